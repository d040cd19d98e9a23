//! The stance foot on the floor (issue 43), by MuJoCo's own positions and contact forces.
//! On MuJoCo's default soft contact (time constant 0.02 s, pyramidal cone) a landing foot
//! crept inside its friction cone and stepping in place walked the robot backward; the
//! model's ground now holds a loaded foot (models/README.md, "Ground").

mod common;

use std::path::{Path, PathBuf};

use fipm::controller::Mode;
use fipm::experiment::scenario::Scenario;
use fipm::experiment::slip::SlipMetrics;
use fipm::profile::Profile;

/// Stepping in place for 30 s on `model` (None: the scenario's own): how far MuJoCo's trunk
/// COM ended from where it started (m) and the feet's slip.
fn step_30_s(mode: Mode, sets: &[&str], model: Option<&Path>, name: &str) -> (f64, SlipMetrics) {
    let (drift, _, slip) = step_30_s_range(mode, sets, model, name);
    (drift, slip)
}

/// [`step_30_s`] with the trunk COM's range over the run (largest less smallest x, m).
fn step_30_s_range(
    mode: Mode,
    sets: &[&str],
    model: Option<&Path>,
    name: &str,
) -> (f64, f64, SlipMetrics) {
    let mut s = common::sets(sets);
    s.push("sim.duration=30".into());
    let cfg = fipm::config::Config::load(None, &s).unwrap();
    let file = model.map_or_else(|| common::model_path("biped.xml"), Path::to_path_buf);
    let m = Scenario::STEP.prepare_model(&file, &cfg).unwrap();
    let dir = common::out(name);
    let o = common::run_on(
        Scenario::STEP,
        mode.label(),
        &m,
        &cfg,
        Some(Profile::zero()),
        Some(&dir),
        None,
    );
    let summary = o.into_walk().unwrap();
    assert!(!summary.fell, "{name}: fell ({:?})", summary.fall_reason);
    // The trace's x is MuJoCo's trunk COM (ground truth), not the controller's estimate.
    let x = common::floats(&dir, "trace.csv", "x");
    let drift = x[x.len() - 1] - x[0];
    let range =
        x.iter().fold(f64::MIN, |a, &b| a.max(b)) - x.iter().fold(f64::MAX, |a, &b| a.min(b));
    std::fs::remove_dir_all(&dir).unwrap();
    (
        drift,
        range,
        summary.slip.expect("a MuJoCo run reports slip"),
    )
}

/// Whether the loaded feet held: under 2 mm over any one loaded interval, under 5 mm net
/// over the run (the soft contact slid them 5 cm).
/// Both by the sole's middle and where the foot presses (`slide_*`).
fn held(slip: &SlipMetrics) -> bool {
    slip.slip_stance_max < 0.002
        && slip.slip_net_max_abs < 0.005
        && slip.slide_stance_max < 0.002
        && slip.slide_net_max_abs < 0.005
}

/// `models/` copied into a scratch folder with `edit` applied to robot.xml's text.
fn models_with(name: &str, edit: impl Fn(&str) -> String) -> PathBuf {
    let dir = common::scratch(name);
    for f in ["biped.xml", "robot.xml"] {
        let text = std::fs::read_to_string(common::model_path(f)).unwrap();
        let text = if f == "robot.xml" {
            let edited = edit(&text);
            assert_ne!(edited, text, "{name}: the edit changed nothing");
            edited
        } else {
            text
        };
        std::fs::write(dir.join(f), text).unwrap();
    }
    dir.join("biped.xml")
}

/// The model with its ground back at MuJoCo's default contact (0.02 s) and pyramidal cone,
/// as it was.
fn soft_ground(name: &str, extra: &str) -> PathBuf {
    let extra = extra.to_string();
    models_with(name, move |t| {
        t.replace("solref=\"-2770 -1404\"", "solref=\"0.02 1\"")
            .replace(" solimp=\"0.5 0.95 0.002\"", "")
            .replace(" cone=\"elliptic\"", &extra)
    })
}

#[test]
fn stepping_in_place_30_s_the_feet_hold_and_the_robot_stays_where_it_stood() {
    let (drift, slip) = step_30_s(Mode::Fipm, &[], None, "hold-fipm");
    eprintln!("fipm: drift {drift:.4} m, {slip:?}");
    assert!(drift.abs() < 0.005, "the trunk moved {drift} m");
    assert!(held(&slip), "the loaded feet slid {slip:?}");
}

/// The IPM and the paper's controller: their feet hold as well. What their trunks still do
/// stepping in place (printed) is their controllers' drift over feet that stand still, not
/// slip: the IPM holds its place by foot placement alone, and the paper's laws carry the
/// bias of their massless-leg pendulum point (tests/paper_preset.rs).
#[test]
fn on_the_ipm_and_the_papers_controller_the_feet_hold_too() {
    for (mode, sets, name) in [
        (Mode::Ipm, &[][..], "hold-ipm"),
        (Mode::Fipm, &["preset=paper"][..], "hold-paper"),
    ] {
        let (drift, slip) = step_30_s(mode, sets, None, name);
        eprintln!("{name}: drift {drift:.4} m, {slip:?}");
        assert!(held(&slip), "{name}: the loaded feet slid {slip:?}");
    }
}

/// Figure 7 (a): an IPM "cannot stay stopped: it cycles R-S-T-U ... moving about 0.2 m back
/// and forth". On feet that hold, the IPM on the paper's own neutral point (the mirror point
/// x_st of eq. 24) wanders by a tenth of a metre and more while stepping in place, as the
/// paper's reduced model does; our IPM (its mode's departures, the orbit neutral first) keeps
/// within centimetres but does not stop either. The paper preset's IPM runs the mirror point
/// too. No loaded foot slides over a stance in any of them: what the trunk does here is the
/// IPM's, not the floor's. (The FIPM, whose ankle can stop the body, stays within 5 mm:
/// the first test.)
#[test]
fn the_ipm_cannot_stay_stopped_on_feet_that_hold() {
    for (sets, name) in [
        (&[][..], "ipm-own"),
        (&["walk.placement_neutral=\"mirror\""][..], "ipm-mirror"),
        (&["preset=paper"][..], "ipm-paper"),
    ] {
        let (drift, range, slip) = step_30_s_range(Mode::Ipm, sets, None, name);
        eprintln!("{name}: drift {drift:.4} m, range {range:.4} m, {slip:?}");
        assert!(
            slip.slip_stance_max < 0.002,
            "{name}: a loaded foot slid {slip:?}"
        );
        if name == "ipm-own" {
            assert!(range > 0.01 && range < 0.05, "{name}: range {range} m");
        } else {
            assert!(range > 0.1, "{name}: range {range} m");
        }
    }
}

#[test]
fn on_mujocos_default_contact_the_feet_crept_inside_their_friction_cone() {
    let (drift, slip) = step_30_s(Mode::Fipm, &[], Some(&soft_ground("soft", "")), "soft");
    eprintln!("0.02 s ground: drift {drift:.4} m, {slip:?}");
    assert!(slip.slip_net_max_abs > 0.02, "{slip:?}");
    assert!(drift < -0.03, "drift {drift} m");
    // A flat sole creeping on a flat floor: the foot's velocity where it presses, integrated,
    // is the motion of its middle (two measures of one slide; on a stone's edge they part).
    assert!(
        (slip.slide_net_max_abs - slip.slip_net_max_abs).abs() < 0.1 * slip.slip_net_max_abs,
        "{slip:?}"
    );
    // At a tangential force far inside the floor's friction cone (mu = 1): the creep of the
    // soft contact, not a foot asking for more than the floor gives.
    let ratio = slip.slip_force_ratio_mean.unwrap();
    assert!(ratio < 0.3, "mean |Fx|/Fz while sliding {ratio}");
    // MuJoCo's noslip solver hardens friction toward its reference acceleration, which is
    // that contact's own damping: the landing foot is still slowed, not held.
    let noslip = soft_ground("noslip", " noslip_iterations=\"10\"");
    let (_, slip) = step_30_s(Mode::Fipm, &[], Some(&noslip), "noslip");
    eprintln!("0.02 s ground, noslip 10: {slip:?}");
    assert!(slip.slip_net_max_abs > 0.02, "{slip:?}");
}

#[test]
fn five_times_the_friction_sank_the_feet_on_the_soft_ground_and_stands_now() {
    // MuJoCo's pyramidal cone softens the contact with the square of the friction: on the
    // old ground the feet sank until a calf touched it; the elliptic cone does not.
    let cfg = fipm::config::Config::load(
        None,
        &common::sets(&["model.friction_scale=5", "sim.duration=1"]),
    )
    .unwrap();
    let m = Scenario::STEP
        .prepare_model(&soft_ground("soft-x5", ""), &cfg)
        .unwrap();
    let s = common::run_on(Scenario::STEP, "fipm", &m, &cfg, None, None, None)
        .into_walk()
        .unwrap();
    assert_eq!(
        s.fall_reason.as_deref(),
        Some("a part other than a foot touches the ground")
    );
    let (_, slip) = step_30_s(Mode::Fipm, &["model.friction_scale=5"], None, "x5");
    assert!(held(&slip), "{slip:?}");
}

#[test]
fn after_the_dumbbell_the_robot_stays_within_1_cm_of_where_it_stood() {
    let s = common::sets(&["sim.duration=20"]);
    let (summary, dir) = common::run(Scenario::DUMBBELL, Mode::Fipm, Profile::zero(), &s, "db20");
    assert!(!summary.fell);
    let r = summary
        .disturbance
        .recovery()
        .expect("a dumbbell's recovery");
    let (t0, x0) = (r.t.unwrap(), r.x_at.unwrap());
    let (t, x) = (
        common::floats(&dir, "trace.csv", "t"),
        common::floats(&dir, "trace.csv", "x"),
    );
    std::fs::remove_dir_all(&dir).unwrap();
    let worst = t
        .iter()
        .zip(&x)
        .filter(|(t, _)| **t >= t0 + 5.0)
        .map(|(_, x)| (x - x0).abs())
        .fold(0.0, f64::max);
    eprintln!(
        "dumbbell: pushed back {} m; from 5 s after: {worst:.4} m",
        r.excursion
    );
    assert!(r.excursion > 0.02, "pushed back only {} m", r.excursion);
    assert!(worst < 0.01, "{worst} m from where it stood");
}

#[test]
fn on_snow_and_stones_no_loaded_foot_slides_over_one_stance() {
    // Snow is slippery (friction 0.3): a foot may slide there when the controller asks more
    // of it, but not over one stance more than on the floor.
    for (kind, name) in [(Scenario::SNOW, "snow"), (Scenario::STONES, "stones")] {
        let (summary, dir) = common::run(kind, Mode::Fipm, Profile::zero(), &[], name);
        std::fs::remove_dir_all(&dir).unwrap();
        assert!(!summary.fell, "{name}: fell");
        let slip = summary.slip.unwrap();
        eprintln!("{name}: {slip:?}");
        assert!(slip.slip_stance_max < 0.002, "{name}: {slip:?}");
    }
}

//! The stance foot on the floor (issue 43), by MuJoCo's own positions and contact forces:
//! the slip metric every run now reports, and the cause it found. On the model's ground
//! (MuJoCo's default soft contact, time constant 0.02 s) a landing foot creeps inside its
//! friction cone; MuJoCo's noslip solver does not stop it, and a ground contact at the
//! stiffest time constant MuJoCo allows does. The model keeps its ground until the gains are
//! retuned on a stiffer one (models/README.md, "Ground").

mod common;

use std::path::{Path, PathBuf};

use fipm::controller::Mode;
use fipm::experiment::scenario::Scenario;
use fipm::experiment::slip::SlipMetrics;
use fipm::profile::Profile;

/// Stepping in place for 30 s on `model` (None: the scenario's own): how far MuJoCo's trunk
/// COM ended from where it started (m) and the feet's slip.
fn step_30_s(mode: Mode, sets: &[&str], model: Option<&Path>, name: &str) -> (f64, SlipMetrics) {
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
    std::fs::remove_dir_all(&dir).unwrap();
    (drift, summary.slip.expect("a MuJoCo run reports slip"))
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

/// The floor with a contact time constant of 0.001 s (2 x the 0.0005 s timestep, the
/// stiffest MuJoCo allows), its parameters the contact's (`solmix`).
fn stiff_ground(name: &str) -> PathBuf {
    models_with(name, |t| {
        t.replace(
            "<geom name=\"floor\" type=\"plane\"",
            "<geom name=\"floor\" solref=\"0.001 1\" solmix=\"1000\" type=\"plane\"",
        )
    })
}

#[test]
fn on_the_default_floor_the_loaded_feet_creep_inside_their_friction_cone() {
    let (drift, slip) = step_30_s(Mode::Fipm, &[], None, "soft");
    eprintln!("default floor: drift {drift:.4} m, {slip:?}");
    // The feet slide back while loaded, and the trunk with them...
    assert!(slip.slip_net_max_abs > 0.02, "{slip:?}");
    assert!(drift < -0.03, "drift {drift} m");
    // ... at a tangential force far inside the floor's friction cone (mu = 1): the creep of
    // the soft contact, not a foot asking for more than the floor gives.
    let ratio = slip.slip_force_ratio_mean.unwrap();
    assert!(ratio < 0.3, "mean |Fx|/Fz while sliding {ratio}");
}

#[test]
fn the_noslip_solver_does_not_stop_the_creep() {
    // Noslip hardens friction toward its reference acceleration, which is the soft
    // contact's own damping: the landing foot is still slowed, not held.
    let model = models_with("noslip", |t| {
        t.replace(
            "integrator=\"Euler\"",
            "integrator=\"Euler\" noslip_iterations=\"10\"",
        )
    });
    let (drift, slip) = step_30_s(Mode::Fipm, &[], Some(&model), "noslip");
    eprintln!("noslip 10: drift {drift:.4} m, {slip:?}");
    assert!(slip.slip_net_max_abs > 0.02, "{slip:?}");
}

#[test]
fn a_ground_at_the_stiffest_time_constant_holds_the_feet_in_both_modes() {
    let model = stiff_ground("stiff");
    for (mode, name) in [(Mode::Fipm, "stiff-fipm"), (Mode::Ipm, "stiff-ipm")] {
        let (drift, slip) = step_30_s(mode, &[], Some(&model), name);
        eprintln!("{name}: drift {drift:.4} m, {slip:?}");
        assert!(
            slip.slip_net_max_abs < 0.002 && slip.slip_stance_max < 0.002,
            "{name}: the loaded feet slid {slip:?}"
        );
    }
    // The FIPM, whose ankle holds its place, then stays where it stood.
    let (drift, _) = step_30_s(Mode::Fipm, &[], Some(&model), "stiff-fipm-again");
    assert!(drift.abs() < 0.005, "the trunk moved {drift} m");
}

#[test]
fn five_times_the_friction_sinks_the_feet_on_the_soft_floor_not_on_the_stiff_one() {
    // MuJoCo's pyramidal cone softens the contact with the square of the friction: on the
    // default floor the feet sink until a calf touches it.
    let cfg = fipm::config::Config::load(
        None,
        &common::sets(&["model.friction_scale=5", "sim.duration=1"]),
    )
    .unwrap();
    let m = Scenario::STEP
        .prepare_model(&common::model_path("biped.xml"), &cfg)
        .unwrap();
    let o = common::run_on(Scenario::STEP, "fipm", &m, &cfg, None, None, None);
    let s = o.into_walk().unwrap();
    assert!(s.fell, "stood at friction x5 on the soft floor");
    assert_eq!(
        s.fall_reason.as_deref(),
        Some("a part other than a foot touches the ground")
    );
    let (_, slip) = step_30_s(
        Mode::Fipm,
        &["model.friction_scale=5"],
        Some(&stiff_ground("stiff-x5")),
        "stiff-x5",
    );
    assert!(slip.slip_net_max_abs < 0.005, "{slip:?}");
}

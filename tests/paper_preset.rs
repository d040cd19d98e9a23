//! The paper's controller (`--preset paper`: every departure off, every reading on) on our
//! robot: it walks, steps in place and takes every disturbance of Figures 14 and 15, and what
//! it does not reach (the displacement targets) is the bias the paper's massless-leg pendulum
//! point predicts.

mod common;

use std::path::Path;

use fipm::controller::Mode;
use fipm::experiment::scenario::Scenario;
use fipm::profile::Profile;

/// Share of the ticks 0.03-0.20 s into each support on which the swing foot carries more than
/// 20 N by MuJoCo's contact forces (the trace's ground truth `grf_l`, `grf_r`).
fn loaded_swing_share(dir: &Path) -> f64 {
    let mut rd = csv::Reader::from_path(dir.join("trace.csv")).unwrap();
    let h = rd.headers().unwrap().clone();
    let col = |n: &str| h.iter().position(|c| c == n).unwrap();
    let (t, stance, grf_l, grf_r) = (col("t"), col("stance"), col("grf_l"), col("grf_r"));
    let (mut since, mut prev, mut n, mut loaded) = (0.0, String::new(), 0usize, 0usize);
    for r in rd.records() {
        let r = r.unwrap();
        let now: f64 = r[t].parse().unwrap();
        if r[stance] != *prev {
            prev = r[stance].to_string();
            since = now;
        }
        if (0.03..=0.20).contains(&(now - since)) {
            let swing = if prev == "L" { &r[grf_r] } else { &r[grf_l] };
            n += 1;
            loaded += usize::from(swing.parse::<f64>().unwrap() > 20.0);
        }
    }
    assert!(n > 100, "{n} ticks");
    loaded as f64 / n as f64
}

#[test]
fn the_papers_controller_meets_figure_12s_targets_on_the_fitted_robot() {
    // The paper's walk session (Figure 12), on which walk.height_wn was picked, and a
    // faster profile nothing was picked on (0.5 m/s reached at 0.25 m/s^2, then a stop):
    // height p99 within 5 mm, pitch within 0.1 rad, displacement within 0.1 m.
    let fast = common::fast_profile();
    for (name, profile, duration) in [
        ("session", Scenario::WALK.profile_from(None).unwrap(), None),
        ("fast", fast, Some(14.0)),
    ] {
        let mut s = common::sets(&["preset=paper"]);
        s.extend(duration.map(|d| format!("sim.duration={d}")));
        let (summary, dir) = common::run(Scenario::WALK, Mode::Fipm, profile, &s, name);
        std::fs::remove_dir_all(dir).unwrap();
        let m = &summary.metrics;
        assert!(!summary.fell, "{name}: fell at {:?}", summary.fall_time);
        assert!(m.height_error_p99 <= 0.005, "{name}: {m:?}");
        assert!(m.pitch_error_max_abs <= 0.1, "{name}: {m:?}");
        assert!(m.displacement_error_max <= 0.1, "{name}: {m:?}");
    }
}

#[test]
fn the_papers_controller_walks_steps_and_takes_every_disturbance() {
    let paper = common::sets(&["preset=paper"]);
    let runs = [
        (Scenario::WALK, Mode::Fipm),
        (Scenario::STEP, Mode::Fipm),
        (Scenario::DUMBBELL, Mode::Fipm),
        (Scenario::PUSH, Mode::Fipm),
        (Scenario::KICK, Mode::Fipm),
        (Scenario::SNOW, Mode::Fipm),
        (Scenario::STONES, Mode::Fipm),
        (Scenario::WALK, Mode::Ipm),
        (Scenario::STEP, Mode::Ipm),
    ];
    for (kind, mode) in runs {
        let profile = kind.profile_from(None).unwrap();
        let name = format!("paper-{kind}-{}", mode.label());
        let (s, dir) = common::run(kind, mode, profile, &paper, &name);
        assert!(
            !s.fell,
            "{kind} {mode:?} fell at {:?}: {:?}",
            s.fall_time, s.fall_reason
        );
        assert!(s.metrics.pitch_error_max_abs < 0.1, "{kind} {mode:?}");
        std::fs::remove_dir_all(dir).unwrap();
    }
    // A velocity profile the readings were not chosen on: 0.3 m/s for 20 s.
    let p = Profile::from_csv(&Path::new(env!("CARGO_MANIFEST_DIR")).join("profiles/walk-0.3.csv"))
        .unwrap();
    for mode in Mode::BOTH {
        let (s, dir) = common::run(Scenario::WALK, mode, p.clone(), &paper, "paper-0.3");
        assert!(!s.fell, "{mode:?} at 0.3 m/s fell at {:?}", s.fall_time);
        std::fs::remove_dir_all(dir).unwrap();
    }
}

#[test]
fn the_lift_reading_lifts_the_swing_foot_off_the_ground() {
    // Stepping in place from rest, eq. 25 as printed keeps the swing foot down (x v >= 0 from
    // the first ticks): MuJoCo's contact forces show it loaded early in most supports. With
    // the lift at the start of each support, it is off the ground.
    let run = |extra: &[&str]| {
        let mut s = common::sets(&["preset=paper", "sim.duration=6"]);
        s.extend(common::sets(extra));
        let (summary, dir) = common::run(
            Scenario::STEP,
            Mode::Fipm,
            Profile::zero(),
            &s,
            &format!("lift-{}", extra.len()),
        );
        let share = loaded_swing_share(&dir);
        let steps = common::floats(&dir, "steps.csv", "t").len();
        std::fs::remove_dir_all(dir).unwrap();
        (summary, share, steps)
    };
    let (read, read_share, read_steps) = run(&[]);
    let (literal, literal_share, _) = run(&["walk.lift_each_support=false"]);
    assert!(!read.fell && read_steps >= 4, "{read_steps} steps");
    assert!(read_share < 0.05, "swing foot loaded on {read_share}");
    assert!(
        literal_share > 0.5,
        "literal eq. 25: swing foot loaded on {literal_share} (fell {})",
        literal.fell
    );
}

#[test]
fn the_papers_drift_is_the_bias_of_its_massless_leg_pendulum_point() {
    // Eq. 22 cancels gravity on the trunk COM (eq. 31), but the whole robot's COM is delta
    // ahead of it wherever the legs' mass is not under the trunk COM. Then
    // m z x'' = m g delta - k v with k = m z0 / dT, so the body settles at
    // v = g delta dT / z0 instead of 0: a drift no foot placement removes while the ankle
    // holds the ZMP inside the foot. The model puts delta at 0 in the standing pose
    // (models/README.md); stepping in place the lifted leg moves it. delta here is MuJoCo's
    // joint angles through the model's mass layout, tick by tick.
    let model = fipm::mujoco::Model::from_xml(common::model_path("biped.xml")).unwrap();
    let robot = fipm::robot::RobotParams::from_model(&model).unwrap();
    // Eq. 25 alone (the rest_descent reading off): the body creeps toward its support and
    // the foot stays up, so the ankle alone holds the ZMP and the bias shows as a drift.
    // With the reading the robot steps in place and eq. 24's integral term takes it out.
    let rest_off = "walk.rest_descent=false";
    let cfg = fipm::config::Config::load(None, &common::sets(&["preset=paper", rest_off])).unwrap();
    let s = common::sets(&["preset=paper", rest_off, "sim.duration=8"]);
    let (summary, dir) = common::run(Scenario::STEP, Mode::Fipm, Profile::zero(), &s, "drift");
    let col = |n: &str| common::floats(&dir, "trace.csv", n);
    let (t, vx, pitch) = (col("t"), col("vx"), col("pitch"));
    let q: Vec<Vec<f64>> = ["hip_l", "knee_l", "ankle_l", "hip_r", "knee_r", "ankle_r"]
        .iter()
        .map(|j| col(&format!("q_{j}")))
        .collect();
    std::fs::remove_dir_all(dir).unwrap();
    assert!(!summary.fell);
    let (mut delta, mut drift, mut n) = (0.0, 0.0, 0.0);
    for i in (0..t.len()).filter(|&i| (1.0..8.0).contains(&t[i])) {
        let angles: fipm::robot::JointAngles = std::array::from_fn(|k| q[k][i]);
        let side = fipm::robot::Side::L;
        let whole = robot.mass_model.com_from_ankle(side, pitch[i], &angles);
        let leg = fipm::kinematics::LegAngles {
            hip: angles[fipm::robot::jidx(side, fipm::robot::Joint::Hip)],
            knee: angles[fipm::robot::jidx(side, fipm::robot::Joint::Knee)],
        };
        let trunk = robot.leg.forward(pitch[i], leg);
        delta += whole.0 - trunk.0;
        drift += vx[i];
        n += 1.0;
    }
    let (delta, drift) = (delta / n, drift / n);
    let predicted = robot.g * delta * cfg.walk.ankle_dt / cfg.walk.z0;
    assert!(delta.abs() > 1e-3, "delta {delta} m: no bias to test");
    assert!(
        (drift / predicted - 1.0).abs() < 0.25,
        "drift {drift} m/s, predicted {predicted} m/s from delta {delta} m"
    );
}

#[test]
fn the_rest_reading_keeps_the_robot_stepping_after_the_dumbbell() {
    // Figure 14 (a): the paper's robot stepped in place through the whole dumbbell test.
    // Eq. 25 alone holds the swing foot up while the body creeps toward its support on the
    // pendulum's E = 0 line, which after the impact it does for as long as we looked; the
    // rest_descent reading lets the foot down when the body will not arrive within a step.
    // Observed on MuJoCo's contact forces (the trace's grf_l, grf_r) from 6 to 12 s.
    let run = |reading: &str| {
        let s = common::sets(&["preset=paper", "sim.duration=12", reading]);
        let (summary, dir) = common::run(
            Scenario::DUMBBELL,
            Mode::Fipm,
            Profile::zero(),
            &s,
            &format!("rest-{reading}"),
        );
        assert!(!summary.fell, "{reading}: {:?}", summary.fall_reason);
        let back = summary
            .disturbance
            .recovery()
            .expect("the dumbbell struck")
            .back_within_5cm_after;
        let col = |n: &str| common::floats(&dir, "trace.csv", n);
        let (t, l, r) = (col("t"), col("grf_l"), col("grf_r"));
        std::fs::remove_dir_all(dir).unwrap();
        let window: Vec<usize> = (0..t.len()).filter(|&i| t[i] >= 6.0).collect();
        let off =
            |f: &[f64]| window.iter().filter(|&&i| f[i] < 1.0).count() as f64 / window.len() as f64;
        (off(&l), off(&r), back)
    };
    let (l, r, back) = run("walk.rest_descent=true");
    assert!(
        l > 0.2 && r > 0.2,
        "with the reading each foot is off the ground part of the time: left {l:.3}, right {r:.3}"
    );
    // Figure 14 (a)'s return, on the shipped preset: within 5 cm of where it was struck
    // within 6 s of the impact, and from then on to the end of the run.
    assert!(
        back.is_some_and(|b| b <= 6.0),
        "back within 5 cm after {back:?}"
    );
    let (l, r, _) = run("walk.rest_descent=false");
    assert!(
        l.max(r) > 0.99 && l.min(r) < 0.01,
        "eq. 25 alone: one foot held up, the other never lifted: left {l:.3}, right {r:.3}"
    );
}

#[test]
fn the_paper_presets_gains_are_the_fit_it_ships() {
    // studies/fitted-paper.toml is what scripts/fit_all.sh fitted (its lowest-cost start);
    // --preset paper carries exactly those values, the robot's foot among them, and the
    // default preset fipm's own.
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/studies/fitted-paper.toml"
    ))
    .unwrap();
    let file: toml::Table = text.parse().unwrap();
    let paper = fipm::config::Config::load(None, &common::sets(&["preset=paper"])).unwrap();
    let ours = fipm::config::Config::default();
    let have = toml::Table::try_from(&paper).unwrap();
    let default = toml::Table::try_from(&ours).unwrap();
    let mut n = 0;
    for (section, table) in &file {
        for (key, value) in table.as_table().unwrap() {
            let want = value.as_float().unwrap();
            assert_eq!(have[section][key].as_float(), Some(want), "{section}.{key}");
            assert_ne!(
                default[section][key].as_float(),
                Some(want),
                "{section}.{key}"
            );
            n += 1;
        }
    }
    assert_eq!(n, fipm::config::PAPER_GAINS.len());
    assert_eq!(paper.walk.zmp_margin, 0.015, "fitted at this margin");
}

/// The targets of `studies/fit-paper-all.toml` that the shipped preset meets (in
/// tables/fit-all.md, the row of the winning start, and the preset's row once the fit has
/// run on a build that carries it); the study file's own bands are checked, none widened.
const MET_BY_THE_PRESET: &[&str] = &[
    "reduced.f_energy_before_touchdown",
    "reduced.o_rest_after",
    "walk.displacement_error_max",
    "walk.height_error_p99",
    "walk.pitch_error_max_abs",
    "dumbbell.excursion_signed",
    "dumbbell.offset_after_8s_max",
    "dumbbell.ctrl_foot_error_max_abs_before_disturbance",
];

#[test]
fn the_shipped_preset_meets_the_bands_its_fit_met() {
    // The objective of studies/fit-paper-all.toml on --preset paper as the binary carries it:
    // the one-candidate study scripts/fit_all.sh scores the preset with (the fit's keys
    // dropped from [set], so the preset's values stand; one candidate, the start).
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/studies/fit-paper-all.toml"
    ))
    .unwrap();
    let mut study: toml::Table = text.parse().unwrap();
    let optimize = study["optimize"].as_table().unwrap().clone();
    let keys = optimize["keys"].as_table().unwrap();
    let set = study["set"].as_table_mut().unwrap();
    set.retain(|k, _| !keys.contains_key(k));
    study["optimize"].as_table_mut().unwrap()["budget"] = toml::Value::Integer(1);
    // The grounds' profiles are relative to the checkout, where the fit runs; this runs in
    // a scratch folder.
    if let Some(profiles) = study["optimize"]
        .as_table_mut()
        .unwrap()
        .get_mut("profiles")
        .and_then(|p| p.as_table_mut())
    {
        for (_, path) in profiles.iter_mut() {
            let rel = path.as_str().unwrap().to_string();
            let full = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(rel);
            *path = toml::Value::String(full.to_str().unwrap().to_string());
        }
    }
    let d = common::scratch("preset-bands");
    std::fs::write(d.join("shipped.toml"), toml::to_string(&study).unwrap()).unwrap();
    let (code, err) = common::fipm(&["study", "run", "shipped.toml", "--out", "o"], &d);
    assert_eq!(code, 0, "{err}");
    let mut rd = csv::Reader::from_path(d.join("o/results.csv")).unwrap();
    let header = rd.headers().unwrap().clone();
    let row = rd.records().next().unwrap().unwrap();
    let value = |name: &str| -> &str { &row[header.iter().position(|h| h == name).unwrap()] };
    assert_eq!(value("fell"), "0", "a scenario of the objective fell");
    let objective = optimize["objective"].as_table().unwrap();
    for target in MET_BY_THE_PRESET {
        let band = objective[*target].as_table().unwrap();
        let v: f64 = value(target).parse().unwrap();
        let lo = band.get("min").and_then(|x| x.as_float());
        let hi = band.get("max").and_then(|x| x.as_float());
        assert!(
            lo.is_none_or(|lo| v >= lo) && hi.is_none_or(|hi| v <= hi),
            "{target} = {v}, band {lo:?} to {hi:?}"
        );
    }
    assert!(!MET_BY_THE_PRESET.is_empty());
    std::fs::remove_dir_all(d).unwrap();
}

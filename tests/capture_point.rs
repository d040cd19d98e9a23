//! The capture-point baseline (`--mode capture-point`, src/controller/capture.rs) in the
//! closed loop: it walks the paper's session within the FIPM's band, its CoP command stays on
//! the model's sole, its stepping goes the way a push goes, and it survives the 150 N pushes
//! and the dumbbell.

use std::path::PathBuf;

use fipm::config::Config;
use fipm::experiment::metrics::WalkMetrics;
use fipm::experiment::registry::CAPTURE_POINT;
use fipm::experiment::runner::Summary;
use fipm::experiment::scenario::Scenario;
use fipm::profile::Profile;
use fipm::robot::RobotParams;

mod common;
use common::floats;

/// `fipm run SCENARIO --mode capture-point` with `sets`, on the scenario's own profile
/// unless `profile` is given.
fn run(
    kind: &'static Scenario,
    sets: &[String],
    profile: Option<Profile>,
    name: &str,
) -> (Summary<WalkMetrics>, PathBuf) {
    let cfg = Config::load(None, sets).unwrap();
    let model = kind
        .prepare_model(&common::model_path(kind.model_file), &cfg)
        .unwrap();
    let dir = common::out(name);
    let s = common::run_on(kind, CAPTURE_POINT, &model, &cfg, profile, Some(&dir), None);
    assert_eq!(s.mode, CAPTURE_POINT);
    (s.into_walk().unwrap(), dir)
}

fn robot() -> RobotParams {
    let model = fipm::mujoco::Model::from_xml(common::model_path("biped.xml")).unwrap();
    RobotParams::from_model(&model).unwrap()
}

/// Every commanded CoP (the trace's `zmp_cmd`, written to 0.1 mm) lies on the sole, between
/// the model's heel and toe less `walk.zmp_margin`; returns the share of single-support
/// ticks whose command is off the ankle (the ankle strategy at work).
fn assert_cop_on_the_sole(dir: &std::path::Path) -> f64 {
    let r = robot();
    let margin = Config::default().walk.zmp_margin;
    let (heel, toe) = (r.heel + margin, r.toe - margin);
    let cmd = floats(dir, "trace.csv", "zmp_cmd");
    for (k, &p) in cmd.iter().enumerate() {
        assert!(
            p >= heel - 5e-5 && p <= toe + 5e-5,
            "tick {k}: CoP command {p} m off the sole [{heel}, {toe}]"
        );
    }
    cmd.iter().filter(|p| p.abs() > 1e-3).count() as f64 / cmd.len() as f64
}

#[test]
fn it_walks_the_papers_session_within_the_fipms_band() {
    // `fipm run walk --mode capture-point`: the paper's session (profiles/walk.csv), to 4 s
    // after its last change, as the FIPM's test (tests/walk.rs) runs it; that test asks 0.1 m
    // of displacement error and 0.1 rad of pitch.
    let p = Profile::paper_session();
    let sets = [format!("sim.duration={}", p.last_change() + 4.0)];
    let (s, dir) = run(Scenario::WALK, &sets, Some(p), "cp-walk");
    let m = &s.metrics;
    assert!(!s.fell, "fell: {:?}", s.fall_reason);
    assert!(
        m.displacement_error_max <= 0.1,
        "displacement {}",
        m.displacement_error_max
    );
    assert!(
        m.pitch_error_max_abs <= 0.1,
        "pitch {}",
        m.pitch_error_max_abs
    );
    assert!(m.steps > 20, "{} steps", m.steps);
    assert!(m.rest_after_stop.expect("comes to rest") < 3.0);
    let active = assert_cop_on_the_sole(&dir);
    assert!(
        active > 0.1,
        "the ankle moves the CoP on {active} of the ticks"
    );
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn a_body_too_fast_gets_its_foot_placed_further_ahead() {
    // Stepping in place, pushed forward or backward: the first placement after the push goes
    // the way the body goes, further than any placement before it. 300 N, not the FIPM's
    // test's 150 N: the capture point's ankle takes a 150 N push inside the sole, and its body
    // is back at rest before the next touchdown (the steps after it are placed as before).
    for force in [300.0, -300.0] {
        let sets = ["sim.duration=3".to_string(), format!("push.force={force}")];
        let cfg = Config::load(None, &sets).unwrap();
        let (_, dir) = run(
            Scenario::PUSH,
            &sets,
            Some(Profile::zero()),
            &format!("cp-place{force}"),
        );
        let t = floats(&dir, "steps.csv", "t");
        let cmd = floats(&dir, "steps.csv", "x_sw_cmd");
        let before = (0..t.len())
            .filter(|&i| t[i] < cfg.push.time)
            .map(|i| cmd[i].abs())
            .fold(0.0, f64::max);
        let after = (0..t.len())
            .find(|&i| t[i] > cfg.push.time + cfg.push.duration)
            .expect("a step after the push");
        assert!(
            cmd[after] * force > 0.0 && cmd[after].abs() > before,
            "push {force}: placement {} against it or not beyond {before}",
            cmd[after]
        );
        std::fs::remove_dir_all(dir).unwrap();
    }
}

#[test]
fn it_survives_the_150_n_pushes_and_the_dumbbell() {
    // The main job's runs: the pushes for 8 s, the dumbbell for 20 s.
    for (kind, sets, name) in [
        (Scenario::PUSH, vec!["sim.duration=8"], "cp-push-fwd"),
        (
            Scenario::PUSH,
            vec!["sim.duration=8", "push.force=-150"],
            "cp-push-back",
        ),
        (Scenario::DUMBBELL, vec!["sim.duration=20"], "cp-dumbbell"),
    ] {
        let sets: Vec<String> = sets.into_iter().map(String::from).collect();
        let (s, dir) = run(kind, &sets, None, name);
        assert!(!s.fell, "{name}: fell: {:?}", s.fall_reason);
        assert_cop_on_the_sole(&dir);
        std::fs::remove_dir_all(dir).unwrap();
    }
}

//! The walking controller on short runs: sign conventions in the closed loop, tracking,
//! stopping, and IPM's zero ankle torque.

use std::path::{Path, PathBuf};

use fipm::config::Config;
use fipm::controller::fipm::Mode;
use fipm::profile::Profile;
use fipm::scenario::{self, ScenarioKind};

const MODEL: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/models/biped.xml");

fn out(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("fipm-walk-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn run(
    name: &str,
    mode: Mode,
    profile: Profile,
    duration: f64,
) -> (scenario::Summary<scenario::WalkMetrics>, PathBuf) {
    let cfg = Config::load(None, &[format!("sim.duration={duration}")]).unwrap();
    let model = scenario::load_model(MODEL.as_ref(), &cfg).unwrap();
    let dir = out(name);
    let o = scenario::run_walk(&model, &cfg, ScenarioKind::Walk, mode, profile, &dir).unwrap();
    (o.summary, dir)
}

fn column(dir: &Path, file: &str, name: &str) -> Vec<String> {
    let mut rd = csv::Reader::from_path(dir.join(file)).unwrap();
    let idx = rd
        .headers()
        .unwrap()
        .iter()
        .position(|h| h == name)
        .unwrap();
    rd.records().map(|r| r.unwrap()[idx].to_string()).collect()
}

fn floats(dir: &Path, file: &str, name: &str) -> Vec<f64> {
    column(dir, file, name)
        .iter()
        .map(|s| s.parse().unwrap())
        .collect()
}

#[test]
fn short_walk_tracks_and_stops() {
    // Speed up to 0.3 m/s, walk, stop: 12 s.
    let p = Profile::new(vec![
        (0.0, 0.0),
        (1.0, 0.0),
        (2.0, 0.3),
        (7.0, 0.3),
        (8.0, 0.0),
    ])
    .unwrap();
    let (s, dir) = run("short", Mode::Fipm, p, 12.0);
    let m = &s.metrics;
    assert!(!s.fell, "fell: {:?}", s.fall_reason);
    assert!(
        m.height_error_p99 <= 0.006,
        "height p99 {}",
        m.height_error_p99
    );
    assert!(
        m.pitch_error_max_abs <= 0.1,
        "pitch {}",
        m.pitch_error_max_abs
    );
    assert!(
        m.displacement_error_max <= 0.1,
        "displacement {}",
        m.displacement_error_max
    );
    assert!(m.x_sw_min >= -0.2 && m.x_sw_max <= 0.2);
    let rest = m.rest_after_stop.expect("comes to rest");
    assert!(rest < 3.0, "rest after {rest} s");
    // Physical consistency: the logged velocity integrates to the logged displacement.
    let (t, x, vx) = (
        floats(&dir, "trace.csv", "t"),
        floats(&dir, "trace.csv", "x"),
        floats(&dir, "trace.csv", "vx"),
    );
    let mut integral = x[0];
    let mut worst: f64 = 0.0;
    for i in 1..t.len() {
        integral += 0.5 * (vx[i] + vx[i - 1]) * (t[i] - t[i - 1]);
        worst = worst.max((integral - x[i]).abs());
    }
    assert!(worst < 0.005, "integral of vx drifts {worst} m from x");
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn a_body_too_fast_gets_its_foot_placed_further_ahead() {
    // Closed loop: steps taken while the body is faster than desired land further ahead of
    // the neutral point (foot error: placement minus x_st at touchdown) than steps taken
    // while it is slower.
    let p = Profile::new(vec![
        (0.0, 0.0),
        (1.0, 0.0),
        (2.0, 0.3),
        (6.0, 0.3),
        (7.0, 0.0),
    ])
    .unwrap();
    let (_, dir) = run("signs", Mode::Fipm, p.clone(), 9.0);
    let t = floats(&dir, "steps.csv", "t");
    let v = floats(&dir, "steps.csv", "vx_est");
    let foot_error = floats(&dir, "steps.csv", "foot_error");
    let mut fast = Vec::new();
    let mut slow = Vec::new();
    for i in 0..t.len() {
        let err = v[i] - p.at(t[i]);
        if err > 0.02 {
            fast.push(foot_error[i]);
        } else if err < -0.02 {
            slow.push(foot_error[i]);
        }
    }
    assert!(
        !fast.is_empty() && !slow.is_empty(),
        "fast {fast:?} slow {slow:?}"
    );
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    assert!(mean(&fast) > mean(&slow), "fast {fast:?} slow {slow:?}");
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn ipm_mode_never_commands_stance_ankle_torque() {
    let (s, dir) = run("ipm", Mode::Ipm, Profile::zero(), 3.0);
    assert_eq!(s.mode, "ipm");
    let t_ankle = floats(&dir, "trace.csv", "t_ankle");
    assert!(t_ankle.iter().all(|&t| t == 0.0));
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn fipm_ankle_keeps_the_commanded_zmp_inside_the_foot() {
    let (s, dir) = run("zmp", Mode::Fipm, Profile::zero(), 4.0);
    let [lo, hi] = s.metrics.zmp_limits;
    for z in floats(&dir, "trace.csv", "zmp_cmd") {
        assert!(
            z >= lo - 1e-9 && z <= hi + 1e-9,
            "zmp_cmd {z} outside [{lo}, {hi}]"
        );
    }
    std::fs::remove_dir_all(dir).unwrap();
}

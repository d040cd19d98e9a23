//! `stand`: 10 s on both feet, and determinism.

mod common;

use fipm::config::Config;
use fipm::experiment::scenario::{self, Scenario};

const MODEL: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/models/biped.xml");

fn out(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("fipm-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

#[test]
fn stands_ten_seconds_without_drift() {
    let cfg = Config::load(None, &["sim.duration=10".into()]).unwrap();
    let model = scenario::load_model(MODEL.as_ref(), &cfg).unwrap();
    let dir = out("stand");
    let o = stand(&model, &cfg, &dir);
    let s = &o;
    assert!(!s.fell, "fell: {:?}", s.fall_reason);
    assert!(
        s.metrics.com_height_drift < 0.005,
        "drift {}",
        s.metrics.com_height_drift
    );
    assert!(
        s.metrics.com_height_offset < 0.005,
        "sag {}",
        s.metrics.com_height_offset
    );
    assert!((s.final_state.t - 10.0).abs() < 0.002);
    // One row per tick plus the header.
    let rows = std::fs::read_to_string(dir.join("trace.csv"))
        .unwrap()
        .lines()
        .count();
    assert_eq!(rows as u64, s.ticks + 1);
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn two_runs_give_identical_bytes() {
    let cfg = Config::load(None, &["sim.duration=2".into()]).unwrap();
    let model = scenario::load_model(MODEL.as_ref(), &cfg).unwrap();
    let (a, b) = (out("det-a"), out("det-b"));
    stand(&model, &cfg, &a);
    stand(&model, &cfg, &b);
    for f in ["trace.csv", "summary.json"] {
        assert_eq!(
            std::fs::read(a.join(f)).unwrap(),
            std::fs::read(b.join(f)).unwrap(),
            "{f}"
        );
    }
    std::fs::remove_dir_all(a).unwrap();
    std::fs::remove_dir_all(b).unwrap();
}

/// `stand` with its own joint servos into `dir`.
fn stand(
    model: &fipm::mujoco::Model,
    cfg: &Config,
    dir: &std::path::Path,
) -> fipm::experiment::runner::Summary<fipm::experiment::metrics::StandMetrics> {
    let s = common::run_on(
        Scenario::STAND,
        "joint-servo",
        model,
        cfg,
        None,
        Some(dir),
        None,
    );
    // Typed by the summary's own metrics, as any program of one's own would.
    s.map_metrics(|m| match m {
        scenario::RunMetrics::Stand(s) => s,
        other => panic!("stand ran another task: {other:?}"),
    })
}

#[test]
fn a_stand_of_under_a_second_reports_no_after_the_first_second_metrics() {
    let cfg = Config::load(None, &["sim.duration=0.5".into()]).unwrap();
    let model = scenario::load_model(MODEL.as_ref(), &cfg).unwrap();
    let dir = out("short-stand");
    let s = stand(&model, &cfg, &dir);
    let m = &s.metrics;
    assert!(
        m.com_height_drift.is_nan() && m.com_height_offset.is_nan() && m.pitch_max_abs.is_nan()
    );
    // The ones of the whole run stay numbers.
    assert!(m.x_excursion.is_finite() && m.zmp_max_abs.is_finite());
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    for k in ["com_height_drift", "com_height_offset", "pitch_max_abs"] {
        assert!(json["metrics"][k].is_null(), "{k}: {}", json["metrics"][k]);
    }
    std::fs::remove_dir_all(dir).unwrap();
}

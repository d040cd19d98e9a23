//! Helpers shared by the scenario tests.
#![allow(dead_code)]

use std::path::{Path, PathBuf};

use fipm::config::Config;
use fipm::controller::fipm::Mode;
use fipm::profile::Profile;
use fipm::scenario::{self, ScenarioKind, Summary, WalkMetrics};

/// A fresh, empty output folder for a test.
pub fn out(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("fipm-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// Runs a walking-controller scenario on its default model with `sets` applied.
pub fn run(
    kind: ScenarioKind,
    mode: Mode,
    profile: Profile,
    sets: &[String],
    name: &str,
) -> (Summary<WalkMetrics>, PathBuf) {
    let cfg = Config::load(None, sets).unwrap();
    let model = scenario::prepare_model(kind, kind.default_model().as_ref(), &cfg).unwrap();
    let dir = out(name);
    let o = scenario::run_walk(&model, &cfg, kind, mode, profile, &dir).unwrap();
    (o, dir)
}

/// One numeric column of a CSV output.
pub fn floats(dir: &Path, file: &str, name: &str) -> Vec<f64> {
    let mut rd = csv::Reader::from_path(dir.join(file)).unwrap();
    let idx = rd
        .headers()
        .unwrap()
        .iter()
        .position(|h| h == name)
        .unwrap_or_else(|| panic!("no column {name}"));
    rd.records()
        .map(|r| r.unwrap()[idx].parse().unwrap())
        .collect()
}

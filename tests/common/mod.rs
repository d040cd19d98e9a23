//! Helpers shared by the scenario tests.
#![allow(dead_code)]

use std::path::{Path, PathBuf};

use fipm::config::Config;
use fipm::controller::Mode;
use fipm::experiment::metrics::WalkMetrics;
use fipm::experiment::observe::Observer;
use fipm::experiment::runner::Summary;
use fipm::experiment::scenario::{self, ModelSource, RunMetrics, RunOptions, Scenario};
use fipm::mujoco::Model;
use fipm::profile::Profile;

/// A model file of the checkout.
pub fn model_path(file: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("models")
        .join(file)
}

/// A fresh, empty output folder for a test.
pub fn out(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("fipm-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// Runs a walking-controller scenario on its default model with `sets` applied.
pub fn run(
    kind: &'static Scenario,
    mode: Mode,
    profile: Profile,
    sets: &[String],
    name: &str,
) -> (Summary<WalkMetrics>, PathBuf) {
    let cfg = Config::load(None, sets).unwrap();
    let model = kind
        .prepare_model(&model_path(kind.model_file), &cfg)
        .unwrap();
    let dir = out(name);
    let o = run_on(
        kind,
        mode.label(),
        &model,
        &cfg,
        Some(profile),
        Some(&dir),
        None,
    );
    (o.into_walk().unwrap(), dir)
}

/// Runs `kind` with the built-in controller `controller` on `model` (prepared for `kind`),
/// after `profile` (none: the scenario's), into `out` if given, `probe` seeing every tick.
pub fn run_on<'a>(
    kind: &Scenario,
    controller: &str,
    model: &'a Model,
    cfg: &Config,
    profile: Option<Profile>,
    out: Option<&'a Path>,
    probe: Option<&'a mut dyn Observer>,
) -> Summary<RunMetrics> {
    let opts = RunOptions {
        out,
        profile,
        probe,
        model: ModelSource::Loaded(model),
        ..RunOptions::default()
    };
    scenario::run_named(kind, Some(controller), cfg, opts).unwrap()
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

/// A fresh scratch folder for a command-line test, named after the test process and `name`.
pub fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("fipm-cmd-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Runs the fipm binary in `cwd`; returns its exit status and stderr.
pub fn fipm(args: &[&str], cwd: &Path) -> (i32, String) {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_fipm"))
        .args(args)
        .current_dir(cwd)
        .output()
        .unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// A profile no gain was picked on: 0.5 m/s (the top of the range) reached at 0.25 m/s^2
/// from 1 s, held to 8 s, then a stop at 10 s (run it 14 s).
pub fn fast_profile() -> Profile {
    Profile::from_csv(&Path::new(env!("CARGO_MANIFEST_DIR")).join("profiles/fast-0.5.csv")).unwrap()
}

/// `KEY=VALUE` strings as `--set` takes them.
pub fn sets(s: &[&str]) -> Vec<String> {
    s.iter().map(|s| s.to_string()).collect()
}

/// The example `name`, built now in this test's profile (a no-op when it is up to date:
/// `cargo test --test NAME` builds no example), in target/<profile>/examples/.
pub fn example_binary(name: &str) -> PathBuf {
    let exe = std::env::current_exe().unwrap();
    // target/<profile>/deps/<test> -> target/<profile>/examples/<name>
    let profile_dir = exe.parent().unwrap().parent().unwrap();
    let mut build = std::process::Command::new(env!("CARGO"));
    build
        .args(["build", "--example", name])
        .current_dir(env!("CARGO_MANIFEST_DIR"));
    if profile_dir.file_name().is_some_and(|n| n == "release") {
        build.arg("--release");
    }
    let status = build.status().unwrap();
    assert!(status.success(), "cargo build --example {name} failed");
    let path = profile_dir.join("examples").join(name);
    assert!(path.exists(), "{} is not built", path.display());
    path
}

//! Bad input: a clear error naming the input, a non-zero exit, nothing left behind, no hang.

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

const BIN: &str = env!("CARGO_BIN_EXE_fipm");
const BROKEN: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/broken.xml");

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("fipm-cli-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Runs fipm with stdin closed in `cwd`; returns (exit code, stderr). Fails the test on a hang.
fn fipm(args: &[&str], cwd: &Path) -> (i32, String) {
    let mut child = Command::new(BIN)
        .args(args)
        .current_dir(cwd)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let start = Instant::now();
    while child.try_wait().unwrap().is_none() {
        if start.elapsed() > Duration::from_secs(60) {
            child.kill().unwrap();
            panic!("fipm {args:?} hung");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    let out = child.wait_with_output().unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn assert_nothing_left(dir: &Path) {
    let left: Vec<_> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert!(
        left.is_empty(),
        "left behind in {}: {left:?}",
        dir.display()
    );
}

fn rejects(args: &[&str], must_name: &str) {
    let cwd = scratch(&must_name.replace(['/', '.', '='], "_"));
    let out = cwd.join("out");
    let mut full = vec![
        "run",
        "stand",
        "--out",
        out.to_str().unwrap(),
        "--duration",
        "0.2",
    ];
    full.extend_from_slice(args);
    let (code, err) = fipm(&full, &cwd);
    assert_ne!(code, 0, "{args:?} accepted: {err}");
    assert!(
        err.contains(must_name),
        "{args:?}: error does not name {must_name}: {err}"
    );
    assert!(!out.exists(), "{args:?} left an output folder");
    assert_nothing_left(&cwd);
    std::fs::remove_dir_all(cwd).unwrap();
}

#[test]
fn missing_model() {
    rejects(
        &["--model", "/nonexistent/robot.xml"],
        "/nonexistent/robot.xml",
    );
}

#[test]
fn broken_xml() {
    rejects(&["--model", BROKEN], "broken.xml");
}

#[test]
fn nan_parameter() {
    rejects(&["--set", "stand.kp=nan"], "stand.kp");
}

#[test]
fn timestep_that_does_not_divide_the_control_period() {
    rejects(&["--set", "sim.timestep=0.0003"], "sim.timestep");
}

#[test]
fn negative_parameter() {
    rejects(&["--set", "sim.duration=-1"], "sim.duration");
}

#[test]
fn unknown_set_key() {
    rejects(&["--set", "stand.kpp=3"], "stand.kpp");
}

#[test]
fn bad_config_file() {
    let dir = scratch("cfgfile");
    let f = dir.join("bad.toml");
    std::fs::write(&f, "[stand]\nkd = \"soft\"\n").unwrap();
    let path = f.to_str().unwrap().to_string();
    rejects(&["--config", &path], "stand.kd");
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn unwritable_output_folder() {
    let cwd = scratch("unwritable");
    // A regular file where a folder should be: unwritable even for root.
    let blocker = cwd.join("blocker");
    std::fs::write(&blocker, b"x").unwrap();
    let out = blocker.join("out");
    let (code, err) = fipm(
        &[
            "run",
            "stand",
            "--out",
            out.to_str().unwrap(),
            "--duration",
            "0.2",
        ],
        &cwd,
    );
    assert_ne!(code, 0);
    assert!(
        err.contains("output folder") && err.contains("blocker"),
        "{err}"
    );
    let left: Vec<_> = std::fs::read_dir(&cwd)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(left, vec![std::ffi::OsString::from("blocker")]);
    std::fs::remove_dir_all(cwd).unwrap();
}

#[test]
fn good_run_leaves_exactly_its_outputs_and_no_mujoco_log() {
    let cwd = scratch("good");
    let (code, err) = fipm(&["run", "stand", "--out", "out", "--duration", "0.2"], &cwd);
    assert_eq!(code, 0, "{err}");
    let mut files: Vec<_> = std::fs::read_dir(cwd.join("out"))
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    files.sort();
    assert_eq!(
        files,
        vec![
            ".fipm-lock",
            ".fipm-outputs",
            "config.toml",
            "qpos.csv",
            "summary.json",
            "trace.csv"
        ]
    );
    assert!(!cwd.join("MUJOCO_LOG.TXT").exists());
    std::fs::remove_dir_all(cwd).unwrap();
}

#[test]
fn info_json_reports_the_model() {
    let cwd = scratch("info");
    let out = Command::new(BIN)
        .args(["info", "--json"])
        .stdin(Stdio::null())
        .output()
        .unwrap();
    assert!(out.status.success());
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["mujoco_version"], 222);
    assert!((v["total_mass"].as_f64().unwrap() - 65.0).abs() < 0.5);
    assert!(v["robot"]["l_t"].as_f64().unwrap() > 0.0);
    std::fs::remove_dir_all(cwd).unwrap();
}

/// docs/commands.md: `fipm info` prints the sensor layout. Each sensor's slice is the one
/// MuJoCo compiled (checked against the model loaded here, not against numbers typed in),
/// the slices tile sensordata, and the text names every sensor with its slice and unit.
#[test]
fn info_prints_the_sensor_layout_of_the_loaded_model() {
    use fipm::mujoco::{Model, ObjKind};
    let model = Model::from_xml(common::model_path("biped.xml")).unwrap();
    let run = |args: &[&str]| {
        let out = Command::new(BIN)
            .args(args)
            .current_dir(env!("CARGO_MANIFEST_DIR"))
            .stdin(Stdio::null())
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        String::from_utf8(out.stdout).unwrap()
    };
    let v: serde_json::Value = serde_json::from_str(&run(&["info", "--json"])).unwrap();
    let sensors = v["sensors"].as_array().unwrap();
    assert_eq!(sensors.len(), model.nsensor());
    assert_eq!(v["nsensordata"], model.nsensordata());
    let mut next = 0;
    for (i, s) in sensors.iter().enumerate() {
        let name = model.name_of(ObjKind::Sensor, i).unwrap();
        assert_eq!(s["name"], name.as_str());
        assert_eq!(s["adr"], model.sensor_adr()[i], "{name}");
        assert_eq!(s["dim"], model.sensor_dim()[i], "{name}");
        assert_eq!(
            s["adr"], next,
            "{name}: the slices tile sensordata in order"
        );
        next += s["dim"].as_u64().unwrap();
        assert!(!s["unit"].as_str().unwrap().is_empty(), "{name}: no unit");
    }
    assert_eq!(next as usize, model.nsensordata());
    // The types and units the controller reads them in (src/robot_reader.rs).
    let by_name = |n: &str| sensors.iter().find(|s| s["name"] == n).unwrap();
    for (name, kind, unit) in [
        ("disp_knee_L", "actuatorpos", "m"),
        ("force_ankle_R", "actuatorfrc", "N"),
        ("touch_L", "touch", "N"),
        ("imu_gyro", "gyro", "rad/s"),
        ("imu_accel", "accelerometer", "m/s^2"),
    ] {
        assert_eq!(by_name(name)["type"], kind, "{name}");
        assert_eq!(by_name(name)["unit"], unit, "{name}");
    }
    assert_eq!(by_name("imu_quat")["type"], "framequat");
    let text = run(&["info"]);
    for s in sensors {
        let (adr, dim) = (s["adr"].as_u64().unwrap(), s["dim"].as_u64().unwrap());
        let slice = if dim == 1 {
            format!("[{adr}]")
        } else {
            format!("[{adr}..{}]", adr + dim)
        };
        let line = text
            .lines()
            .find(|l| l.split_whitespace().next() == s["name"].as_str())
            .unwrap_or_else(|| panic!("no line for {}: {text}", s["name"]));
        let words: Vec<&str> = line.split_whitespace().collect();
        assert_eq!(words[1], s["type"], "{line}");
        assert_eq!(words[2], slice, "{line}");
        assert!(line.ends_with(s["unit"].as_str().unwrap()), "{line}");
    }
}

/// The SCENARIO line of `fipm run --help` is typed by hand (clap's doc comment), unlike the
/// list under it: it must name every built-in scenario, and the walk's line says how long
/// the paper's session runs, which is what a run of it lasts.
#[test]
fn run_help_names_every_scenario_and_the_walks_length() {
    let out = Command::new(BIN)
        .args(["run", "--help"])
        .stdin(Stdio::null())
        .output()
        .unwrap();
    assert!(out.status.success());
    let help = String::from_utf8(out.stdout).unwrap();
    let line = help
        .lines()
        .find(|l| l.trim_start().starts_with("<SCENARIO>"))
        .unwrap_or_else(|| panic!("no SCENARIO line: {help}"));
    for name in fipm::experiment::scenario::Scenario::names() {
        assert!(line.contains(name), "{line}: {name} missing");
    }
    let walk = fipm::experiment::scenario::Scenario::WALK;
    let profile = fipm::profile::Profile::paper_session();
    assert_eq!(walk.default_duration(&profile), Some(40.0));
    assert!(walk.about.contains("40 s in all"), "{}", walk.about);
}

#[test]
fn bad_profile_file() {
    let dir = scratch("profile");
    let f = dir.join("bad.csv");
    std::fs::write(&f, "t,v_d\n0,0\n1,fast\n").unwrap();
    let path = f.to_str().unwrap().to_string();
    let out = dir.join("out");
    let (code, err) = fipm(
        &[
            "run",
            "walk",
            "--profile",
            &path,
            "--out",
            out.to_str().unwrap(),
        ],
        &dir,
    );
    assert_ne!(code, 0);
    assert!(
        err.contains("bad.csv") && err.contains("line 3") && err.contains("v_d"),
        "{err}"
    );
    assert!(!out.exists());
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn profile_on_stand_is_refused() {
    let dir = scratch("stand-profile");
    let (code, err) = fipm(
        &["run", "stand", "--profile", "x.csv", "--out", "out"],
        &dir,
    );
    assert_ne!(code, 0);
    assert!(err.contains("--profile"), "{err}");
    assert_nothing_left(&dir);
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn a_fall_is_a_result_not_a_crash() {
    let dir = scratch("fall");
    let args = [
        "run",
        "push",
        "--mode",
        "ipm",
        "--set",
        "push.force=1500",
        "--set",
        "push.duration=0.2",
        "--duration",
        "5",
        "--out",
        "out",
    ];
    let (code, err) = fipm(&args, &dir);
    assert_eq!(code, 0, "{err}");
    assert!(err.contains("fell"), "{err}");
    let s: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join("out/summary.json")).unwrap()).unwrap();
    assert_eq!(s["fell"], true);
    let t = s["fall_time"].as_f64().unwrap();
    assert!(t > 2.0 && t < 5.0, "{t}");
    let fell = common::floats(&dir.join("out"), "trace.csv", "fell");
    assert_eq!(
        fell.last(),
        Some(&1.0),
        "the last row is the one flagged fell"
    );
    assert_eq!(fell.iter().filter(|&&f| f == 1.0).count(), 1);
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn sweep_gives_the_same_bytes_whatever_the_thread_count() {
    let dir = scratch("sweep");
    let run = |threads: &str, out: &str| {
        let args = [
            "sweep",
            "push",
            "--out",
            out,
            "--param",
            "push.force",
            "--values",
            "100,-100",
            "--threads",
            threads,
            "--set",
            "sim.duration=2.5",
        ];
        let (code, err) = fipm(&args, &dir);
        assert_eq!(code, 0, "{err}");
    };
    run("1", "one");
    run("2", "two");
    let a = std::fs::read(dir.join("one/sweep.csv")).unwrap();
    assert_eq!(a, std::fs::read(dir.join("two/sweep.csv")).unwrap());
    assert_eq!(
        String::from_utf8_lossy(&a).lines().count(),
        5,
        "header + 2 modes x 2 values"
    );
    for run in ["fipm-push.force-100", "ipm-push.force--100"] {
        let t1 = std::fs::read(dir.join("one").join(run).join("trace.csv")).unwrap();
        let t2 = std::fs::read(dir.join("two").join(run).join("trace.csv")).unwrap();
        assert_eq!(t1, t2, "{run}");
    }
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn sweep_rejects_a_bad_value_before_running_anything() {
    let dir = scratch("sweep-bad");
    let (code, err) = fipm(
        &[
            "sweep",
            "step",
            "--out",
            "out",
            "--param",
            "walk.ankle_dt",
            "--values",
            "0.3,-1",
        ],
        &dir,
    );
    assert_ne!(code, 0);
    assert!(err.contains("walk.ankle_dt"), "{err}");
    assert_nothing_left(&dir);
    std::fs::remove_dir_all(dir).unwrap();
}

const NCONMAX: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/nconmax.xml");

#[test]
fn a_full_contact_buffer_fails_the_run_and_says_how_to_raise_it() {
    let cwd = scratch("nconmax");
    let (code, err) = fipm(
        &[
            "run",
            "stand",
            "--model",
            NCONMAX,
            "--out",
            "out",
            "--duration",
            "0.2",
        ],
        &cwd,
    );
    assert_eq!(code, 1, "{err}");
    assert!(
        err.contains("contact buffer full") && err.contains("nconmax"),
        "{err}"
    );
    assert_nothing_left(&cwd);
    std::fs::remove_dir_all(cwd).unwrap();
}

#[test]
fn a_copied_binary_finds_the_models_at_run_time_or_says_where_it_looked() {
    let dir = scratch("copied");
    let bin = dir.join("bin").join("fipm");
    std::fs::create_dir_all(bin.parent().unwrap()).unwrap();
    std::fs::copy(BIN, &bin).unwrap();
    let info = |cwd: &Path, models: Option<&str>| {
        let mut c = Command::new(&bin);
        c.args(["info", "--json"])
            .current_dir(cwd)
            .env_remove("FIPM_MODELS");
        if let Some(m) = models {
            c.env("FIPM_MODELS", m);
        }
        c.stdin(Stdio::null()).output().unwrap()
    };
    // From the checkout: ./models.
    let o = info(Path::new(env!("CARGO_MANIFEST_DIR")), None);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    // Elsewhere: an error that lists the folders searched.
    let elsewhere = dir.join("elsewhere");
    std::fs::create_dir_all(&elsewhere).unwrap();
    let o = info(&elsewhere, None);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(
        err.contains("biped.xml") && err.contains("looked in") && err.contains("FIPM_MODELS"),
        "{err}"
    );
    // Elsewhere with FIPM_MODELS.
    let models = concat!(env!("CARGO_MANIFEST_DIR"), "/models");
    let o = info(&elsewhere, Some(models));
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn a_closed_pipe_ends_quietly() {
    // `fipm info --json | head -1`: the reader is gone before fipm writes.
    let mut child = Command::new(BIN)
        .args(["info", "--json"])
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!err.contains("panicked"), "{err}");
    assert_eq!(out.status.code(), Some(0), "{err}");
}

/// Runs fipm to completion; (exit code, stdout, stderr).
fn fipm_full(args: &[&str], cwd: &Path) -> (i32, String, String) {
    let out = Command::new(BIN)
        .args(args)
        .current_dir(cwd)
        .stdin(Stdio::null())
        .output()
        .unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn names(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

#[test]
fn a_reused_out_folder_keeps_no_file_of_the_earlier_run() {
    let cwd = scratch("reuse");
    let (code, err) = fipm(&["run", "step", "--out", "out", "--duration", "0.6"], &cwd);
    assert_eq!(code, 0, "{err}");
    assert!(cwd.join("out/steps.csv").exists());
    // A file the user put there is theirs: kept.
    std::fs::write(cwd.join("out/notes.txt"), "mine").unwrap();
    let (code, err) = fipm(&["run", "stand", "--out", "out", "--duration", "0.2"], &cwd);
    assert_eq!(code, 0, "{err}");
    assert_eq!(
        names(&cwd.join("out")),
        vec![
            ".fipm-lock",
            ".fipm-outputs",
            "config.toml",
            "notes.txt",
            "qpos.csv",
            "summary.json",
            "trace.csv"
        ]
    );
    let summary = std::fs::read_to_string(cwd.join("out/summary.json")).unwrap();
    assert!(summary.contains("\"stand\""), "{summary}");
    std::fs::remove_dir_all(cwd).unwrap();
}

#[test]
fn a_non_empty_folder_fipm_did_not_write_is_refused_and_left_alone() {
    let cwd = scratch("foreign");
    std::fs::create_dir(cwd.join("data")).unwrap();
    std::fs::write(cwd.join("data/thesis.tex"), "x").unwrap();
    let (code, err) = fipm(
        &["run", "stand", "--out", "data", "--duration", "0.2"],
        &cwd,
    );
    assert_eq!(code, 1);
    assert!(
        err.contains("fipm did not write") && err.contains("thesis.tex"),
        "{err}"
    );
    assert_eq!(names(&cwd.join("data")), vec!["thesis.tex"]);
    std::fs::remove_dir_all(cwd).unwrap();
}

#[test]
fn every_run_ends_with_where_it_wrote_and_its_result() {
    let cwd = scratch("endline");
    let (code, err) = fipm(&["run", "push", "--out", "p", "--duration", "3"], &cwd);
    assert_eq!(code, 0, "{err}");
    let last = err.lines().last().unwrap();
    assert!(
        last.starts_with("fipm: wrote p: push (fipm) did not fall; excursion "),
        "{last}"
    );
    // A push big enough to topple it: the fall is the result, with exit 0.
    let (code, err) = fipm(
        &[
            "run",
            "push",
            "--out",
            "q",
            "--duration",
            "3",
            "--set",
            "push.force=2000",
            "--set",
            "push.duration=0.2",
        ],
        &cwd,
    );
    assert_eq!(code, 0, "{err}");
    let last = err.lines().last().unwrap();
    assert!(
        last.starts_with("fipm: wrote q: push (fipm) fell at t = "),
        "{last}"
    );
    std::fs::remove_dir_all(cwd).unwrap();
}

#[test]
fn config_lists_every_key_and_its_toml_loads_back_to_the_same_run() {
    let cwd = scratch("config");
    let (code, list, err) = fipm_full(&["config"], &cwd);
    assert_eq!(code, 0, "{err}");
    let defaults = toml::Table::try_from(fipm::config::Config::default()).unwrap();
    // Sections' keys, and top-level keys (the preset) as one each.
    let n_keys: usize = defaults
        .values()
        .map(|s| s.as_table().map_or(1, |t| t.len()))
        .sum();
    // Then each mode's own [walk] values, a line each.
    let per_mode: usize = fipm::config::Config::default()
        .walk_modes
        .values()
        .map(|t| t.len())
        .sum();
    assert!(per_mode > 0);
    assert_eq!(list.lines().count(), n_keys + per_mode, "{list}");
    assert!(list.contains("walk.ipm.placement_kp"), "{list}");
    for line in list.lines() {
        // key, default, then a meaning of at least a few words.
        let words: Vec<_> = line.split_whitespace().collect();
        assert!(words.len() >= 4, "no meaning: {line}");
    }
    assert!(
        list.contains("walk.ankle_dt") && list.contains("0.3"),
        "{list}"
    );

    let (code, toml_text, err) = fipm_full(&["config", "--toml", "--set", "stand.kp=2500"], &cwd);
    assert_eq!(code, 0, "{err}");
    std::fs::write(cwd.join("c.toml"), &toml_text).unwrap();
    let run = |args: &[&str]| {
        let (code, err) = fipm(args, &cwd);
        assert_eq!(code, 0, "{err}");
    };
    run(&[
        "run",
        "stand",
        "--out",
        "a",
        "--duration",
        "0.3",
        "--set",
        "stand.kp=2500",
    ]);
    run(&[
        "run",
        "stand",
        "--out",
        "b",
        "--duration",
        "0.3",
        "--config",
        "c.toml",
    ]);
    let a = std::fs::read(cwd.join("a/trace.csv")).unwrap();
    let b = std::fs::read(cwd.join("b/trace.csv")).unwrap();
    assert!(a == b, "the printed config does not reproduce the run");
    // The run folder's own config.toml is the same file.
    let own = std::fs::read_to_string(cwd.join("a/config.toml")).unwrap();
    assert!(own.contains("kp = 2500.0"), "{own}");
    std::fs::remove_dir_all(cwd).unwrap();
}

#[test]
fn sweep_folders_have_no_equals_sign_and_a_key_without_effect_is_named() {
    let cwd = scratch("sweep-names");
    let (code, _, err) = fipm_full(
        &[
            "sweep",
            "step",
            "--out",
            "s",
            "--param",
            "walk.ankle_dt",
            "--values",
            "0.2,0.3",
            "--set",
            "sim.duration=1",
        ],
        &cwd,
    );
    assert_eq!(code, 0, "{err}");
    let runs: Vec<_> = names(&cwd.join("s"))
        .into_iter()
        .filter(|n| n != "sweep.csv" && !n.starts_with(".fipm-"))
        .collect();
    assert_eq!(
        runs,
        vec![
            "fipm-walk.ankle_dt-0.2",
            "fipm-walk.ankle_dt-0.3",
            "ipm-walk.ankle_dt-0.2",
            "ipm-walk.ankle_dt-0.3"
        ]
    );
    // The ankle law is FIPM's: IPM mode ignores it, and the sweep says so; FIPM does not.
    assert!(
        err.contains("walk.ankle_dt has no effect in ipm mode"),
        "{err}"
    );
    assert!(!err.contains("no effect in fipm mode"), "{err}");
    assert!(
        err.lines()
            .last()
            .unwrap()
            .starts_with("fipm: wrote s: 4 runs, 0 fell"),
        "{err}"
    );
    std::fs::remove_dir_all(cwd).unwrap();
}

#[test]
fn a_40_s_walk_writes_at_most_8_mb_of_trace_at_its_documented_resolution() {
    let cwd = scratch("size");
    let (code, err) = fipm(&["run", "walk", "--out", "w"], &cwd);
    assert_eq!(code, 0, "{err}");
    let bytes = std::fs::metadata(cwd.join("w/trace.csv")).unwrap().len();
    let text = std::fs::read_to_string(cwd.join("w/trace.csv")).unwrap();
    let rows = text.lines().count() - 1;
    assert_eq!(rows, 40_000, "the default walk is 40 s at 1 kHz");
    assert!(bytes <= 8_000_000, "{bytes} bytes");
    // Time is an exact decimal: the 5000th tick is 4.999 s, not 4.998999999999949.
    let t: Vec<&str> = text
        .lines()
        .skip(1)
        .map(|l| l.split(',').next().unwrap())
        .collect();
    assert_eq!(t[4999], "4.999");
    std::fs::remove_dir_all(cwd).unwrap();
}

#[test]
fn sweep_takes_a_duration_for_every_run() {
    let cwd = scratch("sweep-duration");
    let (code, err) = fipm(
        &[
            "sweep",
            "step",
            "--out",
            "s",
            "--param",
            "walk.placement_kp",
            "--values",
            "0.1,0.2",
            "--modes",
            "fipm",
            "--duration",
            "0.5",
        ],
        &cwd,
    );
    assert_eq!(code, 0, "{err}");
    for v in ["0.1", "0.2"] {
        let s =
            std::fs::read_to_string(cwd.join(format!("s/fipm-walk.placement_kp-{v}/summary.json")))
                .unwrap();
        assert!(s.contains("\"duration\": 0.5"), "{s}");
    }
    // A metric that does not apply (no disturbance: no excursion; no fall: no fall time) is
    // an empty field, as in every other CSV.
    let mut rd = csv::Reader::from_path(cwd.join("s/sweep.csv")).unwrap();
    let head = rd.headers().unwrap().clone();
    let col = |name: &str| head.iter().position(|h| h == name).unwrap();
    for r in rd.records() {
        let r = r.unwrap();
        assert_eq!(
            (&r[col("fall_time")], &r[col("excursion")]),
            ("", ""),
            "{r:?}"
        );
        assert!(
            r[col("displacement_error_max")]
                .parse::<f64>()
                .unwrap()
                .is_finite(),
            "{r:?}"
        );
        assert!(!r.iter().any(|f| f.eq_ignore_ascii_case("nan")), "{r:?}");
    }
    std::fs::remove_dir_all(cwd).unwrap();
}

/// Runs `args` in a fresh folder: must fail with one error line that names `names_it`,
/// leave nothing behind, and stay short.
fn refused_in(name: &str, args: &[&str], names_it: &str, setup: impl Fn(&Path)) {
    let cwd = scratch(name);
    setup(&cwd);
    let before: Vec<_> = std::fs::read_dir(&cwd)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    let (code, err) = fipm(args, &cwd);
    assert_eq!(code, 1, "{args:?} accepted: {err}");
    assert!(err.contains(names_it), "{args:?}: {err}");
    assert!(err.len() < 2000, "{args:?}: a {} byte error", err.len());
    assert_eq!(
        err.matches("os error").count().min(1),
        err.matches("os error").count(),
        "{err}"
    );
    let after: Vec<_> = std::fs::read_dir(&cwd)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(before, after, "{args:?} left files");
    std::fs::remove_dir_all(cwd).unwrap();
}

#[test]
fn odd_command_lines_get_the_error_that_names_them() {
    let long_key = format!("walk.{}=1", "a".repeat(100_000));
    refused_in(
        "neg",
        &["run", "step", "--duration", "-1", "--out", "o"],
        "sim.duration = -1",
        |_| {},
    );
    refused_in(
        "key",
        &["run", "step", "--set", &long_key, "--out", "o"],
        "bytes in all",
        |_| {},
    );
    refused_in(
        "missing",
        &["run", "step", "--config", "nope.toml", "--out", "o"],
        "nope.toml",
        |_| {},
    );
    refused_in(
        "phase",
        &[
            "phase-plane",
            "--set",
            "phase.dt=1e-5",
            "--set",
            "phase.duration=600",
            "--out",
            "o",
        ],
        "steps an episode",
        |_| {},
    );
    refused_in(
        "threads",
        &[
            "sweep",
            "step",
            "--param",
            "walk.ankle_dt",
            "--values",
            "0.2",
            "--threads",
            "0",
            "--out",
            "o",
        ],
        "--threads 0",
        |_| {},
    );
    refused_in(
        "study-folder",
        &["run", "step", "--out", "s"],
        "is a study's folder",
        |d| {
            std::fs::create_dir_all(d.join("s")).unwrap();
            std::fs::write(d.join("s/study-spec.json"), "{}").unwrap();
        },
    );
    refused_in(
        "not-summary",
        &["compare", "a", "b", "--out", "c"],
        "not a run's summary",
        |d| {
            for r in ["a", "b"] {
                std::fs::create_dir_all(d.join(r)).unwrap();
                std::fs::write(d.join(r).join("summary.json"), "[1, 2]").unwrap();
                std::fs::write(d.join(r).join("trace.csv"), "t\n").unwrap();
            }
        },
    );
}

#[test]
fn more_threads_than_cores_are_capped_with_a_note_and_the_same_bytes() {
    let cwd = scratch("threads-cap");
    let sweep = |threads: &str, out: &str| {
        let (code, err) = fipm(
            &[
                "sweep",
                "step",
                "--param",
                "walk.ankle_dt",
                "--values",
                "0.2,0.3",
                "--duration",
                "0.2",
                "--threads",
                threads,
                "--out",
                out,
            ],
            &cwd,
        );
        assert_eq!(code, 0, "{err}");
        err
    };
    let err = sweep("5000", "a");
    assert!(err.contains("capped at the"), "{err}");
    sweep("1", "b");
    assert_eq!(
        std::fs::read(cwd.join("a/sweep.csv")).unwrap(),
        std::fs::read(cwd.join("b/sweep.csv")).unwrap()
    );
    std::fs::remove_dir_all(cwd).unwrap();
}

#[test]
fn a_run_whose_profile_never_moves_has_no_rest_after_stop() {
    let cwd = scratch("rest");
    for scenario in ["push", "step"] {
        let (code, err) = fipm(
            &["run", scenario, "--duration", "1.5", "--out", scenario],
            &cwd,
        );
        assert_eq!(code, 0, "{err}");
        let s: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(cwd.join(scenario).join("summary.json")).unwrap(),
        )
        .unwrap();
        assert!(
            s["metrics"]["rest_after_stop"].is_null(),
            "{scenario}: {}",
            s["metrics"]
        );
    }
    std::fs::remove_dir_all(cwd).unwrap();
}

#[test]
fn a_truncated_qpos_file_is_named_in_its_error() {
    let cwd = scratch("qpos-cut");
    let (code, err) = fipm(&["run", "stand", "--out", "r", "--duration", "0.2"], &cwd);
    assert_eq!(code, 0, "{err}");
    let path = cwd.join("r/qpos.csv");
    let text = std::fs::read_to_string(&path).unwrap();
    // Cut in the middle of its last row.
    let cut = &text[..text.len() - 15];
    std::fs::write(&path, cut).unwrap();
    let (code, err) = fipm(&["render", "r", "--stills", "0:0.1:2", "--out", "s"], &cwd);
    assert_eq!(code, 1, "{err}");
    assert!(
        err.contains("qpos.csv") && err.contains("cut short"),
        "{err}"
    );
    assert!(!cwd.join("s").exists());
    std::fs::remove_dir_all(cwd).unwrap();
}

/// Issue 37's round: an existing single-file `--out` (item 3), counts without a bound (item 6)
/// and a whole number typed as a float (item 11).
#[test]
fn a_taken_render_file_counts_past_their_bound_and_a_whole_float_seed() {
    let cwd = scratch("round37");
    let (code, err) = fipm(&["run", "stand", "--out", "r", "--duration", "0.2"], &cwd);
    assert_eq!(code, 0, "{err}");
    // A user's file at the video's name is neither replaced nor touched.
    std::fs::write(cwd.join("notes.txt"), "mine").unwrap();
    let (code, err) = fipm(&["render", "r", "--out", "notes.txt"], &cwd);
    assert_eq!(code, 1, "{err}");
    assert!(
        err.contains("notes.txt") && err.contains("--force"),
        "{err}"
    );
    assert_eq!(
        std::fs::read_to_string(cwd.join("notes.txt")).unwrap(),
        "mine"
    );
    // A run whose qpos ends at t = 3000 s: 90 001 frames at 30 fps, refused before filming.
    let path = cwd.join("r/qpos.csv");
    let text = std::fs::read_to_string(&path).unwrap();
    let body = text.trim_end();
    let (before, last) = body.rsplit_once('\n').unwrap();
    let (_, values) = last.split_once(',').unwrap();
    std::fs::write(&path, format!("{before}\n3000,{values}\n")).unwrap();
    let (code, err) = fipm(&["render", "r", "--out", "v.mp4"], &cwd);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("more than the 20000"), "{err}");
    let (code, err) = fipm(
        &["render", "r", "--out", "s", "--stills", "0:0.1:100000000"],
        &cwd,
    );
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("more than the 1000"), "{err}");
    assert!(!cwd.join("v.mp4").exists() && !cwd.join("s").exists());
    // 2 000 states of a 3 s walk wrote 1.9 GB.
    let times: Vec<String> = (0..101).map(|k| format!("{}", k as f64 * 0.01)).collect();
    let (code, err) = fipm(
        &[
            "run",
            "walk",
            "--duration",
            "3",
            "--save-state-at",
            &times.join(","),
            "--out",
            "w",
        ],
        &cwd,
    );
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("more than the 100 states"), "{err}");
    assert!(!cwd.join("w").exists());
    // [optimize] budget = 4294967295 was accepted ("about 98961831 s left").
    std::fs::write(
        cwd.join("tune.toml"),
        "scenario = \"walk\"\nmodes = [\"ipm\"]\n[optimize]\nkeys = { \"walk.placement_kp\" = [0.0, 0.4] }\nobjective = \"velocity_error_rms\"\nbudget = 4294967295\nseed = 1\n",
    )
    .unwrap();
    let (code, err) = fipm(&["study", "run", "tune.toml", "--out", "t"], &cwd);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("1 to 100000"), "{err}");
    assert!(!cwd.join("t").exists());
    // A whole number typed as a float is that number for an integer key; 7.5 is not.
    let (code, out, err) = fipm_full(&["config", "--toml", "--set", "noise.seed=7.0"], &cwd);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("seed = 7\n"), "{out}");
    let (code, _, err) = fipm_full(&["config", "--set", "noise.seed=7.5"], &cwd);
    assert_eq!(code, 1, "{err}");
    assert!(
        err.contains("noise.seed") && err.contains("whole number"),
        "{err}"
    );
    std::fs::remove_dir_all(cwd).unwrap();
}

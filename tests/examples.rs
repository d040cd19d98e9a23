//! Every example runs, and does what its documentation says (scripts/test.sh builds them
//! before the tests).

mod common;

use std::path::PathBuf;
use std::process::Command;

/// The example `name` as `cargo build --release --examples` writes it (scripts/test.sh runs
/// that first), in target/<profile>/examples/ beside this test's deps/ folder. (`cargo test
/// --all-targets` builds examples only as empty test harnesses, `NAME-HASH`.)
fn example(name: &str) -> PathBuf {
    let exe = std::env::current_exe().unwrap();
    let path = exe
        .parent()
        .unwrap()
        .parent()
        .unwrap()
        .join("examples")
        .join(name);
    assert!(
        path.exists(),
        "{} is not built: run `cargo build --release --examples` (scripts/test.sh does)",
        path.display()
    );
    path
}

/// Runs the example `name` with a fresh output folder as its argument, from the checkout;
/// it must succeed. The folder and what it printed.
fn run_example(name: &str) -> (PathBuf, String) {
    let out = std::env::temp_dir().join(format!("fipm-example-{name}-{}", std::process::id()));
    let run = Command::new(example(name))
        .arg(&out)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&run.stdout).into_owned();
    assert!(
        run.status.success(),
        "{name}: {text}{}",
        String::from_utf8_lossy(&run.stderr)
    );
    (out, text)
}

#[test]
fn ankle_stand_runs_a_controller_of_ones_own_beside_the_fipm_in_a_scenario_and_a_study() {
    let (out, text) = run_example("ankle_stand");
    let row = |force: &str, name: &str| -> Vec<String> {
        text.lines()
            .find(|l| l.starts_with(&format!("| {force} | {name} |")))
            .unwrap_or_else(|| panic!("no row {force} {name}: {text}"))
            .split('|')
            .map(|c| c.trim().to_string())
            .collect()
    };
    // Without a step, the ankles take a small push and not a large one.
    assert_eq!(row("50", "ankle-stand")[3], "no", "{text}");
    assert_eq!(row("400", "ankle-stand")[3], "yes", "{text}");
    assert_eq!(row("150", "fipm")[3], "no", "{text}");
    // Its run folder is a run folder like any other, its summary naming the controller.
    let summary: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(out.join("ankle-stand-50/summary.json")).unwrap(),
    )
    .unwrap();
    assert_eq!(summary["mode"], "ankle-stand");
    assert!(out.join("ankle-stand-50/trace.csv").exists());
    // It never steps: its steps.csv still says what its columns are.
    assert_eq!(
        std::fs::read_to_string(out.join("ankle-stand-50/steps.csv")).unwrap(),
        "t,foot,x_sw_cmd,foot_error,step_length,vx_est\n"
    );
    // Nor did MuJoCo see it step: a run without a step has no step metrics (null, not a
    // perfect 0), and a push scenario's velocity target stays zero: nothing tracked.
    let m = &summary["metrics"];
    assert_eq!(m["steps"], 0, "{m}");
    assert_eq!(m["ctrl_steps"], 0, "{m}");
    let step_metrics = [
        "x_sw_min",
        "x_sw_max",
        "foot_error_max_abs",
        "final_speed",
        "velocity_error_rms",
        "ctrl_x_sw_cmd_min",
        "ctrl_x_sw_cmd_max",
        "ctrl_foot_error_max_abs",
    ];
    for k in step_metrics {
        assert!(m[k].is_null(), "{k}: {m}");
    }
    // The FIPM beside it, in the same scenario, steps: its step metrics are numbers.
    let fipm: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("fipm-50/summary.json")).unwrap())
            .unwrap();
    let f = &fipm["metrics"];
    assert!(f["steps"].as_u64().unwrap() > 0, "{f}");
    for k in step_metrics.iter().filter(|k| **k != "velocity_error_rms") {
        assert!(f[k].is_number(), "{k}: {f}");
    }
    assert!(f["velocity_error_rms"].is_null(), "{f}");

    // The study names it in `modes` as it names the FIPM: a row per (mode, force), each the
    // same run as the one above (its excursion to the printed millimetre).
    let mut csv = csv::Reader::from_path(out.join("study/results.csv")).unwrap();
    let head = csv.headers().unwrap().clone();
    let col = |name: &str| head.iter().position(|h| h == name).unwrap();
    let rows: Vec<csv::StringRecord> = csv.records().map(Result::unwrap).collect();
    assert_eq!(rows.len(), 6, "{rows:?}");
    for r in &rows {
        let (mode, force) = (&r[col("mode")], &r[col("push.force")]);
        let printed = row(force, mode);
        assert_eq!(&r[col("fell")], if printed[3] == "yes" { "1" } else { "0" });
        let excursion: f64 = r[col("excursion")].parse().unwrap();
        assert_eq!(format!("{excursion:.3}"), printed[4], "{mode} {force}");
    }
    assert!(rows.iter().any(|r| &r[col("mode")] == "ankle-stand"));

    // The `fipm` command knows only its own controllers (fipm, ipm, capture-point,
    // joint-servo), and says which.
    let refused = Command::new(env!("CARGO_BIN_EXE_fipm"))
        .args(["study", "run"])
        .arg(out.join("study.toml"))
        .arg("--out")
        .arg(out.join("refused"))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&refused.stderr);
    assert!(!refused.status.success());
    assert!(
        err.contains("unknown controller \"ankle-stand\"") && err.contains("fipm, ipm"),
        "{err}"
    );
    assert!(!out.join("refused").exists());
    std::fs::remove_dir_all(out).unwrap();
}

#[test]
fn hip_hold_written_from_the_docs_alone_runs_and_writes_a_run_folder() {
    // examples/hip_hold.rs was written from docs/controller.md and the API docs only, as a
    // check that they suffice: it must run, and its folder is a run folder like any other.
    let (out, text) = run_example("hip_hold");
    assert!(text.contains("hip-hold push 100 N: fell false"), "{text}");
    let folder = out.join("hip-hold-push");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(folder.join("summary.json")).unwrap())
            .unwrap();
    assert_eq!(summary["mode"], "hip-hold");
    // Its trace: the loop's columns, then the two channels it declares.
    let trace = std::fs::read_to_string(folder.join("trace.csv")).unwrap();
    let header: Vec<&str> = trace.lines().next().unwrap().split(',').collect();
    let loop_columns: Vec<&str> = fipm::experiment::runner::LOOP_COLUMNS
        .iter()
        .map(|c| c.0)
        .collect();
    assert_eq!(header[..loop_columns.len()], loop_columns[..]);
    assert_eq!(header[loop_columns.len()..], ["pitch_error", "t_hip"]);
    // What it logged as its pitch error is MuJoCo's trunk pitch (the IMU, no noise) less
    // the pitch it holds, to the trace's resolution.
    let pitch_des = fipm::config::Config::default().walk.pitch_des;
    let col = |n: &str| common::floats(&folder, "trace.csv", n);
    let (pitch, error) = (col("pitch"), col("pitch_error"));
    assert!(pitch.len() > 1000);
    for (p, e) in pitch.iter().zip(&error) {
        assert!(
            (p - pitch_des - e).abs() < 2e-5,
            "pitch {p}, logged error {e}"
        );
    }
    // Written under fipm's folder rules: its manifest lists what it wrote.
    let listed = std::fs::read_to_string(folder.join(".fipm-outputs")).unwrap();
    assert!(
        listed.contains("trace.csv") && listed.contains("summary.json"),
        "{listed}"
    );
    std::fs::remove_dir_all(out).unwrap();
}

//! A controller of one's own through the whole command line: `examples/my_fipm.rs` is
//! `fipm::cli::main` with `servo-stand` added, and its `study run` (sharded, then `study
//! merge`) and `compare` take that controller as they take the FIPM.

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

fn my_fipm() -> PathBuf {
    common::example_binary("my_fipm")
}

/// Runs `bin` with `args` in `cwd`; it must succeed. Its stdout and stderr.
fn ok(bin: &Path, args: &[&str], cwd: &Path) -> (String, String) {
    let out = Command::new(bin)
        .args(args)
        .current_dir(cwd)
        .output()
        .unwrap();
    let (stdout, stderr) = (
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    );
    assert!(out.status.success(), "{args:?}: {stderr}");
    (stdout, stderr)
}

fn records(path: &Path) -> (csv::StringRecord, Vec<csv::StringRecord>) {
    let mut r = csv::Reader::from_path(path).unwrap();
    let head = r.headers().unwrap().clone();
    (head, r.records().map(Result::unwrap).collect())
}

/// The column `name` of `head`.
fn col(head: &csv::StringRecord, name: &str) -> usize {
    head.iter()
        .position(|h| h == name)
        .unwrap_or_else(|| panic!("no column {name} in {head:?}"))
}

/// The study: the user's controller beside the FIPM, under two pushes.
const STUDY: &str = "scenario = \"push\"\nmodes = [\"servo-stand\", \"fipm\"]\nduration = 2.5\n[grid]\n\"push.force\" = [100, 250]\n";

#[test]
fn a_user_binarys_controller_runs_a_sharded_study_merged_as_one_run_writes_it() {
    let bin = my_fipm();
    let dir = common::scratch("cli-study");
    std::fs::write(dir.join("g.toml"), STUDY).unwrap();
    // The plain fipm does not know it, and says so before writing anything.
    let refused = Command::new(env!("CARGO_BIN_EXE_fipm"))
        .args(["study", "run", "g.toml", "--out", "plain"])
        .current_dir(&dir)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&refused.stderr);
    assert!(!refused.status.success());
    assert!(err.contains("unknown controller \"servo-stand\""), "{err}");
    assert!(!dir.join("plain").join("results.csv").exists());

    ok(&bin, &["study", "run", "g.toml", "--out", "whole"], &dir);
    for k in ["1", "2"] {
        let shard = format!("{k}/2");
        ok(
            &bin,
            &[
                "study",
                "run",
                "g.toml",
                "--out",
                &format!("s{k}"),
                "--shard",
                &shard,
            ],
            &dir,
        );
    }
    ok(
        &bin,
        &["study", "merge", "s1", "s2", "--out", "merged"],
        &dir,
    );
    let whole = std::fs::read(dir.join("whole/results.csv")).unwrap();
    assert_eq!(
        whole,
        std::fs::read(dir.join("merged/results.csv")).unwrap(),
        "the merged shards' results.csv is the unsharded run's, byte for byte"
    );
    let (head, rows) = records(&dir.join("whole/results.csv"));
    assert_eq!(rows.len(), 4, "2 controllers x 2 forces");
    let mode = col(&head, "mode");
    let servo = rows.iter().filter(|r| &r[mode] == "servo-stand").count();
    assert_eq!(servo, 2, "{rows:?}");
    // Each shard ran its own half.
    for k in ["1", "2"] {
        let (_, rows) = records(&dir.join(format!("s{k}/results.csv")));
        assert_eq!(rows.len(), 2, "shard {k}");
    }
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn study_status_tells_another_builds_folder_and_study_run_sh_starts_it_over() {
    let bin = my_fipm();
    let fipm = Path::new(env!("CARGO_BIN_EXE_fipm"));
    let dir = common::scratch("cli-status");
    std::fs::write(
        dir.join("f.toml"),
        "scenario = \"push\"\nmodes = [\"fipm\"]\nduration = 0.5\n[grid]\n\"push.force\" = [100]\n",
    )
    .unwrap();
    let word = |bin: &Path, out: &str| {
        let (line, _) = ok(bin, &["study", "status", "f.toml", "--out", out], &dir);
        line.split(':').next().unwrap().to_string()
    };
    assert_eq!(word(fipm, "s"), "new");
    ok(fipm, &["study", "run", "f.toml", "--out", "s"], &dir);
    assert_eq!(word(fipm, "s"), "complete");
    // my_fipm is another executable: another build, whose records it never reuses.
    assert_eq!(word(&bin, "s"), "other-build");
    let refused = Command::new(&bin)
        .args(["study", "run", "f.toml", "--out", "s"])
        .current_dir(&dir)
        .output()
        .unwrap();
    assert!(!refused.status.success());
    // The reproduce script's runner says so and starts it over; then it is my_fipm's.
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("scripts/study_run.sh");
    let bin_arg = bin.display().to_string();
    let (_, err) = ok(&script, &[&bin_arg, "f.toml", "s"], &dir);
    assert!(
        err.contains("study: s: other-build: another build of fipm made it"),
        "{err}"
    );
    assert_eq!(word(&bin, "s"), "complete");
    assert_eq!(word(fipm, "s"), "other-build");
    // A folder of files that are not a study's stops the script, untouched.
    std::fs::create_dir_all(dir.join("other")).unwrap();
    std::fs::write(dir.join("other/notes.txt"), "mine").unwrap();
    assert_eq!(word(&bin, "other"), "foreign");
    let status = Command::new(&script)
        .args([&bin_arg, "f.toml", "other"])
        .current_dir(&dir)
        .output()
        .unwrap();
    assert!(!status.status.success());
    assert_eq!(
        std::fs::read_dir(dir.join("other")).unwrap().count(),
        1,
        "nothing written"
    );
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn compare_labels_a_user_controllers_run_by_the_keys_it_reads_and_draws_what_was_desired() {
    let bin = my_fipm();
    let dir = common::scratch("cli-compare");
    // The user's controller at a stiffer [stand], the FIPM at another placement gain; both
    // pushed, with forces that differ too (a key every run reads).
    ok(
        &bin,
        &[
            "run",
            "push",
            "--mode",
            "servo-stand",
            "--out",
            "servo",
            "--duration",
            "2.5",
            "--set",
            "stand.kp=2500",
            "--set",
            "push.force=120",
        ],
        &dir,
    );
    ok(
        &bin,
        &[
            "run",
            "push",
            "--mode",
            "fipm",
            "--out",
            "fipm",
            "--duration",
            "2.5",
            "--set",
            "walk.placement_kp=0.12",
        ],
        &dir,
    );
    let (table, _) = ok(&bin, &["compare", "servo", "fipm", "--out", "c"], &dir);
    let (head, runs) = records(&dir.join("c/runs.csv"));
    let labels: Vec<&str> = runs.iter().map(|r| &r[0]).collect();
    // Each label: its controller, the keys every run reads, and its own controller's keys
    // only (the FIPM reads [walk], servo-stand declares [stand]).
    assert_eq!(
        labels,
        [
            "servo-stand, stand.kp=2500.0, push.force=120.0",
            "fipm, walk.placement_kp=0.12, push.force=150.0"
        ],
        "{runs:?}"
    );
    // The keys that differ but the run's controller does not read: the defaults' values.
    let defaults = fipm::config::Config::default();
    let value = |x: f64| toml::Value::Float(x).to_string();
    let not_read = col(&head, "not_read");
    assert_eq!(
        runs[0][not_read],
        format!("walk.placement_kp={}", value(defaults.walk.placement_kp))
    );
    assert_eq!(
        runs[1][not_read],
        format!("stand.kp={}", value(defaults.stand.kp))
    );
    assert!(table.contains("| servo-stand, stand.kp=2500.0, push.force=120.0 |"));
    // The disturbance's time, the pulse's start, for both; neither fell.
    let (t_dist, fell) = (col(&head, "disturbance_time"), col(&head, "fell"));
    for r in &runs {
        let t: f64 = r[t_dist].parse().unwrap();
        assert!((2.0..2.01).contains(&t), "{r:?}");
        assert_eq!(&r[fell], "0");
    }
    // v_d: the FIPM logs it, servo-stand does not (its scenario's own profile, then).
    let from = col(&head, "v_d_from");
    assert_eq!((&runs[0][from], &runs[1][from]), ("scenario", "trace"));
    // The overlay's desired displacement is the one the metrics measure against: the
    // largest |x - x0 - x_des| is each run's displacement_error_max.
    let (head, rows) = records(&dir.join("c/overlay.csv"));
    let (x, x_des, v_d) = (col(&head, "x"), col(&head, "x_des"), col(&head, "v_d"));
    for (label, folder) in labels.iter().zip(["servo", "fipm"]) {
        let mine: Vec<_> = rows.iter().filter(|r| &r[0] == *label).collect();
        let f = |r: &csv::StringRecord, i: usize| r[i].parse::<f64>().unwrap();
        let x0 = f(mine[0], x);
        let worst = mine
            .iter()
            .map(|r| (f(r, x) - x0 - f(r, x_des)).abs())
            .fold(0.0, f64::max);
        let s: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(dir.join(folder).join("summary.json")).unwrap(),
        )
        .unwrap();
        let metric = s["metrics"]["displacement_error_max"].as_f64().unwrap();
        assert!(
            (worst - metric).abs() < 5e-5,
            "{folder}: {worst} from the overlay, {metric} in its summary"
        );
        assert!(mine.iter().all(|r| f(r, v_d).is_finite()));
    }
    std::fs::remove_dir_all(dir).unwrap();
}

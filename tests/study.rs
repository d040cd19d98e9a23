//! `fipm study`: the same bytes whatever the threads and the shards, resumable, envelopes
//! that bracket the fall, tuning that repeats itself, bad input refused before any run.

use std::path::Path;
use std::process::Command;

mod common;
use common::{fipm, scratch};

const BIN: &str = env!("CARGO_BIN_EXE_fipm");

fn ok(args: &[&str], cwd: &Path) -> String {
    let (code, err) = fipm(args, cwd);
    assert_eq!(code, 0, "fipm {args:?}: {err}");
    err
}

const GRID: &str = r#"
scenario = "push"
modes = ["ipm", "fipm"]
duration = 4
[set]
"push.time" = 2.0
[grid]
"push.force" = [100, 600]
"walk.placement_kp" = [0.1, 0.2]
"#;

#[test]
fn results_are_the_same_bytes_whatever_the_threads_and_the_shards() {
    let d = scratch("shards");
    std::fs::write(d.join("g.toml"), GRID).unwrap();
    ok(
        &["study", "run", "g.toml", "--out", "one", "--threads", "1"],
        &d,
    );
    ok(
        &["study", "run", "g.toml", "--out", "two", "--threads", "2"],
        &d,
    );
    for k in 1..=3 {
        ok(
            &[
                "study",
                "run",
                "g.toml",
                "--out",
                &format!("s{k}"),
                "--shard",
                &format!("{k}/3"),
            ],
            &d,
        );
    }
    let err = ok(&["study", "merge", "s1", "s2", "s3", "--out", "merged"], &d);
    assert!(err.contains("0 runs simulated, 8 reused"), "{err}");
    let one = std::fs::read(d.join("one/results.csv")).unwrap();
    assert_eq!(one, std::fs::read(d.join("two/results.csv")).unwrap());
    assert_eq!(one, std::fs::read(d.join("merged/results.csv")).unwrap());
    let text = String::from_utf8(one).unwrap();
    // Header + 2 modes x 2 forces x 2 gains; every varied key under its own name.
    assert_eq!(text.lines().count(), 9);
    let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    assert_eq!(
        &header[..5],
        [
            "mode",
            "push.force",
            "walk.placement_kp",
            "fell",
            "fall_time"
        ]
    );
    assert!(header.contains(&"excursion") && header.contains(&"velocity_error_rms"));
    // Each row leads to its run's record, which ran that row's values.
    let run = header.iter().position(|h| *h == "run").unwrap();
    for line in text.lines().skip(1) {
        let c: Vec<&str> = line.split(',').collect();
        let rec = std::fs::read_to_string(d.join("one/runs").join(format!("{}.json", c[run])))
            .unwrap_or_else(|e| panic!("row {line}: no record runs/{}.json: {e}", c[run]));
        assert!(
            rec.contains(&format!("\"{}\"", c[1])) && rec.contains(&format!("\"{}\"", c[2])),
            "row {line}: record {rec}"
        );
    }
    // What the rows say is the runs': 600 N carries each mode and gain further than 100 N,
    // and the FIPM falls at neither.
    let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    let ex = header.iter().position(|h| *h == "excursion").unwrap();
    let rows: Vec<Vec<&str>> = text
        .lines()
        .skip(1)
        .map(|l| l.split(',').collect())
        .collect();
    for r in rows.iter().filter(|r| r[1] == "100") {
        let strong = rows
            .iter()
            .find(|q| q[0] == r[0] && q[2] == r[2] && q[1] == "600")
            .unwrap();
        let (weak, hard): (f64, f64) = (r[ex].parse().unwrap(), strong[ex].parse().unwrap());
        assert!(
            hard > weak,
            "{} kp {}: {hard} m at 600 N, {weak} at 100 N",
            r[0],
            r[2]
        );
    }
    assert!(
        rows.iter().filter(|r| r[0] == "fipm").all(|r| r[3] == "0"),
        "{text}"
    );
    std::fs::remove_dir_all(d).unwrap();
}

#[test]
fn a_killed_study_resumes_without_redoing_or_losing_a_finished_run() {
    let d = scratch("resume");
    let study = GRID.replace("[100, 600]", "[100, 200, 300, 400, 500, 600, 700]");
    std::fs::write(d.join("g.toml"), &study).unwrap();
    ok(&["study", "run", "g.toml", "--out", "whole"], &d);
    // Kill a second copy once its first runs are recorded.
    let mut child = Command::new(BIN)
        .args(["study", "run", "g.toml", "--out", "cut", "--threads", "1"])
        .current_dir(&d)
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let runs = d.join("cut/runs");
    let start = std::time::Instant::now();
    loop {
        let n = std::fs::read_dir(&runs).map_or(0, |r| {
            r.filter(|e| {
                e.as_ref()
                    .unwrap()
                    .file_name()
                    .to_string_lossy()
                    .ends_with(".json")
            })
            .count()
        });
        if n >= 3 || start.elapsed().as_secs() > 60 {
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    assert!(!d.join("cut/results.csv").exists(), "killed before the end");
    // Finished records only: a write cut by the kill is a hidden .partial file.
    let recorded = std::fs::read_dir(&runs)
        .unwrap()
        .filter(|e| {
            let n = e
                .as_ref()
                .unwrap()
                .file_name()
                .to_string_lossy()
                .into_owned();
            n.ends_with(".json") && !n.starts_with('.')
        })
        .count();
    let err = ok(&["study", "run", "g.toml", "--out", "cut"], &d);
    assert!(err.contains("resuming"), "{err}");
    assert!(
        err.contains(&format!(
            "{} runs simulated, {recorded} reused",
            28 - recorded
        )),
        "{err}"
    );
    assert_eq!(
        std::fs::read(d.join("whole/results.csv")).unwrap(),
        std::fs::read(d.join("cut/results.csv")).unwrap()
    );
    std::fs::remove_dir_all(d).unwrap();
}

/// Whether a plain `fipm run push` of the IPM (4 s, pushed at 2.0 s) with `push.force` given
/// as `force`, the text as a user types it, falls: a study's outcome observed outside it.
fn ipm_push_falls(d: &Path, force: &str) -> bool {
    ok(
        &[
            "run",
            "push",
            "--mode",
            "ipm",
            "--out",
            &format!("ipm-push-{force}"),
            "--duration",
            "4",
            "--set",
            "push.time=2.0",
            "--set",
            &format!("push.force={force}"),
        ],
        d,
    )
    .contains(" fell at ")
}

#[test]
fn a_search_brackets_the_fall_within_its_tolerance() {
    let d = scratch("search");
    std::fs::write(
        d.join("s.toml"),
        r#"
scenario = "push"
modes = ["ipm"]
duration = 4
[set]
"push.time" = 2.0
[search]
key = "push.force"
lo = 0
hi = 1500
tol = 25
"#,
    )
    .unwrap();
    ok(&["study", "run", "s.toml", "--out", "s"], &d);
    let text = std::fs::read_to_string(d.join("s/results.csv")).unwrap();
    let row: Vec<&str> = text.lines().nth(1).unwrap().split(',').collect();
    let (limit, bracket): (f64, f64) = (row[3].parse().unwrap(), row[4].parse().unwrap());
    assert!(bracket > limit && bracket - limit <= 25.0, "{text}");
    // Observed with plain runs, not read back from the study's records.
    let fell = |force: f64| ipm_push_falls(&d, &format!("{force}"));
    assert!(!fell(limit), "the IPM fell at its limit {limit} N");
    assert!(fell(bracket), "the IPM survived its bracket {bracket} N");
    std::fs::remove_dir_all(d).unwrap();
}

#[test]
fn tuning_repeats_itself_and_writes_a_config_that_loads() {
    let d = scratch("optimize");
    std::fs::write(
        d.join("o.toml"),
        r#"
scenario = "push"
modes = ["fipm"]
duration = 4
[optimize]
keys = { "walk.placement_kp" = [0.0, 0.4] }
objective = "excursion"
budget = 10
seed = 3
"#,
    )
    .unwrap();
    ok(
        &["study", "run", "o.toml", "--out", "a", "--threads", "1"],
        &d,
    );
    ok(
        &["study", "run", "o.toml", "--out", "b", "--threads", "2"],
        &d,
    );
    let a = std::fs::read_to_string(d.join("a/results.csv")).unwrap();
    assert_eq!(a, std::fs::read_to_string(d.join("b/results.csv")).unwrap());
    assert_eq!(a.lines().count(), 11);
    // The tuned file is a configuration, and its value is the best row's.
    let tuned = std::fs::read_to_string(d.join("a/tuned-fipm.toml")).unwrap();
    let cfg = fipm::config::Config::load(Some(&d.join("a/tuned-fipm.toml")), &[]).unwrap();
    let best = a
        .lines()
        .skip(1)
        .map(|l| l.split(',').collect::<Vec<_>>())
        .min_by(|x, y| {
            x[4].parse::<f64>()
                .unwrap()
                .total_cmp(&y[4].parse().unwrap())
        })
        .unwrap();
    assert_eq!(
        cfg.walk.placement_kp,
        best[3].parse::<f64>().unwrap(),
        "{tuned}"
    );
    // Candidate 0 is the default gain.
    assert!(
        a.lines().nth(1).unwrap().starts_with("fipm,0,0,0.1,"),
        "{a}"
    );
    std::fs::remove_dir_all(d).unwrap();
}

/// A candidate costs the same whether its runs were simulated now or read back from their
/// records: a study run whole and the same study run again over its own records (every run
/// reused, as a resumed study reads the runs done before it stopped) write the same bytes.
/// The cost sums several terms, so a cost summed from the full-precision metrics of a fresh
/// run would differ in its last digits from one summed from the recorded metrics.
#[test]
fn a_cost_read_from_the_records_is_the_cost_simulated() {
    let d = scratch("optimize-reread");
    std::fs::write(
        d.join("o.toml"),
        r#"
scenario = "push"
modes = ["fipm"]
duration = 3
[set]
"push.time" = 1.5
[optimize]
keys = { "walk.placement_kp" = [0.0, 0.4], "walk.lift_height" = [0.02, 0.06] }
budget = 16
seed = 5
[optimize.objective]
"push.excursion" = 3.0
"push.height_error_rms" = 70.0
"push.pitch_error_rms" = 11.0
"push.displacement_error_max" = { max = 0.01, weight = 7.0 }
"#,
    )
    .unwrap();
    ok(&["study", "run", "o.toml", "--out", "a"], &d);
    let first = std::fs::read_to_string(d.join("a/results.csv")).unwrap();
    let tuned = std::fs::read_to_string(d.join("a/tuned-fipm.toml")).unwrap();
    let err = ok(&["study", "run", "o.toml", "--out", "a"], &d);
    assert!(err.contains("0 runs simulated"), "{err}");
    assert_eq!(
        first,
        std::fs::read_to_string(d.join("a/results.csv")).unwrap(),
        "results.csv read back from the records"
    );
    assert_eq!(
        tuned,
        std::fs::read_to_string(d.join("a/tuned-fipm.toml")).unwrap()
    );
    std::fs::remove_dir_all(d).unwrap();
}

#[test]
fn bad_studies_are_refused_before_any_run_and_leave_nothing() {
    let d = scratch("bad");
    let cases: &[(&str, &str, &str)] = &[
        (
            "unknown key",
            "scenario = \"push\"\ngird = 1\n",
            "unknown field `gird`",
        ),
        (
            "unknown config key",
            "scenario = \"push\"\n[grid]\n\"push.forse\" = [1, 2]\n",
            "push.forse",
        ),
        (
            "empty grid",
            "scenario = \"push\"\n[grid]\n\"push.force\" = []\n",
            "has no values",
        ),
        (
            "lo >= hi",
            "scenario = \"push\"\n[search]\nkey = \"push.force\"\nlo = 10\nhi = 5\ntol = 1\n",
            "lo = 10 must be below hi = 5",
        ),
        ("bad scenario", "scenario = \"fly\"\n", "unknown scenario"),
    ];
    for (what, text, want) in cases {
        std::fs::write(d.join("x.toml"), text).unwrap();
        let (code, err) = fipm(&["study", "run", "x.toml", "--out", "out"], &d);
        assert_eq!(code, 1, "{what}");
        assert!(err.contains(want), "{what}: {err}");
        assert!(!d.join("out").exists(), "{what}: left an output folder");
    }
    std::fs::write(d.join("g.toml"), GRID).unwrap();
    for shard in ["0/2", "3/2", "2", "a/b"] {
        let (code, err) = fipm(
            &["study", "run", "g.toml", "--out", "out", "--shard", shard],
            &d,
        );
        assert_eq!(code, 2, "{shard}: {err}");
        assert!(err.contains("expected K/N"), "{err}");
    }
    // Shards of two different studies do not merge.
    ok(
        &["study", "run", "g.toml", "--out", "a1", "--shard", "1/2"],
        &d,
    );
    std::fs::write(
        d.join("h.toml"),
        GRID.replace("duration = 4", "duration = 3"),
    )
    .unwrap();
    ok(
        &["study", "run", "h.toml", "--out", "b2", "--shard", "2/2"],
        &d,
    );
    let (code, err) = fipm(&["study", "merge", "a1", "b2", "--out", "m"], &d);
    assert_eq!(code, 1);
    assert!(err.contains("another study"), "{err}");
    assert!(!d.join("m").exists());
    // A shard missing.
    let (code, err) = fipm(&["study", "merge", "a1", "--out", "m"], &d);
    assert_eq!(code, 1);
    assert!(err.contains("exactly once"), "{err}");
    assert!(!d.join("m").exists());
    std::fs::remove_dir_all(d).unwrap();
}

/// The start of a FIPM push search as [`push_falls`] runs it by hand: the searched range
/// follows.
const FIPM_PUSH_SEARCH: &str = r#"
scenario = "push"
modes = ["fipm"]
duration = 4
[set]
"push.time" = 2.0
"walk.placement_kp" = 0.2
[search]
key = "push.force"
"#;

/// Whether a plain `fipm run push` of 4 s (placement_kp 0.2, the studies' setting) pushed
/// at `time` s with `force` N falls: the check of a study's outcome outside the study.
fn push_falls(d: &Path, out: &str, time: f64, force: f64) -> bool {
    let out = d.join(out);
    let (code, err) = fipm(
        &[
            "run",
            "push",
            "--duration",
            "4",
            "--set",
            &format!("push.time={time:?}"),
            "--set",
            "walk.placement_kp=0.2",
            "--set",
            &format!("push.force={force:?}"),
            "--out",
            out.to_str().unwrap(),
        ],
        d,
    );
    assert_eq!(code, 0, "{err}");
    err.lines().last().unwrap().contains(" fell at ")
}

#[test]
fn the_robust_limit_is_below_every_fall_the_bisection_stepped_over() {
    // Falls are not monotone in the push: bisection finds one edge of a ragged boundary. The
    // scan up from lo in 10 N steps finds the first fall, and plain runs confirm both ends:
    // the robust limit survives, the first fall falls, and so does the bisected limit
    // survive above it.
    let d = scratch("robust");
    let study = FIPM_PUSH_SEARCH.to_string()
        + r#"lo = 500.0
hi = 1000.0
tol = 5.0
scan = 10.0
"#;
    std::fs::write(d.join("s.toml"), study).unwrap();
    ok(&["study", "run", "s.toml", "--out", "o"], &d);
    let text = std::fs::read_to_string(d.join("o/results.csv")).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let row: Vec<&str> = lines.next().unwrap().split(',').collect();
    let get = |name: &str| -> f64 {
        row[header.iter().position(|h| *h == name).unwrap()]
            .parse()
            .unwrap()
    };
    let (limit, robust, first) = (get("limit"), get("robust_limit"), get("first_fall"));
    assert!(
        robust < limit,
        "robust {robust} N, bisected {limit} N: {text}"
    );
    assert_eq!(first, robust + 10.0);
    let falls = |force: f64| push_falls(&d, &format!("r{force}"), 2.0, force);
    assert!(!falls(robust) && falls(first) && !falls(limit));
    std::fs::remove_dir_all(d).unwrap();
}

#[test]
fn each_mode_runs_at_its_own_configuration_file() {
    // `configs` applies a file per mode, as `--config` would: the study's row is the run
    // `fipm run --config` makes, and an edited file is another study.
    let d = scratch("configs");
    std::fs::write(
        d.join("slow.toml"),
        "[walk]\nankle_dt = 0.3\nplacement_kp = 0.05\n",
    )
    .unwrap();
    let study = r#"
scenario = "step"
modes = ["ipm", "fipm"]
duration = 1.0
configs = { fipm = "slow.toml" }
"#;
    std::fs::write(d.join("c.toml"), study).unwrap();
    ok(&["study", "run", "c.toml", "--out", "o"], &d);
    let text = std::fs::read_to_string(d.join("o/results.csv")).unwrap();
    let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    let col = header
        .iter()
        .position(|h| *h == "displacement_error_max")
        .unwrap();
    let row = |mode: &str| -> String {
        text.lines()
            .find(|l| l.starts_with(&format!("{mode},")))
            .unwrap()
            .split(',')
            .nth(col)
            .unwrap()
            .to_string()
    };
    let summary = |extra: &[&str], out: &str| -> String {
        let mut args = vec!["run", "step", "--duration", "1.0", "--out", out];
        args.extend(extra);
        ok(&args, &d);
        let s = std::fs::read_to_string(d.join(out).join("summary.json")).unwrap();
        let v: serde_json::Value = serde_json::from_str(&s).unwrap();
        // (Stepping in place has no velocity target to track: its velocity_error_rms is
        // null, its displacement error how far it strayed.)
        format!("{}", v["metrics"]["displacement_error_max"])
    };
    let tuned = summary(&["--mode", "fipm", "--config", "slow.toml"], "r1");
    let plain = summary(&["--mode", "ipm"], "r2");
    assert_eq!(
        row("fipm").parse::<f64>().unwrap(),
        tuned.parse::<f64>().unwrap()
    );
    assert_eq!(
        row("ipm").parse::<f64>().unwrap(),
        plain.parse::<f64>().unwrap()
    );
    assert_ne!(
        row("fipm"),
        summary(&["--mode", "fipm"], "r3"),
        "the file made a difference"
    );
    std::fs::write(d.join("slow.toml"), "[walk]\nankle_dt = 0.25\n").unwrap();
    let (code, err) = fipm(&["study", "run", "c.toml", "--out", "o"], &d);
    assert_ne!(code, 0);
    assert!(err.contains("holds another study"), "{err}");
    std::fs::write(d.join("bad.toml"), study.replace("fipm = ", "walk = ")).unwrap();
    let (code, err) = fipm(&["study", "run", "bad.toml", "--out", "b"], &d);
    assert_ne!(code, 0);
    assert!(err.contains("not in modes"), "{err}");
    std::fs::remove_dir_all(d).unwrap();
}

#[test]
fn survival_curves_span_the_edge_count_what_the_runs_did_and_repeat_whatever_the_threads() {
    // Three runs a level, each with the push up to 5 ms early or late: the curve must start
    // at two levels where all three survive and end at two where all three fall, its counts
    // must be what the runs recorded (checked again by plain `fipm run`s of one level), and
    // the jitter must reach the push time.
    let d = scratch("survival");
    let study = FIPM_PUSH_SEARCH.to_string()
        + r#"lo = 300.0
hi = 1500.0
tol = 20.0
scan = 20.0
survival = { step = 100.0, samples = 3, seed = 5, jitter = { "push.time" = 0.005 } }
"#;
    std::fs::write(d.join("s.toml"), study).unwrap();
    ok(
        &["study", "run", "s.toml", "--out", "o1", "--threads", "1"],
        &d,
    );
    ok(
        &["study", "run", "s.toml", "--out", "o2", "--threads", "2"],
        &d,
    );
    let curve = std::fs::read_to_string(d.join("o1/survival.csv")).unwrap();
    for f in ["survival.csv", "results.csv"] {
        assert_eq!(
            std::fs::read(d.join("o1").join(f)).unwrap(),
            std::fs::read(d.join("o2").join(f)).unwrap(),
            "{f} differs between 1 and 2 threads"
        );
    }
    let header: Vec<&str> = curve.lines().next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let levels: Vec<(f64, u32)> = curve
        .lines()
        .skip(1)
        .map(|l| {
            let c: Vec<&str> = l.split(',').collect();
            (
                c[col("value")].parse().unwrap(),
                c[col("survived")].parse().unwrap(),
            )
        })
        .collect();
    assert!(levels.len() >= 4, "{curve}");
    let n = levels.len();
    assert!(
        levels[0].0 == 300.0 || levels[..2].iter().all(|l| l.1 == 3),
        "the curve does not start where every run survives: {curve}"
    );
    assert!(
        levels[n - 2..].iter().all(|l| l.1 == 0),
        "the curve does not end where every run falls: {curve}"
    );
    for w in levels.windows(2) {
        assert_eq!(
            w[1].0 - w[0].0,
            100.0,
            "levels not on the 100 N grid: {curve}"
        );
    }
    // The runs of one level, from their records: three distinct push times within 5 ms.
    let level = levels
        .iter()
        .find(|l| l.1 > 0 && l.1 < 3)
        .unwrap_or(&levels[0]);
    let mut runs = Vec::new();
    for e in std::fs::read_dir(d.join("o1/runs")).unwrap() {
        let rec: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(e.unwrap().path()).unwrap()).unwrap();
        let sets = rec["key"]["sets"].as_array().unwrap();
        let get = |k: &str| -> Option<f64> {
            sets.iter()
                .rev()
                .find(|p| p[0] == k)
                .map(|p| p[1].as_str().unwrap().parse().unwrap())
        };
        let t = get("push.time").unwrap();
        if get("push.force") == Some(level.0) && t != 2.0 {
            runs.push((t, rec["outcome"]["fell"].as_bool().unwrap()));
        }
    }
    runs.sort_by(|a, b| a.0.total_cmp(&b.0));
    assert_eq!(runs.len(), 3, "level {} N: {runs:?}", level.0);
    assert!(runs.windows(2).all(|w| w[0].0 < w[1].0), "{runs:?}");
    assert!(runs.iter().all(|r| (r.0 - 2.0).abs() <= 0.005), "{runs:?}");
    assert_eq!(
        runs.iter().filter(|r| !r.1).count() as u32,
        level.1,
        "{runs:?}"
    );
    for (i, (t, fell)) in runs.iter().enumerate() {
        assert_eq!(
            push_falls(&d, &format!("r{i}"), *t, level.0),
            *fell,
            "push at {t} s, {} N",
            level.0
        );
    }
    std::fs::remove_dir_all(d).unwrap();
}

#[test]
fn every_value_a_search_prints_is_a_value_it_ran_and_reruns_to_its_outcome() {
    // Bisecting 0..1500 N to 25 N visits 1500 k / 64 N: values of up to 7 significant
    // digits (726.5625), which a 6-digit cell printed as another push (726.562).
    let d = scratch("roundtrip");
    std::fs::write(
        d.join("s.toml"),
        r#"
scenario = "push"
modes = ["ipm"]
duration = 4
[set]
"push.time" = 2.0
[search]
key = "push.force"
lo = 0
hi = 1500
tol = 25
scan = 100
[search.survival]
step = 50
samples = 3
seed = 1
jitter = { "push.time" = 0.003 }
"#,
    )
    .unwrap();
    ok(&["study", "run", "s.toml", "--out", "s"], &d);
    // The forces the study ran, as its records hold them.
    let mut ran = std::collections::BTreeSet::new();
    for e in std::fs::read_dir(d.join("s/runs")).unwrap() {
        let text = std::fs::read_to_string(e.unwrap().path()).unwrap();
        let v: serde_json::Value = serde_json::from_str(&text).unwrap();
        for kv in v["key"]["sets"].as_array().unwrap() {
            if kv[0] == "push.force" {
                let x: f64 = kv[1].as_str().unwrap().parse().unwrap();
                ran.insert(x.to_bits());
            }
        }
    }
    let column = |file: &str, name: &str| -> Vec<String> {
        let mut rd = csv::Reader::from_path(d.join("s").join(file)).unwrap();
        let i = rd
            .headers()
            .unwrap()
            .iter()
            .position(|h| h == name)
            .unwrap();
        rd.records().map(|r| r.unwrap()[i].to_string()).collect()
    };
    let mut printed = Vec::new();
    for name in [
        "limit",
        "bracket",
        "robust_limit",
        "first_fall",
        "survival_50_lo",
        "survival_50_hi",
    ] {
        printed.extend(column("results.csv", name));
    }
    printed.extend(column("survival.csv", "value"));
    let printed: Vec<String> = printed.into_iter().filter(|t| !t.is_empty()).collect();
    assert!(printed.len() > 6, "{printed:?}");
    for text in &printed {
        let x: f64 = text.parse().unwrap();
        assert!(
            ran.contains(&x.to_bits()),
            "{text} N is printed but was never run"
        );
    }
    // The printed text itself, rerun by a user: the limit survives, the bracket falls.
    let rerun = |text: &str| ipm_push_falls(&d, text);
    let (limit, bracket) = (
        column("results.csv", "limit"),
        column("results.csv", "bracket"),
    );
    assert!(!rerun(&limit[0]), "the limit {} N fell", limit[0]);
    assert!(rerun(&bracket[0]), "the bracket {} N survived", bracket[0]);
    std::fs::remove_dir_all(d).unwrap();
}

// The FIPM alone: the IPM's point foot (`walk.limp_ankles`) simulates an edited copy of the
// model, and a branch saves its state on the loaded model only, so IPM runs do not branch.
const BRANCHING: &str = r#"
scenario = "push"
modes = ["fipm"]
duration = 3

[grid]
"push.time" = [1.5, 1.6]

[search]
key = "push.force"
lo = 0
hi = 1500
tol = 50

[search.survival]
step = 250
samples = 2
seed = 3
jitter = { "push.time" = 0.005 }
"#;

/// Every file of `dir/sub` by name, with its bytes.
fn files(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut v: Vec<_> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| {
            let e = e.unwrap();
            let name = e.file_name().to_string_lossy().into_owned();
            (name, std::fs::read(e.path()).unwrap_or_default())
        })
        .collect();
    v.sort();
    v
}

/// Runs `d/s.toml` into `d/branched` as `fipm study run` does and into `d/plain` with
/// `--no-branch`, and checks that results.csv and every run's record (its key, outcome and
/// checksum) are the same bytes.
fn branched_and_plain(d: &Path, branched: &str, plain: &str) {
    ok(&["study", "run", "s.toml", "--out", branched], d);
    ok(
        &["study", "run", "s.toml", "--out", plain, "--no-branch"],
        d,
    );
    let read = |f: String| std::fs::read(d.join(f)).unwrap();
    assert!(read(format!("{branched}/results.csv")) == read(format!("{plain}/results.csv")));
    assert_eq!(
        files(&d.join(branched).join("runs")),
        files(&d.join(plain).join("runs"))
    );
}

#[test]
fn runs_that_share_their_beginning_branch_from_it_and_give_the_same_bytes() {
    // A push search: the runs of a cell differ only in the push's force, so the stepping
    // before the push is simulated once and every run goes on from the state saved there.
    let d = scratch("branching");
    std::fs::write(d.join("s.toml"), BRANCHING).unwrap();
    branched_and_plain(&d, "branched", "plain");
    let read = |f: &str| std::fs::read(d.join(f)).unwrap();
    assert!(read("branched/survival.csv") == read("plain/survival.csv"));
    let counts = |f: &str| {
        let v: serde_json::Value = serde_json::from_slice(&read(f)).unwrap();
        let c = &v["counts"];
        let n = |k: &str| c[k].as_u64().unwrap();
        (n("physics_steps"), n("physics_steps_saved"), n("branched"))
    };
    let (steps, saved, branched) = counts("branched/study.json");
    let (plain, none, _) = counts("plain/study.json");
    assert_eq!(none, 0);
    assert_eq!(steps + saved, plain, "the steps simulated and saved add up");
    assert!(
        branched > 0 && saved * 10 > plain * 3,
        "saved {saved} of {plain}"
    );
    // With per-tick files a run writes its whole trace, so nothing branches: the traces
    // are those of the plain runs.
    ok(
        &["study", "run", "s.toml", "--out", "traced", "--traces"],
        &d,
    );
    ok(
        &[
            "study",
            "run",
            "s.toml",
            "--out",
            "traced-plain",
            "--traces",
            "--no-branch",
        ],
        &d,
    );
    let traces = |f: &str| {
        let mut v = Vec::new();
        for run in files(&d.join(f)) {
            v.push((run.0.clone(), files(&d.join(f).join(&run.0))));
        }
        v
    };
    assert_eq!(traces("traced/traces"), traces("traced-plain/traces"));
    std::fs::remove_dir_all(d).unwrap();
}

#[test]
fn a_push_after_the_runs_end_branches_to_the_same_bytes() {
    // The branch point is capped at the run's end: a 1.5 s run never sees the 2 s push,
    // and every one of its runs is the same shared beginning.
    let d = scratch("branch-late");
    let study = "scenario = \"push\"\nmodes = [\"fipm\"]\nduration = 1.5\n[grid]\n\"push.force\" = [100, 200, 300]\n";
    std::fs::write(d.join("s.toml"), study).unwrap();
    branched_and_plain(&d, "b", "p");
    let read = |f: &str| std::fs::read(d.join(f)).unwrap();
    let v: serde_json::Value = serde_json::from_slice(&read("b/study.json")).unwrap();
    assert_eq!(v["counts"]["branched"], 2, "{}", v["counts"]);
    std::fs::remove_dir_all(d).unwrap();
}

#[test]
fn a_band_term_costs_its_distance_outside_the_band_and_nothing_within() {
    // On the reduced model (fast): E before A's first touchdown against a band, and the O
    // push's rest time against an upper bound, both by what the runs computed.
    let d = scratch("band");
    std::fs::write(
        d.join("o.toml"),
        r#"
scenario = "reduced"
modes = ["fipm"]
preset = "paper"
[set]
# Started near the band's edge (E 0.038 J/kg at a 0.045 margin), so candidates fall on both
# sides of it.
"walk.zmp_margin" = 0.045
[optimize]
keys = { "walk.zmp_margin" = [0.015, 0.05] }
budget = 8
seed = 2
[optimize.objective]
"reduced.a_energy_before_touchdown" = { min = 0.035, max = 0.065, weight = 30.0 }
"reduced.o_rest_after" = { max = 0.5, weight = 2.0 }
"reduced.f_steps" = { weight = 0.0 }
"#,
    )
    .unwrap();
    ok(&["study", "run", "o.toml", "--out", "a"], &d);
    let mut r = csv::Reader::from_path(d.join("a/results.csv")).unwrap();
    let h = r.headers().unwrap().clone();
    let col = |n: &str| h.iter().position(|c| c == n).unwrap();
    let (cost, e, rest) = (
        col("cost"),
        col("reduced.a_energy_before_touchdown"),
        col("reduced.o_rest_after"),
    );
    let (mut inside, mut outside) = (0, 0);
    for row in r.records() {
        let row = row.unwrap();
        let (e, rest): (f64, f64) = (row[e].parse().unwrap(), row[rest].parse().unwrap());
        let want =
            30.0 * ((0.035 - e).max(0.0) + (e - 0.065).max(0.0)) + 2.0 * (rest - 0.5).max(0.0);
        let got: f64 = row[cost].parse().unwrap();
        assert!(
            (got - want).abs() <= 1e-4 * want.max(1e-3),
            "cost {got}, terms give {want}"
        );
        if (0.035..=0.065).contains(&e) {
            inside += 1;
        } else {
            outside += 1;
        }
    }
    // The margins searched reach both sides of the band's edge (issue 28's front).
    assert!(
        inside > 0 && outside > 0,
        "{inside} inside, {outside} outside"
    );
    let tuned = std::fs::read_to_string(d.join("a/tuned-fipm.toml")).unwrap();
    assert!(
        tuned.contains("30 x outside(reduced.a_energy_before_touchdown, in [0.035, 0.065])"),
        "{tuned}"
    );
    // A band's ends out of order, a negative weight: refused before any run.
    for (term, says) in [
        ("{ min = 0.1, max = 0.0, weight = 1.0 }", "min <= max"),
        ("{ max = 0.1, weight = -1.0 }", "positive finite weight"),
        // A misspelt end would drop the target: refused, naming it.
        ("{ mx = 0.1, weight = 1.0 }", "unknown field `mx`"),
        ("{ max = 0.1 }", "a band needs its weight"),
        ("{ weight = 2.0 }", "needs its min or max"),
        ("{ max = 0.1, weight = 0.0 }", "a band of weight 0"),
    ] {
        let text = format!(
            "scenario = \"reduced\"\n[optimize]\nkeys = {{ \"walk.zmp_margin\" = [0.015, 0.05] }}\nbudget = 2\nseed = 1\n[optimize.objective]\n\"reduced.a_excursion\" = {term}\n"
        );
        std::fs::write(d.join("bad.toml"), text).unwrap();
        assert!(!d.join("bad").exists());
        let (code, err) = fipm(&["study", "run", "bad.toml", "--out", "bad"], &d);
        assert_eq!(code, 1, "{err}");
        assert!(err.contains(says), "{err}");
        assert!(!d.join("bad").exists());
    }
    // A metric of another task's runs would cost the same on every candidate: refused.
    for (term, says) in [
        (
            "\"reduced.steps\" = 1.0",
            "reduced's runs have no metric steps",
        ),
        (
            "\"walk.a_rest_after\" = 1.0",
            "walk's runs have no metric a_rest_after",
        ),
    ] {
        let text = format!(
            "scenario = \"reduced\"\n[optimize]\nkeys = {{ \"walk.zmp_margin\" = [0.015, 0.05] }}\nbudget = 2\nseed = 1\n[optimize.objective]\n{term}\n"
        );
        std::fs::write(d.join("bad.toml"), text).unwrap();
        let (code, err) = fipm(&["study", "run", "bad.toml", "--out", "bad"], &d);
        assert_eq!(code, 1, "{err}");
        assert!(err.contains(says), "{err}");
    }
    std::fs::remove_dir_all(d).unwrap();
}

/// `[optimize] durations`: an objective scenario runs for its own length while the others
/// keep theirs (Figure 14 (a)'s return needs a 20 s dumbbell), read from each run's record;
/// a duration for a scenario no term runs, or one that is not a length, is refused first.
#[test]
fn an_objective_scenario_may_run_for_its_own_length() {
    let d = scratch("durations");
    let study = |durations: &str| {
        format!(
            "scenario = \"step\"\nmodes = [\"fipm\"]\nduration = 3\n[optimize]\nkeys = {{ \"walk.placement_kp\" = [0.05, 0.15] }}\nbudget = 1\nseed = 1\n{durations}\n[optimize.objective]\n\"step.displacement_error_max\" = 1.0\n\"dumbbell.excursion\" = 1.0\n"
        )
    };
    std::fs::write(d.join("o.toml"), study("durations = { dumbbell = 4.5 }")).unwrap();
    ok(&["study", "run", "o.toml", "--out", "a"], &d);
    let mut lengths = std::collections::BTreeMap::new();
    for e in std::fs::read_dir(d.join("a/runs")).unwrap() {
        let rec: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(e.unwrap().path()).unwrap()).unwrap();
        // The run's configuration as the study sent it: its last sim.duration counts.
        let key = &rec["key"];
        let d = key["sets"]
            .as_array()
            .unwrap()
            .iter()
            .rev()
            .find(|kv| kv[0] == "sim.duration")
            .map(|kv| kv[1].as_str().unwrap().parse::<f64>().unwrap());
        lengths.insert(key["scenario"].as_str().unwrap().to_string(), d);
    }
    assert_eq!(lengths.get("step"), Some(&Some(3.0)), "{lengths:?}");
    assert_eq!(lengths.get("dumbbell"), Some(&Some(4.5)), "{lengths:?}");
    for (durations, says) in [
        (
            "durations = { push = 20.0 }",
            "no objective term runs that scenario",
        ),
        (
            "durations = { dumbbell = -1.0 }",
            "positive number of seconds",
        ),
    ] {
        std::fs::write(d.join("bad.toml"), study(durations)).unwrap();
        let (code, err) = fipm(&["study", "run", "bad.toml", "--out", "bad"], &d);
        assert_eq!(code, 1, "{err}");
        assert!(err.contains(says), "{err}");
        assert!(!d.join("bad").exists());
    }
    std::fs::remove_dir_all(d).unwrap();
}

/// Each run record's scenario and how far its swing foot reached ahead (`x_sw_max`, m, as
/// the run measured it).
fn reach_of_runs(runs: &Path) -> std::collections::BTreeMap<String, f64> {
    let mut out = std::collections::BTreeMap::new();
    for e in std::fs::read_dir(runs).unwrap() {
        let rec: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(e.unwrap().path()).unwrap()).unwrap();
        let reach = rec["outcome"]["metrics"]
            .as_array()
            .unwrap()
            .iter()
            .find(|kv| kv[0] == "x_sw_max")
            .and_then(|kv| kv[1].as_f64())
            .unwrap();
        out.insert(rec["key"]["scenario"].as_str().unwrap().to_string(), reach);
    }
    out
}

/// `[optimize] profiles`: an objective scenario walks its own profile (Figure 15's grounds
/// walked as the replication walks them), read from each run's record, while the study's
/// scenario keeps the study's, and without the profile the same scenario steps in place; a
/// profile for a scenario no term runs, for the reduced model (pushed, not walked), for the
/// study's own scenario (its `profile` says it), or a file that does not load is refused
/// before any run.
#[test]
fn an_objective_scenario_may_walk_its_own_profile() {
    let d = scratch("profiles");
    std::fs::write(d.join("p.csv"), "t,v_d\n0,0\n1,0\n1.6,0.3\n3,0.3\n").unwrap();
    let study = |extra: &str, terms: &str| {
        format!(
            "scenario = \"step\"\nmodes = [\"fipm\"]\nduration = 3\n[optimize]\nkeys = {{ \"walk.placement_kp\" = [0.05, 0.15] }}\nbudget = 1\nseed = 1\n{extra}\n[optimize.objective]\n\"step.displacement_error_max\" = 1.0\n{terms}"
        )
    };
    let two = "\"snow.height_error_p99\" = 1.0\n";
    std::fs::write(
        d.join("o.toml"),
        study("profiles = { snow = \"p.csv\" }", two),
    )
    .unwrap();
    ok(&["study", "run", "o.toml", "--out", "a"], &d);
    let mut profiles = std::collections::BTreeMap::new();
    for e in std::fs::read_dir(d.join("a/runs")).unwrap() {
        let rec: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(e.unwrap().path()).unwrap()).unwrap();
        let key = &rec["key"];
        profiles.insert(
            key["scenario"].as_str().unwrap().to_string(),
            key["profile"].as_str().map(str::to_string),
        );
    }
    assert_eq!(
        profiles.get("snow"),
        Some(&Some("p.csv".into())),
        "{profiles:?}"
    );
    assert_eq!(profiles.get("step"), Some(&None), "{profiles:?}");
    // What the record names is what ran: the snow walked at the profile's 0.3 m/s (its
    // swing foot reached ahead), where the study's step stepped in place.
    let ran = reach_of_runs(&d.join("a/runs"));
    assert!(ran["snow"] > 0.05, "{ran:?}");
    assert!(ran["step"] < 0.01, "{ran:?}");
    // The profile's content is the study's: edited, the folder holds another study.
    std::fs::write(d.join("p.csv"), "t,v_d\n0,0\n1,0\n1.6,0.2\n3,0.2\n").unwrap();
    let (code, err) = fipm(&["study", "run", "o.toml", "--out", "a"], &d);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("holds another study"), "{err}");
    // The control: the same study without the profile steps in place on the snow too.
    std::fs::write(d.join("plain.toml"), study("", two)).unwrap();
    ok(&["study", "run", "plain.toml", "--out", "plain"], &d);
    for (scenario, reach) in reach_of_runs(&d.join("plain/runs")) {
        assert!(reach < 0.01, "{scenario}: x_sw_max {reach}");
    }
    for (extra, terms, says) in [
        (
            "profiles = { push = \"p.csv\" }",
            two,
            "no objective term runs that scenario",
        ),
        (
            "profiles = { reduced = \"p.csv\" }",
            "\"reduced.o_rest_after\" = 1.0\n",
            "only a walking scenario follows a profile",
        ),
        ("profiles = { snow = \"missing.csv\" }", two, "missing.csv"),
        (
            "profiles = { step = \"p.csv\" }",
            two,
            "give its profile with the study's `profile` key",
        ),
    ] {
        std::fs::write(d.join("bad.toml"), study(extra, terms)).unwrap();
        let (code, err) = fipm(&["study", "run", "bad.toml", "--out", "bad"], &d);
        assert_eq!(code, 1, "{err}");
        assert!(err.contains(says), "{err}");
        assert!(!d.join("bad").exists());
    }
    std::fs::remove_dir_all(d).unwrap();
}

/// `[optimize] population`: each generation holds that many candidates (the last what the
/// budget leaves), the same bytes whatever the threads; `population = 8` is the search
/// without the key, candidate for candidate; the tuned file's header names the width; 3 (an
/// elite of 1) is refused before any run.
#[test]
fn a_generation_holds_the_population_asked_for() {
    let d = scratch("population");
    let study = |population: &str| {
        format!(
            "scenario = \"push\"\nmodes = [\"fipm\"]\nduration = 4\n[optimize]\nkeys = {{ \"walk.placement_kp\" = [0.0, 0.4] }}\nobjective = \"excursion\"\nbudget = 40\nseed = 3\n{population}"
        )
    };
    std::fs::write(d.join("wide.toml"), study("population = 16\n")).unwrap();
    ok(
        &["study", "run", "wide.toml", "--out", "a", "--threads", "1"],
        &d,
    );
    ok(
        &["study", "run", "wide.toml", "--out", "b", "--threads", "2"],
        &d,
    );
    let text = std::fs::read_to_string(d.join("a/results.csv")).unwrap();
    assert_eq!(
        text,
        std::fs::read_to_string(d.join("b/results.csv")).unwrap()
    );
    let mut sizes: Vec<usize> = Vec::new();
    for l in text.lines().skip(1) {
        let g: usize = l.split(',').nth(1).unwrap().parse().unwrap();
        if g == sizes.len() {
            sizes.push(0);
        }
        sizes[g] += 1;
    }
    assert_eq!(sizes, [16, 16, 8], "{text}");
    // One descent: no column to say which.
    assert!(!text.lines().next().unwrap().contains("descent"), "{text}");
    let tuned = std::fs::read_to_string(d.join("a/tuned-fipm.toml")).unwrap();
    assert!(tuned.contains("40 candidates, 16 a generation)"), "{tuned}");
    // The default width, given or not: the same candidates and costs.
    std::fs::write(d.join("eight.toml"), study("population = 8\n")).unwrap();
    std::fs::write(d.join("none.toml"), study("")).unwrap();
    ok(&["study", "run", "eight.toml", "--out", "eight"], &d);
    ok(&["study", "run", "none.toml", "--out", "none"], &d);
    assert_eq!(
        std::fs::read_to_string(d.join("eight/results.csv")).unwrap(),
        std::fs::read_to_string(d.join("none/results.csv")).unwrap()
    );
    std::fs::write(d.join("bad.toml"), study("population = 3\n")).unwrap();
    let (code, err) = fipm(&["study", "run", "bad.toml", "--out", "bad"], &d);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("population = 3"), "{err}");
    assert!(!d.join("bad").exists());
    std::fs::remove_dir_all(d).unwrap();
}

/// `[optimize] restart_after` (IPOP): after that many generations without a gain (the
/// descent's best improving by more than 0.1 %) the search starts a fresh descent with twice
/// the generation; replayed from results.csv's own costs, every generation has the size the
/// rule gives and the descent results.csv names, a restart happens, and the bytes do not
/// depend on the threads. 0 is refused.
#[test]
fn a_stalled_descent_restarts_with_twice_the_generation() {
    let d = scratch("restarts");
    let study = |after: &str, width: &str| {
        format!(
            "scenario = \"push\"\nmodes = [\"fipm\"]\nduration = 4\n[optimize]\nkeys = {{ \"walk.placement_kp\" = [0.0, 0.4] }}\nobjective = \"excursion\"\nbudget = 40\nseed = 3\nrestart_after = {after}\n{width}"
        )
    };
    // 1: any generation without a gain restarts; 2: two in a row, a gain between resetting
    // the count; and from a generation of 4 (`population`), which a restart doubles too.
    for (after, first) in [(1, 8), (2, 8), (1, 4)] {
        let width = if first == 8 {
            String::new()
        } else {
            format!("population = {first}\n")
        };
        std::fs::write(d.join("o.toml"), study(&after.to_string(), &width)).unwrap();
        let (a, b) = (format!("a{after}-{first}"), format!("b{after}-{first}"));
        ok(
            &["study", "run", "o.toml", "--out", &a, "--threads", "1"],
            &d,
        );
        ok(
            &["study", "run", "o.toml", "--out", &b, "--threads", "2"],
            &d,
        );
        let text = std::fs::read_to_string(d.join(&a).join("results.csv")).unwrap();
        assert_eq!(
            text,
            std::fs::read_to_string(d.join(&b).join("results.csv")).unwrap()
        );
        // Each generation's size, lowest cost and descent (the column fipm writes when the
        // search restarts), in order.
        let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
        let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
        let (gen_at, cost_at, descent_at) = (col("generation"), col("cost"), col("descent"));
        let mut gens: Vec<(usize, f64, usize)> = Vec::new();
        for l in text.lines().skip(1) {
            let f: Vec<&str> = l.split(',').collect();
            let g: usize = f[gen_at].parse().unwrap();
            let (cost, descent): (f64, usize) =
                (f[cost_at].parse().unwrap(), f[descent_at].parse().unwrap());
            if g == gens.len() {
                gens.push((0, f64::INFINITY, descent));
            }
            assert_eq!(descent, gens[g].2, "one descent a generation: {l}");
            gens[g].0 += 1;
            gens[g].1 = gens[g].1.min(cost);
        }
        let (mut population, mut best, mut stale, mut left) = (first, f64::INFINITY, 0, 40);
        let mut restarts = 0;
        for &(size, lowest, descent) in &gens {
            assert_eq!(
                size,
                population.min(left),
                "restart_after {after}: {gens:?}"
            );
            assert_eq!(descent, restarts, "restart_after {after}: {gens:?}");
            left -= size;
            if best.is_infinite() || best - lowest > 1e-3 * best.abs() {
                (best, stale) = (lowest, 0);
            } else {
                stale += 1;
            }
            if stale >= after {
                (population, best, stale) = (2 * population, f64::INFINITY, 0);
                restarts += 1;
            }
        }
        assert!(
            restarts >= 1,
            "restart_after {after}: no descent stalled: {gens:?}"
        );
    }
    std::fs::write(d.join("bad.toml"), study("0", "")).unwrap();
    let (code, err) = fipm(&["study", "run", "bad.toml", "--out", "bad"], &d);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("restart_after = 0"), "{err}");
    assert!(!d.join("bad").exists());
    std::fs::remove_dir_all(d).unwrap();
}

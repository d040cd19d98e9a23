//! `fipm compare`: runs side by side, labelled by what differs, each number the one its run
//! folder holds.

mod common;

use std::path::Path;

fn read(path: &Path) -> (csv::StringRecord, Vec<csv::StringRecord>) {
    let mut r = csv::Reader::from_path(path).unwrap();
    let head = r.headers().unwrap().clone();
    (head, r.records().map(Result::unwrap).collect())
}

#[test]
fn compare_labels_runs_by_their_mode_and_the_keys_that_differ_and_tables_their_own_numbers() {
    let dir = common::scratch("compare");
    let cwd = Path::new(env!("CARGO_MANIFEST_DIR"));
    let d = |n: &str| dir.join(n).display().to_string();
    let (a, b, c) = (d("a"), d("b"), d("c"));
    let run = |args: &[&str]| {
        let (code, err) = common::fipm(args, cwd);
        assert_eq!(code, 0, "{args:?}: {err}");
    };
    run(&["run", "step", "--out", &a, "--set", "sim.duration=1.5"]);
    run(&[
        "run",
        "step",
        "--mode",
        "ipm",
        "--out",
        &b,
        "--set",
        "sim.duration=1.5",
        "--set",
        "walk.z0=0.69",
    ]);
    run(&["compare", &a, &b, "--out", &c]);

    let (_, runs) = read(&dir.join("c/runs.csv"));
    let labels: Vec<&str> = runs.iter().map(|r| &r[0]).collect();
    // The modes differ by the z0 set here and by the IPM's own values ([walk.ipm]): its
    // point foot and what its tuning study set. Past a few keys a label counts them, and
    // the `differing` column lists them.
    assert_eq!(labels, ["fipm, 6 keys differ", "ipm, 6 keys differ"]);
    assert_eq!(
        &runs[1][8],
        "walk.z0=0.69; walk.placement_kp=0.1531; walk.placement_ki=0.1095; walk.step_frequency=3.216; walk.height_wn=22.84; walk.limp_ankles=true"
    );

    // Each column of metrics.csv is its run's summary, at six significant digits.
    let (head, rows) = read(&dir.join("c/metrics.csv"));
    assert_eq!(head.len(), 3);
    for (col, folder) in [(1, &a), (2, &b)] {
        let s: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(Path::new(folder).join("summary.json")).unwrap(),
        )
        .unwrap();
        let mut checked = 0;
        for (k, v) in s["metrics"].as_object().unwrap() {
            let Some(x) = v.as_f64() else { continue };
            let row = rows
                .iter()
                .find(|r| &r[0] == k)
                .unwrap_or_else(|| panic!("no row {k}"));
            let y: f64 = row[col].parse().unwrap();
            assert!(
                (x - y).abs() <= 1e-5 * x.abs().max(1e-9),
                "{k}: {x} in the summary, {y} in the table"
            );
            checked += 1;
        }
        assert!(checked > 10, "{checked}");
    }
    let md = std::fs::read_to_string(dir.join("c/metrics.md")).unwrap();
    assert!(
        md.starts_with(&format!(
            "| metric | unit | {} | {} |",
            labels[0], labels[1]
        )),
        "{md}"
    );

    // Every row says its unit.
    assert!(
        md.contains("| height_error_p99 | m |") && md.contains("| pitch_error_max_abs | rad |"),
        "{md}"
    );

    // The overlay holds every tick of both traces.
    let (head, rows) = read(&dir.join("c/overlay.csv"));
    assert_eq!(
        head.iter().collect::<Vec<_>>(),
        ["label", "t", "x", "vx", "z", "pitch", "zmp", "v_d", "x_des"]
    );
    let ticks = common::floats(Path::new(&a), "trace.csv", "t").len();
    assert_eq!(rows.iter().filter(|r| &r[0] == labels[0]).count(), ticks);
    assert_eq!(rows.len(), 2 * ticks);

    // A folder that is not a run: refused, naming it, and no output written.
    let (code, err) = common::fipm(&["compare", &a, &d("nothing"), "--out", &d("e")], cwd);
    assert_ne!(code, 0);
    assert!(
        err.contains("nothing") && err.contains("not a finished run folder"),
        "{err}"
    );
    assert!(!dir.join("e").exists());
    std::fs::remove_dir_all(dir).unwrap();
}

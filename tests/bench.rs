//! `fipm bench` times what `fipm run` does: its co-simulation is the run itself, so it writes
//! the same files, byte for byte.

mod common;

use fipm::config::Config;
use fipm::experiment::registry::Registry;
use fipm::experiment::scenario::Scenario;
use fipm::profile::Profile;

#[test]
fn the_bench_runs_the_scenario_as_fipm_run_does() {
    let sets = |s: &[&str]| s.iter().map(|s| s.to_string()).collect::<Vec<_>>();
    for kind in [Scenario::STAND, Scenario::STEP] {
        let cfg =
            Config::load(None, &sets(&["bench.round_seconds=0.5", "bench.rounds=1"])).unwrap();
        let model = kind
            .prepare_model(&common::model_path(kind.model_file), &cfg)
            .unwrap();
        let scratch = common::out(&format!("bench-{kind}"));
        let r =
            fipm::commands::cosim_speed::run(kind, &model, &cfg, &scratch, &Registry::builtin())
                .unwrap();
        assert!(r.ratio > 0.0 && r.substeps == 2, "{r:?}");
        // The same scenario through `fipm run`'s entry points, 0.5 s.
        let run_cfg = Config::load(None, &sets(&["sim.duration=0.5"])).unwrap();
        let dir = common::out(&format!("run-{kind}"));
        let profile = kind.profile_from(None).unwrap();
        assert_eq!(profile.points(), Profile::zero().points());
        let controller = kind.task.default_controller();
        common::run_on(kind, controller, &model, &run_cfg, None, Some(&dir), None);
        for file in ["trace.csv", "qpos.csv", "summary.json"] {
            let bench = std::fs::read(scratch.join(kind.to_string()).join(file)).unwrap();
            let run = std::fs::read(dir.join(file)).unwrap();
            assert!(bench == run, "{kind} {file}: the bench wrote other bytes");
        }
        std::fs::remove_dir_all(scratch).unwrap();
        std::fs::remove_dir_all(dir).unwrap();
    }
}

/// `fipm bench --study`: the three passes run the whole study (every run replayed, on the
/// same trajectory), the kept folder is the study's as `fipm study run` writes it, and its
/// `study.json` says the throughput.
#[test]
fn the_study_bench_replays_every_run_and_keeps_the_study_as_run() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let file = root.join("studies/example.toml");
    let study = fipm::study::Study::load(&file).unwrap();
    let scratch = common::out("study-bench-scratch");
    let kept = common::out("study-bench");
    let (report, t) = fipm::study::throughput::run(&study, None, &scratch, &kept).unwrap();
    assert_eq!(
        (t.runs, t.replay_diverged, report.threads),
        (6, 0, 2),
        "{t:?}"
    );
    let mut steps = 0;
    for e in std::fs::read_dir(kept.join("runs")).unwrap() {
        let rec: serde_json::Value =
            serde_json::from_slice(&std::fs::read(e.unwrap().path()).unwrap()).unwrap();
        steps += rec["outcome"]["physics_steps"].as_u64().unwrap();
    }
    assert_eq!(t.physics_steps, steps);
    let written: serde_json::Value =
        serde_json::from_slice(&std::fs::read(kept.join("study.json")).unwrap()).unwrap();
    assert_eq!(written["throughput"]["physics_steps"].as_u64(), Some(steps));
    assert!(
        t.one_thread_ratio.is_finite() && t.one_thread_ratio > 0.0,
        "{t:?}"
    );
    assert!(
        t.two_thread_speedup.is_finite() && t.two_thread_speedup > 0.0,
        "{t:?}"
    );
    // The same study by `fipm study run` on one thread: the same results.
    let plain = common::out("study-bench-plain");
    let (code, err) = common::fipm(
        &[
            "study",
            "run",
            file.to_str().unwrap(),
            "--out",
            plain.to_str().unwrap(),
            "--threads",
            "1",
        ],
        root,
    );
    assert_eq!(code, 0, "{err}");
    assert_eq!(
        std::fs::read(plain.join("results.csv")).unwrap(),
        std::fs::read(kept.join("results.csv")).unwrap()
    );
    // A folder that holds anything is refused, and left as it was.
    let before = std::fs::read(kept.join("study.json")).unwrap();
    let (code, err) = common::fipm(
        &[
            "bench",
            "--study",
            file.to_str().unwrap(),
            "--out",
            kept.to_str().unwrap(),
        ],
        root,
    );
    assert!(code != 0 && err.contains("new or empty"), "{code} {err}");
    assert_eq!(std::fs::read(kept.join("study.json")).unwrap(), before);
    for d in [scratch, kept, plain] {
        let _ = std::fs::remove_dir_all(d);
    }
}

/// The replay checks that it follows the run: the dumbbell's hold sets the dumbbell's state
/// itself before each tick, which replaying the inputs cannot copy, so its replays are
/// reported as having left their runs' trajectories.
#[test]
fn a_replay_that_leaves_the_run_is_reported() {
    let dir = common::out("study-bench-dumbbell");
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("dumbbell.toml");
    std::fs::write(
        &file,
        "scenario = \"dumbbell\"\nmodes = [\"fipm\"]\nduration = 2\n[grid]\n\"dumbbell.mass\" = [5]\n",
    )
    .unwrap();
    let study = fipm::study::Study::load(&file).unwrap();
    let (_, t) =
        fipm::study::throughput::run(&study, None, &dir.join("scratch"), &dir.join("kept"))
            .unwrap();
    assert_eq!((t.runs, t.replay_diverged), (1, 1), "{t:?}");
    std::fs::remove_dir_all(dir).unwrap();
}

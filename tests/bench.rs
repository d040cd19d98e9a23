//! `fipm bench` times what `fipm run` does: its co-simulation is the run itself, so it writes
//! the same files, byte for byte.

mod common;

use fipm::config::Config;
use fipm::controller::Mode;
use fipm::experiment::scenario::{self, ScenarioKind};
use fipm::profile::Profile;

#[test]
fn the_bench_runs_the_scenario_as_fipm_run_does() {
    let sets = |s: &[&str]| s.iter().map(|s| s.to_string()).collect::<Vec<_>>();
    for kind in [ScenarioKind::Stand, ScenarioKind::Step] {
        let cfg =
            Config::load(None, &sets(&["bench.round_seconds=0.5", "bench.rounds=1"])).unwrap();
        let model =
            scenario::prepare_model(kind, &common::model_path(kind.model_file()), &cfg).unwrap();
        let scratch = common::out(&format!("bench-{kind}"));
        let r = fipm::experiment::bench::run(kind, &model, &cfg, &scratch).unwrap();
        assert!(r.ratio > 0.0 && r.substeps == 2, "{r:?}");
        // The same scenario through `fipm run`'s entry points, 0.5 s.
        let run_cfg = Config::load(None, &sets(&["sim.duration=0.5"])).unwrap();
        let dir = common::out(&format!("run-{kind}"));
        match kind {
            ScenarioKind::Stand => {
                scenario::run_stand(&model, &run_cfg, &dir).unwrap();
            }
            _ => {
                let profile = kind.profile(None).unwrap();
                assert_eq!(profile.points(), Profile::zero().points());
                scenario::run_walk(&model, &run_cfg, kind, Mode::Fipm, profile, &dir).unwrap();
            }
        }
        for file in ["trace.csv", "qpos.csv", "summary.json"] {
            let bench = std::fs::read(scratch.join(kind.to_string()).join(file)).unwrap();
            let run = std::fs::read(dir.join(file)).unwrap();
            assert!(bench == run, "{kind} {file}: the bench wrote other bytes");
        }
        std::fs::remove_dir_all(scratch).unwrap();
        std::fs::remove_dir_all(dir).unwrap();
    }
}

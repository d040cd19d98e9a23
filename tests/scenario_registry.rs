//! A scenario of one's own in a study: registered by name (`Scenario::register`), named
//! by a study file as a built-in one is, and its own disturbance reporting the robot's
//! recovery (`DisturbanceReport::Own`), so that its runs have the recovery metrics in
//! results.csv. Nothing of the library changes for it.

use std::path::Path;

use anyhow::Result;
use fipm::config::Config;
use fipm::experiment::disturbance::{Disturbance, DisturbanceReport, OwnReport, Recovery};
use fipm::experiment::registry::Registry;
use fipm::experiment::scenario::Scenario;
use fipm::mujoco::kind;
use fipm::sim::{CoSim, GroundTruth};
use fipm::study::driver;
use fipm::study::spec::Study;

/// When the shove starts and how long it lasts, s; its force, N (world x, on the trunk).
const SHOVE: (f64, f64, f64) = (1.5, 0.1, 300.0);

/// A short forward shove on the trunk whose recovery this file tracks itself.
struct Shove {
    body: usize,
    recovery: Recovery,
}

impl Disturbance for Shove {
    fn before_tick(&mut self, t: f64, sim: &mut CoSim) -> Result<()> {
        let (from, long, force) = SHOVE;
        let on = t >= from && t < from + long;
        sim.data_mut().xfrc_applied_of_mut(self.body)[0] = if on { force } else { 0.0 };
        Ok(())
    }
    fn after_tick(&mut self, _: &CoSim, truth: &GroundTruth) -> Result<()> {
        if truth.t >= SHOVE.0 {
            self.recovery.start(truth.t, truth.x);
        }
        self.recovery.track(truth);
        Ok(())
    }
    fn finish(self: Box<Self>) -> Result<DisturbanceReport> {
        let mut fields = serde_json::Map::new();
        fields.insert("shove_force".into(), SHOVE.2.into());
        Ok(DisturbanceReport::Own(OwnReport {
            fields,
            recovery: Some(self.recovery.finish()),
        }))
    }
}

fn shove(sim: &CoSim, _: &Config, _: Option<&Path>) -> Result<Box<dyn Disturbance>> {
    let body = sim.data().model().id::<kind::Body>("body")?.index();
    Ok(Box::new(Shove {
        body,
        recovery: Recovery::default(),
    }))
}

/// Stepping in place, shoved forward once.
static SHOVED: Scenario = Scenario {
    name: "shoved",
    about: "step in place, shoved forward on the trunk at 1.5 s",
    disturbed: true,
    disturbance: shove,
    ..*Scenario::STEP
};

/// Another scenario under a built-in name.
static IMPOSTOR: Scenario = Scenario {
    name: "walk",
    ..*Scenario::STEP
};

#[test]
fn a_scenario_of_ones_own_runs_in_a_study_with_its_recovery_metrics() {
    Scenario::register(&SHOVED).unwrap();
    // Once more is harmless; a taken name is refused.
    Scenario::register(&SHOVED).unwrap();
    assert!(Scenario::register(&IMPOSTOR).is_err());
    let reg = Registry::builtin();
    assert!(std::ptr::eq(Scenario::named("shoved").unwrap(), &SHOVED));
    assert!(Scenario::names().contains(&"shoved"));

    let d = std::env::temp_dir().join(format!("fipm-registry-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    let file = d.join("s.toml");
    std::fs::write(
        &file,
        "scenario = \"shoved\"\nmodes = [\"ipm\", \"fipm\"]\nduration = 4\n",
    )
    .unwrap();
    let study = Study::load_with(&file, &reg).unwrap();
    driver::run(&study, &d.join("out"), &driver::RunOptions::new(&reg)).unwrap();
    let mut csv = csv::Reader::from_path(d.join("out/results.csv")).unwrap();
    let head = csv.headers().unwrap().clone();
    let col = |name: &str| head.iter().position(|h| h == name).unwrap();
    let (mode, excursion, at) = (col("mode"), col("excursion"), col("disturbance_time"));
    let rows: Vec<_> = csv.records().map(|r| r.unwrap()).collect();
    assert_eq!(rows.len(), 2);
    for r in &rows {
        let e: f64 = r[excursion].parse().unwrap();
        let t: f64 = r[at].parse().unwrap();
        assert!(e > 0.0, "{}: excursion {e}", &r[mode]);
        assert!((t - SHOVE.0).abs() < 2e-3, "{}: struck at {t}", &r[mode]);
    }
    std::fs::remove_dir_all(d).unwrap();
}

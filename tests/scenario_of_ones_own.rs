//! A scenario of one's own, written in this one file and run through the same entry point as
//! the built-in ones: adding a scenario needs no change to the library. (A built-in one is a
//! value in `src/experiment/scenarios.rs`, and its settings' section in `src/config.rs` if it
//! has any: docs/architecture.md.)

mod common;

use std::path::Path;

use anyhow::Result;
use fipm::config::Config;
use fipm::experiment::disturbance::{Disturbance, DisturbanceReport};
use fipm::experiment::observe::{Observer, Tick};
use fipm::experiment::scenario::{self, RunOptions, Scenario};
use fipm::mujoco::kind;
use fipm::sim::{CoSim, GroundTruth};

/// The backward pull on the trunk, N (world x), from `TUG_FROM` on.
const TUG: f64 = -40.0;
/// When the pull starts, s.
const TUG_FROM: f64 = 2.0;

/// A rope pulling the trunk backward with a constant force: a disturbance the library does
/// not have.
struct Tug {
    body: usize,
}

impl Disturbance for Tug {
    fn before_tick(&mut self, t: f64, sim: &mut CoSim) -> Result<()> {
        let f = if t >= TUG_FROM { TUG } else { 0.0 };
        sim.data_mut().xfrc_applied_of_mut(self.body)[0] = f;
        Ok(())
    }
    fn after_tick(&mut self, _: &CoSim, _: &GroundTruth) -> Result<()> {
        Ok(())
    }
    fn finish(self: Box<Self>) -> Result<DisturbanceReport> {
        Ok(DisturbanceReport::None)
    }
}

fn tug(sim: &CoSim, _: &Config, _: Option<&Path>) -> Result<Box<dyn Disturbance>> {
    let body = sim.data().model().id::<kind::Body>("body")?.index();
    Ok(Box::new(Tug { body }))
}

/// Stepping in place while pulled backward.
static TUGGED: Scenario = Scenario {
    name: "tugged",
    about: "step in place, pulled backward on the trunk from 2 s",
    disturbance: tug,
    // The rest as the built-in stepping in place has it.
    ..*Scenario::STEP
};

/// What MuJoCo was given on the trunk, and where the trunk was, every tick.
#[derive(Default)]
struct Pulled {
    /// (t, xfrc_applied x on the trunk, trunk x)
    rows: Vec<(f64, f64, f64)>,
}

impl Observer for Pulled {
    fn observe(&mut self, tick: &Tick) {
        let model = tick.data.model();
        let body = model.id::<kind::Body>("body").unwrap().index();
        let fx = tick.data.xfrc_applied()[6 * body];
        self.rows.push((tick.truth.t, fx, tick.truth.x));
    }
}

fn run(
    s: &Scenario,
    probe: &mut Pulled,
) -> fipm::experiment::runner::Summary<scenario::RunMetrics> {
    let mut cfg = Config::default();
    cfg.sim.duration = 6.0;
    let opts = RunOptions {
        probe: Some(probe),
        model: scenario::ModelSource::File(&common::model_path(s.model_file)),
        ..RunOptions::default()
    };
    scenario::run_named(s, None, &cfg, opts).unwrap()
}

#[test]
fn a_scenario_written_outside_the_library_runs_through_the_one_entry_point() {
    let (mut pulled, mut free) = (Pulled::default(), Pulled::default());
    let s = run(&TUGGED, &mut pulled);
    let step = run(Scenario::STEP, &mut free);
    assert_eq!(s.scenario, "tugged");
    assert_eq!(s.mode, "fipm", "a walking task's own controller");
    assert!(
        !s.fell,
        "40 N pulls, it does not topple: {:?}",
        s.fall_reason
    );
    // What MuJoCo was given: nothing before 2 s, the pull after; nothing in `step`.
    // The loop's clock: tick k starts at k x 1 ms.
    let tick_time = |k: usize| k as f64 * fipm::controller::CONTROL_PERIOD;
    for (k, &(t, fx, _)) in pulled.rows.iter().enumerate() {
        let want = if tick_time(k) >= TUG_FROM { TUG } else { 0.0 };
        assert_eq!(fx, want, "xfrc_applied x on the trunk at t = {t}");
    }
    assert!(free.rows.iter().all(|r| r.1 == 0.0));
    // The same run until the pull starts (same bytes in, same states out), then the pulled
    // robot is carried backward of the free one.
    let split = (0..pulled.rows.len())
        .position(|k| tick_time(k) >= TUG_FROM)
        .unwrap();
    assert!(split > 1000);
    assert_eq!(pulled.rows[..split], free.rows[..split]);
    let (x_pulled, x_free) = (s.final_state.x, step.final_state.x);
    assert!(
        x_pulled < x_free - 0.02,
        "pulled back by {TUG} N for 4 s: x {x_pulled:.4} m against {x_free:.4} m free"
    );
}

#[test]
fn any_controller_runs_in_any_scenario_which_fixes_the_pose_and_the_metrics() {
    let mut cfg = Config::default();
    cfg.sim.duration = 1.0;
    let run = |s: &Scenario, controller: Option<&str>| {
        let model = common::model_path(s.model_file);
        let opts = RunOptions {
            model: scenario::ModelSource::File(&model),
            ..RunOptions::default()
        };
        scenario::run_named(s, controller, &cfg, opts).unwrap()
    };
    let servo = run(Scenario::STAND, None);
    let ipm = run(Scenario::STAND, Some("ipm"));
    let step_servo = run(Scenario::STEP, Some("joint-servo"));
    assert_eq!(servo.mode, "joint-servo", "stand's own controller");
    assert_eq!(ipm.mode, "ipm");
    assert_eq!(step_servo.mode, "joint-servo");
    // The scenario's task decides the metrics, whatever the controller.
    assert!(matches!(ipm.metrics, scenario::RunMetrics::Stand(_)));
    assert!(matches!(step_servo.metrics, scenario::RunMetrics::Walk(_)));
    // The controller named is the one that ran: MuJoCo's trajectory differs.
    assert_ne!(
        (servo.final_state.x, servo.final_state.pitch),
        (ipm.final_state.x, ipm.final_state.pitch)
    );
    let model = common::model_path("biped.xml");
    let opts = RunOptions {
        model: scenario::ModelSource::File(&model),
        ..RunOptions::default()
    };
    let e = scenario::run_named(Scenario::STAND, Some("nobody"), &cfg, opts).unwrap_err();
    assert!(
        e.to_string()
            .contains("fipm, ipm, capture-point, joint-servo"),
        "{e}"
    );
}

#[test]
fn a_scenario_whose_disturbance_may_act_from_the_start_saves_no_state() {
    // TUGGED says nothing of when its pull begins (Disturbance::quiet_until's default), so
    // a state saved in it could miss the pull: refused before anything runs.
    let mut cfg = Config::default();
    cfg.sim.duration = 4.0;
    let d = std::env::temp_dir().join(format!("fipm-tugged-save-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    let opts = RunOptions {
        out: Some(&d),
        save_at: &[3.0],
        ..Default::default()
    };
    let e = scenario::run_named(&TUGGED, None, &cfg, opts)
        .unwrap_err()
        .to_string();
    assert!(e.contains("from the start"), "{e}");
    assert!(!d.exists(), "nothing written");
}

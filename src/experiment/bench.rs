//! `fipm bench`: co-simulation against bare `mj_step` on the same model, same process.

use std::path::Path;
use std::time::Instant;

use anyhow::{Result, bail};
use serde::Serialize;

use crate::config::Config;
use crate::controller::fipm::Fipm;
use crate::controller::stand::Stand;
use crate::controller::{Controller, Mode};
use crate::mujoco::Model;
use crate::sim::CoSim;
use crate::trace::CsvFile;

use super::runner::{TraceRow, stance_cop};
use super::scenario::ScenarioKind;

/// Benchmark result for one scenario, physics steps per second.
#[derive(Debug, Serialize)]
pub struct BenchResult {
    /// The scenario timed (`stand`, `step` or `walk`).
    pub scenario: ScenarioKind,
    /// Co-simulation (controller + ground truth + trace written at full rate), physics steps/s.
    pub cosim_steps_per_s: f64,
    /// Bare `mj_step`, steps/s.
    pub bare_steps_per_s: f64,
    /// cosim / bare.
    pub ratio: f64,
    /// Physics steps per control tick.
    pub substeps: usize,
    /// Rounds of each kind.
    pub rounds: u32,
    /// Simulated seconds per round.
    pub round_seconds: f64,
}

/// The scenarios `fipm bench` can time.
pub const SCENARIOS: [ScenarioKind; 3] =
    [ScenarioKind::Stand, ScenarioKind::Step, ScenarioKind::Walk];

fn controller(
    scenario: ScenarioKind,
    sim: &mut CoSim,
    cfg: &Config,
) -> Result<Box<dyn Controller>> {
    Ok(match scenario {
        ScenarioKind::Stand => {
            sim.place_standing(0.0, cfg.stand.z0, 0.0, 0.0)?;
            Box::new(Stand::new(sim.params().clone(), cfg.stand.clone())?)
        }
        ScenarioKind::Step | ScenarioKind::Walk => {
            sim.place_standing(0.0, cfg.walk.z0, cfg.walk.pitch_des, 0.0)?;
            let profile = scenario.profile(None)?;
            Box::new(Fipm::new(
                sim.params().clone(),
                cfg.walk.clone(),
                Mode::Fipm,
                profile,
            ))
        }
        other => bail!("fipm bench times stand, step or walk, not {other}"),
    })
}

/// Alternates rounds of the co-simulation of `scenario` (FIPM mode for the walking ones,
/// trace and steps written into `scratch`) and of bare `mj_step` replaying the controls it
/// produced from the same initial state, so both integrate the same trajectory; reports the
/// best round of each, the least disturbed by the rest of the machine.
pub fn run(
    scenario: ScenarioKind,
    model: &Model,
    cfg: &Config,
    scratch: &Path,
) -> Result<BenchResult> {
    let ticks = (cfg.bench.round_seconds / crate::controller::CONTROL_PERIOD).round() as usize;
    let mut best_co = f64::INFINITY;
    let mut best_bare = f64::INFINITY;
    let mut substeps = 1;
    let nu = model.nu();
    let mut controls = vec![0.0; ticks * nu];
    for _ in 0..cfg.bench.rounds {
        let mut sim = CoSim::new(model)?;
        let mut ctl = controller(scenario, &mut sim, cfg)?;
        substeps = sim.substeps();
        let mut trace = CsvFile::create(scratch, "bench-trace.csv")?;
        let mut steps = CsvFile::create(scratch, "bench-steps.csv")?;
        let t0 = Instant::now();
        for chunk in controls.chunks_exact_mut(nu) {
            let (_, g) = sim.tick(ctl.as_mut())?;
            let view = ctl.view();
            let cop = stance_cop(&g, view.support);
            trace.row(&TraceRow::new(&g, &view, cop, false))?;
            if let Some(ev) = ctl.take_step() {
                steps.row(&ev)?;
            }
            chunk.copy_from_slice(sim.data().ctrl());
        }
        best_co = best_co.min(t0.elapsed().as_secs_f64());
        trace.commit()?;
        steps.commit()?;

        let mut bare = CoSim::new(model)?;
        controller(scenario, &mut bare, cfg)?;
        let t0 = Instant::now();
        for chunk in controls.chunks_exact(nu) {
            bare.bare_tick(chunk)?;
        }
        best_bare = best_bare.min(t0.elapsed().as_secs_f64());
    }
    let steps = (ticks * substeps) as f64;
    let cosim = steps / best_co;
    let bare = steps / best_bare;
    Ok(BenchResult {
        scenario,
        cosim_steps_per_s: cosim,
        bare_steps_per_s: bare,
        ratio: cosim / bare,
        substeps,
        rounds: cfg.bench.rounds,
        round_seconds: cfg.bench.round_seconds,
    })
}

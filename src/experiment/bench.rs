//! `fipm bench`: co-simulation against bare `mj_step` on the same model, same process.

use std::path::Path;
use std::time::Instant;

use anyhow::{Result, bail};
use serde::Serialize;

use crate::config::Config;
use crate::controller::{CONTROL_PERIOD, Mode};
use crate::mujoco::Model;

use super::observe::{Observer, Tick};
use super::perturb;
use super::scenario::{self, ScenarioKind};

/// Benchmark result for one scenario, physics steps per second.
#[derive(Debug, Serialize)]
pub struct BenchResult {
    /// The scenario timed (`stand`, `step` or `walk`).
    pub scenario: ScenarioKind,
    /// The run as `fipm run` does it (controller, force loop, ground truth, metrics, every
    /// per-tick file written), physics steps/s.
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

/// Records the commands of every tick, for the bare replay.
struct Controls(Vec<f64>);

impl Observer for Controls {
    fn observe(&mut self, tick: &Tick) {
        self.0.extend_from_slice(tick.ctrl);
    }
}

/// Alternates rounds of `scenario` run exactly as `fipm run` runs it (the same function:
/// force loop, metrics, disturbance, and every file written, into `scratch/<scenario>`; FIPM
/// mode for the walking ones) and of bare `mj_step` replaying the controls that run sent,
/// from the same initial state, so both integrate the same trajectory; reports the best
/// round of each, the least disturbed by the rest of the machine.
pub fn run(
    scenario: ScenarioKind,
    model: &Model,
    cfg: &Config,
    scratch: &Path,
) -> Result<BenchResult> {
    if !SCENARIOS.contains(&scenario) {
        bail!("fipm bench times stand, step or walk, not {scenario}");
    }
    let mut cfg = cfg.clone();
    cfg.sim.duration = cfg.bench.round_seconds;
    let out = scratch.join(scenario.to_string());
    let nu = model.nu();
    let mut best_co = f64::INFINITY;
    let mut best_bare = f64::INFINITY;
    let mut substeps = 1;
    let mut ticks = 0;
    for _ in 0..cfg.bench.rounds {
        let mut controls = Controls(Vec::with_capacity(
            (cfg.sim.duration / CONTROL_PERIOD).round() as usize * nu,
        ));
        let t0 = Instant::now();
        let (steps, n) = match scenario {
            ScenarioKind::Stand => {
                let s = scenario::run_stand_probed(model, &cfg, Some(&out), &mut controls)?;
                (s.substeps, s.ticks)
            }
            _ => {
                let profile = scenario.profile(None)?;
                let s = scenario::run_walk_probed(
                    model,
                    &cfg,
                    scenario,
                    Mode::Fipm,
                    profile,
                    Some(&out),
                    &mut controls,
                )?;
                (s.substeps, s.ticks)
            }
        };
        best_co = best_co.min(t0.elapsed().as_secs_f64());
        (substeps, ticks) = (steps, n as usize);

        let physics = perturb::physics_model(model, &cfg.model)?;
        let mut bare = scenario::cosim(model, &physics, &cfg)?;
        scenario::place(scenario, &mut bare, &cfg)?;
        let t0 = Instant::now();
        for chunk in controls.0.chunks_exact(nu) {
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

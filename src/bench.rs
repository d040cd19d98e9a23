//! `fipm bench`: co-simulation against bare `mj_step` on the same model, same process.

use std::path::Path;
use std::time::Instant;

use anyhow::Result;
use serde::Serialize;

use crate::config::Config;
use crate::controller::stand::Stand;
use crate::mujoco::Model;
use crate::scenario::TraceRow;
use crate::sim::{CONTROL_PERIOD, CoSim, Controller};
use crate::trace::CsvFile;

/// Benchmark result, physics steps per second.
#[derive(Debug, Serialize)]
pub struct BenchResult {
    /// Co-simulation (controller + ground truth + trace written at full rate), physics steps/s.
    pub cosim_steps_per_s: f64,
    /// Bare `mj_step`, steps/s.
    pub bare_steps_per_s: f64,
    /// cosim / bare.
    pub ratio: f64,
    /// Physics steps per control tick.
    pub substeps: usize,
    /// Rounds of each kind.
    pub rounds: usize,
}

/// Alternates rounds of the `stand` co-simulation (with its trace written into `scratch`)
/// and of bare `mj_step` replaying the controls it produced from the same initial state, so
/// both integrate the same trajectory; reports the best round of each, the least disturbed
/// by the rest of the machine.
pub fn run(model: &Model, cfg: &Config, scratch: &Path) -> Result<BenchResult> {
    let ticks = (cfg.bench.round_seconds / CONTROL_PERIOD).round() as u64;
    let rounds = cfg.bench.rounds as usize;
    let mut best_co = f64::INFINITY;
    let mut best_bare = f64::INFINITY;
    let mut substeps = 1;
    for _ in 0..rounds {
        let mut sim = CoSim::new(model)?;
        sim.place_standing(0.0, cfg.stand.z0, 0.0, 0.0)?;
        substeps = sim.substeps();
        let mut ctl = Stand::new(sim.params().clone(), cfg.stand.clone())?;
        let mut trace = CsvFile::create(scratch, "bench-trace.csv")?;
        let nu = model.nu();
        let mut controls = vec![0.0; ticks as usize * nu];
        let t0 = Instant::now();
        for chunk in controls.chunks_exact_mut(nu) {
            let (_, g) = sim.tick(&mut ctl)?;
            trace.row(&TraceRow::new(&g, &ctl.view(), false))?;
            chunk.copy_from_slice(sim.data().ctrl());
        }
        best_co = best_co.min(t0.elapsed().as_secs_f64());
        trace.commit()?;

        let mut bare = CoSim::new(model)?;
        bare.place_standing(0.0, cfg.stand.z0, 0.0, 0.0)?;
        let t0 = Instant::now();
        for chunk in controls.chunks_exact(nu) {
            bare.bare_tick(chunk)?;
        }
        best_bare = best_bare.min(t0.elapsed().as_secs_f64());
    }
    let steps = (ticks as usize * substeps) as f64;
    let cosim = steps / best_co;
    let bare = steps / best_bare;
    Ok(BenchResult {
        cosim_steps_per_s: cosim,
        bare_steps_per_s: bare,
        ratio: cosim / bare,
        substeps,
        rounds,
    })
}

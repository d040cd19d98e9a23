//! `fipm bench`: one scenario's co-simulation speed against bare `mj_step` on the same
//! model, same process, the bare replay (`crate::experiment::replay`) in lock step with the
//! run; its time is taken out of the run's.
//!
//! Named for what it measures, beside [`crate::study::throughput`] (`fipm bench --study`):
//! both are `fipm bench`, but this one times a single run, tick by tick, and the other a
//! whole study's passes over threads and branching. They share no code but the replay, so
//! they stay two modules, each called what it is rather than both `bench`.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result, bail};
use serde::Serialize;

use crate::config::Config;
use crate::mujoco::Model;

use crate::experiment::perturb;
use crate::experiment::registry::{MakeController, Registry};
use crate::experiment::replay::BareReplay;
use crate::experiment::scenario::{self, ModelSource, RunOptions, Scenario};

/// Benchmark result for one scenario, physics steps per second.
#[derive(Debug, Serialize)]
pub struct BenchResult {
    /// The scenario timed (`stand`, `step` or `walk`).
    pub scenario: &'static Scenario,
    /// The controller timed, by its registry name (`fipm bench`: the scenario's own).
    pub controller: String,
    /// The run as `fipm run` does it (controller, force loop, ground truth, metrics, every
    /// per-tick file written and renamed into place), physics steps/s, in the fastest round.
    pub cosim_steps_per_s: f64,
    /// Bare `mj_step`, steps/s, in the fastest round.
    pub bare_steps_per_s: f64,
    /// Median over the rounds of cosim / bare steps per second within the round.
    pub ratio: f64,
    /// The worst and the best round's ratio.
    pub ratio_range: [f64; 2],
    /// Median over the rounds of the same ratio in the loop alone (from the first tick to the
    /// last, without the set-up before and the files' completion after).
    pub loop_ratio: f64,
    /// The loop's time beyond bare `mj_step`, per control tick, µs (median round).
    pub overhead_us_per_tick: f64,
    /// The run's time outside its loop (set-up, and the files' completion: their last rows
    /// written and renamed into place), ms (median round).
    pub fixed_ms: f64,
    /// Physics steps per control tick.
    pub substeps: usize,
    /// Rounds.
    pub rounds: u32,
    /// Simulated seconds per round.
    pub round_seconds: f64,
}

/// The scenarios `fipm bench` can time.
pub const SCENARIOS: [&Scenario; 3] = [Scenario::STAND, Scenario::STEP, Scenario::WALK];

/// One round's times, s.
struct Round {
    /// The whole run (loop, set-up and the files' completion), without the replay.
    cosim: f64,
    /// The replay's `mj_step` calls.
    bare: f64,
    /// Per tick in the loop (between the first and the last tick): the run's and the
    /// replay's.
    loop_cosim: f64,
    loop_bare: f64,
}

/// Runs `scenario` `cfg.bench.rounds` times exactly as `fipm run` runs it (the same function:
/// force loop, metrics, disturbance, and every file written, into `scratch/<scenario>`; FIPM
/// mode for the walking ones), with the bare replay in lock step; reports the median ratio
/// and the fastest round of each.
pub fn run(
    scenario: &'static Scenario,
    model: &Model,
    cfg: &Config,
    scratch: &Path,
    controllers: &Registry,
) -> Result<BenchResult> {
    let name = scenario.task.default_controller();
    run_with(scenario, name, controllers.find(name)?, model, cfg, scratch)
}

/// [`run`] with the controller `make` builds, named `name` (the Python package times a
/// controller written in Python this way).
pub fn run_with(
    scenario: &'static Scenario,
    name: &str,
    make: &MakeController,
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
    // The model `scenario::run` simulates for this controller (its mode's own values).
    let physics = perturb::physics_model(model, &perturb::simulated_error(&cfg.for_mode(name)?))?;
    let mut rounds = Vec::new();
    let (mut substeps, mut ticks) = (1, 0);
    for _ in 0..cfg.bench.rounds {
        let r;
        (r, substeps, ticks) = round(scenario, name, make, model, &physics, &cfg, &out)?;
        rounds.push(r);
    }
    let steps = (ticks * substeps) as f64;
    let best = |pick: fn(&Round) -> f64| rounds.iter().map(pick).fold(f64::INFINITY, f64::min);
    let sorted = |f: &dyn Fn(&Round) -> f64| {
        let mut v: Vec<f64> = rounds.iter().map(f).collect();
        v.sort_by(f64::total_cmp);
        v
    };
    let ratios = sorted(&|r| r.bare / r.cosim);
    Ok(BenchResult {
        scenario,
        controller: name.to_string(),
        cosim_steps_per_s: steps / best(|r| r.cosim),
        bare_steps_per_s: steps / best(|r| r.bare),
        ratio: median(&ratios),
        ratio_range: [ratios[0], ratios[ratios.len() - 1]],
        loop_ratio: median(&sorted(&|r| r.loop_bare / r.loop_cosim)),
        overhead_us_per_tick: median(&sorted(&|r| (r.loop_cosim - r.loop_bare) * 1e6)),
        fixed_ms: median(&sorted(&|r| (r.cosim - r.loop_cosim * ticks as f64) * 1e3)),
        substeps,
        rounds: cfg.bench.rounds,
        round_seconds: cfg.bench.round_seconds,
    })
}

/// One round: the run into `out` with the bare replay in lock step; its times, the physics
/// steps per tick and the ticks.
fn round(
    scenario: &'static Scenario,
    name: &str,
    make: &MakeController,
    model: &Model,
    physics: &Option<Model>,
    cfg: &Config,
    out: &Path,
) -> Result<(Round, usize, usize)> {
    let mut replay = BareReplay::placed(scenario, model, physics, cfg)?;
    // As `fipm run` clears a folder's earlier outputs before it runs: a file renamed over an
    // earlier one makes ext4 write it out at once (its `auto_da_alloc`).
    if out.exists() {
        std::fs::remove_dir_all(out)?;
    }
    let t0 = Instant::now();
    let opts = RunOptions {
        out: Some(out),
        out_held: true,
        probe: Some(&mut replay),
        model: ModelSource::Loaded(model),
        ..Default::default()
    };
    let s = scenario::run(scenario, name, |r, c, p| make(r, c, p), cfg, opts)?;
    let (substeps, ticks) = (s.substeps, s.ticks as usize);
    let total = t0.elapsed();
    let r = replay
        .finish()
        .with_context(|| format!("the bare replay of {scenario} failed"))?;
    if r.loop_ticks == 0 {
        bail!("{scenario}: the bench needs a round of at least two ticks");
    }
    if let Some(t) = r.left_at {
        bail!("{scenario}: the bare replay left the run's trajectory at t = {t} s");
    }
    let loop_ticks = r.loop_ticks as f64;
    let loop_bare = r.loop_spent.as_secs_f64();
    let round = Round {
        cosim: (total - r.spent - r.aside).as_secs_f64(),
        bare: r.spent.as_secs_f64(),
        loop_cosim: (r.loop_wall - r.loop_spent - r.loop_aside).as_secs_f64() / loop_ticks,
        loop_bare: loop_bare / loop_ticks,
    };
    Ok((round, substeps, ticks))
}

/// The median of sorted, non-empty `v`.
fn median(v: &[f64]) -> f64 {
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        (v[n / 2 - 1] + v[n / 2]) / 2.0
    }
}

/// The bench's scratch folder, `fipm-bench-PID` in the temp folder, locked for the bench's
/// life ([`crate::outdir::lock_dir`]): removed when dropped, and by the signal and
/// fatal-error paths (registered). Made after removing the stale ones: a folder whose lock is
/// free (its bench is gone, whatever stopped it: a SIGKILL too, and whatever PID namespace it
/// ran in, since the kernel drops a dead process's locks), or one without a lock (an older
/// fipm's) whose process is gone and that is untouched for a day.
pub struct Scratch(pub PathBuf, Option<crate::outdir::DirLock>);

impl Scratch {
    /// Makes it, after removing the stale ones.
    pub fn new() -> Result<Self> {
        let tmp = std::env::temp_dir();
        if let Ok(entries) = std::fs::read_dir(&tmp) {
            for e in entries.flatten() {
                let name = e.file_name().to_string_lossy().into_owned();
                let Some(pid) = name
                    .strip_prefix("fipm-bench-")
                    .and_then(|pid| pid.parse::<u32>().ok())
                    .filter(|&pid| pid != std::process::id())
                else {
                    continue;
                };
                let path = e.path();
                let locked = path.join(crate::outdir::LOCK);
                if std::fs::symlink_metadata(&path).is_ok_and(|m| m.is_dir())
                    && locked.is_file()
                    && !locked.is_symlink()
                {
                    // Free only if its bench is gone: held while the folder is removed.
                    if let Ok(lock) = crate::outdir::lock_dir(&path) {
                        let _ = std::fs::remove_dir_all(&path);
                        drop(lock);
                    }
                    continue;
                }
                // A process of another PID namespace sharing the temp folder may still use
                // it: only folders untouched for a day are another's leftovers.
                let stale = !Path::new(&format!("/proc/{pid}")).exists()
                    && e.metadata()
                        .and_then(|m| m.modified())
                        .is_ok_and(|t| t.elapsed().is_ok_and(|d| d.as_secs() > 86_400));
                if stale {
                    let _ = std::fs::remove_dir_all(path);
                }
            }
        }
        let dir = tmp.join(format!("fipm-bench-{}", std::process::id()));
        crate::outdir::partials::register_scratch(dir.clone());
        let lock = crate::outdir::lock_dir(&dir)
            .with_context(|| format!("cannot create {}", dir.display()))?;
        Ok(Scratch(dir, Some(lock)))
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
        crate::outdir::partials::forget_scratch(&self.0);
        self.1.take();
    }
}

/// `fipm bench`'s report: a line per scenario, then what the numbers are.
pub fn report(results: &[BenchResult], out: &mut dyn Write) -> Result<()> {
    for r in results {
        writeln!(
            out,
            "{:5}: co-simulation {:.0} steps/s, bare mj_step {:.0} steps/s, ratio {:.3} in the best round, {:.3} in the median, {:.3} in the worst; in the loop {:.3}, {:.2} us a tick beyond the physics; {:.1} ms outside the loop",
            r.scenario.name,
            r.cosim_steps_per_s,
            r.bare_steps_per_s,
            r.ratio_range[1],
            r.ratio,
            r.ratio_range[0],
            r.loop_ratio,
            r.overhead_us_per_tick,
            r.fixed_ms
        )?;
    }
    if let Some(r) = results.first() {
        writeln!(
            out,
            "({} physics steps per 1 ms tick; {} rounds of {} s, each a `fipm run` writing all its files with bare mj_step replaying its commands in lock step; ratio: the run's steps/s (its wall time less the replay's, mj_step and its copying and checks) over the replay's mj_step within a round; steps/s: the fastest round's; walking scenarios in FIPM mode)",
            r.substeps, r.rounds, r.round_seconds
        )?;
    }
    Ok(())
}

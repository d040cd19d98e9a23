//! `fipm bench --study FILE`: a study's speed against bare `mj_step`, on one thread and on
//! two.
//!
//! Three passes of the same study, each into a folder of its own: on one thread with every
//! run beside a bare replay in lock step ([`crate::experiment::replay`]), which gives the
//! ratio to bare `mj_step` measured on the same host at the same moments; then plainly on
//! one thread and on two, which gives the speed-up. The three must write the same
//! `results.csv`, byte for byte.

use std::path::Path;

use anyhow::{Context, Result, bail};
use serde::Serialize;

use super::exec::ReplayTotals;
use super::output::{self, Done, StudyReport};
use super::{Shard, Study};

/// A study's speed, physics steps per second of wall time.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct Throughput {
    /// Runs in the study.
    pub runs: usize,
    /// Physics steps the study simulates.
    pub physics_steps: u64,
    /// Bare `mj_step` replaying every run, steps/s.
    pub bare_steps_per_s: f64,
    /// The study on one thread beside the replays, steps/s: its wall time less the replays'
    /// (their `mj_step` calls and their set-up).
    pub one_thread_steps_per_s: f64,
    /// `one_thread_steps_per_s / bare_steps_per_s`.
    pub one_thread_ratio: f64,
    /// The study alone on one thread, steps/s.
    pub one_thread_plain_steps_per_s: f64,
    /// The study alone on two threads, steps/s.
    pub two_threads_steps_per_s: f64,
    /// `two_threads_steps_per_s / one_thread_plain_steps_per_s`.
    pub two_thread_speedup: f64,
    /// Runs whose replay left the run's trajectory (the dumbbell's hold moves the state
    /// itself): their bare time is of other physics, so the ratio is approximate if not 0.
    pub replay_diverged: usize,
}

/// Runs the three passes of `study`, the first two in `scratch`, the two-thread one into
/// `out` (new or empty); writes `out/study.json` with the throughput and returns it.
pub fn run(
    study: &Study,
    model: Option<&Path>,
    scratch: &Path,
    out: &Path,
) -> Result<(StudyReport, Throughput)> {
    if out.exists() && std::fs::read_dir(out)?.next().is_some() {
        bail!(
            "{}: the study bench runs every run anew into a new or empty folder (a study's folder would resume from its records); give another --out",
            out.display()
        );
    }
    let pool = |n| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .context("cannot start the worker threads")
    };
    let (replayed, totals) =
        pool(1)?.install(|| output::run_replayed(study, &scratch.join("replayed"), model))?;
    let one = pool(1)?.install(|| plain(study, &scratch.join("one"), model))?;
    let two = pool(2)?.install(|| plain(study, out, model))?;
    for (dir, name) in [
        (scratch.join("replayed"), "beside the replays"),
        (scratch.join("one"), "on one thread"),
    ] {
        let a = std::fs::read(dir.join("results.csv"))?;
        let b = std::fs::read(out.join("results.csv"))?;
        if a != b {
            bail!(
                "the study wrote other results {name} than on two threads ({} against {}): runs must not depend on the threads; please report it",
                dir.display(),
                out.display()
            );
        }
    }
    let t = throughput(&replayed, &totals, &one, &two)?;
    let mut report = two.report;
    report.throughput = Some(t);
    crate::trace::write_json(out, "study.json", &report)?;
    Ok((report, t))
}

fn plain(study: &Study, dir: &Path, model: Option<&Path>) -> Result<Done> {
    output::run(study, dir, Shard::ALL, false, model)
}

fn throughput(
    replayed: &Done,
    totals: &ReplayTotals,
    one: &Done,
    two: &Done,
) -> Result<Throughput> {
    let r = &replayed.report;
    let steps = r.counts.physics_steps;
    if steps == 0 || totals.physics_steps != steps {
        bail!(
            "the replays stepped {} of the study's {steps} physics steps",
            totals.physics_steps
        );
    }
    let steps_f = steps as f64;
    let bare = steps_f / totals.bare_seconds;
    let own = steps_f / (r.wall_time - totals.bare_seconds - totals.setup_seconds);
    let one_plain = steps_f / one.report.wall_time;
    let two_plain = steps_f / two.report.wall_time;
    Ok(Throughput {
        runs: r.counts.simulated,
        physics_steps: steps,
        bare_steps_per_s: bare,
        one_thread_steps_per_s: own,
        one_thread_ratio: own / bare,
        one_thread_plain_steps_per_s: one_plain,
        two_threads_steps_per_s: two_plain,
        two_thread_speedup: two_plain / one_plain,
        replay_diverged: totals.diverged,
    })
}

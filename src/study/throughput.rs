//! `fipm bench --study FILE`: a study's throughput against bare `mj_step`, on one thread
//! and on two. Named for what it measures, beside [`crate::commands::cosim_speed`] (`fipm
//! bench` of one scenario, timed tick by tick): this one times whole passes of a study, so
//! it is the study's throughput, and lives with the study driver it runs.
//!
//! Passes of the same study, each into a folder of its own: on one thread with every run
//! beside a bare replay in lock step (`crate::experiment::replay`), which gives the ratio
//! to bare `mj_step` measured on the same host at the same moments; then plainly (every run
//! from tick 0) on one thread and on two, and as `fipm study run` runs it (runs that share
//! their beginning branch from it) on one thread, alternating, 3 rounds: the speed-up, and
//! what branching saves in physics steps and in wall time. Every pass must write the same
//! `results.csv`, byte for byte.

use std::path::Path;

use anyhow::{Context, Result, bail};

use super::Study;
use super::driver::{self, Done};
use super::exec::{Counts, ReplayTotals};
use super::output::{StudyReport, Throughput};
use crate::experiment::registry::Registry;

/// Rounds of the one- and two-thread passes.
const ROUNDS: usize = 3;

/// Runs the passes of `study` in `scratch`, the last two-thread one into `out` (new or
/// empty); writes `out/study.json` with the throughput and returns it.
pub fn run(
    study: &Study,
    model: Option<&Path>,
    scratch: &Path,
    out: &Path,
) -> Result<(StudyReport, Throughput)> {
    run_with(study, model, scratch, out, &Registry::builtin())
}

/// [`run`], the study's modes named in `controllers` (`fipm bench --study` of a program of
/// one's own).
pub fn run_with(
    study: &Study,
    model: Option<&Path>,
    scratch: &Path,
    out: &Path,
    controllers: &Registry,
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
    let options = driver::RunOptions {
        model,
        ..driver::RunOptions::new(controllers)
    };
    let (replayed, totals) =
        pool(1)?.install(|| driver::run_replayed(study, &scratch.join("replayed"), &options))?;
    // One thread and two in alternate rounds, the fastest of each: the host's speed drifts
    // over seconds, and a pass takes a few. The last two-thread pass is the one kept.
    let reference = std::fs::read(scratch.join("replayed").join("results.csv"))?;
    // [one thread, two threads, one thread branched]
    let mut fastest = [f64::INFINITY; 3];
    let mut kept = None;
    let mut branched = None;
    for round in 0..ROUNDS {
        for (i, (threads, branching)) in [(1, false), (2, false), (1, true)].into_iter().enumerate()
        {
            let last = round + 1 == ROUNDS && threads == 2;
            let dir = if last {
                out.to_path_buf()
            } else {
                let how = if branching { "-branched" } else { "" };
                scratch.join(format!("{threads}{how}-{round}"))
            };
            let pass = driver::RunOptions {
                branch: branching,
                ..options
            };
            let d = pool(threads)?.install(|| driver::run(study, &dir, &pass))?;
            if std::fs::read(dir.join("results.csv"))? != reference {
                bail!(
                    "the study wrote other results on {threads} threads{} ({}) than beside the replays on one ({}): runs must not depend on the threads or on branching; please report it",
                    if branching { ", branched" } else { "" },
                    dir.display(),
                    scratch.join("replayed").display()
                );
            }
            fastest[i] = fastest[i].min(d.report.wall_time);
            if branching {
                branched = Some(d.report.counts);
            }
            if last {
                kept = Some(d);
            }
        }
    }
    let branched = branched.expect("a branched round");
    let t = throughput(&replayed, &totals, fastest, &branched)?;
    let mut report = kept.expect("a last round").report;
    report.throughput = Some(t);
    crate::trace::write_json(out, "study.json", &report)?;
    Ok((report, t))
}

/// The throughput from the replayed pass, the fastest one- and two-thread and branched
/// one-thread wall times, s, and the branched pass's counts.
fn throughput(
    replayed: &Done,
    totals: &ReplayTotals,
    fastest: [f64; 3],
    branched: &Counts,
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
    let own =
        steps_f / (r.wall_time - totals.bare_seconds - totals.setup_seconds - totals.aside_seconds);
    let one_plain = steps_f / fastest[0];
    let two_plain = steps_f / fastest[1];
    Ok(Throughput {
        runs: r.counts.simulated,
        physics_steps: steps,
        bare_steps_per_s: bare,
        one_thread_steps_per_s: own,
        one_thread_ratio: own / bare,
        one_thread_plain_steps_per_s: one_plain,
        two_threads_steps_per_s: two_plain,
        two_thread_speedup: two_plain / one_plain,
        branched_physics_steps: branched.physics_steps,
        branched_runs: branched.branched,
        physics_steps_saved_share: branched.physics_steps_saved as f64 / steps_f,
        one_thread_branched_wall_time: fastest[2],
        one_thread_unbranched_wall_time: fastest[0],
        branched_wall_ratio: fastest[2] / fastest[0],
        replay_diverged: totals.diverged,
    })
}

/// `fipm bench --study FILE`'s text: the throughput `t` of the study in `file`, and where
/// its two-thread pass was kept (`keep`) if it was.
pub(crate) fn report(
    t: &Throughput,
    file: &Path,
    keep: Option<&Path>,
    out: &mut dyn std::io::Write,
) -> Result<()> {
    writeln!(
        out,
        "{}: {} runs, {} physics steps; one thread {:.0} steps/s against bare mj_step {:.0} steps/s, ratio {:.3}; alone {:.0} steps/s on one thread, {:.0} on two, speed-up {:.2}x{}",
        file.display(),
        t.runs,
        t.physics_steps,
        t.one_thread_steps_per_s,
        t.bare_steps_per_s,
        t.one_thread_ratio,
        t.one_thread_plain_steps_per_s,
        t.two_threads_steps_per_s,
        t.two_thread_speedup,
        if t.replay_diverged > 0 {
            format!(
                " ({} runs' replays left their trajectory: the ratio is approximate)",
                t.replay_diverged
            )
        } else {
            String::new()
        }
    )?;
    writeln!(
        out,
        "branching (runs that share their beginning go on from a state saved there, as `fipm study run` runs them): {} of the {} runs branched, {} physics steps simulated, {:.1} % fewer; one thread {:.2} s against {:.2} s from tick 0, wall-time ratio {:.3}",
        t.branched_runs,
        t.runs,
        t.branched_physics_steps,
        100.0 * t.physics_steps_saved_share,
        t.one_thread_branched_wall_time,
        t.one_thread_unbranched_wall_time,
        t.branched_wall_ratio
    )?;
    writeln!(
        out,
        "(one thread: the study's wall time less the replays' in lock step beside it, their mj_step, set-up, copying and checks; alone: every run from tick 0, the fastest of 3 alternating rounds; every pass, branched or not, wrote the same results.csv{})",
        keep.map_or(String::new(), |d| format!(
            "; {} holds the two-thread pass",
            d.display()
        ))
    )?;
    Ok(())
}

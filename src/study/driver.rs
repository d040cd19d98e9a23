//! Runs a study: checks every run of its plan before anything is written, claims its
//! folder (new, empty, or the same study's: a resume), runs what is missing by its method
//! (grid, random, search, optimize) on the executor's threads, and assembles `results.csv`
//! and `study.json`; merges shards into the same files. The files themselves are
//! `super::output`'s.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result, bail};

use crate::experiment::registry::Registry;
use crate::precision::{exact, round_significant};
use crate::trace::write_json;

use super::exec::{Executor, ReplayTotals, Traces};
use super::optimize;
pub use super::output::Status;
use super::output::{
    Inputs, SpecFile, StudyReport, claim, copy_records, shard_spec, write_candidates, write_cells,
    write_runs, write_tuned,
};
use super::plan::{self, Point};
use super::search;
use super::spec::{Method, Shard, Study};

/// What `fipm study run` did, for its last line.
#[derive(Debug)]
pub struct Done {
    /// The report written.
    pub report: StudyReport,
    /// Files written besides results.csv and study.json (tuned configurations).
    pub extra: Vec<PathBuf>,
    /// One line on the results.
    pub summary: String,
}

impl Done {
    /// `fipm study run`'s (and `merge`'s) last line, for the study folder `dir`.
    pub(crate) fn line(&self, dir: &Path) -> String {
        let c = self.report.counts;
        format!(
            "fipm: wrote {}: {}; {} runs simulated, {} reused, {} failed, {:.1} s{}",
            dir.display(),
            self.summary,
            c.simulated,
            c.reused,
            c.failed,
            self.report.wall_time,
            if self.extra.is_empty() {
                String::new()
            } else {
                let names: Vec<_> = self.extra.iter().map(|p| p.display().to_string()).collect();
                format!("; {}", names.join(", "))
            }
        )
    }
}

/// Starts the study in `dir` over (`fipm study run --restart`): removes what a study wrote
/// there (its spec, records, results and tables; a user's other files stay), under the
/// folder's lock, so that the next run neither resumes nor refuses it. A folder without a
/// study is left as it is. Returns how many names went.
pub fn restart(dir: &Path) -> Result<usize> {
    if !dir.exists() {
        return Ok(0);
    }
    let _lock = crate::trace::lock_dir(dir)?;
    super::output::restart(dir)
}

/// How a study runs, for [`run`], [`run_replayed`] and [`status`]: one value instead of a
/// parameter each, so that a new way of running (as branching was) is a field with its
/// default here, not another argument at every caller.
#[derive(Clone, Copy)]
pub struct RunOptions<'a> {
    /// The shard this process runs (`--shard K/N`); [`Shard::ALL`] by default.
    pub shard: Shard,
    /// Whether each run's per-tick files are written under `DIR/traces/` (`--traces`).
    pub traces: bool,
    /// The model, if not the scenario's default (`--model`).
    pub model: Option<&'a Path>,
    /// The controllers the study's modes are named in; the study must have been loaded with
    /// the same names ([`Study::load_with`]).
    pub controllers: &'a Registry,
    /// Whether runs that share their beginning go on from a state saved there (the default);
    /// `false` simulates every run from tick 0 (`--no-branch`): the same results, bytes for
    /// bytes, the reference the branched study is checked and timed against.
    pub branch: bool,
}

impl<'a> RunOptions<'a> {
    /// The whole study, without traces, on the scenario's model, branching, its modes named
    /// in `controllers` (`Registry::builtin()` for the built-in ones; a program of one's own
    /// passes its own, `examples/ankle_stand.rs`).
    pub fn new(controllers: &'a Registry) -> Self {
        RunOptions {
            shard: Shard::ALL,
            traces: false,
            model: None,
            controllers,
            branch: true,
        }
    }
}

/// What `dir` holds against `study` (`options.shard` and `options.model` as `fipm study
/// run` would run it): whether a `fipm study run` there starts, resumes, finds it complete,
/// or must start over (`--restart`) because another build or another study made it. Reads
/// only; the digest is the one the run would claim the folder with.
pub fn status(study: &Study, dir: &Path, options: &RunOptions) -> Result<Status> {
    let inputs = Inputs::of(study, options.model)?;
    let spec = SpecFile {
        digest: inputs.digest(study),
        shard: options.shard,
        study: study.clone(),
        inputs,
    };
    super::output::status(dir, &spec)
}

/// Runs (or resumes) `study` into `dir` as `options` say (`fipm study run`).
pub fn run(study: &Study, dir: &Path, options: &RunOptions) -> Result<Done> {
    let pass = if options.branch {
        Pass::Plain
    } else {
        Pass::Unbranched
    };
    run_in(study, dir, options, pass).map(|(done, _)| done)
}

/// How a pass runs its runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Pass {
    /// As `fipm study run`: runs that share their beginning branch from it.
    Plain,
    /// Every run from tick 0.
    Unbranched,
    /// Every run from tick 0 beside a bare `mj_step` replay.
    Replayed,
}

/// [`run`], every run from tick 0 beside a bare `mj_step` replay in lock step (`fipm bench
/// --study`; `options.branch` does not apply: a run beside a replay never branches): the
/// study's results, and what the replays measured.
pub fn run_replayed(
    study: &Study,
    dir: &Path,
    options: &RunOptions,
) -> Result<(Done, ReplayTotals)> {
    let (done, replayed) = run_in(study, dir, options, Pass::Replayed)?;
    Ok((done, replayed.expect("replayed")))
}

fn run_in(
    study: &Study,
    dir: &Path,
    options: &RunOptions,
    pass: Pass,
) -> Result<(Done, Option<ReplayTotals>)> {
    let RunOptions {
        shard,
        traces,
        model,
        controllers,
        branch: _,
    } = *options;
    if matches!(&study.method, Method::Optimize(_)) && shard != Shard::ALL {
        bail!(
            "--shard applies to grid, random and search studies; an optimisation runs its generations in order"
        );
    }
    let inputs = Inputs::of(study, model)?;
    let spec = SpecFile {
        digest: inputs.digest(study),
        shard,
        study: study.clone(),
        inputs,
    };
    preflight(study, model, controllers)?;
    // Held for the whole command: a second writer is refused, never mixed in.
    let _lock = crate::trace::lock_dir(dir)?;
    claim(dir, &spec)?;
    let start = Instant::now();
    let traces = if traces { Traces::ById } else { Traces::None };
    let mut ex = Executor::new(dir, traces, model, false)?.with_controllers(controllers.clone());
    match pass {
        Pass::Plain => {}
        Pass::Unbranched => ex = ex.without_branching(),
        // A run beside a replay has a probe, and a run with a probe never branches.
        Pass::Replayed => ex = ex.with_replay().without_branching(),
    }
    let done = assemble(study, &spec.digest, dir, shard, &ex, start);
    ex.finish();
    Ok((done?, ex.replayed()))
}

/// Seconds between two lines of the check's progress.
const PROGRESS_EVERY: f64 = 2.0;

/// Checks, before the folder is claimed, that every run of the plan loads its configuration
/// and that one tick runs of the first run of each mode and of each value of a text axis (a
/// body name): a study that cannot run fails here and leaves nothing behind, instead of
/// recording an error for every run.
fn preflight(study: &Study, model: Option<&Path>, controllers: &Registry) -> Result<()> {
    let ex = Executor::checker(model).with_controllers(controllers.clone());
    let points = match &study.method {
        Method::Optimize(_) => study
            .modes
            .iter()
            .map(|m| Point {
                mode: m.clone(),
                axes: Vec::new(),
                sample: None,
            })
            .collect(),
        _ => plan::points(study),
    };
    let mut tried = BTreeSet::new();
    // A large plan takes a while to check (a configuration load a run): say so, and how far.
    let start = Instant::now();
    let mut said = start;
    for (k, p) in points.iter().enumerate() {
        if said.elapsed().as_secs_f64() >= PROGRESS_EVERY {
            said = Instant::now();
            let rate = k as f64 / start.elapsed().as_secs_f64();
            eprintln!(
                "study: checked {k}/{} runs before writing anything, about {:.0} s left",
                points.len(),
                (points.len() - k) as f64 / rate
            );
        }
        let text: Vec<&(String, String)> = p
            .axes
            .iter()
            .filter(|(_, v)| v.parse::<f64>().is_err())
            .collect();
        let dry = tried.insert((p.mode.clone(), format!("{text:?}")));
        let key = p.key(study, &[]);
        ex.check(&key, dry).with_context(|| {
            format!(
                "the study cannot run {} {} with {:?}; nothing was written",
                key.scenario, key.mode, key.sets
            )
        })?;
    }
    Ok(())
}

/// The plan's points (runs, or a search's cells) that `shard` owns, in the plan's order.
fn owned_points(study: &Study, shard: Shard) -> Vec<Point> {
    plan::points(study)
        .into_iter()
        .enumerate()
        .filter(|(i, _)| shard.owns(*i))
        .map(|(_, p)| p)
        .collect()
}

/// Each mode's lowest and highest limit over the cells, for the command's last line.
fn limits(study: &Study, s: &super::spec::Search, found: &[search::Cell]) -> String {
    let per_mode: Vec<String> = study
        .modes
        .iter()
        .map(|m| {
            let l: Vec<f64> = found
                .iter()
                .filter(|c| &c.point.mode == m)
                .map(|c| c.limit.unwrap_or(0.0))
                .collect();
            let min = l.iter().copied().fold(f64::INFINITY, f64::min);
            let max = l.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            format!("{m} {} {}..{}", s.key, exact(Some(min)), exact(Some(max)))
        })
        .collect();
    per_mode.join(", ")
}

/// Runs whatever is missing (nothing, when merging) and writes results.csv and study.json.
fn assemble(
    study: &Study,
    digest: &str,
    dir: &Path,
    shard: Shard,
    ex: &Executor,
    start: Instant,
) -> Result<Done> {
    let mut extra = Vec::new();
    let (rows, summary) = match &study.method {
        Method::Grid | Method::Random(_) => {
            let points = owned_points(study, shard);
            ex.expect(points.len());
            ex.record_all(points.len(), |i| points[i].key(study, &[]))?;
            let (n, fell) = write_runs(dir, study, &points, ex)?;
            (n, format!("{n} runs, {fell} fell"))
        }
        Method::Search(s) => {
            let found = search::run(ex, study, s, &owned_points(study, shard))?;
            let n = write_cells(dir, s, &found)?;
            (n, format!("{n} cells; limits {}", limits(study, s, &found)))
        }
        Method::Optimize(o) => {
            let cands = optimize::run(ex, study, o)?;
            let n = write_candidates(dir, study, o, &cands)?;
            let mut lines = Vec::new();
            for mode in &study.modes {
                if let Some(b) = optimize::best(&cands, mode) {
                    let first = cands.iter().find(|c| &c.mode == mode).expect("one");
                    extra.push(write_tuned(dir, study, o, b, first.cost)?);
                    lines.push(format!(
                        "{mode} cost {} (defaults {})",
                        round_significant(b.cost, 4),
                        round_significant(first.cost, 4)
                    ));
                }
            }
            (n, format!("{n} candidates; best {}", lines.join(", ")))
        }
    };
    let counts = ex.counts();
    let wall = start.elapsed().as_secs_f64();
    let threads = rayon::current_num_threads();
    let report = StudyReport {
        digest: digest.to_string(),
        study: study.clone(),
        shard,
        fipm_version: env!("CARGO_PKG_VERSION"),
        mujoco_version: crate::mujoco::version(),
        rows,
        counts,
        threads,
        wall_time: wall,
        physics_steps_per_second_per_thread: counts.physics_steps as f64 / wall / threads as f64,
        throughput: None,
    };
    write_json(dir, "study.json", &report)?;
    Ok(Done {
        report,
        extra,
        summary,
    })
}

/// Merges finished shard folders of one study into `out`: their run records, then the
/// results assembled exactly as an unsharded run would.
pub fn merge(shards: &[PathBuf], out: &Path) -> Result<Done> {
    let first = shard_spec(shards)?;
    let mut study = first.study.clone();
    study.read_configs()?;
    let spec = SpecFile {
        digest: first.digest.clone(),
        shard: Shard::ALL,
        study: study.clone(),
        inputs: first.inputs.clone(),
    };
    crate::trace::in_out_dir(out, || {
        claim(out, &spec)?;
        let runs = out.join("runs");
        crate::outdir::register(&runs)?;
        std::fs::create_dir_all(&runs)?;
        for d in shards {
            copy_records(d, &runs, &study)?;
        }
        let ex = Executor::new(out, Traces::None, None, true)?;
        assemble(&study, &spec.digest, out, Shard::ALL, &ex, Instant::now())
    })
}

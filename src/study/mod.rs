//! Studies: many runs of one scenario over varied parameters, on one machine or sharded
//! across a cluster, resumable, with the same bytes whatever the threads or shards.
//!
//! - [`spec`]: the study file (`fipm study run FILE.toml`), checked before any run;
//! - `plan`: the runs a grid or seeded random study makes, and the cells of a search;
//! - `exec`: runs executed once each, recorded under `DIR/runs/`, in parallel, with progress;
//! - `search`, `optimize`: the envelope by bisection, gains tuned per mode;
//! - `output`: `results.csv` and `study.json` from the records; `fipm study merge`;
//! - `sweep`: `fipm sweep`, a one-key study with per-run folders;
//! - `ablation`: `fipm ablation`, what each departure from the paper buys;
//! - [`throughput`]: `fipm bench --study`, a study's speed against bare `mj_step` (one
//!   scenario's is [`crate::commands::cosim_speed`]).
//!
//! Every run is identified by what it runs (`exec::RunKey`: scenario, mode, profile and
//! the `--set` list), and its summary is recorded in `DIR/runs/<hash>.json` as soon as it
//! ends. Results are assembled from those records in the plan's order, so a killed study
//! resumes without redoing a finished run, and shards merged from their records give the
//! very bytes of the unsharded run.

pub(crate) mod ablation;
pub mod driver;
pub(crate) mod exec;
pub(crate) mod optimize;
pub(crate) mod output;
pub(crate) mod plan;
pub(crate) mod search;
pub mod spec;
pub(crate) mod sweep;
pub mod throughput;

pub use spec::{Shard, Study};

/// The worker threads of a batch: `threads`, or one per core. More threads than cores run
/// no faster (every run is bound by its core) and only cost memory and start-up, so a larger
/// `--threads` is capped at the cores, with a note; the outputs do not depend on it.
pub fn workers(threads: Option<usize>) -> anyhow::Result<rayon::ThreadPool> {
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let threads = match threads {
        Some(0) => anyhow::bail!("--threads 0: give at least 1 (or leave it out: one per core)"),
        Some(n) if n > cores => {
            eprintln!(
                "fipm: --threads {n} capped at the {cores} cores (more threads than cores run no faster)"
            );
            cores
        }
        Some(n) => n,
        None => cores,
    };
    anyhow::Context::context(
        rayon::ThreadPoolBuilder::new().num_threads(threads).build(),
        "cannot start the worker threads",
    )
}

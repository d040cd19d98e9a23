//! `fipm sweep`: one parameter over a list of values, in each mode: a one-key study whose
//! runs also write their per-tick files, each into `DIR/MODE-KEY-VALUE/`, and whose table is
//! `DIR/sweep.csv`.
//!
//! The runs go through the study executor, in parallel, and the table is assembled in the
//! order of the inputs, so the outputs are the same bytes whatever the number of threads.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use serde::Serialize;

use crate::config::Config;
use crate::experiment::folder::RunFolder;
use crate::experiment::registry::Registry;
use crate::experiment::scenario::Scenario;
use crate::trace::CsvFile;

use super::exec::{Executor, RunKey, Traces};

/// One row of `sweep.csv`.
#[derive(Debug, Serialize)]
pub struct SweepRow {
    /// The controller, by its registry name (ipm, fipm, ...).
    pub mode: String,
    /// The parameter swept.
    pub key: String,
    /// Its value, as given.
    pub value: String,
    /// Folder of the run, relative to the sweep's.
    pub run: String,
    /// Fell, 0/1.
    pub fell: u8,
    /// When, s (empty if it did not).
    pub fall_time: Option<f64>,
    /// Height error p99, m.
    pub height_error_p99: Option<f64>,
    /// Pitch error max, rad.
    pub pitch_error_max_abs: Option<f64>,
    /// Velocity error rms over steps, m/s.
    pub velocity_error_rms: Option<f64>,
    /// Displacement error max, m.
    pub displacement_error_max: Option<f64>,
    /// Excursion after a disturbance, m (empty without one).
    pub excursion: Option<f64>,
    /// Time back within 5 cm after a disturbance, s (empty if never or without one).
    pub back_within_5cm_after: Option<f64>,
    /// Touchdowns.
    pub steps: u64,
}

/// What to sweep.
#[derive(Clone)]
pub struct SweepSpec<'a> {
    /// Scenario.
    pub kind: &'static Scenario,
    /// Model file.
    pub model: &'a Path,
    /// Configuration file applied first, if any.
    pub config: Option<&'a Path>,
    /// `--set` overrides applied before the swept value.
    pub sets: &'a [String],
    /// Parameter swept.
    pub key: &'a str,
    /// Its values.
    pub values: &'a [String],
    /// Modes: controllers by their names in `controllers`.
    pub modes: &'a [String],
    /// Desired-velocity profile file, if not the scenario's.
    pub profile: Option<&'a Path>,
    /// The controllers the modes name.
    pub controllers: &'a Registry,
}

/// A run's folder name: `MODE-KEY-VALUE`, with characters other than letters, digits, `.`,
/// `-` and `_` (a string value's quotes, a slash) as `_`, so the name needs no quoting.
pub fn run_folder(mode: &str, key: &str, value: &str) -> String {
    format!("{mode}-{key}-{value}")
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || "._-".contains(c) {
                c
            } else {
                '_'
            }
        })
        .collect()
}

/// What a sweep found.
#[derive(Debug)]
pub struct SweepResult {
    /// One row per run, modes then values in the order given.
    pub rows: Vec<SweepRow>,
    /// Modes in which every value wrote the same `trace.csv` bytes: the key does nothing
    /// there (the ankle gains in IPM mode, say). Empty with fewer than two values.
    pub no_effect: Vec<String>,
}

/// One run of the sweep: its mode, the value, its folder's name, its key.
struct Job {
    mode: String,
    value: String,
    folder: String,
    key: RunKey,
}

impl SweepResult {
    /// `fipm sweep`'s report: a line per run.
    pub fn report(&self, out: &mut dyn std::io::Write) -> Result<()> {
        let show = |v: Option<f64>, d: usize| v.map_or("-".to_string(), |v| format!("{v:.d$}"));
        for r in &self.rows {
            writeln!(
                out,
                "{:4} {} {}: fell {}, height p99 {} m, velocity rms {} m/s, displacement {} m, excursion {} m",
                r.mode,
                r.key,
                r.value,
                r.fell,
                show(r.height_error_p99, 4),
                show(r.velocity_error_rms, 3),
                show(r.displacement_error_max, 3),
                show(r.excursion, 3)
            )?;
        }
        Ok(())
    }

    /// `fipm sweep`'s lines on stderr once it wrote `dir`: a note for each mode in which
    /// `key` did nothing over its `values` values, then what fell.
    pub fn lines(&self, key: &str, values: usize, dir: &Path) -> Vec<String> {
        let mut lines: Vec<String> = self
            .no_effect
            .iter()
            .map(|mode| {
                format!(
                    "fipm: note: {key} has no effect in {mode} mode: its {values} runs wrote identical traces"
                )
            })
            .collect();
        let fell: Vec<_> = self
            .rows
            .iter()
            .filter(|r| r.fell == 1)
            .map(|r| r.run.as_str())
            .collect();
        lines.push(format!(
            "fipm: wrote {}: {} runs, {} fell{}",
            dir.display(),
            self.rows.len(),
            fell.len(),
            if fell.is_empty() {
                String::new()
            } else {
                format!(" ({})", fell.join(", "))
            }
        ));
        lines
    }
}

/// Runs the sweep; writes `out/sweep.csv` and one folder per run.
pub fn run(spec: &SweepSpec, out: &Path) -> Result<SweepResult> {
    if !spec.kind.walks() {
        bail!(
            "fipm sweep runs the walking scenarios, not `{}` (a study sweeps the others: [grid] in a study file, docs/studies.md)",
            spec.kind.name
        );
    }
    if spec.values.is_empty() {
        bail!("--values is empty: give a comma-separated list, e.g. --values 0.1,0.2");
    }
    // One run a value: a value twice would be two runs into one folder (whose rows then
    // depend on which thread finished last).
    let same = |a: &str, b: &str| match (a.trim().parse::<f64>(), b.trim().parse::<f64>()) {
        (Ok(x), Ok(y)) => x == y,
        _ => a.trim() == b.trim(),
    };
    for (i, v) in spec.values.iter().enumerate() {
        if let Some(w) = spec.values[..i].iter().find(|w| same(w, v)) {
            bail!("--values lists {v} twice (as {w} and {v}): give each value once");
        }
    }
    let jobs = plan(spec)?;
    crate::trace::prepare_out_dir(out)?;
    let names = jobs
        .iter()
        .map(|j| (j.key.id(), PathBuf::from(&j.folder)))
        .collect();
    let ex = Executor::new(out, Traces::Named(names), Some(spec.model), false)?
        .with_controllers(spec.controllers.clone());
    ex.expect(jobs.len());
    let keys: Vec<RunKey> = jobs.iter().map(|j| j.key.clone()).collect();
    let outcomes = ex.run_all(&keys);
    ex.finish();
    // The records were the executor's bookkeeping; a sweep's outputs are its folders.
    let _ = std::fs::remove_dir_all(out.join("runs"));
    let outcomes = outcomes?;
    if let Some(o) = outcomes.iter().find(|o| o.error.is_some()) {
        bail!(
            "a sweep run failed: {}",
            o.error.as_deref().unwrap_or_default()
        );
    }
    let rows: Vec<SweepRow> = jobs
        .into_iter()
        .zip(&outcomes)
        .map(|(j, o)| SweepRow {
            mode: j.mode,
            key: spec.key.to_string(),
            value: j.value,
            run: j.folder,
            fell: o.fell as u8,
            fall_time: o.fall_time,
            height_error_p99: o.metric("height_error_p99"),
            pitch_error_max_abs: o.metric("pitch_error_max_abs"),
            velocity_error_rms: o.metric("velocity_error_rms"),
            displacement_error_max: o.metric("displacement_error_max"),
            excursion: o.metric("excursion"),
            back_within_5cm_after: o.metric("back_within_5cm_after"),
            steps: o.metric("steps").unwrap_or(0.0) as u64,
        })
        .collect();
    let mut csv = CsvFile::create(out, "sweep.csv")?;
    for r in &rows {
        csv.row(r)?;
    }
    csv.commit()?;
    let no_effect = no_effect(spec, out, &rows)?;
    Ok(SweepResult { rows, no_effect })
}

/// The runs, modes then values; every configuration loaded (checked) before any runs. The
/// configuration file's keys become part of each run's name, then the --set list, then the
/// swept value.
fn plan(spec: &SweepSpec) -> Result<Vec<Job>> {
    let mut fixed: Vec<(String, String)> = match spec.config {
        Some(f) => Config::file_sets(f)?,
        None => Vec::new(),
    };
    for s in spec.sets {
        let (k, v) = s
            .split_once('=')
            .with_context(|| format!("--set {s}: expected KEY=VALUE"))?;
        fixed.push((k.trim().to_string(), v.trim().to_string()));
    }
    let mut jobs = Vec::new();
    for mode in spec.modes {
        spec.controllers.find(mode)?;
        for value in spec.values {
            let mut s = fixed.clone();
            s.push((spec.key.to_string(), value.clone()));
            let list: Vec<String> = s.iter().map(|(k, v)| format!("{k}={v}")).collect();
            Config::load(None, &list)?;
            jobs.push(Job {
                mode: mode.clone(),
                value: value.clone(),
                folder: run_folder(mode, spec.key, value),
                key: RunKey {
                    scenario: spec.kind,
                    mode: mode.clone(),
                    profile: spec.profile.map(Path::to_path_buf),
                    sets: s,
                },
            });
        }
    }
    Ok(jobs)
}

/// The modes in which every value wrote the same `trace.csv` bytes (none with one value).
fn no_effect(spec: &SweepSpec, out: &Path, rows: &[SweepRow]) -> Result<Vec<String>> {
    let mut none = Vec::new();
    if spec.values.len() < 2 {
        return Ok(none);
    }
    for mode in spec.modes {
        let traces = rows
            .iter()
            .filter(|r| &r.mode == mode)
            .map(|r| std::fs::read(RunFolder::new(&out.join(&r.run)).file(RunFolder::TRACE)))
            .collect::<std::io::Result<Vec<_>>>()
            .context("cannot read back a sweep trace")?;
        if traces.windows(2).all(|w| w[0] == w[1]) {
            none.push(mode.clone());
        }
    }
    Ok(none)
}

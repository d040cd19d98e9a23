//! `fipm sweep`: one parameter over a list of values, in both modes, runs in parallel
//! (headless batches for CI and gain comparisons between IPM and FIPM).
//!
//! Each run is independent and writes its own folder; the table is assembled in the order of
//! the inputs, so the outputs are the same bytes whatever the number of threads.

use std::path::Path;

use anyhow::{Context, Result, bail};
use rayon::prelude::*;
use serde::Serialize;

use crate::config::Config;
use crate::controller::Mode;
use crate::profile::Profile;
use crate::trace::{CsvFile, prepare_out_dir};

use super::scenario::{self, ScenarioKind};

/// One row of `sweep.csv`.
#[derive(Debug, Serialize)]
pub struct SweepRow {
    /// ipm or fipm.
    pub mode: &'static str,
    /// The parameter swept.
    pub key: String,
    /// Its value, as given.
    pub value: String,
    /// Folder of the run, relative to the sweep's.
    pub run: String,
    /// Fell, 0/1.
    pub fell: u8,
    /// When, s (NaN if not).
    pub fall_time: f64,
    /// Height error p99, m.
    pub height_error_p99: f64,
    /// Pitch error max, rad.
    pub pitch_error_max_abs: f64,
    /// Velocity error rms over steps, m/s.
    pub velocity_error_rms: f64,
    /// Displacement error max, m.
    pub displacement_error_max: f64,
    /// Excursion after a disturbance, m (NaN without one).
    pub excursion: f64,
    /// Time back within 5 cm after a disturbance, s (NaN if never or without one).
    pub back_within_5cm_after: f64,
    /// Touchdowns.
    pub steps: u64,
}

/// What to sweep.
#[derive(Debug, Clone)]
pub struct SweepSpec<'a> {
    /// Scenario.
    pub kind: ScenarioKind,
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
    /// Modes.
    pub modes: &'a [Mode],
    /// Desired velocity.
    pub profile: &'a Profile,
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
    pub no_effect: Vec<Mode>,
}

/// Runs the sweep; writes `out/sweep.csv` and one folder per run.
pub fn run(spec: &SweepSpec, out: &Path) -> Result<SweepResult> {
    let SweepSpec {
        kind,
        model: model_path,
        config: file,
        sets,
        key,
        values,
        modes,
        profile,
    } = spec.clone();
    if !kind.walks() {
        bail!("fipm sweep runs the walking scenarios, not `stand`");
    }
    if values.is_empty() {
        bail!("--values is empty: give a comma-separated list, e.g. --values 0.1,0.2");
    }
    // Check every configuration before running any.
    let mut jobs = Vec::new();
    for &mode in modes {
        for value in values {
            let mut s = sets.to_vec();
            s.push(format!("{key}={value}"));
            let cfg = Config::load(file, &s)?;
            jobs.push((mode, value.clone(), cfg));
        }
    }
    prepare_out_dir(out)?;
    let rows: Vec<Result<SweepRow>> = jobs
        .par_iter()
        .map(|(mode, value, cfg)| {
            let run = run_folder(mode.label(), key, value);
            let model = scenario::prepare_model(kind, model_path, cfg)?;
            let o = scenario::run_walk(&model, cfg, kind, *mode, profile.clone(), &out.join(&run))
                .with_context(|| format!("run {run}"))?;
            let s = o;
            let m = &s.metrics;
            let rec = s.disturbance.recovery();
            Ok(SweepRow {
                mode: mode.label(),
                key: key.to_string(),
                value: value.clone(),
                run,
                fell: s.fell as u8,
                fall_time: s.fall_time.unwrap_or(f64::NAN),
                height_error_p99: m.height_error_p99,
                pitch_error_max_abs: m.pitch_error_max_abs,
                velocity_error_rms: m.velocity_error_rms,
                displacement_error_max: m.displacement_error_max,
                excursion: rec.map_or(f64::NAN, |r| r.excursion),
                back_within_5cm_after: rec
                    .and_then(|r| r.back_within_5cm_after)
                    .unwrap_or(f64::NAN),
                steps: m.steps,
            })
        })
        .collect();
    let rows = rows.into_iter().collect::<Result<Vec<_>>>()?;
    let mut csv = CsvFile::create(out, "sweep.csv")?;
    for r in &rows {
        csv.row(r)?;
    }
    csv.commit()?;
    let mut no_effect = Vec::new();
    if values.len() > 1 {
        for &mode in modes {
            let traces = rows
                .iter()
                .filter(|r| r.mode == mode.label())
                .map(|r| std::fs::read(out.join(&r.run).join("trace.csv")))
                .collect::<std::io::Result<Vec<_>>>()
                .context("cannot read back a sweep trace")?;
            if traces.windows(2).all(|w| w[0] == w[1]) {
                no_effect.push(mode);
            }
        }
    }
    Ok(SweepResult { rows, no_effect })
}

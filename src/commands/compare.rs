//! `fipm compare`: run folders side by side. Each run is labelled by its mode and by the
//! configuration keys whose values differ between the runs (read from each folder's
//! `config.toml`) and that it reads: its controller's ([`Registry::reads`]), its scenario's
//! pose ([`Scenario::pose_keys`]) and every key no controller reads (the simulation's, the
//! disturbances', the valves'); their metrics go in one table (a column per run) and their
//! traces, with each run's v_d and desired displacement, in one file for
//! `scripts/plot_compare.py` to overlay on shared axes.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};

use crate::config::Config;
use crate::controller::CONTROL_PERIOD;
use crate::precision::{cell, write_fixed};
use crate::trace::{CsvFile, write_text};

use crate::experiment::folder::RunFolder;
use crate::experiment::metrics;
use crate::experiment::models;
use crate::experiment::registry::Registry;
use crate::experiment::scenario::Scenario;
use crate::profile::Profile;

/// The trace columns overlaid, MuJoCo's ground truth: time (s), the trunk COM's x (m), its
/// velocity (m/s) and height (m), the trunk pitch (rad), and the stance CoP from the ankle
/// (m).
pub const OVERLAY_COLUMNS: [&str; 6] = ["t", "x", "vx", "z", "pitch", "zmp"];

/// The columns `overlay.csv` adds after [`OVERLAY_COLUMNS`]: the desired velocity v_d (m/s)
/// and the desired displacement from the run's first row, its sum over the ticks (m), as
/// the metrics count it (`displacement_error_max` is the largest |x - x0 - x_des|).
pub const DESIRED_COLUMNS: [&str; 2] = ["v_d", "x_des"];

/// The trace column a controller that reports itself as a pendulum logs its v_d in
/// ([`crate::controller::ControllerView::CHANNELS`]): the profile's, at each tick.
const VX_DES: &str = "vx_des";

/// The figure `scripts/plot_compare.py` draws into a compare folder from its overlay.csv
/// (removed when the folder is written again).
pub const PLOT_FILE: &str = "compare.png";

/// Differing keys listed in a label, at most; beyond, the label counts them and
/// `runs.csv` lists them.
const KEYS_IN_LABEL: usize = 3;

/// One run folder, read.
#[derive(Debug)]
pub struct Run {
    /// The folder.
    pub dir: PathBuf,
    /// Its label in the tables and the figure.
    pub label: String,
    /// The controller mode its summary names.
    pub mode: String,
    /// Its scenario.
    pub scenario: String,
    /// Whether it fell.
    pub fell: bool,
    /// When it fell, s.
    pub fall_time: Option<f64>,
    /// Its metrics, in its summary's order.
    pub metrics: Vec<(String, Option<f64>)>,
    /// The configuration keys whose values differ from another run's and that this run
    /// reads, with this run's values: its label's.
    pub differing: Vec<(String, String)>,
    /// The keys that differ but that only other controllers read (this run's values): not
    /// in its label.
    pub not_read: Vec<(String, String)>,
    /// When its disturbance acted (the pulse began, the dumbbell hit), s; none without one.
    pub disturbance_time: Option<f64>,
    /// The model file it ran.
    pub model: String,
    /// That file's content hash when it ran ([`models::content_hash`]).
    pub model_hash: String,
}

/// Reads `dirs` (folders `fipm run --out` wrote) and labels them, by the configuration
/// each run's controller reads as `controllers` declares it.
pub fn read(dirs: &[PathBuf], controllers: &Registry) -> Result<Vec<Run>> {
    if dirs.len() < 2 {
        bail!(
            "fipm compare needs two run folders or more; got {}",
            dirs.len()
        );
    }
    let mut runs = Vec::new();
    let mut configs = Vec::new();
    for dir in dirs {
        let folder = RunFolder::new(dir);
        let s = folder.summary()?;
        // A run's summary names its mode and scenario and says whether it fell; any other
        // JSON is not one.
        if !(s["mode"].is_string() && s["scenario"].is_string() && s["fell"].is_boolean()) {
            bail!(
                "{}: its {} is not a run's summary (no mode, scenario and fell); give a folder `fipm run --out` wrote",
                dir.display(),
                RunFolder::SUMMARY
            );
        }
        if s["ticks"].is_u64() && s["substeps"] == 0 {
            bail!(
                "{} is a run of the reduced model ({}), which writes no trace.csv to compare; compare its summary.json's metrics, or the runs of `fipm phase-plane`",
                dir.display(),
                s["scenario"].as_str().unwrap_or("?")
            );
        }
        if !folder.file(RunFolder::TRACE).exists() {
            bail!(
                "{} has no {}; re-run it with --out",
                dir.display(),
                RunFolder::TRACE
            );
        }
        let cfg = Config::load(Some(&folder.file(RunFolder::CONFIG)), &[])
            .with_context(|| format!("{}: its {}", dir.display(), RunFolder::CONFIG))?;
        configs.push(settings(&cfg)?);
        let text = |v: &serde_json::Value| v.as_str().unwrap_or("?").to_string();
        let metrics = metrics::flat(&s);
        let disturbance_time = metrics
            .iter()
            .find(|(m, _)| m == "disturbance_time")
            .and_then(|(_, v)| *v);
        runs.push(Run {
            dir: dir.clone(),
            label: String::new(),
            mode: text(&s["mode"]),
            scenario: text(&s["scenario"]),
            fell: s["fell"].as_bool().unwrap_or(false),
            fall_time: s["fall_time"].as_f64(),
            metrics,
            differing: Vec::new(),
            not_read: Vec::new(),
            disturbance_time,
            model: text(&s["provenance"]["model"]),
            model_hash: text(&s["provenance"]["model_hash"]),
        });
    }
    for (key, _) in &configs[0] {
        let values: Vec<&String> = configs
            .iter()
            .map(|c| &c.iter().find(|(k, _)| k == key).expect("every key").1)
            .collect();
        if values.iter().any(|v| *v != values[0]) {
            for (run, v) in runs.iter_mut().zip(values) {
                let pair = (key.clone(), v.clone());
                if reads(controllers, run, key) {
                    run.differing.push(pair);
                } else {
                    run.not_read.push(pair);
                }
            }
        }
    }
    for r in &runs {
        if controllers.get(&r.mode).is_none() {
            eprintln!(
                "fipm: note: {}'s controller {:?} is not one of this program's ({}): its label names none of the controllers' keys",
                r.dir.display(),
                r.mode,
                controllers.names().join(", ")
            );
        }
    }
    label(&mut runs);
    warn_models(&runs);
    Ok(runs)
}

/// Whether `run` reads `key`: a key no controller of `controllers` reads (every run does),
/// one its own controller declares, or one its scenario places the robot by.
fn reads(controllers: &Registry, run: &Run, key: &str) -> bool {
    !controllers.is_controllers_key(key)
        || Registry::key_in(controllers.reads(&run.mode), key)
        || run
            .scenario
            .parse::<&'static Scenario>()
            .is_ok_and(|s| s.pose_keys().contains(&key))
}

/// Each run's label: its mode, its scenario where they differ, and its differing keys (or
/// their count, beyond [`KEYS_IN_LABEL`]); labels left equal get the folder's name.
fn label(runs: &mut [Run]) {
    let scenarios_differ = runs.iter().any(|r| r.scenario != runs[0].scenario);
    for run in runs.iter_mut() {
        let mut parts = vec![run.mode.clone()];
        if scenarios_differ {
            parts.push(run.scenario.clone());
        }
        if run.differing.len() <= KEYS_IN_LABEL {
            parts.extend(run.differing.iter().map(|(k, v)| format!("{k}={v}")));
        } else {
            parts.push(format!("{} keys differ", run.differing.len()));
        }
        run.label = parts.join(", ");
    }
    let labels: Vec<String> = runs.iter().map(|r| r.label.clone()).collect();
    for run in runs.iter_mut() {
        if labels.iter().filter(|l| **l == run.label).count() > 1 {
            let name = run.dir.file_name().map_or_else(
                || run.dir.display().to_string(),
                |n| n.to_string_lossy().into_owned(),
            );
            run.label = format!("{} ({name})", run.label);
        }
    }
}

/// Every key of `cfg` and its value as the configuration file writes it, in file order.
fn settings(cfg: &Config) -> Result<Vec<(String, String)>> {
    let table = toml::Table::try_from(cfg)?;
    Ok(Config::keys()
        .iter()
        .map(|k| {
            let v = crate::config::value_in(&table, &k.key).expect("every key has a value");
            (k.key.clone(), v.to_string())
        })
        .collect())
}

/// Warns when the runs ran different models, or a model other than the one found now.
fn warn_models(runs: &[Run]) {
    for r in runs {
        if r.model_hash != runs[0].model_hash {
            eprintln!(
                "fipm: warning: {} ran model {} (hash {}), {} ran {} (hash {}): the runs differ in their robot too",
                runs[0].dir.display(),
                runs[0].model,
                runs[0].model_hash,
                r.dir.display(),
                r.model,
                r.model_hash
            );
        }
        let file = r
            .scenario
            .parse::<&'static Scenario>()
            .map(|k| k.model_file)
            .unwrap_or(models::BIPED);
        if let Ok(here) = models::find(file).and_then(|p| Ok((models::content_hash(&p)?, p)))
            && here.0 != r.model_hash
        {
            eprintln!(
                "fipm: warning: {} ran model {} (hash {}); the model found now, {}, differs (hash {})",
                r.dir.display(),
                r.model,
                r.model_hash,
                here.1.display(),
                here.0
            );
        }
    }
}

/// Writes `out/metrics.csv` and `metrics.md` (a row per metric, a column per run),
/// `runs.csv` (each run's label, folder, mode, scenario, fall, model, the differing keys it
/// reads, its disturbance's time, the differing keys it does not read, and where its v_d is
/// from) and
/// `overlay.csv` (every run's [`OVERLAY_COLUMNS`] and [`DESIRED_COLUMNS`], labelled).
pub fn write(runs: &[Run], out: &Path) -> Result<()> {
    write_metrics(runs, out)?;
    let sources = write_overlay(runs, out)?;
    write_runs(runs, &sources, out)
}

fn write_metrics(runs: &[Run], out: &Path) -> Result<()> {
    let mut names: Vec<String> = Vec::new();
    for r in runs {
        for (m, _) in &r.metrics {
            if !names.contains(m) {
                names.push(m.clone());
            }
        }
    }
    let mut rows: Vec<(String, Vec<String>)> = vec![
        (
            "fell".into(),
            runs.iter()
                .map(|r| if r.fell { "1" } else { "0" }.to_string())
                .collect(),
        ),
        (
            "fall_time".into(),
            runs.iter().map(|r| cell(r.fall_time)).collect(),
        ),
    ];
    for n in &names {
        rows.push((
            n.clone(),
            runs.iter()
                .map(|r| cell(r.metrics.iter().find(|(m, _)| m == n).and_then(|(_, v)| *v)))
                .collect(),
        ));
    }
    let mut csv = CsvFile::create(out, "metrics.csv")?;
    csv.record(std::iter::once("metric").chain(runs.iter().map(|r| r.label.as_str())))?;
    for (n, cells) in &rows {
        csv.record(std::iter::once(n.as_str()).chain(cells.iter().map(String::as_str)))?;
    }
    csv.commit()?;
    let mut md = format!(
        "| metric | unit | {} |\n|---|---|{}\n",
        runs.iter()
            .map(|r| r.label.replace('|', "/"))
            .collect::<Vec<_>>()
            .join(" | "),
        "---|".repeat(runs.len())
    );
    for (n, cells) in &rows {
        let cells: Vec<&str> = cells
            .iter()
            .map(|c| if c.is_empty() { "-" } else { c.as_str() })
            .collect();
        let unit = metrics::unit(n).unwrap_or("");
        md.push_str(&format!("| {n} | {unit} | {} |\n", cells.join(" | ")));
    }
    write_text(out, "metrics.md", &md)?;
    Ok(())
}

fn write_runs(runs: &[Run], sources: &[VdSource], out: &Path) -> Result<()> {
    let mut csv = CsvFile::create(out, "runs.csv")?;
    csv.record([
        "label",
        "folder",
        "mode",
        "scenario",
        "fell",
        "fall_time",
        "model",
        "model_hash",
        "differing",
        "disturbance_time",
        "not_read",
        "v_d_from",
    ])?;
    let pairs = |p: &[(String, String)]| {
        p.iter()
            .map(|(k, v)| format!("{k}={v}"))
            .collect::<Vec<_>>()
            .join("; ")
    };
    for (r, from) in runs.iter().zip(sources) {
        csv.record([
            r.label.as_str(),
            &r.dir.display().to_string(),
            &r.mode,
            &r.scenario,
            if r.fell { "1" } else { "0" },
            &cell(r.fall_time),
            &r.model,
            &r.model_hash,
            &pairs(&r.differing),
            &cell(r.disturbance_time),
            &pairs(&r.not_read),
            from.word(),
        ])?;
    }
    csv.commit()?;
    Ok(())
}

/// Where a run's v_d in `overlay.csv` is from.
#[derive(Debug, Clone, Copy)]
enum VdSource {
    /// Its trace's `vx_des`, which its controller logged.
    Trace,
    /// Its scenario's own profile: its controller logs no v_d, and a run folder does not
    /// keep a `--profile` file.
    Scenario,
}

impl VdSource {
    fn word(self) -> &'static str {
        match self {
            VdSource::Trace => "trace",
            VdSource::Scenario => "scenario",
        }
    }
}

/// Writes `overlay.csv`; returns where each run's v_d came from.
fn write_overlay(runs: &[Run], out: &Path) -> Result<Vec<VdSource>> {
    let mut csv = CsvFile::create(out, "overlay.csv")?;
    csv.record(
        std::iter::once("label")
            .chain(OVERLAY_COLUMNS)
            .chain(DESIRED_COLUMNS),
    )?;
    let mut sources = Vec::new();
    for r in runs {
        let path = RunFolder::new(&r.dir).file(RunFolder::TRACE);
        let mut trace = csv::Reader::from_path(&path)
            .with_context(|| format!("cannot read {}", path.display()))?;
        let head = trace.headers()?.clone();
        let cols: Vec<usize> = OVERLAY_COLUMNS
            .iter()
            .map(|c| {
                head.iter()
                    .position(|h| h == *c)
                    .with_context(|| format!("{} has no column {c}", path.display()))
            })
            .collect::<Result<_>>()?;
        let logged = head.iter().position(|h| h == VX_DES);
        let profile = match logged {
            Some(_) => None,
            None => {
                let own = r
                    .scenario
                    .parse::<&'static Scenario>()
                    .map_or_else(|_| Profile::zero(), |s| (s.profile)());
                eprintln!(
                    "fipm: note: {} logs no {VX_DES} (its controller's v_d): its v_d and desired displacement are its scenario's own profile's (a run's folder does not keep a --profile file)",
                    r.dir.display()
                );
                Some(own)
            }
        };
        sources.push(if logged.is_some() {
            VdSource::Trace
        } else {
            VdSource::Scenario
        });
        let t_col = cols[0];
        let mut x_des = 0.0;
        let (mut vd_text, mut x_text) = (Vec::new(), Vec::new());
        for row in trace.records() {
            let row = row.with_context(|| format!("corrupt {}", path.display()))?;
            let number = |i: usize| {
                row[i]
                    .parse::<f64>()
                    .with_context(|| format!("{}: {:?} is not a number", path.display(), &row[i]))
            };
            let v_d = match (logged, &profile) {
                (Some(i), _) => number(i)?,
                (None, Some(p)) => p.at(number(t_col)?),
                (None, None) => unreachable!("a profile when no v_d is logged"),
            };
            // As the walking metrics sum it: each tick adds its v_d over one control period.
            x_des += v_d * CONTROL_PERIOD;
            vd_text.clear();
            x_text.clear();
            write_fixed(&mut vd_text, v_d, 4);
            write_fixed(&mut x_text, x_des, 5);
            let desired = [
                std::str::from_utf8(&vd_text).expect("ascii"),
                std::str::from_utf8(&x_text).expect("ascii"),
            ];
            csv.record(
                std::iter::once(r.label.as_str())
                    .chain(cols.iter().map(|&i| &row[i]))
                    .chain(desired),
            )?;
        }
    }
    csv.commit()?;
    Ok(sources)
}

/// `fipm compare`'s report once `dir` is written: its table on `out`, and its lines.
pub fn report(dir: &Path, out: &mut dyn std::io::Write) -> Result<()> {
    // Drawn by scripts/plot_compare.py, not by fipm: left alone, but said to be stale.
    if dir.join(PLOT_FILE).exists() {
        eprintln!(
            "fipm: {} is from the earlier overlay; redraw it with scripts/plot_compare.py {}",
            dir.join(PLOT_FILE).display(),
            dir.display()
        );
    }
    write!(out, "{}", std::fs::read_to_string(dir.join("metrics.md"))?)?;
    eprintln!(
        "fipm: wrote {}; draw the overlay with scripts/plot_compare.py {}",
        dir.display(),
        dir.display()
    );
    Ok(())
}

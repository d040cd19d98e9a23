//! A study folder's files: `study-spec.json` (what it runs, written first, and the claim on
//! the folder), `runs/` (one record per run), `results.csv`, the search's and the
//! optimiser's tables, and `study.json` (written last). [`super::driver`] runs the study
//! that fills them.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use serde::{Deserialize, Serialize};

use crate::precision::{cell, exact, round_significant};
use crate::trace::{CsvFile, write_json, write_text};

use super::exec::{Counts, Executor, Outcome};
use super::optimize;
use super::plan::Point;
use super::search;
use super::spec::{Optimize, Search, Shard, Study};

pub(super) const SPEC_FILE: &str = "study-spec.json";

/// `study-spec.json`: the study a folder holds, so a resume or a merge can check it.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub(super) struct SpecFile {
    /// Digest of the study, its inputs and fipm's defaults.
    pub(super) digest: String,
    /// Which shard the folder holds.
    pub(super) shard: Shard,
    /// The study.
    pub(super) study: Study,
    /// What it reads besides its file.
    pub(super) inputs: Inputs,
}

/// What a study reads besides its file, by content: a resume with an edited model or
/// profile is another study.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub(super) struct Inputs {
    /// The model files the runs load (`--model`, else the model file of every scenario the
    /// study runs: its own and its objective's), with their includes: content hash.
    models: String,
    /// The study's profile file: content hash.
    profile: Option<String>,
    /// Each mode's configuration file (`configs`): content hash.
    #[serde(default)]
    configs: std::collections::BTreeMap<String, String>,
    /// Each objective scenario's profile file (`[optimize] profiles`): content hash, so an
    /// edited profile is another study, as the study's own is.
    #[serde(default, skip_serializing_if = "std::collections::BTreeMap::is_empty")]
    profiles: std::collections::BTreeMap<String, String>,
    /// fipm's built-in configuration (every default, each mode's own `[walk.MODE]` values
    /// among them): content hash. A run's key names only what the study sets, so a changed
    /// default is another study, never a reuse of records made under the old one.
    #[serde(default)]
    defaults: String,
    /// The build that runs it: [`crate::hash::executable`], the executable's content hash
    /// (empty in a folder of a fipm that did not record it). Records of one build are never
    /// reused by another: code changed between two runs (a controller's, a user's own) would
    /// otherwise mix two programs' results in one results.csv.
    #[serde(default)]
    pub(super) build: String,
}

impl Inputs {
    pub(super) fn of(study: &Study, model: Option<&Path>) -> Result<Self> {
        use crate::experiment::models;
        let files = match model {
            Some(m) => vec![m.to_path_buf()],
            None => {
                // Each scenario's own file: a scenario of one's own may load another.
                let mut names = vec![study.scenario.model_file];
                if let super::spec::Method::Optimize(o) = &study.method {
                    names.extend(
                        o.objective
                            .terms(study.scenario)?
                            .iter()
                            .map(|t| t.scenario.model_file),
                    );
                }
                let mut seen = BTreeSet::new();
                names.retain(|n| seen.insert(*n));
                names.into_iter().map(models::find).collect::<Result<_>>()?
            }
        };
        let hashes: Result<Vec<String>> = files.iter().map(|f| models::content_hash(f)).collect();
        // A file the runs read, by its content, for the study key that names it.
        let hash = |path: &Path, key: String| -> Result<String> {
            let bytes = std::fs::read(path)
                .with_context(|| format!("{key}: cannot read {}", path.display()))?;
            Ok(crate::hash::hex(&bytes))
        };
        let profile = match &study.profile {
            Some(p) => Some(hash(p, "profile".into())?),
            None => None,
        };
        let mut configs = std::collections::BTreeMap::new();
        for (mode, path) in &study.configs {
            configs.insert(mode.clone(), hash(path, format!("configs.{mode}"))?);
        }
        let mut profiles = std::collections::BTreeMap::new();
        if let super::spec::Method::Optimize(o) = &study.method {
            for (scenario, path) in &o.profiles {
                let key = format!("[optimize] profiles {scenario:?}");
                profiles.insert(scenario.clone(), hash(path, key)?);
            }
        }
        Ok(Inputs {
            models: hashes?.join("+"),
            profile,
            configs,
            profiles,
            defaults: crate::hash::hex(crate::config::Config::default().to_toml().as_bytes()),
            build: crate::hash::executable().to_string(),
        })
    }

    /// The study's digest with these inputs: equal for every shard of one study.
    pub(super) fn digest(&self, study: &Study) -> String {
        let text = format!(
            "{}{}",
            study.digest(),
            serde_json::to_string(self).expect("inputs serialize")
        );
        crate::hash::hex(text.as_bytes())
    }
}

/// `study.json`.
#[derive(Debug, Serialize)]
pub struct StudyReport {
    /// The study file's digest (equal for every shard of one study).
    pub digest: String,
    /// The study as resolved.
    pub study: Study,
    /// This folder's part.
    pub shard: Shard,
    /// fipm's version.
    pub fipm_version: &'static str,
    /// MuJoCo's version (e.g. 222).
    pub mujoco_version: i32,
    /// Rows of results.csv.
    pub rows: usize,
    /// Runs simulated now, reused from records, failed with an error.
    pub counts: Counts,
    /// Threads used.
    pub threads: usize,
    /// Wall time of this command, s.
    pub wall_time: f64,
    /// Physics steps simulated per second of wall time, per thread.
    pub physics_steps_per_second_per_thread: f64,
    /// `fipm bench --study` only: this study's speed against bare `mj_step`, on one thread
    /// and on two.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub throughput: Option<Throughput>,
}

/// A study's speed, physics steps per second of wall time (`fipm bench --study`,
/// [`super::bench`]).
#[derive(Debug, Clone, Copy, Serialize)]
pub struct Throughput {
    /// Runs in the study.
    pub runs: usize,
    /// Physics steps the study simulates.
    pub physics_steps: u64,
    /// Bare `mj_step` replaying every run, steps/s.
    pub bare_steps_per_s: f64,
    /// The study on one thread beside the replays, steps/s: its wall time less the replays'
    /// (their `mj_step` calls, their set-up, and their copying of the inputs and checks).
    pub one_thread_steps_per_s: f64,
    /// `one_thread_steps_per_s / bare_steps_per_s`.
    pub one_thread_ratio: f64,
    /// The study alone on one thread, every run from tick 0, steps/s, in the fastest of 3
    /// rounds.
    pub one_thread_plain_steps_per_s: f64,
    /// The study alone on two threads, every run from tick 0, steps/s, in the fastest of 3
    /// rounds (alternating with the one-thread ones).
    pub two_threads_steps_per_s: f64,
    /// `two_threads_steps_per_s / one_thread_plain_steps_per_s`.
    pub two_thread_speedup: f64,
    /// Physics steps the study simulates as `fipm study run` runs it, its runs that share
    /// their beginning going on from a state saved there.
    pub branched_physics_steps: u64,
    /// Runs that went on from a saved beginning.
    pub branched_runs: u64,
    /// The share of `physics_steps` branching did not simulate.
    pub physics_steps_saved_share: f64,
    /// The branched study on one thread, its fastest wall time of 3 rounds, s.
    pub one_thread_branched_wall_time: f64,
    /// The study with every run from tick 0 on one thread, its fastest wall time, s.
    pub one_thread_unbranched_wall_time: f64,
    /// `one_thread_branched_wall_time / one_thread_unbranched_wall_time`.
    pub branched_wall_ratio: f64,
    /// Runs whose replay left the run's trajectory (the dumbbell's hold moves the state
    /// itself): their bare time is of other physics, so the ratio is approximate if not 0.
    pub replay_diverged: usize,
}

/// Makes `dir` this study's: new, empty, or holding the same study and shard (a resume).
pub(super) fn claim(dir: &Path, spec: &SpecFile) -> Result<()> {
    let path = dir.join(SPEC_FILE);
    if dir.exists() {
        match std::fs::read_to_string(&path) {
            Ok(text) => {
                let old: SpecFile = serde_json::from_str(&text)
                    .with_context(|| format!("corrupt {}", path.display()))?;
                if old.inputs.build != spec.inputs.build {
                    bail!(
                        "{} holds records of another build of fipm (executable {}; this one is {}): records made by other code are never reused; pick a new --out, or give --restart to start the study over in it",
                        dir.display(),
                        if old.inputs.build.is_empty() {
                            "not recorded: an older fipm"
                        } else {
                            &old.inputs.build
                        },
                        spec.inputs.build
                    );
                }
                if old.digest != spec.digest || old.shard != spec.shard {
                    bail!(
                        "{} holds another study or shard (its file, inputs, model or fipm's defaults differ); pick another --out, or give --restart to start the study over in it",
                        dir.display()
                    );
                }
                eprintln!("study: resuming in {}", dir.display());
                return Ok(());
            }
            Err(_) => {
                // A study stopped before its spec was written leaves only unfinished files.
                for e in std::fs::read_dir(dir)
                    .with_context(|| format!("cannot list {}", dir.display()))?
                {
                    let name = e?.file_name().to_string_lossy().into_owned();
                    if crate::trace::is_partial(&name) {
                        let _ = std::fs::remove_file(dir.join(&name));
                    } else if name != crate::trace::LOCK && name != crate::trace::MANIFEST {
                        bail!(
                            "output folder {} holds files that are not a study's (e.g. {name}); pick an empty or new --out folder",
                            dir.display()
                        );
                    }
                }
            }
        }
    }
    crate::trace::prepare_out_dir(dir)?;
    write_json(dir, SPEC_FILE, spec)?;
    Ok(())
}

/// What a study folder holds against the study a run would put there
/// ([`super::driver::status`], `fipm study status`).
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Status {
    /// Nothing yet (no folder, an empty one, or a study's unfinished files only): it starts.
    New,
    /// This study, by this build, unfinished: it resumes from the runs recorded.
    Resumes,
    /// This study, by this build, finished: a run reuses every record and rewrites the same
    /// results.
    Complete,
    /// A study another build of fipm (another executable) made: its records are never
    /// reused; `--restart` starts it over. The executable's hash it recorded (empty: an
    /// older fipm's).
    OtherBuild(String),
    /// Another study or shard (its file, inputs, model or fipm's defaults differ): `--restart`
    /// starts it over.
    OtherStudy,
    /// Files that are not a study's, such as this one: a run refuses the folder, and
    /// `--restart` removes nothing of it.
    Foreign(String),
}

impl Status {
    /// Its word, first on `fipm study status`'s line: new, resumes, complete, other-build,
    /// other-study or foreign.
    pub fn word(&self) -> &'static str {
        match self {
            Status::New => "new",
            Status::Resumes => "resumes",
            Status::Complete => "complete",
            Status::OtherBuild(_) => "other-build",
            Status::OtherStudy => "other-study",
            Status::Foreign(_) => "foreign",
        }
    }

    /// Whether the study must start over (`--restart`) to run in its folder.
    pub fn starts_over(&self) -> bool {
        matches!(self, Status::OtherBuild(_) | Status::OtherStudy)
    }
}

impl std::fmt::Display for Status {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let this = crate::hash::executable();
        match self {
            Status::New => write!(f, "new: nothing of it yet, it starts"),
            Status::Resumes => write!(f, "resumes: this study by this build, unfinished"),
            Status::Complete => write!(
                f,
                "complete: this study by this build, finished (a run rewrites the same results)"
            ),
            Status::OtherBuild(b) => write!(
                f,
                "other-build: another build of fipm made it (executable {}; this one is {this}): it must start over (--restart)",
                if b.is_empty() {
                    "not recorded: an older fipm"
                } else {
                    b
                }
            ),
            Status::OtherStudy => write!(
                f,
                "other-study: it holds another study or shard (its file, inputs, model or fipm's defaults differ): it must start over (--restart)"
            ),
            Status::Foreign(name) => write!(
                f,
                "foreign: it holds files that are not a study's (e.g. {name}): fipm neither runs nor removes anything there"
            ),
        }
    }
}

/// What `dir` holds against `spec` ([`claim`]'s checks, without writing).
pub(super) fn status(dir: &Path, spec: &SpecFile) -> Result<Status> {
    if !dir.exists() {
        return Ok(Status::New);
    }
    let path = dir.join(SPEC_FILE);
    let Ok(text) = std::fs::read_to_string(&path) else {
        for e in std::fs::read_dir(dir).with_context(|| format!("cannot list {}", dir.display()))? {
            let name = e?.file_name().to_string_lossy().into_owned();
            if !crate::trace::is_partial(&name)
                && name != crate::trace::LOCK
                && name != crate::trace::MANIFEST
            {
                return Ok(Status::Foreign(name));
            }
        }
        return Ok(Status::New);
    };
    let old: SpecFile =
        serde_json::from_str(&text).with_context(|| format!("corrupt {}", path.display()))?;
    if old.inputs.build != spec.inputs.build {
        return Ok(Status::OtherBuild(old.inputs.build));
    }
    if old.digest != spec.digest || old.shard != spec.shard {
        return Ok(Status::OtherStudy);
    }
    // study.json is written last, when every run is recorded and results.csv assembled.
    let report: Option<serde_json::Value> = std::fs::read_to_string(dir.join("study.json"))
        .ok()
        .and_then(|t| serde_json::from_str(&t).ok());
    let done = report.is_some_and(|r| r["digest"] == spec.digest.as_str())
        && dir.join("results.csv").is_file();
    Ok(if done {
        Status::Complete
    } else {
        Status::Resumes
    })
}

/// What a study writes in its folder: removed by [`restart`], and nothing else is.
const STUDY_FILES: [&str; 6] = [
    SPEC_FILE,
    "study.json",
    "results.csv",
    "survival.csv",
    "runs",
    "traces",
];

/// Empties `dir` of a study's files (`--restart`), so the study starts over in it: the
/// names a study writes ([`STUDY_FILES`], `tuned-MODE.toml`) and fipm's unfinished files;
/// a user's other files stay (and the claim then refuses them, naming one). A folder that
/// holds no study is left alone. Returns how many names went.
pub(super) fn restart(dir: &Path) -> Result<usize> {
    if !dir.join(SPEC_FILE).is_file() {
        return Ok(0);
    }
    let mut gone = 0;
    for e in std::fs::read_dir(dir).with_context(|| format!("cannot list {}", dir.display()))? {
        let e = e?;
        let name = e.file_name().to_string_lossy().into_owned();
        let tuned = name.starts_with("tuned-") && name.ends_with(".toml");
        if !(STUDY_FILES.contains(&name.as_str()) || tuned || crate::trace::is_partial(&name)) {
            continue;
        }
        let path = e.path();
        let removed = if e.file_type()?.is_dir() {
            std::fs::remove_dir_all(&path)
        } else {
            std::fs::remove_file(&path)
        };
        removed.with_context(|| format!("--restart: cannot remove {}", path.display()))?;
        gone += 1;
    }
    Ok(gone)
}

/// Metric columns: every metric any outcome has, in order of first appearance.
fn metric_columns(outcomes: impl Iterator<Item = Result<Outcome>>) -> Result<Vec<String>> {
    let mut seen = BTreeSet::new();
    let mut cols = Vec::new();
    for o in outcomes {
        for (k, _) in o?.metrics {
            if seen.insert(k.clone()) {
                cols.push(k);
            }
        }
    }
    Ok(cols)
}

fn axis_names(points: &[Point]) -> Vec<String> {
    points
        .first()
        .map(|p| p.axes.iter().map(|a| a.0.clone()).collect())
        .unwrap_or_default()
}

/// results.csv of a grid or random study, streamed from the records (two passes: the
/// metric columns, then the rows), so memory does not grow with the number of runs.
pub(super) fn write_runs(
    dir: &Path,
    study: &Study,
    points: &[Point],
    ex: &Executor,
) -> Result<(usize, usize)> {
    let outcome = |p: &Point| ex.reread(&p.key(study, &[]));
    let axes = axis_names(points);
    let metrics = metric_columns(points.iter().map(outcome))?;
    let random = study.random().is_some();
    let mut csv = CsvFile::create(dir, "results.csv")?;
    let mut header = vec!["mode".to_string()];
    if random {
        header.push("sample".into());
    }
    header.extend(axes.iter().cloned());
    // `run`: the record's name, runs/<run>.json (and traces/<run>/ with --traces).
    header.extend(["fell", "fall_time", "error", "run"].map(String::from));
    header.extend(metrics.iter().cloned());
    csv.record(&header)?;
    let mut fell = 0;
    for p in points {
        let o = outcome(p)?;
        fell += o.fell as usize;
        let mut row = vec![p.mode.clone()];
        if random {
            row.push(p.sample.map_or(String::new(), |s| s.to_string()));
        }
        row.extend(p.axes.iter().map(|a| a.1.clone()));
        row.push((o.fell as u8).to_string());
        row.push(cell(o.fall_time));
        row.push(o.error.clone().unwrap_or_default());
        row.push(p.key(study, &[]).id());
        row.extend(metrics.iter().map(|m| cell(o.metric(m))));
        csv.record(&row)?;
    }
    csv.commit()?;
    Ok((points.len(), fell))
}

pub(super) fn write_cells(dir: &Path, s: &Search, cells: &[search::Cell]) -> Result<usize> {
    let points: Vec<Point> = cells.iter().map(|c| c.point.clone()).collect();
    let axes = axis_names(&points);
    let mut csv = CsvFile::create(dir, "results.csv")?;
    let mut header = vec!["mode".to_string()];
    header.extend(axes.iter().cloned());
    header.extend(
        [
            "key",
            "sign",
            "limit",
            "bracket",
            "robust_limit",
            "first_fall",
        ]
        .map(String::from),
    );
    let curves = s.survival.is_some();
    if curves {
        header.extend(["survival_50", "survival_50_lo", "survival_50_hi"].map(String::from));
    }
    header.push("runs".into());
    csv.record(&header)?;
    for c in cells {
        let mut row = vec![c.point.mode.clone()];
        row.extend(c.point.axes.iter().map(|a| a.1.clone()));
        row.push(s.key.clone());
        row.push(format!("{}", s.sign));
        row.push(exact(c.limit));
        row.push(exact(c.bracket));
        row.push(exact(c.robust));
        row.push(exact(c.first_fall));
        if curves {
            let half = search::half_value(&c.survival);
            row.push(cell(half.map(|h| h.0)));
            row.push(exact(half.and_then(|h| h.1)));
            row.push(exact(half.and_then(|h| h.2)));
        }
        row.push(c.runs.to_string());
        csv.record(&row)?;
    }
    csv.commit()?;
    if curves {
        write_survival(dir, &axes, cells)?;
    }
    Ok(cells.len())
}

/// survival.csv: a row per cell and level of the survival curves.
pub(super) fn write_survival(dir: &Path, axes: &[String], cells: &[search::Cell]) -> Result<()> {
    let mut csv = CsvFile::create(dir, "survival.csv")?;
    let mut header = vec!["mode".to_string()];
    header.extend(axes.iter().cloned());
    header.extend(["value", "samples", "survived", "rate", "rate_lo", "rate_hi"].map(String::from));
    csv.record(&header)?;
    for c in cells {
        for l in &c.survival {
            let (lo, hi) = l.interval();
            let mut row = vec![c.point.mode.clone()];
            row.extend(c.point.axes.iter().map(|a| a.1.clone()));
            row.push(exact(Some(l.value)));
            row.push(l.samples.to_string());
            row.push(l.survived.to_string());
            row.extend([l.rate(), lo, hi].map(|x| cell(Some(x))));
            csv.record(&row)?;
        }
    }
    csv.commit()?;
    Ok(())
}

pub(super) fn write_candidates(
    dir: &Path,
    study: &Study,
    o: &Optimize,
    cands: &[optimize::Candidate],
) -> Result<usize> {
    let terms = o.objective.terms(study.scenario)?;
    let mut csv = CsvFile::create(dir, "results.csv")?;
    // The descent a candidate belongs to, where the search restarts (without restarts, every
    // candidate's is 0 and the column would only say so).
    let restarts = o.restart_after.is_some();
    let mut header = vec!["mode".to_string(), "generation".into()];
    if restarts {
        header.push("descent".into());
    }
    header.push("candidate".into());
    header.extend(o.keys.keys().cloned());
    header.push("cost".into());
    header.push("fell".into());
    header.extend(terms.iter().map(|t| format!("{}.{}", t.scenario, t.metric)));
    csv.record(&header)?;
    for c in cands {
        let mut row = vec![c.mode.clone(), c.generation.to_string()];
        if restarts {
            row.push(c.descent.to_string());
        }
        row.push(c.index.to_string());
        row.extend(c.values.iter().map(|v| format!("{}", v.1)));
        row.push(cell(Some(c.cost)));
        row.push((c.fell as u8).to_string());
        row.extend(c.terms.iter().map(|t| cell(*t)));
        csv.record(&row)?;
    }
    csv.commit()?;
    Ok(cands.len())
}

/// `DIR/tuned-MODE.toml`: the best candidate as a configuration file for `--config`.
pub(super) fn write_tuned(
    dir: &Path,
    study: &Study,
    o: &Optimize,
    best: &optimize::Candidate,
    defaults_cost: f64,
) -> Result<PathBuf> {
    let mut table = toml::Table::new();
    for (k, v) in &best.values {
        let (s, f) = k.split_once('.').expect("a config key");
        table
            .entry(s.to_string())
            .or_insert_with(|| toml::Value::Table(toml::Table::new()))
            .as_table_mut()
            .expect("section")
            .insert(f.to_string(), toml::Value::Float(*v));
    }
    let terms = o.objective.terms(study.scenario)?;
    let objective: Vec<String> = terms.iter().map(|t| t.describe()).collect();
    let text = format!(
        "# {} gains tuned by `fipm study run` (cross-entropy method, seed {}, {} candidates{}{}):\n\
         # cost {} against {} at the defaults; cost = {} (a fall costs {}).\n{}",
        best.mode.to_uppercase(),
        o.seed,
        o.budget,
        o.population
            .map(|p| format!(", {p} a generation"))
            .unwrap_or_default(),
        o.restart_after
            .map(|g| format!(", restarts after {g} generations without a gain"))
            .unwrap_or_default(),
        round_significant(best.cost, 4),
        round_significant(defaults_cost, 4),
        objective.join(" + "),
        optimize::FALL_COST,
        toml::to_string(&table)?
    );
    write_text(dir, &format!("tuned-{}.toml", best.mode), &text)
}

/// The spec the shard folders share, once each is checked: its own digest recomputed (not
/// trusted), finished, of one study, and together shards 1..N each once.
pub(super) fn shard_spec(shards: &[PathBuf]) -> Result<SpecFile> {
    if shards.is_empty() {
        bail!("give the shard folders to merge");
    }
    let mut specs = Vec::new();
    for d in shards {
        let path = d.join(SPEC_FILE);
        let text = std::fs::read_to_string(&path)
            .with_context(|| format!("{} is not a study folder (no {SPEC_FILE})", d.display()))?;
        let spec: SpecFile =
            serde_json::from_str(&text).with_context(|| format!("corrupt {}", path.display()))?;
        // The digest is recomputed, not trusted: a spec edited after the run (a cut grid
        // under the old digest) is not the study its records ran.
        let recomputed = spec.inputs.digest(&spec.study);
        if recomputed != spec.digest {
            bail!(
                "{} does not match its own digest {} (the study in it digests to {recomputed}): it was edited; rerun that shard",
                path.display(),
                spec.digest
            );
        }
        if !d.join("study.json").exists() {
            bail!(
                "{} is unfinished (no study.json); resume it with fipm study run first",
                d.display()
            );
        }
        specs.push(spec);
    }
    let first = &specs[0];
    for (d, s) in shards.iter().zip(&specs) {
        if s.digest != first.digest {
            bail!(
                "{} is a shard of another study than {} (digests {} and {})",
                d.display(),
                shards[0].display(),
                s.digest,
                first.digest
            );
        }
        if s.shard.count != first.shard.count {
            bail!(
                "{} was cut into {} shards, {} into {}",
                d.display(),
                s.shard.count,
                shards[0].display(),
                first.shard.count
            );
        }
    }
    let mut have: Vec<u32> = specs.iter().map(|s| s.shard.index).collect();
    have.sort();
    let want: Vec<u32> = (1..=first.shard.count).collect();
    if have != want {
        bail!(
            "the shards given are {:?} of {}: merge each of 1..{} exactly once",
            have,
            first.shard.count,
            first.shard.count
        );
    }
    Ok(specs.swap_remove(0))
}

/// Copies the run records of shard folder `d` into `runs`, each checked to be intact and a
/// run of `study`.
pub(super) fn copy_records(d: &Path, runs: &Path, study: &Study) -> Result<()> {
    for e in std::fs::read_dir(d.join("runs"))
        .with_context(|| format!("cannot list {}/runs", d.display()))?
    {
        let e = e?;
        let name = e.file_name();
        let plain = !name.to_string_lossy().starts_with('.');
        if plain && name.to_string_lossy().ends_with(".json") {
            super::exec::check_record(&e.path(), study)?;
            // As every output: beside it first, never through a link planted at the name.
            let name = name.to_string_lossy();
            let (guard, mut file) = crate::trace::AtomicFile::create(runs, &name)?;
            let ctx = || format!("cannot copy {}", e.path().display());
            let mut from = std::fs::File::open(e.path()).with_context(ctx)?;
            std::io::copy(&mut from, &mut file).with_context(ctx)?;
            guard.commit(file)?;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::experiment::scenario::Scenario;

    /// A scenario of one's own on another model file (the robot without its floor).
    static ON_ROBOT_XML: Scenario = Scenario {
        model_file: "robot.xml",
        ..*Scenario::WALK
    };

    #[test]
    fn the_identity_hashes_the_model_file_of_every_scenario_a_study_runs() {
        let dir = std::env::temp_dir().join(format!("fipm-inputs-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let file = dir.join("s.toml");
        std::fs::write(&file, "scenario = \"walk\"\nmodes = [\"fipm\"]\n").unwrap();
        let walk = Study::load(&file).unwrap();
        let mut own = walk.clone();
        own.scenario = &ON_ROBOT_XML;
        let (a, b) = (
            Inputs::of(&walk, None).unwrap(),
            Inputs::of(&own, None).unwrap(),
        );
        assert_ne!(
            a.models, b.models,
            "robot.xml's runs would reuse biped.xml's records"
        );
        assert_eq!(a.build, crate::hash::executable());
        assert_eq!(a.build.len(), 16, "{}", a.build);
        std::fs::remove_dir_all(dir).unwrap();
    }
}

//! Runs executed once each: a run is named by what it runs, recorded when it ends, and never
//! run again for the same study folder.

use std::collections::HashMap;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use anyhow::{Context, Result, bail};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::config::Config;
use crate::experiment::models;
use crate::experiment::observe::Observer;
use crate::experiment::perturb;
use crate::experiment::registry::Registry;
use crate::experiment::replay::BareReplay;
use crate::experiment::scenario::{self, Branch, Branches, ModelSource, RunOptions, Scenario};
use crate::mujoco::Model;
use crate::precision::{JSON_DIGITS, round_significant};
use crate::profile::Profile;
use crate::trace::write_json;

/// A compiled scene's identity: its scenario, model file and [`Scenario::scene_key`].
type SceneKey = (&'static Scenario, PathBuf, String);

/// What one run runs: its identity.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunKey {
    /// Scenario.
    pub scenario: &'static Scenario,
    /// ipm or fipm.
    pub mode: String,
    /// Desired-velocity profile file, if not the scenario's.
    pub profile: Option<PathBuf>,
    /// `--set` list, in order (later wins).
    pub sets: Vec<(String, String)>,
}

impl RunKey {
    /// The record's file name: a digest of the key.
    pub fn id(&self) -> String {
        let text = serde_json::to_string(self).expect("key serializes");
        crate::hash::hex(text.as_bytes())
    }
}

/// What a run gave: the summary's numbers, flat.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Outcome {
    /// Whether it fell.
    pub fell: bool,
    /// When, s.
    pub fall_time: Option<f64>,
    /// A MuJoCo error that ended it (divergence), if any: a result too.
    pub error: Option<String>,
    /// Metric name -> value (null where it does not apply), in the summary's order.
    pub metrics: Vec<(String, Option<f64>)>,
    /// Physics steps simulated.
    pub physics_steps: u64,
}

impl Outcome {
    /// The outcome at the resolution its record holds ([`JSON_DIGITS`] significant digits):
    /// what a later command reading the record sees. A study scores this, so a candidate
    /// simulated now and one read back from its record (a resumed or repeated study) cost
    /// the same, bit for bit, and make the same choices.
    fn into_recorded(mut self) -> Self {
        let round = |x: f64| round_significant(x, JSON_DIGITS);
        self.fall_time = self.fall_time.map(round);
        for (_, v) in &mut self.metrics {
            *v = v.map(round);
        }
        self
    }

    /// A metric's value.
    pub fn metric(&self, name: &str) -> Option<f64> {
        self.metrics
            .iter()
            .find(|(k, _)| k == name)
            .and_then(|(_, v)| *v)
    }
}

/// `runs/<id>.json`.
#[derive(Debug, Serialize, Deserialize)]
struct Record {
    key: RunKey,
    outcome: Outcome,
    /// [`checksum`] of the key and the outcome as written: an edited record is refused
    /// (absent in records written before it existed).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    check: Option<String>,
}

/// FNV-1a of the key and outcome at the resolution the record holds them.
fn checksum(key: &RunKey, outcome: &Outcome) -> String {
    let mut v = serde_json::to_value((key, outcome)).expect("a record serializes");
    crate::trace::round_json(&mut v);
    crate::hash::hex(v.to_string().as_bytes())
}

/// Reads the record at `path`, refusing one whose checksum does not match (edited).
fn read_record(path: &Path) -> Result<Option<Record>> {
    let Ok(text) = std::fs::read_to_string(path) else {
        return Ok(None);
    };
    let rec: Record = serde_json::from_str(&text)
        .with_context(|| format!("corrupt run record {}", path.display()))?;
    if let Some(c) = &rec.check
        && *c != checksum(&rec.key, &rec.outcome)
    {
        bail!(
            "run record {} was edited (its checksum does not match its contents); remove it to run it again",
            path.display()
        );
    }
    Ok(Some(rec))
}

/// Checks that the record at `path` is intact and a run of `study` (its scenario, one of
/// its modes, and its fixed settings first): what `merge` copies.
pub fn check_record(path: &Path, study: &super::spec::Study) -> Result<()> {
    let rec =
        read_record(path)?.with_context(|| format!("cannot read run record {}", path.display()))?;
    let k = &rec.key;
    let mut prefix = study.mode_sets(&k.mode).to_vec();
    prefix.extend(study.fixed_sets());
    if k.scenario != study.scenario
        || !study.modes.contains(&k.mode)
        || !k.sets.starts_with(&prefix)
    {
        bail!(
            "run record {} is not a run of this study ({} {} {:?}); remove it",
            path.display(),
            k.scenario,
            k.mode,
            k.sets
        );
    }
    Ok(())
}

/// Where runs write their per-tick files.
#[derive(Debug, Clone)]
pub enum Traces {
    /// Nowhere: a study's cost is the physics.
    None,
    /// `DIR/traces/<id>/`.
    ById,
    /// A folder per run id, given (`fipm sweep`'s `MODE-KEY-VALUE`).
    Named(std::collections::HashMap<String, PathBuf>),
}

/// Runs keys against a study folder's records.
pub struct Executor {
    runs: PathBuf,
    traces: Traces,
    dir: PathBuf,
    model: Option<PathBuf>,
    /// Merging: every run must already be recorded.
    cache_only: bool,
    progress: Progress,
    /// Compiled scenes, by (scenario, model file, stones): loaded once, duplicated per run.
    scenes: Mutex<HashMap<SceneKey, Arc<Model>>>,
    /// The controllers a run's mode names.
    controllers: Registry,
    /// With [`Executor::with_replay`]: what the bare replays beside the runs measured.
    replay: Option<Mutex<ReplayTotals>>,
    /// The runs' shared beginnings; none: every run from tick 0.
    branches: Option<Branches>,
}

/// What bare `mj_step` replays in lock step beside a study's runs measured
/// ([`crate::experiment::replay`]; `fipm bench --study`).
#[derive(Debug, Clone, Copy, Default, Serialize)]
pub struct ReplayTotals {
    /// Time in bare `mj_step` over every run, s.
    pub bare_seconds: f64,
    /// Time making and placing the replays' simulations, s: the bench's cost, not the study's.
    pub setup_seconds: f64,
    /// Time in the replays' own work beside their `mj_step` calls (copying the runs' inputs,
    /// checking the trajectories), s: the bench's cost too.
    pub aside_seconds: f64,
    /// Physics steps replayed.
    pub physics_steps: u64,
    /// Runs whose replay left the run's trajectory (a scenario that moves the state itself,
    /// as the dumbbell's hold does) or failed: their bare time is of other physics.
    pub diverged: usize,
}

/// How the executor went.
#[derive(Debug, Clone, Copy, Default, Serialize)]
pub struct Counts {
    /// Runs simulated now.
    pub simulated: usize,
    /// Runs found already recorded.
    pub reused: usize,
    /// Runs ended by an error (recorded as results).
    pub failed: usize,
    /// Physics steps simulated now (without those branched runs took from a saved state).
    pub physics_steps: u64,
    /// Runs that went on from a beginning another run of the study simulated
    /// ([`crate::experiment::scenario::Branches`]).
    pub branched: u64,
    /// Physics steps those runs did not simulate.
    pub physics_steps_saved: u64,
}

impl Executor {
    /// Records under `dir/runs`; per-tick files as `traces` says.
    pub fn new(dir: &Path, traces: Traces, model: Option<&Path>, cache_only: bool) -> Result<Self> {
        let runs = dir.join("runs");
        crate::outdir::register(&runs)?;
        std::fs::create_dir_all(&runs)
            .with_context(|| format!("cannot create {}", runs.display()))?;
        Ok(Executor {
            runs,
            traces,
            dir: dir.to_path_buf(),
            model: model.map(Path::to_path_buf),
            cache_only,
            progress: Progress::new(),
            scenes: Mutex::new(HashMap::new()),
            controllers: Registry::builtin(),
            replay: None,
            branches: Some(Branches::default()),
        })
    }

    /// Runs every run from tick 0: no shared beginnings (the results are the same bytes;
    /// `fipm study run --no-branch`, and the bench's reference).
    pub fn without_branching(mut self) -> Self {
        self.branches = None;
        self
    }

    /// Replays every run on bare `mj_step` in lock step, for [`Executor::replayed`].
    pub fn with_replay(mut self) -> Self {
        self.replay = Some(Mutex::new(ReplayTotals::default()));
        self
    }

    /// What the replays measured, if [`Executor::with_replay`].
    pub fn replayed(&self) -> Option<ReplayTotals> {
        self.replay
            .as_ref()
            .map(|r| *r.lock().expect("replay lock"))
    }

    /// Runs the modes as `controllers` names them (the built-in ones only, unless told).
    pub fn with_controllers(mut self, controllers: Registry) -> Self {
        self.controllers = controllers;
        self
    }

    /// The counts so far.
    pub fn counts(&self) -> Counts {
        let mut c = self.progress.counts();
        if let Some(b) = &self.branches {
            use std::sync::atomic::Ordering::Relaxed;
            c.branched = b.reused.load(Relaxed);
            c.physics_steps_saved = b.steps_saved.load(Relaxed);
            c.physics_steps -= c.physics_steps_saved;
        }
        c
    }

    /// Announces `n` more runs to come (for the progress and the time left).
    pub fn expect(&self, n: usize) {
        self.progress.add(n);
    }

    /// The outcomes of `keys`, in order; the missing ones simulated in parallel.
    pub fn run_all(&self, keys: &[RunKey]) -> Result<Vec<Outcome>> {
        keys.par_iter().map(|k| self.run(k)).collect()
    }

    /// Makes sure every key of `keys` has a record, in parallel, keeping no outcome in
    /// memory: a study of any size then reads them back one at a time.
    pub fn record_all<K: Fn(usize) -> RunKey + Sync>(&self, n: usize, key: K) -> Result<()> {
        (0..n)
            .into_par_iter()
            .try_for_each(|i| self.run(&key(i)).map(drop))
    }

    /// A recorded run's outcome, if there is a record (an error if it is not this run's).
    fn recorded(&self, key: &RunKey, id: &str) -> Result<Option<Outcome>> {
        let path = self.runs.join(format!("{id}.json"));
        let Some(rec) = read_record(&path)? else {
            return Ok(None);
        };
        if rec.key != *key {
            bail!(
                "run record {} belongs to another run (digest collision); remove it",
                path.display()
            );
        }
        Ok(Some(rec.outcome))
    }

    /// The outcome of a run recorded earlier in this command, without counting it.
    pub fn reread(&self, key: &RunKey) -> Result<Outcome> {
        self.recorded(key, &key.id())?
            .with_context(|| format!("run {} has no record", key.id()))
    }

    /// The outcome of one run: its record, or a simulation recorded now.
    pub fn run(&self, key: &RunKey) -> Result<Outcome> {
        let id = key.id();
        if let Some(o) = self.recorded(key, &id)? {
            self.progress.done(false, true, 0);
            return Ok(o);
        }
        if self.cache_only {
            bail!(
                "run {id} ({} {} {:?}) is in no shard: merge every shard of the study, each finished",
                key.scenario,
                key.mode,
                key.sets
            );
        }
        let outcome = self.simulate(key, &id)?.into_recorded();
        write_json(
            &self.runs,
            &format!("{id}.json"),
            &Record {
                key: key.clone(),
                check: Some(checksum(key, &outcome)),
                outcome: outcome.clone(),
            },
        )?;
        self.progress
            .done(outcome.error.is_some(), false, outcome.physics_steps);
        Ok(outcome)
    }

    /// An executor that records nothing, for [`Executor::check`] before a study claims its
    /// folder.
    pub fn checker(model: Option<&Path>) -> Self {
        Executor {
            runs: PathBuf::new(),
            traces: Traces::None,
            dir: PathBuf::new(),
            model: model.map(Path::to_path_buf),
            cache_only: false,
            progress: Progress::new(),
            scenes: Mutex::new(HashMap::new()),
            controllers: Registry::builtin(),
            replay: None,
            branches: None,
        }
    }

    /// Checks that `key` can run: its profile and configuration load, and with `dry` its
    /// scene compiles and one control tick of it runs, so every name it gives the model
    /// (a pushed body, the trunk) exists. Writes nothing.
    pub fn check(&self, key: &RunKey, dry: bool) -> Result<()> {
        self.config(key)?;
        if dry {
            let mut tick = key.clone();
            tick.sets.push(("sim.duration".into(), "0.001".into()));
            if let Some(e) = self.simulate(&tick, "check")?.error {
                bail!(e);
            }
        }
        Ok(())
    }

    /// The profile and the configuration of a run.
    fn config(&self, key: &RunKey) -> Result<(Profile, Config)> {
        let profile = key.scenario.profile_from(key.profile.as_deref())?;
        let mut sets: Vec<String> = key
            .scenario
            .default_duration(&profile)
            .map(|d| format!("sim.duration={d}"))
            .into_iter()
            .collect();
        sets.extend(key.sets.iter().map(|(k, v)| format!("{k}={v}")));
        Ok((profile, Config::load(None, &sets)?))
    }

    fn simulate(&self, key: &RunKey, id: &str) -> Result<Outcome> {
        let kind = key.scenario;
        let (profile, cfg) = self.config(key)?;
        let path = models::resolve(self.model.as_deref(), kind.model_file)?;
        let scene = self.scene(kind, &path, &cfg)?;
        let configured = kind.configured(&scene, &cfg)?;
        let model = configured.as_ref().unwrap_or(&scene);
        let out = match &self.traces {
            Traces::None => None,
            Traces::ById => Some(self.dir.join("traces").join(id)),
            Traces::Named(names) => names.get(id).map(|n| self.dir.join(n)),
        };
        let make = self.controllers.find(&key.mode)?;
        let physics;
        let mut replay = match &self.replay {
            // The reduced model steps no MuJoCo: nothing to replay beside it.
            Some(_) if kind.task.moves_bodies() => {
                let t0 = Instant::now();
                let error = perturb::simulated_error(&cfg.for_mode(&key.mode)?);
                physics = perturb::physics_model(model, &error)?;
                let bare = BareReplay::placed(kind, model, &physics, &cfg)?;
                Some((bare, t0.elapsed()))
            }
            _ => None,
        };
        let probe = replay.as_mut().map(|(r, _)| r as &mut dyn Observer);
        let opts = RunOptions {
            out: out.as_deref(),
            // The study holds its folder; a run clears only its own files in it.
            out_held: true,
            profile: Some(profile),
            probe,
            model: ModelSource::Loaded(model),
            duration: None,
            // A per-run copy of the model shares its state with no other run.
            branch: configured.is_none().then(|| self.branch_of(key)).flatten(),
            ..Default::default()
        };
        let summary = scenario::run(kind, &key.mode, |r, c, p| make(r, c, p), &cfg, opts)
            .map(|s| to_value(&s));
        if let (Some((r, setup)), Some(totals)) = (replay, &self.replay) {
            let mut t = totals.lock().expect("replay lock");
            t.setup_seconds += setup.as_secs_f64();
            match r.finish() {
                Ok(r) => {
                    t.bare_seconds += r.spent.as_secs_f64();
                    t.aside_seconds += r.aside.as_secs_f64();
                    t.physics_steps += r.steps;
                    t.diverged += r.left_at.is_some() as usize;
                }
                Err(_) => t.diverged += 1,
            }
        }
        match summary {
            Ok(v) => Ok(flatten(&v)),
            // Divergence and MuJoCo warnings are outcomes of the physics, recorded as such;
            // anything else (a file that cannot be written) stops the study.
            Err(e) if e.chain().any(|c| c.is::<crate::mujoco::MjError>()) => Ok(Outcome {
                fell: false,
                fall_time: None,
                error: Some(format!("{e:#}")),
                metrics: Vec::new(),
                physics_steps: 0,
            }),
            Err(e) => Err(e),
        }
    }

    /// Where `key`'s run keeps its beginning: under its identity without the scenario's
    /// late keys, so that runs differing only in those share it.
    fn branch_of(&self, key: &RunKey) -> Option<Branch<'_>> {
        let (cache, point) = (self.branches.as_ref()?, key.scenario.branch?);
        let mut early = key.clone();
        early
            .sets
            .retain(|(k, _)| !point.late.contains(&k.as_str()));
        let model = self.model.as_deref().map(Path::display);
        Some(Branch {
            cache,
            key: format!("{} {:?}", early.id(), model.map(|m| m.to_string())),
        })
    }

    /// The compiled scene for a run, compiled on first use.
    fn scene(&self, kind: &'static Scenario, path: &Path, cfg: &Config) -> Result<Arc<Model>> {
        let key = (kind, path.to_path_buf(), (kind.scene_key)(cfg)?);
        if let Some(m) = self.scenes.lock().expect("scene lock").get(&key) {
            return Ok(m.clone());
        }
        // Compiled outside the lock; two threads may both compile a new scene once.
        let m = Arc::new((kind.scene)(path, cfg)?);
        Ok(self
            .scenes
            .lock()
            .expect("scene lock")
            .entry(key)
            .or_insert(m)
            .clone())
    }

    /// Ends the progress display.
    pub fn finish(&self) {
        self.progress.finish();
    }
}

fn to_value<T: Serialize>(s: &T) -> serde_json::Value {
    serde_json::to_value(s).expect("summary serializes")
}

/// The summary's numbers: metrics, then the disturbance's recovery.
fn flatten(summary: &serde_json::Value) -> Outcome {
    let metrics = crate::experiment::metrics::flat(summary);
    let ticks = summary["ticks"].as_u64().unwrap_or(0);
    let substeps = summary["substeps"].as_u64().unwrap_or(0);
    Outcome {
        fell: summary["fell"].as_bool().unwrap_or(false),
        fall_time: summary["fall_time"].as_f64(),
        error: None,
        metrics,
        physics_steps: ticks * substeps,
    }
}

/// Runs done, failures and the time left: a bar on a terminal, plain lines otherwise.
struct Progress {
    bar: Option<indicatif::ProgressBar>,
    total: AtomicUsize,
    state: Mutex<ProgressState>,
}

#[derive(Default)]
struct ProgressState {
    counts: Counts,
    last_line: Option<Instant>,
    started: Option<Instant>,
}

impl Progress {
    fn new() -> Self {
        let bar = std::io::stderr().is_terminal().then(|| {
            let b = indicatif::ProgressBar::new(0);
            b.set_style(
                indicatif::ProgressStyle::with_template(
                    "study {bar:30} {pos}/{len} runs, {msg} eta {eta}",
                )
                .expect("template"),
            );
            b
        });
        Progress {
            bar,
            total: AtomicUsize::new(0),
            state: Mutex::new(ProgressState::default()),
        }
    }

    fn add(&self, n: usize) {
        let total = self.total.fetch_add(n, Ordering::Relaxed) + n;
        if let Some(b) = &self.bar {
            b.set_length(total as u64);
        }
    }

    fn counts(&self) -> Counts {
        self.state.lock().expect("progress lock").counts
    }

    /// One run finished: reused from its record, or simulated with `steps` physics steps.
    fn done(&self, failed: bool, reused: bool, steps: u64) {
        let mut s = self.state.lock().expect("progress lock");
        s.counts.physics_steps += steps;
        let now = Instant::now();
        s.started.get_or_insert(now);
        if reused {
            s.counts.reused += 1;
        } else {
            s.counts.simulated += 1;
        }
        s.counts.failed += failed as usize;
        let done = s.counts.reused + s.counts.simulated;
        let planned = self.total.load(Ordering::Relaxed);
        // Past the planned count (a search that needs more runs than estimated) the total
        // grows with the runs: a line every 10 s then, not one a run.
        let total = planned.max(done);
        match &self.bar {
            Some(b) => {
                b.set_position(done as u64);
                b.set_message(format!("{} failed,", s.counts.failed));
            }
            None => {
                let due = s
                    .last_line
                    .is_none_or(|t| now.duration_since(t) >= Duration::from_secs(10));
                if due || done == planned {
                    let elapsed = now.duration_since(s.started.expect("set")).as_secs_f64();
                    let fresh = s.counts.simulated.max(1) as f64;
                    let left = elapsed / fresh * (total - done) as f64;
                    eprintln!(
                        "study: {done}/{total} runs ({} reused), {} failed, about {left:.0} s left",
                        s.counts.reused, s.counts.failed
                    );
                    s.last_line = Some(now);
                }
            }
        }
    }

    fn finish(&self) {
        if let Some(b) = &self.bar {
            b.finish_and_clear();
        }
    }
}

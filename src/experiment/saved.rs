//! A run saved between two ticks to a file, to go on from in another process:
//! `fipm run S --save-state-at T` writes `state-<ms>ms.fipm` into its folder, `fipm run S
//! --from FILE` goes on from it, to the same trace rows and summary the run from tick 0
//! gives (`tests/saved_state.rs`).
//!
//! The file: [`MAGIC`], one line of JSON saying who saved what ([`Header`]: scenario,
//! controller, time, configuration, model, fipm's revision; `head -2 FILE` reads it), then
//! the state in postcard's binary form ([`Payload`]: the profile and
//! [`super::runner::LoopState`], every number bit for bit). A state is for the fipm and
//! MuJoCo build that wrote it on a machine of the same word sizes, and for the same
//! compiled model: the model's digest is checked when it is put back.

use std::io::Write;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use serde::{Deserialize, Serialize};

use crate::config::Config;
use crate::controller::CONTROL_PERIOD;
use crate::profile::Profile;

use super::runner::LoopState;
use super::scenario::{Scenario, Task};

/// The first bytes of a state file.
pub const MAGIC: &[u8] = b"fipm saved run, format 1\n";

/// Who saved a state, and of what: the state file's readable part.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Header {
    /// The scenario it was saved in.
    pub scenario: String,
    /// Its task (`stand` or `walk`): a run goes on from it only in a scenario of the same.
    pub task: String,
    /// The controller, by its registry name.
    pub controller: String,
    /// The tick it goes on with (ticks `0..tick` had run).
    pub tick: u64,
    /// That tick's time, s.
    pub t: f64,
    /// The configuration the run had (every key, the controller's own values folded in),
    /// as a configuration file: the run that goes on from it runs under it.
    pub config: String,
    /// [`crate::mujoco::Model::digest`] of the model it simulated.
    pub model_digest: String,
    /// The model file, as found when saved, and its content hash.
    pub model: PathBuf,
    /// See `model`.
    pub model_hash: String,
    /// The fipm that saved it, and its git revision (null outside a checkout).
    pub fipm_version: String,
    /// See `fipm_version`.
    pub git_revision: Option<String>,
}

/// A state file's binary part.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Payload {
    /// The desired-velocity profile the run had, (t, v_d) points, s and m/s.
    pub profile: Vec<(f64, f64)>,
    /// The run between two ticks.
    pub state: LoopState,
}

/// A state file, read or to be written.
#[derive(Debug, Clone)]
pub struct SavedRun {
    /// Who saved it, and of what.
    pub header: Header,
    /// The state itself.
    pub payload: Payload,
    /// Where it was read from, and the digest of its bytes (none: not read from a file).
    pub source: Option<(PathBuf, String)>,
}

/// In `summary.json` of a run that went on from a saved state: which state, and who saved
/// it.
#[derive(Debug, Clone, Serialize)]
pub struct Origin {
    /// The state file, as given.
    pub file: PathBuf,
    /// FNV-1a of its bytes, 16 hex digits.
    pub file_digest: String,
    /// The scenario and controller it was saved in.
    pub scenario: String,
    /// See `scenario`.
    pub controller: String,
    /// The tick and time it went on from, s.
    pub tick: u64,
    /// See `tick`.
    pub t: f64,
    /// The keys this run set to other values than the saved run had (the disturbance's,
    /// the duration).
    pub changed: Vec<String>,
    /// The fipm that saved it, and its git revision.
    pub fipm_version: String,
    /// See `fipm_version`.
    pub git_revision: Option<String>,
    /// The model it simulated: its digest.
    pub model_digest: String,
}

/// In `summary.json` of a run that saved states: each one.
#[derive(Debug, Clone, Serialize)]
pub struct Written {
    /// Its file's name in the run folder.
    pub file: String,
    /// The tick and time it goes on from, s.
    pub tick: u64,
    /// See `tick`.
    pub t: f64,
}

/// The tick a state asked for at `t` seconds is saved before.
pub fn tick_of(t: f64) -> u64 {
    (t / CONTROL_PERIOD).round() as u64
}

/// The name of the state file saved before `tick`.
pub fn file_name(tick: u64) -> String {
    format!("state-{tick}ms.fipm")
}

fn task_name(task: Task) -> &'static str {
    match task {
        Task::Stand => "stand",
        Task::Walk => "walk",
    }
}

/// What the robot does in a task, in words.
fn task_words(task: &str) -> &str {
    match task {
        "stand" => "stands",
        "walk" => "walks or steps",
        other => other,
    }
}

/// The ticks `--save-state-at` asks for, checked against the run: times within it, none
/// twice, and none once the scenario's disturbance has begun (its state is not saved).
pub fn save_ticks(times: &[f64], scenario: &Scenario, cfg: &Config) -> Result<Vec<u64>> {
    let end = super::runner::planned_ticks(cfg);
    let mut ticks = Vec::with_capacity(times.len());
    for &t in times {
        if !t.is_finite() || t < 0.0 || tick_of(t) > end {
            bail!(
                "--save-state-at {t}: a time within the run, 0 to {} s, was expected",
                cfg.sim.duration
            );
        }
        let tick = tick_of(t);
        if scenario.disturbed {
            match scenario.branch {
                Some(b) if tick <= b.tick(cfg) => {}
                Some(b) => bail!(
                    "--save-state-at {t}: {} is disturbed from {} s on, and a state is saved only before its disturbance acts (at most {} s)",
                    scenario.name,
                    (b.onset)(cfg),
                    b.tick(cfg) as f64 * CONTROL_PERIOD
                ),
                None => bail!(
                    "--save-state-at {t}: the disturbance of {} keeps state from the start, which is not saved; save the state in an undisturbed scenario (step) and go on from it",
                    scenario.name
                ),
            }
        }
        if ticks.contains(&tick) {
            bail!("--save-state-at {t}: that tick ({tick} ms) is asked for twice");
        }
        ticks.push(tick);
    }
    ticks.sort_unstable();
    Ok(ticks)
}

impl SavedRun {
    /// A state of a run of `scenario` with `controller` under `cfg` and `profile` on
    /// `model` (the one simulated), to be written.
    pub fn new(
        scenario: &Scenario,
        controller: &str,
        cfg: &Config,
        profile: &Profile,
        model: &crate::mujoco::Model,
        state: LoopState,
    ) -> Result<Self> {
        let p = super::runner::Provenance::of(model)?;
        Ok(SavedRun {
            header: Header {
                scenario: scenario.name.into(),
                task: task_name(scenario.task).into(),
                controller: controller.into(),
                tick: state.tick,
                t: state.tick as f64 * CONTROL_PERIOD,
                config: cfg.to_toml(),
                model_digest: model.digest(),
                model: p.model,
                model_hash: p.model_hash,
                fipm_version: p.fipm_version.into(),
                git_revision: p.git_revision.map(Into::into),
            },
            payload: Payload {
                profile: profile.points().to_vec(),
                state,
            },
            source: None,
        })
    }

    /// Writes it into `dir` as [`file_name`] of its tick, atomically; its entry for the
    /// summary.
    pub fn write(&self, dir: &Path) -> Result<Written> {
        let name = file_name(self.header.tick);
        let (guard, file) = crate::trace::AtomicFile::create(dir, &name)?;
        let mut out = std::io::BufWriter::new(file);
        let ctx = || format!("cannot write {}", dir.join(&name).display());
        out.write_all(MAGIC).with_context(ctx)?;
        serde_json::to_writer(&mut out, &self.header).with_context(ctx)?;
        out.write_all(b"\n").with_context(ctx)?;
        let payload = postcard::to_stdvec(&self.payload).context("a state encodes")?;
        out.write_all(&payload).with_context(ctx)?;
        let file = out
            .into_inner()
            .map_err(|e| e.into_error())
            .with_context(ctx)?;
        guard.commit(file)?;
        Ok(Written {
            file: name,
            tick: self.header.tick,
            t: self.header.t,
        })
    }

    /// Reads a state file; the error names the file and what is wrong with it.
    pub fn read(path: &Path) -> Result<Self> {
        let what = || format!("--from {}", path.display());
        let bytes = std::fs::read(path).with_context(|| {
            format!(
                "{}: cannot read it (give a state file that `fipm run --save-state-at` wrote)",
                what()
            )
        })?;
        let not_one = || {
            format!(
                "{}: not a state file of this fipm (`fipm run --save-state-at` writes them)",
                what()
            )
        };
        let rest = bytes.strip_prefix(MAGIC).with_context(not_one)?;
        let line = rest
            .iter()
            .position(|&b| b == b'\n')
            .with_context(not_one)?;
        let header: Header = serde_json::from_slice(&rest[..line]).with_context(not_one)?;
        let damaged = || format!("{}: its state is cut short or damaged", what());
        let (payload, left): (Payload, _) =
            postcard::take_from_bytes(&rest[line + 1..]).with_context(damaged)?;
        if !left.is_empty() {
            bail!(damaged());
        }
        if payload.state.tick != header.tick {
            bail!("{}: its header and its state disagree on the tick", what());
        }
        Ok(SavedRun {
            header,
            payload,
            source: Some((path.to_path_buf(), crate::hash::hex(&bytes))),
        })
    }

    /// The configuration it ran under, with `sets` over it (`--set`, `--duration`).
    pub fn config_with(&self, sets: &[String]) -> Result<Config> {
        let origin = match &self.source {
            Some((p, _)) => format!("the configuration saved in {}", p.display()),
            None => "the saved configuration".into(),
        };
        Ok(Config::load_text(&self.header.config, &origin, sets)?)
    }

    /// The profile it ran after.
    pub fn profile(&self) -> Result<Profile> {
        Profile::new(self.payload.profile.clone()).context("the saved profile")
    }

    /// Checks that a run of `scenario` with `controller` under `cfg` can go on from this
    /// state, and says what of the configuration it changes: the same controller and
    /// task; a configuration that differs only in the duration and, in a scenario whose
    /// disturbance begins later, in that disturbance's section; a disturbance that does
    /// not act before the state's tick; a duration that reaches past it. (The model is
    /// checked by its digest when the state is put back.)
    pub fn check(&self, scenario: &Scenario, controller: &str, cfg: &Config) -> Result<Origin> {
        let h = &self.header;
        let file = self
            .source
            .as_ref()
            .map(|s| s.0.clone())
            .unwrap_or_default();
        let what = format!("--from {}", file.display());
        if h.controller != controller {
            bail!(
                "{what} was saved with controller {}, not {controller}: run it with --mode {} (or leave --mode out)",
                h.controller,
                h.controller
            );
        }
        if h.task != task_name(scenario.task) {
            bail!(
                "{what} was saved in {}, where the robot {}; in {} it {}: go on from it in a scenario where it {} too",
                h.scenario,
                task_words(&h.task),
                scenario.name,
                task_words(task_name(scenario.task)),
                task_words(&h.task)
            );
        }
        let saved = self.config_with(&[])?;
        let mut changed = saved.differing_keys(cfg);
        let section = scenario
            .branch
            .and(scenario.section)
            .map(|s| format!("{s}."));
        let may =
            |k: &str| k == "sim.duration" || section.as_deref().is_some_and(|s| k.starts_with(s));
        let refused: Vec<&String> = changed.iter().filter(|k| !may(k)).collect();
        if !refused.is_empty() {
            let list = refused
                .iter()
                .map(|k| k.as_str())
                .collect::<Vec<_>>()
                .join(", ");
            bail!(
                "{what}: {list} acted before the saved state ({} s) and cannot change in a run that goes on from it; the keys that may: sim.duration{}",
                h.t,
                section
                    .as_deref()
                    .map_or(String::new(), |s| format!(" and {s}*"))
            );
        }
        if scenario.disturbed {
            match scenario.branch {
                Some(b) if h.tick <= b.tick(cfg) => {}
                Some(b) => bail!(
                    "{what}: the disturbance of {} begins at {} s, before the saved state's {} s: set it later",
                    scenario.name,
                    (b.onset)(cfg),
                    h.t
                ),
                None => bail!(
                    "{what}: the disturbance of {} acts from the start; a run of it cannot go on from a saved state",
                    scenario.name
                ),
            }
        }
        if h.tick > super::runner::planned_ticks(cfg) {
            bail!(
                "{what}: the state is at {} s, past this run's end ({} s): give a longer --duration",
                h.t,
                cfg.sim.duration
            );
        }
        changed.sort();
        Ok(Origin {
            file,
            file_digest: self
                .source
                .as_ref()
                .map(|s| s.1.clone())
                .unwrap_or_default(),
            scenario: h.scenario.clone(),
            controller: h.controller.clone(),
            tick: h.tick,
            t: h.t,
            changed,
            fipm_version: h.fipm_version.clone(),
            git_revision: h.git_revision.clone(),
            model_digest: h.model_digest.clone(),
        })
    }
}

//! A run saved between two ticks to a file, to go on from in another process:
//! `fipm run S --save-state-at T` writes `state-<ms>ms.fipm` into its folder, `fipm run S
//! --from FILE` goes on from it, to the same trace rows and summary the run from tick 0
//! gives (`tests/saved_state.rs`).
//!
//! The file: [`MAGIC`], one line of JSON saying who saved what ([`Header`]: scenario,
//! controller, time, configuration, model, fipm's revision; `head -2 FILE` reads it), then
//! the state in postcard's binary form ([`Payload`]: the profile and
//! [`super::runner::LoopState`], every number bit for bit). The header's last field, its
//! `digest`, covers every byte of the file, the header's own too, so an edited header (a
//! gain, the controller) is refused as a damaged payload is. A state is for the fipm and
//! MuJoCo build that wrote it on a machine of the same word sizes, and for the same
//! compiled model: the model's digest is checked when it is put back.

use std::io::Write;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use serde::{Deserialize, Serialize};

use crate::config::Config;
use crate::controller::CONTROL_PERIOD;
use crate::profile::Profile;

use super::runner::{LoopState, Origin, Written};

/// The first bytes of a state file.
pub const MAGIC: &[u8] = b"fipm saved run, format 3\n";

/// The first bytes of a state file of format 1, whose digest covered its payload only.
const MAGIC_1: &[u8] = b"fipm saved run, format 1\n";

/// The first bytes of a state file of format 2, whose walking metrics had no MuJoCo
/// touchdowns (`experiment::touchdown`): its state no longer decodes.
const MAGIC_2: &[u8] = b"fipm saved run, format 2\n";

/// The most states one run saves (`--save-state-at`): each is a file of about 1 MB, and
/// 2 000 of them filled 1.9 GB.
pub const MAX_SAVED_STATES: usize = 100;

/// The most bytes a state file may hold (one is about 1 MB): checked before it is read.
pub const MAX_STATE_FILE_BYTES: u64 = 64 << 20;

/// The digest's place-holder while the file's digest is computed: 16 zeros.
const NO_DIGEST: &str = "0000000000000000";

/// How the header's line ends: its `digest` field, then the closing brace.
fn digest_field(digest: &str) -> String {
    format!(",\"digest\":\"{digest}\"}}")
}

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
    /// FNV-1a of the whole file, this field's 16 hex digits read as zeros: a damaged or
    /// edited state is refused, not run. Always the header's last field.
    pub digest: String,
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

/// The tick a state asked for at `t` seconds is saved before.
pub fn tick_of(t: f64) -> u64 {
    (t / CONTROL_PERIOD).round() as u64
}

/// The time of `tick`, s, correctly rounded (2.3, where `tick * CONTROL_PERIOD` gives
/// 2.3000000000000003).
pub fn tick_time(tick: u64) -> f64 {
    tick as f64 / (1.0 / CONTROL_PERIOD).round()
}

/// The name of the state file saved before `tick`: its time in whole milliseconds.
pub fn file_name(tick: u64) -> String {
    format!("state-{}ms.fipm", (tick_time(tick) * 1000.0).round() as u64)
}

impl SavedRun {
    /// A state of a run of the scenario `scenario` (its task `task`: `stand` or `walk`) with
    /// `controller` under `cfg` and `profile` on `model` (the one simulated), to be written.
    pub fn new(
        scenario: &str,
        task: &str,
        controller: &str,
        cfg: &Config,
        profile: &Profile,
        model: &crate::mujoco::Model,
        state: LoopState,
    ) -> Result<Self> {
        let p = super::runner::Provenance::of(model)?;
        Ok(SavedRun {
            header: Header {
                scenario: scenario.into(),
                task: task.into(),
                controller: controller.into(),
                tick: state.tick,
                t: tick_time(state.tick),
                config: cfg.to_toml(),
                model_digest: model.digest(),
                model: p.model,
                model_hash: p.model_hash,
                fipm_version: p.fipm_version.into(),
                git_revision: p.git_revision.map(Into::into),
                digest: String::new(),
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
        let payload = postcard::to_stdvec(&self.payload).context("a state encodes")?;
        let header = Header {
            digest: NO_DIGEST.into(),
            ..self.header.clone()
        };
        let mut line = serde_json::to_string(&header).context("a header encodes")?;
        let mut h = crate::hash::Fnv::new();
        for part in [MAGIC, line.as_bytes(), b"\n", &payload] {
            h.write(part);
        }
        let at = line.len() - digest_field(NO_DIGEST).len();
        line.replace_range(at.., &digest_field(&format!("{:016x}", h.finish())));
        out.write_all(MAGIC).with_context(ctx)?;
        out.write_all(line.as_bytes()).with_context(ctx)?;
        out.write_all(b"\n").with_context(ctx)?;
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
        let kind = "a state file that `fipm run --save-state-at` wrote";
        let bytes = crate::config::read_regular_file(path, MAX_STATE_FILE_BYTES, kind).map_err(
            |e| match e.kind() {
                // Not a regular file, or too large: the message says what to give.
                std::io::ErrorKind::Other => anyhow::anyhow!("{}: {e}", what()),
                _ => anyhow::anyhow!("{}: cannot read it ({e}); give {kind}", what()),
            },
        )?;
        let not_one = || {
            format!(
                "{}: not a state file of this fipm (`fipm run --save-state-at` writes them)",
                what()
            )
        };
        if bytes.starts_with(MAGIC_1) {
            bail!(
                "{}: a state file of format 1, whose digest left its header out; save it again with this fipm (`fipm run --save-state-at`)",
                what()
            );
        }
        if bytes.starts_with(MAGIC_2) {
            bail!(
                "{}: a state file of format 2, from before the step metrics were MuJoCo's; save it again with this fipm (`fipm run --save-state-at`)",
                what()
            );
        }
        let rest = bytes.strip_prefix(MAGIC).with_context(not_one)?;
        let line = rest
            .iter()
            .position(|&b| b == b'\n')
            .with_context(not_one)?;
        let damaged = || {
            format!(
                "{}: its header or state is cut short or damaged, or was edited (its digest covers every byte); save it again",
                what()
            )
        };
        // The digest is checked before the header is believed: over the file as written,
        // its own 16 digits read as zeros.
        let text = std::str::from_utf8(&rest[..line]).with_context(not_one)?;
        let tail = digest_field(NO_DIGEST).len();
        let (head, field) = text
            .len()
            .checked_sub(tail)
            .filter(|&at| text.is_char_boundary(at))
            .map(|at| text.split_at(at))
            .with_context(not_one)?;
        let digest = field
            .strip_prefix(",\"digest\":\"")
            .and_then(|f| f.strip_suffix("\"}"))
            .filter(|d| d.bytes().all(|b| b.is_ascii_hexdigit()))
            .with_context(not_one)?;
        let mut h = crate::hash::Fnv::new();
        for part in [
            MAGIC,
            head.as_bytes(),
            digest_field(NO_DIGEST).as_bytes(),
            b"\n",
            &rest[line + 1..],
        ] {
            h.write(part);
        }
        if format!("{:016x}", h.finish()) != digest {
            bail!(damaged());
        }
        let header: Header = serde_json::from_str(text).with_context(not_one)?;
        let body = &rest[line + 1..];
        let (payload, left): (Payload, _) =
            postcard::take_from_bytes(body).with_context(damaged)?;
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
}

// The checks of what a run may save, and whether it may go on from a state, by its
// scenario's name, task and section (`scenario::run` calls them before anything is written
// or run).

/// What the robot does in a task named in a state file, in words.
fn task_words(task: &str) -> &str {
    match task {
        "stand" => "stands",
        "walk" => "walks or steps",
        other => other,
    }
}

/// The last tick a state may be saved before, or gone on from, under a disturbance quiet
/// until `quiet` s: two ticks before the tick at that time (the loop's clock is a sum of
/// physics steps, and the truth's time may run a tick ahead of the tick's); none for one
/// that acts from the start.
fn last_quiet_tick(quiet: f64) -> Option<u64> {
    if quiet == f64::INFINITY {
        return Some(u64::MAX);
    }
    let k = (quiet / CONTROL_PERIOD).floor() - 2.0;
    (k >= 0.0).then_some(k as u64)
}

/// The ticks `--save-state-at` asks for, checked against the run: times within it, none
/// twice, none before the state it goes on from (`from`, its tick), and none once its
/// disturbance, quiet until `quiet` s, may act.
pub(crate) fn save_ticks(
    times: &[f64],
    scenario: &str,
    cfg: &Config,
    quiet: f64,
    from: Option<u64>,
) -> Result<Vec<u64>> {
    let max = super::saved::MAX_SAVED_STATES;
    if times.len() > max {
        bail!(
            "--save-state-at: {} times, more than the {max} states one run saves (each is a file of about 1 MB); give at most {max}",
            times.len()
        );
    }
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
        match last_quiet_tick(quiet) {
            Some(last) if tick <= last => {}
            Some(last) => bail!(
                "--save-state-at {t}: the disturbance of {} acts from {quiet} s, and a state is saved only before it acts: at {} s at the latest",
                scenario,
                tick_time(last)
            ),
            None => bail!(
                "--save-state-at {t}: the disturbance of {} acts (or keeps state) from the start, so a run of it neither saves a state nor goes on from one",
                scenario
            ),
        }
        if let Some(f) = from.filter(|&f| tick < f) {
            bail!(
                "--save-state-at {t}: before the saved state this run goes on from ({} s)",
                tick_time(f)
            );
        }
        if ticks.contains(&tick) {
            bail!("--save-state-at {t}: that tick ({tick} ms) is asked for twice");
        }
        ticks.push(tick);
    }
    ticks.sort_unstable();
    Ok(ticks)
}

/// Checks that a run of `scenario` with `controller` under `cfg` can go on from the saved
/// state, and says what of the configuration it changes: the same fipm build, controller and
/// task; a configuration that differs only in the duration and, in a scenario whose
/// disturbance (quiet until `quiet` s) begins later, in that disturbance's section; a
/// disturbance that does not act before the state's tick; a duration that reaches past it.
/// (The model is checked by its digest before the run, [`run`].)
pub(crate) fn check_from(
    saved: &SavedRun,
    (scenario, task, section): (&str, &str, Option<&str>),
    controller: &str,
    cfg: &Config,
    quiet: f64,
) -> Result<Origin> {
    let h = &saved.header;
    let file = saved
        .source
        .as_ref()
        .map(|s| s.0.clone())
        .unwrap_or_default();
    let what = format!("--from {}", file.display());
    let here = (env!("CARGO_PKG_VERSION"), option_env!("FIPM_GIT_REVISION"));
    if h.fipm_version != here.0 || h.git_revision.as_deref() != here.1 {
        bail!(
            "{what} was saved by fipm {} ({}), and this is fipm {} ({}): a state goes on only in the build that saved it (its layout is the build's); run the saving run again with this fipm",
            h.fipm_version,
            h.git_revision.as_deref().unwrap_or("no git revision"),
            here.0,
            here.1.unwrap_or("no git revision")
        );
    }
    if h.controller != controller {
        bail!(
            "{what} was saved with controller {}, not {controller}: run it with --mode {} (or leave --mode out)",
            h.controller,
            h.controller
        );
    }
    if h.task != task {
        bail!(
            "{what} was saved in {}, where the robot {}; in {} it {}: go on from it in a scenario where it {} too",
            h.scenario,
            task_words(&h.task),
            scenario,
            task_words(task),
            task_words(&h.task)
        );
    }
    let saved_cfg = saved.config_with(&[])?;
    let mut changed = saved_cfg.differing_keys(cfg);
    // A disturbance that begins later reads its section only from then on.
    let late = section
        .filter(|_| quiet > 0.0 && quiet < f64::INFINITY)
        .map(|s| format!("{s}."));
    let may = |k: &str| k == "sim.duration" || late.as_deref().is_some_and(|s| k.starts_with(s));
    let refused: Vec<&str> = changed
        .iter()
        .map(String::as_str)
        .filter(|k| !may(k))
        .collect();
    if !refused.is_empty() {
        bail!(
            "{what}: {} may have acted before the saved state ({} s) and cannot change in a run that goes on from it; the keys that may: sim.duration{}",
            refused.join(", "),
            h.t,
            late.as_deref()
                .map_or(String::new(), |s| format!(" and {s}*"))
        );
    }
    match last_quiet_tick(quiet) {
        Some(last) if h.tick <= last => {}
        Some(_) => bail!(
            "{what}: the disturbance of {} acts from {quiet} s, too soon for a state at {} s{}",
            scenario,
            h.t,
            section.map_or(String::new(), |s| format!(
                ": set {s}.time to {} s or later",
                tick_time(h.tick + 2)
            ))
        ),
        None => bail!(
            "{what}: the disturbance of {} acts (or keeps state) from the start, so a run of it cannot go on from a saved state",
            scenario
        ),
    }
    if h.tick > super::runner::planned_ticks(cfg) {
        bail!(
            "{what}: the state is at {} s, past this run's end ({} s; --duration counts from the saved run's start): give a longer --duration",
            h.t,
            cfg.sim.duration
        );
    }
    changed.sort();
    Ok(Origin {
        file,
        file_digest: saved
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

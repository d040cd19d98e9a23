//! The run loop: ticks the co-simulation for a duration, detects falls, feeds observers,
//! writes `trace.csv`, `steps.csv` and `summary.json`.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use serde::Serialize;

use crate::config::Config;
use crate::controller::{CONTROL_PERIOD, Controller, Support};
use crate::mujoco::{Data, Model, ObjKind};
use crate::sim::{CoSim, GroundTruth, SimState};
use crate::trace::Format::{Fixed, Word};
use crate::trace::{CsvFile, Format, RowFile, write_json, write_text};

use super::disturbance::{Disturbance, DisturbanceReport};
use super::folder::RunFolder;
use super::observe::{Metrics, Observer, Tick};
use super::slip::{SlipMetrics, SlipObserver};

/// The loop's own columns of `trace.csv`, for every controller, and their resolution: time,
/// the ground truth, the measured stance CoP, the contact forces, the joint angles and the
/// fall flag. The controller's own channels follow them ([`Controller::channels`]). Units SI
/// (m, s, rad, N); documented in docs/outputs.md. Time 1 us, trunk COM x and z 10 um, the
/// other positions 0.1 mm, angles 1e-5 rad, velocities 0.1 mm/s, forces 0.1 N: finer than
/// the sensors' noise and than any figure shows.
pub const LOOP_COLUMNS: [(&str, Format); 18] = [
    ("t", Fixed(6)),
    ("x", Fixed(5)),
    ("z", Fixed(5)),
    ("pitch", Fixed(5)),
    ("vx", Fixed(4)),
    ("vz", Fixed(4)),
    ("zmp", Fixed(4)),
    ("grf_l", Fixed(1)),
    ("grf_r", Fixed(1)),
    ("hip_x", Fixed(4)),
    ("hip_z", Fixed(4)),
    ("q_hip_l", Fixed(5)),
    ("q_knee_l", Fixed(5)),
    ("q_ankle_l", Fixed(5)),
    ("q_hip_r", Fixed(5)),
    ("q_knee_r", Fixed(5)),
    ("q_ankle_r", Fixed(5)),
    ("fell", Word(&["0", "1"])),
];

/// The columns of a `trace.csv` of `controller`: the loop's, then its own channels.
pub fn trace_columns(controller: &dyn Controller) -> Vec<(&'static str, Format)> {
    let mut c = LOOP_COLUMNS.to_vec();
    c.extend_from_slice(controller.channels());
    c
}

/// One row of `trace.csv` into `row` (cleared first): the loop's columns from the truth and
/// the measured stance CoP ([`stance_cop`]), then the controller's channels.
pub fn trace_row(
    row: &mut Vec<f64>,
    g: &GroundTruth,
    stance_cop: f64,
    fell: bool,
    controller: &dyn Controller,
) {
    let q = g.q;
    row.clear();
    row.extend_from_slice(&[
        g.t,
        g.x,
        g.z,
        g.pitch,
        g.vx,
        g.vz,
        stance_cop,
        g.grf[0],
        g.grf[1],
        g.hip[0],
        g.hip[1],
        q[0],
        q[1],
        q[2],
        q[3],
        q[4],
        q[5],
        f64::from(u8::from(fell)),
    ]);
    let n = row.len();
    row.resize(n + controller.channels().len(), 0.0);
    controller.channel_values(&mut row[n..]);
}

/// Decimals of `qpos.csv` (m and rad: 10 um, 1e-5 rad).
const QPOS_DECIMALS: u32 = 5;

/// `qpos.csv`: MuJoCo's generalised coordinates at the start of every tick, one column per
/// coordinate named after its joint (`name_0`, `name_1`, ... for a joint with several), so
/// that a replay sets `mjData.qpos` from it without re-simulating.
struct QposFile {
    file: RowFile,
    /// The row being written, reused.
    row: Vec<f64>,
}

impl QposFile {
    fn create(model: &Model, dir: &Path) -> Result<Self> {
        let mut columns = vec![("t".to_string(), Fixed(6))];
        columns.extend(
            qpos_columns(model)
                .into_iter()
                .map(|c| (c, Fixed(QPOS_DECIMALS))),
        );
        Ok(QposFile {
            file: RowFile::create(dir, RunFolder::QPOS, &columns)?,
            row: Vec::with_capacity(columns.len()),
        })
    }

    fn row(&mut self, data: &Data) -> Result<()> {
        self.row.clear();
        self.row.push(data.time());
        self.row.extend_from_slice(data.qpos());
        self.file.row(&self.row)
    }
}

/// Column names of `qpos.csv` after `t`, in qpos order.
pub fn qpos_columns(model: &Model) -> Vec<String> {
    let mut names = vec![String::new(); model.nq()];
    let adr = model.jnt_qposadr();
    for (j, &a) in adr.iter().enumerate() {
        let width = match model.jnt_type()[j] {
            0 => 7, // free
            1 => 4, // ball
            _ => 1, // slide, hinge
        };
        let name = model
            .name_of(ObjKind::Joint, j)
            .unwrap_or_else(|| format!("joint{j}"));
        for k in 0..width {
            names[a as usize + k] = if width == 1 {
                name.clone()
            } else {
                format!("{name}_{k}")
            };
        }
    }
    names
}

/// Measured centre of pressure of the supporting foot relative to its ankle, m (both feet:
/// the combined one relative to the mean ankle), from the contact forces; NaN when unloaded.
pub fn stance_cop(g: &GroundTruth, support: Support) -> f64 {
    match support {
        Support::Single(s) => g.cop[s.index()],
        Support::Double => {
            // Both feet: the combined centre of pressure relative to the mean ankle.
            let f = g.grf[0] + g.grf[1];
            if f > 1.0 {
                let c = |i: usize| {
                    if g.cop[i].is_nan() {
                        0.0
                    } else {
                        (g.cop[i] + g.ankle[i][0]) * g.grf[i]
                    }
                };
                (c(0) + c(1)) / f - 0.5 * (g.ankle[0][0] + g.ankle[1][0])
            } else {
                f64::NAN
            }
        }
    }
}

/// Final state in `summary.json`.
#[derive(Debug, Serialize)]
pub struct FinalState {
    /// Time, s.
    pub t: f64,
    /// Trunk COM x, m.
    pub x: f64,
    /// Trunk COM height, m.
    pub z: f64,
    /// Pitch, rad.
    pub pitch: f64,
    /// Forward velocity, m/s.
    pub vx: f64,
}

/// `summary.json`.
#[derive(Debug, Serialize)]
pub struct Summary<M> {
    /// Scenario name.
    pub scenario: &'static str,
    /// Controller mode.
    pub mode: String,
    /// The configuration's preset (`default` or `paper`).
    pub preset: crate::config::Preset,
    /// Each departure from the paper, and whether this run had it on.
    pub departures: Vec<Switch>,
    /// Each reading of the paper, and whether this run had it on.
    pub readings: Vec<Switch>,
    /// Requested duration, s.
    pub duration: f64,
    /// Whether the robot fell.
    pub fell: bool,
    /// When, s (null if it did not).
    pub fall_time: Option<f64>,
    /// Why, in words.
    pub fall_reason: Option<String>,
    /// State at the end.
    pub final_state: FinalState,
    /// Control ticks run.
    pub ticks: u64,
    /// Physics substeps per tick.
    pub substeps: usize,
    /// Scenario metrics.
    pub metrics: M,
    /// The feet's slip on the floor by MuJoCo's positions and contact forces (absent for a
    /// run without MuJoCo: the reduced model has no floor).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub slip: Option<SlipMetrics>,
    /// What the disturbance did (dumbbell, pulse), or null.
    pub disturbance: DisturbanceReport,
    /// Which code and which model made it.
    pub provenance: Provenance,
    /// The saved state this run went on from (`fipm run --from`); absent for a run from
    /// tick 0.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub from: Option<Origin>,
    /// The states this run saved on its way (`fipm run --save-state-at`); absent when none.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub states: Vec<Written>,
}

impl<M> Summary<M> {
    /// The same summary with its metrics mapped.
    pub fn map_metrics<N>(self, f: impl FnOnce(M) -> N) -> Summary<N> {
        self.try_map_metrics(|m| Ok(f(m)))
            .expect("an infallible map")
    }

    /// The same summary with its metrics mapped, or `f`'s error.
    pub fn try_map_metrics<N>(self, f: impl FnOnce(M) -> Result<N>) -> Result<Summary<N>> {
        Ok(Summary {
            scenario: self.scenario,
            mode: self.mode,
            preset: self.preset,
            departures: self.departures,
            readings: self.readings,
            duration: self.duration,
            fell: self.fell,
            fall_time: self.fall_time,
            fall_reason: self.fall_reason,
            final_state: self.final_state,
            ticks: self.ticks,
            substeps: self.substeps,
            metrics: f(self.metrics)?,
            slip: self.slip,
            disturbance: self.disturbance,
            provenance: self.provenance,
            from: self.from,
            states: self.states,
        })
    }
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

/// Which code and which model made a run.
#[derive(Debug, Clone, Serialize)]
pub struct Provenance {
    /// The model file, as found (for the stones, the robot file their scene was built from).
    pub model: std::path::PathBuf,
    /// Content hash of that file and of every file it includes
    /// ([`super::models::content_hash`]); `fipm render` warns when the model it loads differs.
    pub model_hash: String,
    /// fipm's version.
    pub fipm_version: &'static str,
    /// The git revision fipm was built from, `-dirty` with uncommitted changes; null when it
    /// was not built in a git checkout.
    pub git_revision: Option<&'static str>,
}

impl Provenance {
    /// Of a run of `model`.
    pub fn of(model: &Model) -> Result<Self> {
        Ok(Provenance {
            model: model.path().to_path_buf(),
            model_hash: super::models::content_hash(model.path())?,
            fipm_version: env!("CARGO_PKG_VERSION"),
            git_revision: option_env!("FIPM_GIT_REVISION"),
        })
    }
}

/// One departure from the paper ([`crate::config::DEPARTURES`]: on is our law, off the
/// paper's) or one reading of it ([`crate::config::READINGS`]: on is the reading, off its
/// alternative) in a summary.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct Switch {
    /// Its name.
    pub name: &'static str,
    /// Whether it is on.
    pub on: bool,
}

/// Why a state counts as a fall, if it does.
pub fn fall_reason(g: &GroundTruth, z_nominal: f64, cfg: &Config) -> Option<String> {
    if g.z < cfg.sim.fall_height_ratio * z_nominal {
        Some(format!(
            "trunk COM at {:.3} m, below {:.2} of its nominal {:.3} m",
            g.z, cfg.sim.fall_height_ratio, z_nominal
        ))
    } else if g.pitch.abs() > cfg.sim.fall_pitch {
        Some(format!(
            "pitch {:.3} rad beyond {:.3} rad",
            g.pitch, cfg.sim.fall_pitch
        ))
    } else if g.body_on_ground {
        Some("a part other than a foot touches the ground".into())
    } else {
        None
    }
}

/// Who acts in a run besides the physics.
pub struct Actors<'a, M> {
    /// The controller.
    pub controller: &'a mut dyn Controller,
    /// The scenario's metrics.
    pub metrics: M,
    /// Any other observer (an experiment collecting data in memory).
    pub probe: &'a mut dyn Observer,
    /// Disturbance acting on the simulation.
    pub disturbance: Box<dyn Disturbance>,
}

/// What is being run, for the summary and the fall test.
#[derive(Debug, Clone)]
pub struct RunSpec {
    /// Scenario name.
    pub scenario: &'static str,
    /// Controller mode, as written in the summary.
    pub mode: String,
    /// Nominal trunk COM height above the floor, m (falls are judged against it).
    pub z_nominal: f64,
    /// Write `steps.csv`, one row per touchdown.
    pub steps: bool,
}

/// The per-tick files of a run folder.
struct RunFiles {
    trace: RowFile,
    /// The trace row being written, reused.
    row: Vec<f64>,
    qpos: QposFile,
    steps: Option<CsvFile>,
}

/// The summary of a run that ended at `p` (its last tick's state, the ticks done, the fall
/// if any, the feet's slip) with `metrics`' output.
fn summarize<M: Metrics>(
    spec: &RunSpec,
    cfg: &Config,
    p: Progress,
    sim: &CoSim,
    metrics: M,
    disturbance: Box<dyn Disturbance>,
) -> Result<Summary<M::Output>> {
    let Progress {
        fell,
        last,
        done,
        slip,
        ..
    } = p;
    let g = last.context("duration shorter than one control tick")?;
    let (metrics, slip) = (metrics.finish(), slip.finish());
    Ok(Summary {
        scenario: spec.scenario,
        mode: spec.mode.clone(),
        preset: cfg.preset,
        departures: crate::config::departures_on(cfg)
            .into_iter()
            .map(|(name, on)| Switch { name, on })
            .collect(),
        readings: crate::config::readings_on(cfg)
            .into_iter()
            .map(|(name, on)| Switch { name, on })
            .collect(),
        duration: cfg.sim.duration,
        fell: fell.is_some(),
        fall_time: fell.as_ref().map(|f| f.0),
        fall_reason: fell.map(|f| f.1),
        final_state: FinalState {
            t: g.t,
            x: g.x,
            z: g.z,
            pitch: g.pitch,
            vx: g.vx,
        },
        ticks: done,
        substeps: sim.substeps(),
        metrics,
        slip: Some(slip),
        disturbance: disturbance.finish()?,
        provenance: Provenance::of(sim.data().model())?,
        from: None,
        states: Vec::new(),
    })
}

/// Where a run is between two ticks, besides the simulation and its actors: the next
/// tick, the fall if there was one, the last tick's ground truth, the ticks run.
#[derive(Debug, Clone, Default, Serialize, serde::Deserialize)]
struct Progress {
    next: u64,
    fell: Option<(f64, String)>,
    last: Option<GroundTruth>,
    done: u64,
    /// The feet on the floor, watched from tick 0 (a run from a saved state goes on with it).
    slip: SlipObserver,
}

/// What a stretch of ticks acts through ([`run_ticks`]), borrowed from its run.
struct TickActors<'a, M> {
    controller: &'a mut dyn Controller,
    metrics: &'a mut M,
    probe: &'a mut dyn Observer,
    disturbance: &'a mut dyn Disturbance,
}

/// Runs ticks `p.next..to` (or until a fall): the order of a tick's parts
/// (disturbance, qpos row, tick, fall check, observers, rows) is the loop's contract with
/// every observer, best read in one place.
fn run_ticks<M: Metrics>(
    spec: &RunSpec,
    sim: &mut CoSim,
    actors: TickActors<'_, M>,
    cfg: &Config,
    files: &mut Option<RunFiles>,
    p: &mut Progress,
    to: u64,
) -> Result<()> {
    let TickActors {
        controller,
        metrics,
        probe,
        disturbance,
    } = actors;
    let RunSpec {
        scenario,
        ref mode,
        z_nominal,
        ..
    } = *spec;
    while p.next < to && p.fell.is_none() {
        let k = p.next;
        disturbance.before_tick(k as f64 * CONTROL_PERIOD, sim)?;
        if let Some(f) = files.as_mut() {
            f.qpos.row(sim.data())?;
        }
        let (sensors, truth) = sim
            .tick(controller)
            .with_context(|| format!("scenario {scenario} ({mode})"))?;
        if let Some(e) = controller.failure() {
            return Err(e.context(format!(
                "scenario {scenario} ({mode}): the controller failed at t = {:.3} s",
                truth.t
            )));
        }
        disturbance.after_tick(sim, &truth)?;
        p.done += 1;
        p.next += 1;
        let reason = fall_reason(&truth, z_nominal, cfg);
        let view = controller.view();
        let cop = stance_cop(&truth, view.support);
        let tick = Tick {
            sensors: &sensors,
            truth: &truth,
            view: &view,
            data: sim.data(),
            stance_cop: cop,
            struck_at: disturbance.struck_at(),
        };
        metrics.observe(&tick);
        probe.observe(&tick);
        p.slip.observe(&truth, CONTROL_PERIOD);
        if let Some(f) = files.as_mut() {
            trace_row(&mut f.row, &truth, cop, reason.is_some(), controller);
            f.trace.row(&f.row)?;
        }
        if let Some(ev) = controller.take_step() {
            metrics.step(&ev, &truth);
            probe.step(&ev, &truth);
            if let Some(f) = files.as_mut().and_then(|f| f.steps.as_mut()) {
                f.row(&ev)?;
            }
        }
        p.last = Some(truth);
        if let Some(r) = reason {
            p.fell = Some((truth.t, r));
        }
    }
    Ok(())
}

/// The run's ticks at its configured duration.
pub fn planned_ticks(cfg: &Config) -> u64 {
    (cfg.sim.duration / CONTROL_PERIOD).round() as u64
}

/// A run between two ticks, as bytes: the co-simulation's state, the controller's, the
/// metrics' tallies and the loop's progress. What a state file carries
/// (`super::saved::SavedRun`); [`LoopState::restore`] puts it back.
#[derive(Debug, Clone, Serialize, serde::Deserialize)]
pub struct LoopState {
    /// The tick it goes on with: ticks `0..tick` have run.
    pub tick: u64,
    sim: Vec<u8>,
    controller: Vec<u8>,
    metrics: Vec<u8>,
    progress: Progress,
}

/// A run restored from a [`LoopState`], ready for [`run_loop`] to go on from
/// ([`Waypoints::from`]).
#[derive(Debug)]
pub struct Restored {
    progress: Progress,
}

impl LoopState {
    /// The state of a run about to run tick `p.next`.
    fn of<M: Metrics>(
        sim: &CoSim,
        controller: &dyn Controller,
        metrics: &M,
        p: &Progress,
    ) -> Result<Self> {
        Ok(LoopState {
            tick: p.next,
            sim: sim.state_bytes(),
            controller: controller
                .save_state()
                .context("this controller cannot save its state")?,
            metrics: metrics
                .save()
                .context("these metrics cannot save their state")?,
            progress: p.clone(),
        })
    }

    /// Puts the saved run back into `sim` (the same model and settings: checked by the
    /// model's digest), `controller` (built as the saved one was) and `metrics` (built for
    /// this run); [`run_loop`] goes on from the returned value.
    pub fn restore<M: Metrics>(
        &self,
        sim: &mut CoSim,
        controller: &mut dyn Controller,
        metrics: &mut M,
    ) -> Result<Restored> {
        sim.set_state_bytes(&self.sim)?;
        controller.load_state(&self.controller)?;
        metrics.load(&self.metrics)?;
        anyhow::ensure!(
            self.progress.next == self.tick && self.progress.fell.is_none(),
            "a saved state at tick {} that says it is at tick {}{}",
            self.tick,
            self.progress.next,
            if self.progress.fell.is_some() {
                " after a fall"
            } else {
                ""
            }
        );
        Ok(Restored {
            progress: self.progress.clone(),
        })
    }
}

/// Where a run starts and which of its states it hands out on its way.
#[derive(Default)]
pub struct Waypoints<'a> {
    /// Go on from a restored state ([`LoopState::restore`]) instead of tick 0.
    pub from: Option<Restored>,
    /// Ticks to save the state at (each before that tick runs), ascending; those past the
    /// end or a fall are never reached.
    pub save_at: &'a [u64],
    /// Takes each state saved.
    pub save: Option<&'a mut dyn FnMut(LoopState) -> Result<()>>,
}

/// Runs the controller for the configured duration, writing `trace.csv`, `qpos.csv`,
/// `steps.csv` and `config.toml` into `out` (nothing when `out` is `None`: a study keeps only
/// the summary); the caller writes `summary.json` after them ([`write_summary`]). Stops early
/// at a fall (a result, not an error). Divergence is an error, and the files being written
/// are not committed (a state already saved stays; the folder's rules remove it with the
/// rest, [`crate::outdir::in_out_dir`]). From tick 0, or from a restored state
/// (`waypoints.from`: its files then begin at that tick); hands the states asked for to
/// `waypoints.save`.
pub fn run_loop<M: Metrics>(
    spec: RunSpec,
    sim: &mut CoSim,
    actors: Actors<M>,
    cfg: &Config,
    out: Option<&Path>,
    waypoints: Waypoints,
) -> Result<Summary<M::Output>> {
    let Actors {
        controller,
        mut metrics,
        probe,
        mut disturbance,
    } = actors;
    let mut files = match out {
        Some(dir) => Some(RunFiles {
            trace: RowFile::create(dir, RunFolder::TRACE, &trace_columns(controller))?,
            row: Vec::new(),
            qpos: QposFile::create(sim.data().model(), dir)?,
            steps: if spec.steps {
                Some(CsvFile::create_with_header(
                    dir,
                    RunFolder::STEPS,
                    &crate::controller::StepEvent::COLUMNS,
                )?)
            } else {
                None
            },
        }),
        None => None,
    };
    let Waypoints {
        from,
        save_at,
        mut save,
    } = waypoints;
    let mut p = from.map_or_else(Progress::default, |r| r.progress);
    let end = planned_ticks(cfg);
    // Run to each save point in turn, then to the end; a fall ends the run wherever it comes.
    let start = p.next;
    let saves = save_at.iter().filter(|&&at| at >= start && at <= end);
    for (to, saving) in saves.map(|&at| (at, true)).chain([(end, false)]) {
        let actors = TickActors {
            controller: &mut *controller,
            metrics: &mut metrics,
            probe: &mut *probe,
            disturbance: disturbance.as_mut(),
        };
        run_ticks(&spec, sim, actors, cfg, &mut files, &mut p, to)?;
        if p.fell.is_some() {
            break;
        }
        if let (true, Some(save)) = (saving, save.as_mut()) {
            save(LoopState::of(sim, controller, &metrics, &p)?)?;
        }
    }
    let summary = summarize(&spec, cfg, p, sim, metrics, disturbance)?;
    if let (Some(f), Some(dir)) = (files, out) {
        f.trace.commit()?;
        f.qpos.file.commit()?;
        if let Some(s) = f.steps {
            s.commit()?;
        }
        write_text(dir, RunFolder::CONFIG, &cfg.to_toml())?;
    }
    Ok(summary)
}

/// Writes a run's `summary.json` into its folder: last, since its presence means the files
/// beside it are complete.
pub fn write_summary<M: Serialize>(dir: &Path, summary: &Summary<M>) -> Result<PathBuf> {
    write_json(dir, RunFolder::SUMMARY, summary)
}

/// A run paused between two ticks, to go on from as often as wanted: the simulation's
/// state, a copy of the controller and of the metrics, and the loop's progress. A run that
/// writes no files and has no probe can pause; its disturbance is not kept (one that acts
/// only after the pause is made again for each branch: [`resume`]).
pub struct Paused<M> {
    sim: SimState,
    controller: Box<dyn Controller + Send>,
    metrics: M,
    progress: Progress,
}

/// Runs ticks `0..at` (or to a fall) and pauses there; `None` if the controller cannot be
/// copied ([`Controller::snapshot`]). The disturbance must not act, nor keep anything,
/// before `at`.
pub fn pause<M: Metrics + Clone>(
    spec: &RunSpec,
    sim: &mut CoSim,
    controller: &mut dyn Controller,
    mut metrics: M,
    mut disturbance: Box<dyn Disturbance>,
    cfg: &Config,
    at: u64,
) -> Result<Option<Paused<M>>> {
    if controller.snapshot().is_none() {
        return Ok(None);
    }
    let mut p = Progress::default();
    let actors = TickActors {
        controller: &mut *controller,
        metrics: &mut metrics,
        probe: &mut super::observe::NoProbe,
        disturbance: disturbance.as_mut(),
    };
    run_ticks(spec, sim, actors, cfg, &mut None, &mut p, at)?;
    Ok(controller.snapshot().map(|controller| Paused {
        sim: sim.save(),
        controller,
        metrics,
        progress: p,
    }))
}

/// A branch of a paused run, ready to go on: the paused simulation's state restored into
/// its co-simulation, and its own copies of the controller, the metrics and the progress.
pub struct Branched<M> {
    controller: Box<dyn Controller + Send>,
    metrics: M,
    progress: Progress,
}

impl<M: Clone> Paused<M> {
    /// A branch of this run on `sim` (a co-simulation of the model and settings it was paused
    /// with), restored to the paused state. The pause itself is left as it was, for more.
    pub fn branch(&self, sim: &mut CoSim) -> Result<Branched<M>> {
        sim.restore(&self.sim)?;
        Ok(Branched {
            controller: self
                .controller
                .snapshot()
                .context("a paused controller copies")?,
            metrics: self.metrics.clone(),
            progress: self.progress.clone(),
        })
    }
}

/// Goes on from a branch ([`Paused::branch`]) on `sim` to the end of the run `cfg`
/// configures, with `disturbance` (made for this branch): the same summary, bit for bit, as
/// the run from tick 0 would give.
pub fn resume<M: Metrics>(
    branch: Branched<M>,
    spec: &RunSpec,
    sim: &mut CoSim,
    disturbance: Box<dyn Disturbance>,
    cfg: &Config,
) -> Result<Summary<M::Output>> {
    let Branched {
        mut controller,
        metrics,
        progress,
    } = branch;
    // The loop as every run has it, from the branch's progress, with no files.
    let actors = Actors {
        controller: controller.as_mut(),
        metrics,
        probe: &mut super::observe::NoProbe,
        disturbance,
    };
    let from = Waypoints {
        from: Some(Restored { progress }),
        ..Default::default()
    };
    run_loop(spec.clone(), sim, actors, cfg, None, from)
}

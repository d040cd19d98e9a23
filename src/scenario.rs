//! Scenarios: initial conditions, the controller, the run loop, the outputs.

use std::path::Path;

use anyhow::{Context, Result};
use serde::Serialize;

use crate::config::Config;
use crate::controller::stand::Stand;
use crate::mujoco::Model;
use crate::robot::SensorSnapshot;
use crate::sim::{CONTROL_PERIOD, CoSim, Controller, ControllerView, GroundTruth};
use crate::trace::{CsvFile, prepare_out_dir, write_json};

/// Scenarios `fipm run` knows.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum ScenarioKind {
    /// Stand on both feet with joint servos.
    Stand,
}

/// One row of `trace.csv`: ground truth, then the controller's view (suffix `_est` or
/// `_cmd`). Units SI (m, s, rad, N, N m); documented in README.md.
#[derive(Debug, Serialize)]
pub struct TraceRow {
    t: f64,
    x: f64,
    z: f64,
    pitch: f64,
    vx: f64,
    vz: f64,
    vx_des: f64,
    x_st: f64,
    z_st: f64,
    pitch_est: f64,
    vx_est: f64,
    stance: &'static str,
    zmp: f64,
    zmp_cmd: f64,
    energy: f64,
    t_hip: f64,
    t_ankle: f64,
    grf_l: f64,
    grf_r: f64,
    hip_x: f64,
    hip_z: f64,
    q_hip_l: f64,
    q_knee_l: f64,
    q_ankle_l: f64,
    q_hip_r: f64,
    q_knee_r: f64,
    q_ankle_r: f64,
    fell: u8,
}

impl TraceRow {
    /// Combines the truth and the controller's view of one tick.
    pub fn new(g: &GroundTruth, v: &ControllerView, fell: bool) -> Self {
        let stance_cop = match v.support {
            crate::sim::Support::Single(s) => g.cop[s.index()],
            crate::sim::Support::Double => {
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
        };
        let q = |k: usize| g.q[k];
        TraceRow {
            t: g.t,
            x: g.x,
            z: g.z,
            pitch: g.pitch,
            vx: g.vx,
            vz: g.vz,
            vx_des: v.vx_des,
            x_st: v.x_st,
            z_st: v.z_st,
            pitch_est: v.pitch,
            vx_est: v.vx,
            stance: v.support.label(),
            zmp: stance_cop,
            zmp_cmd: v.zmp_cmd,
            energy: v.energy,
            t_hip: v.t_hip,
            t_ankle: v.t_ankle,
            grf_l: g.grf[0],
            grf_r: g.grf[1],
            hip_x: g.hip[0],
            hip_z: g.hip[1],
            q_hip_l: q(0),
            q_knee_l: q(1),
            q_ankle_l: q(2),
            q_hip_r: q(3),
            q_knee_r: q(4),
            q_ankle_r: q(5),
            fell: fell as u8,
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

/// Metrics of a `stand` run.
#[derive(Debug, Serialize, Default)]
pub struct StandMetrics {
    /// Trunk COM height the controller aims for (foot height + z0), m.
    pub z_target: f64,
    /// Largest |z(t) - z(1 s)| after the first second: drift of the COM height, m.
    pub com_height_drift: f64,
    /// Mean |z - z_target| after the first second (static sag of the servos), m.
    pub com_height_offset: f64,
    /// Largest |pitch| after the first second, rad.
    pub pitch_max_abs: f64,
    /// Largest |x - x(0)|, m.
    pub x_excursion: f64,
    /// Largest |zmp| (combined centre of pressure relative to the ankles), m.
    pub zmp_max_abs: f64,
}

/// `summary.json`.
#[derive(Debug, Serialize)]
pub struct Summary<M> {
    /// Scenario name.
    pub scenario: ScenarioKind,
    /// Controller mode.
    pub mode: &'static str,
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
}

/// How a run ended.
pub struct Outcome<M> {
    /// The summary also written to disk.
    pub summary: Summary<M>,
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
    } else if g.body_on_floor {
        Some("a part other than a foot touches the floor".into())
    } else {
        None
    }
}

/// Per-tick observer of a run (metrics); sees the truth, never feeds the controller.
pub trait Observer {
    /// The metrics type it produces.
    type Metrics: Serialize;
    /// One tick.
    fn observe(
        &mut self,
        sensors: &SensorSnapshot,
        truth: &GroundTruth,
        view: &ControllerView,
        row: &TraceRow,
    );
    /// Final metrics.
    fn finish(self) -> Self::Metrics;
}

/// What is being run, for the summary and the fall test.
#[derive(Debug, Clone, Copy)]
pub struct RunSpec {
    /// Scenario.
    pub scenario: ScenarioKind,
    /// Controller mode, as written in the summary.
    pub mode: &'static str,
    /// Nominal trunk COM height above the floor, m (falls are judged against it).
    pub z_nominal: f64,
}

/// Runs `controller` for the configured duration, writing `trace.csv` and `summary.json`
/// into `out`. Stops early at a fall (a result, not an error). Divergence is an error and
/// leaves no output.
pub fn run_loop<O: Observer>(
    spec: RunSpec,
    sim: &mut CoSim,
    controller: &mut dyn Controller,
    mut observer: O,
    cfg: &Config,
    out: &Path,
) -> Result<Outcome<O::Metrics>> {
    let RunSpec {
        scenario,
        mode,
        z_nominal,
    } = spec;
    let mut trace = CsvFile::create(out, "trace.csv")?;
    let ticks = (cfg.sim.duration / CONTROL_PERIOD).round() as u64;
    let mut fell = None;
    let mut last = None;
    let mut done = 0;
    for _ in 0..ticks {
        let (sensors, truth) = sim
            .tick(controller)
            .with_context(|| format!("scenario {scenario:?} ({mode})"))?;
        done += 1;
        let reason = fall_reason(&truth, z_nominal, cfg);
        let row = TraceRow::new(&truth, &controller.view(), reason.is_some());
        observer.observe(&sensors, &truth, &controller.view(), &row);
        trace.row(&row)?;
        last = Some(truth);
        if let Some(r) = reason {
            fell = Some((truth.t, r));
            break;
        }
    }
    let g = last.context("duration shorter than one control tick")?;
    let summary = Summary {
        scenario,
        mode,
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
        metrics: observer.finish(),
    };
    // Summary last: its presence means the trace beside it is complete.
    trace.commit()?;
    write_json(out, "summary.json", &summary)?;
    Ok(Outcome { summary })
}

struct StandObserver {
    z_target: f64,
    z_ref: Option<f64>,
    x0: Option<f64>,
    offset_sum: f64,
    n: u64,
    m: StandMetrics,
}

impl Observer for StandObserver {
    type Metrics = StandMetrics;
    fn observe(
        &mut self,
        _s: &SensorSnapshot,
        g: &GroundTruth,
        _v: &ControllerView,
        row: &TraceRow,
    ) {
        let x0 = *self.x0.get_or_insert(g.x);
        self.m.x_excursion = self.m.x_excursion.max((g.x - x0).abs());
        if row.zmp.is_finite() {
            self.m.zmp_max_abs = self.m.zmp_max_abs.max(row.zmp.abs());
        }
        if g.t >= 1.0 {
            let z_ref = *self.z_ref.get_or_insert(g.z);
            self.m.com_height_drift = self.m.com_height_drift.max((g.z - z_ref).abs());
            self.m.pitch_max_abs = self.m.pitch_max_abs.max(g.pitch.abs());
            self.offset_sum += (g.z - self.z_target).abs();
            self.n += 1;
        }
    }
    fn finish(mut self) -> StandMetrics {
        self.m.z_target = self.z_target;
        self.m.com_height_offset = if self.n > 0 {
            self.offset_sum / self.n as f64
        } else {
            f64::NAN
        };
        self.m
    }
}

/// Loads the model with the configured timestep.
pub fn load_model(path: &Path, cfg: &Config) -> Result<Model> {
    let mut model = Model::from_xml(path)?;
    for w in model.warnings() {
        eprintln!("fipm: MuJoCo warning while loading {}: {w}", path.display());
    }
    model.set_timestep(cfg.sim.timestep);
    Ok(model)
}

/// `fipm run stand`.
pub fn run_stand(model: &Model, cfg: &Config, out: &Path) -> Result<Outcome<StandMetrics>> {
    prepare_out_dir(out)?;
    let mut sim = CoSim::new(model)?;
    sim.place_standing(0.0, cfg.stand.z0, 0.0, 0.0)?;
    let params = sim.params().clone();
    let z_target = params.com_height(cfg.stand.z0);
    let mut ctl = Stand::new(params, cfg.stand.clone())?;
    let obs = StandObserver {
        z_target,
        z_ref: None,
        x0: None,
        offset_sum: 0.0,
        n: 0,
        m: StandMetrics::default(),
    };
    let spec = RunSpec {
        scenario: ScenarioKind::Stand,
        mode: "joint-servo",
        z_nominal: z_target,
    };
    run_loop(spec, &mut sim, &mut ctl, obs, cfg, out)
}

//! Scenarios: initial conditions, the controller, the run loop, the outputs.

use std::path::Path;

use anyhow::{Context, Result};
use serde::Serialize;

use crate::config::Config;
use crate::controller::fipm::{Fipm, Mode};
use crate::controller::stand::Stand;
use crate::disturbance::{Disturbance, Dumbbell, Pulse, Undisturbed};
use crate::mujoco::Model;
use crate::profile::Profile;
use crate::robot::SensorSnapshot;
use crate::sim::{
    CONTROL_PERIOD, CoSim, Controller, ControllerView, GroundTruth, StepEvent, Support,
};
use crate::trace::{CsvFile, prepare_out_dir, write_json};

/// Scenarios `fipm run` knows.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum ScenarioKind {
    /// Stand on both feet with joint servos.
    Stand,
    /// Walk after a desired-velocity profile (Figure 12).
    Walk,
    /// Step in place, v_d = 0.
    Step,
    /// Stepping in place, hit by the dumbbell (Figures 13-14; model models/dumbbell.xml).
    Dumbbell,
    /// A force pulse on the trunk (Figure 15a).
    Push,
    /// A force pulse on a calf (Figure 15b).
    Kick,
    /// Soft, slippery ground (Figure 15c).
    Snow,
    /// Rough ground of fixed stones (Figure 15d).
    Stones,
}

impl ScenarioKind {
    /// Whether the walking controller runs it.
    pub fn walks(self) -> bool {
        !matches!(self, ScenarioKind::Stand)
    }
    /// The model it runs on unless `--model` says otherwise.
    pub fn default_model(self) -> &'static str {
        match self {
            ScenarioKind::Dumbbell => concat!(env!("CARGO_MANIFEST_DIR"), "/models/dumbbell.xml"),
            _ => concat!(env!("CARGO_MANIFEST_DIR"), "/models/biped.xml"),
        }
    }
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
    /// What the disturbance did (dumbbell, pulse), or null.
    pub disturbance: serde_json::Value,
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
    /// A support exchange (walking controllers only).
    fn step(&mut self, _event: &StepEvent, _truth: &GroundTruth) {}
    /// Final metrics.
    fn finish(self) -> Self::Metrics;
}

/// Who acts in a run besides the physics.
pub struct Actors<'a, O> {
    /// The controller.
    pub controller: &'a mut dyn Controller,
    /// Metrics.
    pub observer: O,
    /// Disturbance acting on the simulation.
    pub disturbance: Box<dyn Disturbance>,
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
    /// Write `steps.csv`, one row per touchdown.
    pub steps: bool,
}

/// Runs `controller` for the configured duration, writing `trace.csv` and `summary.json`
/// into `out`. Stops early at a fall (a result, not an error). Divergence is an error and
/// leaves no output.
pub fn run_loop<O: Observer>(
    spec: RunSpec,
    sim: &mut CoSim,
    actors: Actors<O>,
    cfg: &Config,
    out: &Path,
) -> Result<Summary<O::Metrics>> {
    let Actors {
        controller,
        mut observer,
        mut disturbance,
    } = actors;
    let RunSpec {
        scenario,
        mode,
        z_nominal,
        steps,
    } = spec;
    let mut trace = CsvFile::create(out, "trace.csv")?;
    let mut steps_csv = if steps {
        Some(CsvFile::create(out, "steps.csv")?)
    } else {
        None
    };
    let ticks = (cfg.sim.duration / CONTROL_PERIOD).round() as u64;
    let mut fell = None;
    let mut last = None;
    let mut done = 0;
    for k in 0..ticks {
        disturbance.before_tick(k as f64 * CONTROL_PERIOD, sim)?;
        let (sensors, truth) = sim
            .tick(controller)
            .with_context(|| format!("scenario {scenario:?} ({mode})"))?;
        disturbance.after_tick(sim, &truth)?;
        done += 1;
        let reason = fall_reason(&truth, z_nominal, cfg);
        let view = controller.view();
        let row = TraceRow::new(&truth, &view, reason.is_some());
        observer.observe(&sensors, &truth, &view, &row);
        trace.row(&row)?;
        if let Some(ev) = controller.take_step() {
            observer.step(&ev, &truth);
            if let Some(f) = steps_csv.as_mut() {
                f.row(&ev)?;
            }
        }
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
        disturbance: disturbance.finish()?,
    };
    // Summary last: its presence means the files beside it are complete.
    trace.commit()?;
    if let Some(f) = steps_csv {
        f.commit()?;
    }
    write_json(out, "summary.json", &summary)?;
    Ok(summary)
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

/// Loads the model a scenario runs on: the dumbbell sized as configured, the snow's ground,
/// the stones laid on the floor of `path`.
pub fn prepare_model(kind: ScenarioKind, path: &Path, cfg: &Config) -> Result<Model> {
    match kind {
        ScenarioKind::Stones => {
            let dir = std::env::temp_dir();
            let scene = crate::disturbance::stones_scene(path, &cfg.stones, &dir)?;
            let model = load_model(&scene, cfg);
            let _ = std::fs::remove_file(&scene);
            model
        }
        ScenarioKind::Snow => {
            let mut model = load_model(path, cfg)?;
            crate::disturbance::set_ground(&mut model, &cfg.snow)?;
            Ok(model)
        }
        ScenarioKind::Dumbbell => {
            let mut model = load_model(path, cfg)?;
            Dumbbell::configure(&mut model, &cfg.dumbbell)?;
            Ok(model)
        }
        _ => load_model(path, cfg),
    }
}

/// `fipm run stand`.
pub fn run_stand(model: &Model, cfg: &Config, out: &Path) -> Result<Summary<StandMetrics>> {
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
        steps: false,
    };
    let actors = Actors {
        controller: &mut ctl,
        observer: obs,
        disturbance: Box::new(Undisturbed),
    };
    run_loop(spec, &mut sim, actors, cfg, out)
}

/// |error| histogram with 0.05 mm bins up to 0.1 m: percentiles in flat memory.
#[derive(Debug, Clone)]
struct Histogram {
    bins: Vec<u64>,
    n: u64,
}

impl Histogram {
    const BIN: f64 = 5e-5;
    fn new() -> Self {
        Histogram {
            bins: vec![0; 2001],
            n: 0,
        }
    }
    fn add(&mut self, v: f64) {
        let i = ((v.abs() / Self::BIN) as usize).min(self.bins.len() - 1);
        self.bins[i] += 1;
        self.n += 1;
    }
    /// Upper edge of the bin holding the `q` quantile (an over-estimate by at most one bin).
    fn quantile(&self, q: f64) -> f64 {
        let want = (q * self.n as f64).ceil() as u64;
        let mut acc = 0;
        for (i, &c) in self.bins.iter().enumerate() {
            acc += c;
            if acc >= want.max(1) {
                return (i + 1) as f64 * Self::BIN;
            }
        }
        f64::NAN
    }
}

/// Metrics of `walk` and `step` (all errors against ground truth).
#[derive(Debug, Serialize, Default)]
pub struct WalkMetrics {
    /// Trunk COM height the controller aims for (foot height + z0), m.
    pub z_target: f64,
    /// RMS of |z - z_target| after the first second, m.
    pub height_error_rms: f64,
    /// 99th percentile of |z - z_target| after the first second, m.
    pub height_error_p99: f64,
    /// RMS pitch error, rad.
    pub pitch_error_rms: f64,
    /// Largest |pitch error|, rad.
    pub pitch_error_max_abs: f64,
    /// RMS over steps of (mean vx - mean v_d) during the step, m/s.
    pub velocity_error_rms: f64,
    /// Largest |x - x0 - integral of v_d|, m.
    pub displacement_error_max: f64,
    /// Stance-foot centre of pressure relative to its ankle from the contact forces, lowest
    /// and highest, m.
    pub zmp_min: f64,
    /// See `zmp_min`.
    pub zmp_max: f64,
    /// ZMP of eq. 9 on the controller's data (the paper's Figure 14c), lowest and highest, m.
    pub zmp_cmd_min: f64,
    /// See `zmp_cmd_min`.
    pub zmp_cmd_max: f64,
    /// ZMP limits the ankle law used (foot edges less the margin), m.
    pub zmp_limits: [f64; 2],
    /// Commanded placement x_sw at touchdown, lowest and highest, m.
    pub x_sw_min: f64,
    /// See `x_sw_min`.
    pub x_sw_max: f64,
    /// Two-foot position error at touchdown (Figure 14d), largest |value|, m.
    pub foot_error_max_abs: f64,
    /// Touchdowns.
    pub steps: u64,
    /// Time after the profile's last change at which the step-averaged |vx| first fell
    /// below 0.02 m/s (null if never, or if the profile does not end at rest), s.
    pub rest_after_stop: Option<f64>,
    /// Largest step-averaged |vx| over the last 2 s, m/s.
    pub final_speed: f64,
}

struct WalkObserver {
    z_target: f64,
    pitch_des: f64,
    x0: Option<f64>,
    x_des: f64,
    height: Histogram,
    height_sq: f64,
    pitch_sq: f64,
    n: u64,
    n_height: u64,
    step_start: f64,
    step_vx: f64,
    step_vd: f64,
    step_n: u64,
    vel_sq: f64,
    stop_time: Option<f64>,
    duration: f64,
    m: WalkMetrics,
}

impl WalkObserver {
    fn new(
        z_target: f64,
        pitch_des: f64,
        zmp_limits: (f64, f64),
        profile: &Profile,
        duration: f64,
    ) -> Self {
        let ends_at_rest = profile.points().last().is_some_and(|p| p.1 == 0.0);
        WalkObserver {
            z_target,
            pitch_des,
            x0: None,
            x_des: 0.0,
            height: Histogram::new(),
            height_sq: 0.0,
            pitch_sq: 0.0,
            n: 0,
            n_height: 0,
            step_start: 0.0,
            step_vx: 0.0,
            step_vd: 0.0,
            step_n: 0,
            vel_sq: 0.0,
            stop_time: ends_at_rest.then(|| profile.last_change()),
            duration,
            m: WalkMetrics {
                z_target,
                zmp_min: f64::INFINITY,
                zmp_max: f64::NEG_INFINITY,
                zmp_cmd_min: f64::INFINITY,
                zmp_cmd_max: f64::NEG_INFINITY,
                zmp_limits: [zmp_limits.0, zmp_limits.1],
                x_sw_min: f64::INFINITY,
                x_sw_max: f64::NEG_INFINITY,
                ..Default::default()
            },
        }
    }
}

impl Observer for WalkObserver {
    type Metrics = WalkMetrics;
    fn observe(
        &mut self,
        _s: &SensorSnapshot,
        g: &GroundTruth,
        v: &ControllerView,
        row: &TraceRow,
    ) {
        let x0 = *self.x0.get_or_insert(g.x);
        self.x_des += v.vx_des * CONTROL_PERIOD;
        self.m.displacement_error_max = self
            .m
            .displacement_error_max
            .max((g.x - x0 - self.x_des).abs());
        let pe = g.pitch - self.pitch_des;
        self.pitch_sq += pe * pe;
        self.n += 1;
        self.m.pitch_error_max_abs = self.m.pitch_error_max_abs.max(pe.abs());
        if g.t >= 1.0 {
            let he = g.z - self.z_target;
            self.height.add(he);
            self.height_sq += he * he;
            self.n_height += 1;
        }
        if row.zmp.is_finite() {
            self.m.zmp_min = self.m.zmp_min.min(row.zmp);
            self.m.zmp_max = self.m.zmp_max.max(row.zmp);
        }
        if v.zmp_cmd.is_finite() {
            self.m.zmp_cmd_min = self.m.zmp_cmd_min.min(v.zmp_cmd);
            self.m.zmp_cmd_max = self.m.zmp_cmd_max.max(v.zmp_cmd);
        }
        self.step_vx += g.vx;
        self.step_vd += v.vx_des;
        self.step_n += 1;
    }

    fn step(&mut self, ev: &StepEvent, g: &GroundTruth) {
        self.m.steps += 1;
        self.m.x_sw_min = self.m.x_sw_min.min(ev.x_sw_cmd);
        self.m.x_sw_max = self.m.x_sw_max.max(ev.x_sw_cmd);
        self.m.foot_error_max_abs = self.m.foot_error_max_abs.max(ev.foot_error.abs());
        if self.step_n > 0 {
            let n = self.step_n as f64;
            let (vx, vd) = (self.step_vx / n, self.step_vd / n);
            self.vel_sq += (vx - vd).powi(2);
            if let Some(stop) = self.stop_time
                && self.step_start >= stop
                && self.m.rest_after_stop.is_none()
                && vx.abs() < 0.02
            {
                self.m.rest_after_stop = Some(g.t - stop);
            }
            if g.t >= self.duration - 2.0 {
                self.m.final_speed = self.m.final_speed.max(vx.abs());
            }
        }
        self.step_start = g.t;
        self.step_vx = 0.0;
        self.step_vd = 0.0;
        self.step_n = 0;
    }

    fn finish(mut self) -> WalkMetrics {
        let nh = self.n_height.max(1) as f64;
        self.m.height_error_rms = (self.height_sq / nh).sqrt();
        self.m.height_error_p99 = self.height.quantile(0.99);
        self.m.pitch_error_rms = (self.pitch_sq / self.n.max(1) as f64).sqrt();
        self.m.velocity_error_rms = (self.vel_sq / self.m.steps.max(1) as f64).sqrt();
        self.m
    }
}

/// `fipm run walk` and `fipm run step`: the walking controller after `profile`.
pub fn run_walk(
    model: &Model,
    cfg: &Config,
    scenario: ScenarioKind,
    mode: Mode,
    profile: Profile,
    out: &Path,
) -> Result<Summary<WalkMetrics>> {
    prepare_out_dir(out)?;
    let mut sim = CoSim::new(model)?;
    sim.place_standing(0.0, cfg.walk.z0, cfg.walk.pitch_des, 0.0)?;
    let params = sim.params().clone();
    let z_target = params.com_height(cfg.walk.z0);
    let ctl = Fipm::new(params, cfg.walk.clone(), mode, profile.clone());
    let obs = WalkObserver::new(
        z_target,
        cfg.walk.pitch_des,
        ctl.zmp_limits(),
        &profile,
        cfg.sim.duration,
    );
    let mut ctl = ctl;
    let disturbance: Box<dyn Disturbance> = match scenario {
        ScenarioKind::Dumbbell => Box::new(Dumbbell::new(&sim, &cfg.dumbbell, out)?),
        ScenarioKind::Push => Box::new(Pulse::new(&sim, &cfg.push)?),
        ScenarioKind::Kick => Box::new(Pulse::new(&sim, &cfg.kick)?),
        _ => Box::new(Undisturbed),
    };
    let spec = RunSpec {
        scenario,
        mode: mode.label(),
        z_nominal: z_target,
        steps: true,
    };
    let actors = Actors {
        controller: &mut ctl,
        observer: obs,
        disturbance,
    };
    run_loop(spec, &mut sim, actors, cfg, out)
}

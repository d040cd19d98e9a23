//! Beyond the paper: the phase portrait of the whole robot in MuJoCo under the pushes of
//! Figure 7 (same velocity changes, while stepping in place), beside what the reduced model
//! predicts from the same state, to show how well the reduced model stands for the robot.
//!
//! Each push starts from the paper's state for it, as near as the robot comes to it: for O,
//! rest over the support ((x_st, xdot_st) = (0, 0)), the tick of stepping in place within
//! 0.8 s after 2 s nearest to it; for A and F, a body moving at `phase.trigger_speed` towards
//! its support on the E = 0 line (x_st = -v / w), the tick nearest to it once the robot,
//! walking at that speed, has been told to stop (v_d stepping to 0 at 4 s) and comes to
//! rest over its support, as the paper's body does. The tick is found by a run without the
//! push (runs are deterministic, so the pushed run is the same up to then); the state found
//! is reported beside the one asked for.

use std::io::Write;
use std::path::Path;

use anyhow::{Context, Result};
use serde::Serialize;

use crate::config::{Config, PulseConfig};
use crate::controller::{Mode, Support};
use crate::lipm::orbit_energy;
use crate::mujoco::Model;
use crate::profile::Profile;
use crate::reduced::{PhaseRow, ReducedLaws, episode};
use crate::robot::RobotParams;
use crate::trace::{CsvFile, write_json};

use crate::experiment::observe::{Observer, Tick};
use crate::experiment::registry::built_in;
use crate::experiment::runner::Summary;
use crate::experiment::scenario::{self, ModelSource, RunMetrics, RunOptions, Scenario};

/// How long a push lasts, s: short against the 0.4 s step, as the paper's instantaneous jumps.
const PUSH_DURATION: f64 = 0.02;
/// The push comes after this, s: stepping in place has settled by then.
const PUSH_TIME: f64 = 2.0;
/// The window after `PUSH_TIME` searched for the common state, s: two steps of 0.4 s.
const SEARCH: f64 = 0.8;
/// How long after the push the two are compared, s.
const HORIZON: f64 = 3.0;
/// A and F: the walk at `phase.trigger_speed` is told to stop from this time, s.
const STOP_FROM: f64 = 4.0;
/// ... over this long, s; the tick nearest the paper's state is searched from then on, so
/// that v_d is 0 at every push and what follows it is the push's alone. A step (1 ms: a
/// profile's points need distinct times): the body keeps its walking state into the next
/// touchdown, where it comes nearest the paper's state; on the ground that holds a foot a
/// ramp of 0.25 s let the ankle slow the FIPM first, and it had passed its support before
/// the search began.
const STOP_OVER: f64 = 0.001;
/// ... and the tick nearest the paper's state is searched until this long after `STOP_FROM`, s.
const STOP_SEARCH: f64 = 2.5;

/// One row of `mujoco.csv`.
#[derive(Debug, Serialize)]
struct Row {
    /// mujoco or reduced.
    source: &'static str,
    /// ipm or fipm (the paper calls them models, hence the column's name).
    #[serde(rename = "model")]
    mode: &'static str,
    push: &'static str,
    /// Time since the end of the push, s.
    #[serde(serialize_with = "crate::precision::decimals::<6, _>")]
    t: f64,
    /// COM relative to the stance ankle (the controller's view for MuJoCo), m.
    #[serde(serialize_with = "crate::precision::decimals::<5, _>")]
    x: f64,
    /// Velocity, m/s.
    #[serde(serialize_with = "crate::precision::decimals::<5, _>")]
    xdot: f64,
    /// COM, world, relative to where it was at the end of the push, m.
    #[serde(serialize_with = "crate::precision::decimals::<5, _>")]
    x_world: f64,
    /// TD at a touchdown.
    event: &'static str,
}

/// Whole robot against reduced model for one push and one mode.
#[derive(Debug, Serialize)]
pub struct Comparison {
    /// A, F or O.
    pub push: &'static str,
    /// ipm or fipm (`model` in the file: the paper calls them models).
    #[serde(rename = "model")]
    pub mode: &'static str,
    /// Velocity change asked for, m/s.
    pub dv: f64,
    /// When the push began, s (the tick nearest the common state).
    pub push_time: f64,
    /// The paper's state before this push: x (m), xdot (m/s) relative to the support.
    pub paper_state: [f64; 2],
    /// State just before the push, as the controller saw it: x (m), xdot (m/s), the tick
    /// nearest `paper_state`.
    pub before_push: [f64; 2],
    /// COM height above the ankle the reduced model used (the robot's mean), m.
    pub z0: f64,
    /// State right after the push, as the controller saw it: x (m), xdot (m/s).
    pub after_push: [f64; 2],
    /// Orbit energy about the ankle right after the push, J/kg, as the controller saw it.
    pub energy_after: f64,
    /// The same from MuJoCo's state: the trunk COM's velocity and its x from the stance
    /// ankle, J/kg. Apart from `energy_after` where the push lifted the stance foot: in
    /// flight the controller's estimate holds its value (`walk.ballistic_flight`) and does
    /// not see the push until a foot is down.
    pub energy_after_truth: f64,
    /// Largest world excursion within the horizon: robot, reduced model, m.
    pub excursion: [f64; 2],
    /// Touchdowns within the horizon: robot, reduced model.
    pub steps: [u32; 2],
    /// The robot fell.
    pub fell: bool,
    /// When, s (null if it did not).
    pub fall_time: Option<f64>,
    /// It fell before the push came: the fields above it are null, nothing to compare.
    pub fell_before_push: bool,
}

/// Runs the pushes A, F, O in both modes; writes `DIR/mujoco.csv`, `DIR/mujoco-summary.json`
/// and each run's files under `DIR/mujoco-<push>-<mode>/`.
pub fn run(
    model: &Model,
    cfg: &Config,
    robot: &RobotParams,
    out: &Path,
) -> Result<Vec<Comparison>> {
    crate::trace::prepare_out_dir(out)?;
    let mut csv = CsvFile::create(out, "mujoco.csv")?;
    let mut reports = Vec::new();
    for (push, dv) in [
        ("A", cfg.phase.a_dv),
        ("F", cfg.phase.f_dv),
        ("O", cfg.phase.o_dv),
    ] {
        for mode in Mode::BOTH {
            let p = Push {
                name: push,
                dv,
                mode,
            };
            // Each mode at its own values ([walk.MODE]).
            let cfg = cfg.for_mode(mode.label())?;
            reports.push(push_once(model, &cfg, robot, out, &p, &mut csv)?);
        }
    }
    csv.commit()?;
    write_json(out, "mujoco-summary.json", &reports)?;
    Ok(reports)
}

/// One push of Figure 7 on one mode.
struct Push {
    /// A, F or O.
    name: &'static str,
    /// The velocity change, m/s.
    dv: f64,
    mode: Mode,
}

/// The whole robot pushed by `p` at its common state, then the reduced model from the state
/// the push left; both trajectories into `csv`.
fn push_once(
    model: &Model,
    cfg: &Config,
    robot: &RobotParams,
    out: &Path,
    p: &Push,
    csv: &mut CsvFile,
) -> Result<Comparison> {
    let start_state = Start::of(p.name, cfg, robot);
    let (push_time, before_push) = common_state(model, cfg, robot, p.mode, &start_state)?;
    let mut c = cfg.clone();
    c.sim.duration = push_time + PUSH_DURATION + HORIZON;
    c.push = PulseConfig {
        force: robot.mass * p.dv / PUSH_DURATION,
        duration: PUSH_DURATION,
        time: push_time,
        body: "body".into(),
    };
    // The push is built here, not typed by the user: say which input sized it.
    c.validate().with_context(|| {
        format!(
            "push {}: a velocity change of {} m/s on the {} kg robot needs {} N for {} s",
            p.name, p.dv, robot.mass, c.push.force, PUSH_DURATION
        )
    })?;
    let dir = out.join(format!("mujoco-{}-{}", p.name, p.mode.label()));
    let start = push_time + PUSH_DURATION;
    let mut collect = Collect {
        from: start,
        rows: Vec::new(),
    };
    let o = push_run(
        model,
        &c,
        p.mode,
        start_state.profile.clone(),
        Some(&dir),
        &mut collect,
    )?;
    let after = collect.rows;
    let mut report = Comparison {
        push: p.name,
        mode: p.mode.label(),
        dv: p.dv,
        push_time,
        paper_state: start_state.target,
        before_push,
        z0: f64::NAN,
        after_push: [f64::NAN; 2],
        energy_after: f64::NAN,
        energy_after_truth: f64::NAN,
        excursion: [f64::NAN; 2],
        steps: [0, 0],
        fell: o.fell,
        fall_time: o.fall_time,
        fell_before_push: true,
    };
    let Some(first) = after.first() else {
        // It fell before the push (the paper preset's IPM does): a result, reported with
        // nothing to compare.
        return Ok(report);
    };
    let z0 = after.iter().map(|r| r.z_st).sum::<f64>() / after.len() as f64;
    let laws = ReducedLaws {
        z0,
        ..ReducedLaws::new(&cfg.walk, robot)
    };
    let reduced = episode(
        p.mode,
        (first.x_st, first.vx_est),
        &laws,
        cfg.phase.dt,
        HORIZON,
    );
    let (robot_excursion, robot_steps) = write_robot(csv, p, start, &after)?;
    let reduced_excursion = write_reduced(csv, p, &reduced)?;
    report.z0 = z0;
    report.after_push = [first.x_st, first.vx_est];
    report.energy_after = orbit_energy(first.vx_est, first.x_st, robot.g, z0);
    report.energy_after_truth = orbit_energy(first.vx_true, first.x_st_true, robot.g, z0);
    report.excursion = [robot_excursion, reduced_excursion];
    report.steps = [
        robot_steps,
        reduced.iter().filter(|r| r.event == "TD").count() as u32,
    ];
    report.fell_before_push = false;
    Ok(report)
}

/// The robot's rows after the push; its largest world excursion, m, and its touchdowns.
fn write_robot(csv: &mut CsvFile, p: &Push, start: f64, after: &[Sample]) -> Result<(f64, u32)> {
    let first = &after[0];
    let mut steps = 0;
    let mut excursion: f64 = 0.0;
    for (k, r) in after.iter().enumerate() {
        let td = k > 0 && r.support != after[k - 1].support;
        steps += td as u32;
        excursion = excursion.max((r.x_world - first.x_world).abs());
        csv.row(&Row {
            source: "mujoco",
            mode: p.mode.label(),
            push: p.name,
            t: r.t - start,
            x: r.x_st,
            xdot: r.vx_est,
            x_world: r.x_world - first.x_world,
            event: if td { "TD" } else { "" },
        })?;
    }
    Ok((excursion, steps))
}

/// The reduced model's rows; its largest world excursion, m.
fn write_reduced(csv: &mut CsvFile, p: &Push, reduced: &[PhaseRow]) -> Result<f64> {
    let mut excursion: f64 = 0.0;
    let x0 = reduced.first().map_or(0.0, |r| r.x_world);
    for r in reduced {
        excursion = excursion.max((r.x_world - x0).abs());
        csv.row(&Row {
            source: "reduced",
            mode: p.mode.label(),
            push: p.name,
            t: r.t,
            x: r.x,
            xdot: r.xdot,
            x_world: r.x_world - x0,
            event: r.event,
        })?;
    }
    Ok(excursion)
}

/// Where a push of Figure 7 starts: the paper's state, the desired velocity that brings the
/// robot there, and the window searched for the tick nearest to it.
struct Start {
    /// (x_st, xdot_st), m and m/s.
    target: [f64; 2],
    profile: Profile,
    /// From, to, s.
    window: (f64, f64),
}

impl Start {
    fn of(push: &str, cfg: &Config, robot: &RobotParams) -> Self {
        if push == "O" {
            return Start {
                target: [0.0, 0.0],
                profile: Profile::zero(),
                window: (PUSH_TIME, PUSH_TIME + SEARCH),
            };
        }
        let v = cfg.phase.trigger_speed;
        let w = (robot.g / cfg.walk.z0).sqrt();
        Start {
            // On the E = 0 line towards the support: x = -v / w.
            target: [-v / w, v],
            profile: Profile::new(vec![
                (0.0, 0.0),
                (1.0, 0.0),
                (2.0, v),
                (STOP_FROM, v),
                (STOP_FROM + STOP_OVER, 0.0),
            ])
            .expect("a valid profile: trigger_speed is within the profile's range"),
            window: (STOP_FROM + STOP_OVER, STOP_FROM + STOP_SEARCH),
        }
    }
}

/// The tick of `mode`'s unpushed run within `start`'s window whose state (as the
/// controller sees it) is nearest `start.target`, by the pendulum's own scale
/// (w x_st, xdot_st) with w = sqrt(g / z_st); and that state. A run that falls first keeps
/// the window's start (nothing to push).
fn common_state(
    model: &Model,
    cfg: &Config,
    robot: &RobotParams,
    mode: Mode,
    start: &Start,
) -> Result<(f64, [f64; 2])> {
    let mut c = cfg.clone();
    c.sim.duration = start.window.1;
    c.push.force = 0.0;
    let mut probe = Collect {
        from: start.window.0,
        rows: Vec::new(),
    };
    push_run(model, &c, mode, start.profile.clone(), None, &mut probe)?;
    let [tx, tv] = start.target;
    let distance = |r: &Sample| {
        let w = (robot.g / r.z_st.max(1e-3)).sqrt();
        (w * (r.x_st - tx)).hypot(r.vx_est - tv)
    };
    Ok(probe
        .rows
        .iter()
        .min_by(|a, b| distance(a).total_cmp(&distance(b)))
        .map_or((start.window.0, [f64::NAN; 2]), |r| {
            (r.t, [r.x_st, r.vx_est])
        }))
}

/// The controller's view of the pendulum and the true trunk position, per tick after `from`.
struct Collect {
    from: f64,
    rows: Vec<Sample>,
}

struct Sample {
    t: f64,
    x_st: f64,
    z_st: f64,
    vx_est: f64,
    support: Support,
    /// Trunk COM world x, m (ground truth, for the excursion).
    x_world: f64,
    /// Trunk COM velocity, m/s, and x from the stance ankle (both ankles' middle in double
    /// support), m: ground truth.
    vx_true: f64,
    x_st_true: f64,
}

impl Observer for Collect {
    fn observe(&mut self, tick: &Tick) {
        if tick.truth.t >= self.from - 1e-9 {
            self.rows.push(Sample {
                t: tick.truth.t,
                x_st: tick.view.x_st,
                z_st: tick.view.z_st,
                vx_est: tick.view.vx,
                support: tick.view.support,
                x_world: tick.truth.x,
                vx_true: tick.truth.vx,
                x_st_true: tick.truth.x
                    - match tick.view.support {
                        Support::Single(side) => tick.truth.ankle[side.index()][0],
                        Support::Double => 0.5 * (tick.truth.ankle[0][0] + tick.truth.ankle[1][0]),
                    },
            });
        }
    }
}

/// The push scenario on `model` in `mode` after `profile`, into `out` (a folder the
/// phase-plane command holds) if given, `probe` seeing every tick.
fn push_run(
    model: &Model,
    cfg: &Config,
    mode: Mode,
    profile: Profile,
    out: Option<&Path>,
    probe: &mut dyn Observer,
) -> Result<Summary<RunMetrics>> {
    let opts = RunOptions {
        out,
        out_held: true,
        profile: Some(profile),
        probe: Some(probe),
        model: ModelSource::Loaded(model),
        duration: None,
        branch: None,
        ..Default::default()
    };
    let make = |r: &RobotParams, c: &Config, p: &Profile| Ok(built_in(mode, r, c, p));
    scenario::run(Scenario::PUSH, mode.label(), make, cfg, opts)
}

/// The whole robot's part of `fipm phase-plane --mujoco`'s line: the pushes and the falls.
pub(crate) fn line(comparisons: &[Comparison]) -> String {
    let falls = comparisons.iter().filter(|c| c.fell).count();
    format!("MuJoCo: {} pushes, {falls} falls", comparisons.len())
}

/// `fipm phase-plane --mujoco`'s report on the whole robot.
pub fn report(comparisons: &[Comparison], out: &mut dyn Write) -> Result<()> {
    for c in comparisons {
        if c.fell_before_push {
            writeln!(
                out,
                "MuJoCo {} {:4}: fell at t = {:.3} s, before the push",
                c.push,
                c.mode,
                c.fall_time.unwrap_or(f64::NAN)
            )?;
            continue;
        }
        writeln!(
            out,
            "MuJoCo {} {:4}: pushed at {:.3} s from x {:+.4} m, xdot {:+.4} m/s (the paper's state: {:+.4} m, {:+.4} m/s); E after {:.4} (MuJoCo's state: {:.4}), excursion robot {:.3} m / reduced {:.3} m, steps {} / {}, fell {}",
            c.push,
            c.mode,
            c.push_time,
            c.before_push[0],
            c.before_push[1],
            c.paper_state[0],
            c.paper_state[1],
            c.energy_after,
            c.energy_after_truth,
            c.excursion[0],
            c.excursion[1],
            c.steps[0],
            c.steps[1],
            c.fell
        )?;
    }
    Ok(())
}

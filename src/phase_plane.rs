//! The reduced model of the paper's "Comparative analysis in phase-plane" (Figures 6, 7):
//! the linear inverted pendulum at z0 with support exchange at touchdown (eq. 29), and for
//! the FIPM a stance ZMP inside the foot driven by the same ankle law as the full controller
//! (eq. 22 within eq. 16, [`crate::controller::laws`]) (eq. 30). Swing-foot placement is the
//! full controller's eq. 24. No MuJoCo.
//!
//! `x` is the COM relative to the current stance ankle, `p` the stance ZMP relative to the
//! same ankle (0 for the IPM): x'' = g / z0 (x - p). The energy logged is taken about the
//! current pivot p: E = x'^2 / 2 - g / (2 z0) (x - p)^2 (eq. 28 for p = 0).

use serde::{Deserialize, Serialize};

use crate::controller::fipm::Mode;
use crate::controller::laws::{self, Plant};
use crate::lipm::{omega, orbit_energy, step};

/// Reduced-model settings (`[phase]` in the configuration).
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct PhaseConfig {
    /// Pendulum height, m (the paper's 0.7).
    pub z0: f64,
    /// Integration step, s.
    pub dt: f64,
    /// Simulated time, s.
    pub duration: f64,
    /// Start: COM this far from the ankle on the E = 0 line, moving toward it, m.
    pub start_x: f64,
    /// Disturbances A and F fire when the approaching body has slowed to this speed, m/s
    /// (0.2 m/s makes the paper's energies: E = v dv + dv^2 / 2).
    pub trigger_speed: f64,
    /// Velocity change of disturbance A, m/s.
    pub a_dv: f64,
    /// Velocity change of disturbance F, m/s.
    pub f_dv: f64,
    /// Velocity change of disturbance O, m/s.
    pub o_dv: f64,
    /// Fixed times for A, F, O, s; negative: the default trigger (A, F at `trigger_speed`,
    /// O when the body is at rest).
    pub a_time: f64,
    /// See `a_time`.
    pub f_time: f64,
    /// See `a_time`.
    pub o_time: f64,
    /// Swing duration before a touchdown, s (the full controller's step period).
    pub swing_time: f64,
    /// Eq. 22 response time dT of the reduced FIPM, s. Stopping on the E = 0 orbit needs
    /// dT < sqrt(z0 / g) = 0.27 s.
    pub ankle_dt: f64,
    /// Touchdowns aim at E = -reversal_energy about the new ankle, J/kg: just inside the
    /// stopping orbit, so that the body turns back before the new ankle.
    pub reversal_energy: f64,
}

impl Default for PhaseConfig {
    fn default() -> Self {
        PhaseConfig {
            z0: 0.7,
            dt: 1e-3,
            duration: 12.0,
            start_x: -0.1,
            trigger_speed: 0.2,
            a_dv: 0.29,
            f_dv: 0.12,
            o_dv: 0.08,
            a_time: -1.0,
            f_time: -1.0,
            o_time: -1.0,
            swing_time: 0.4,
            reversal_energy: 0.003,
            ankle_dt: 0.15,
        }
    }
}

/// What the reduced model shares with the walking controller and the robot model.
#[derive(Debug, Clone, Copy)]
pub struct SharedLaws {
    /// |x_sw| limit, m.
    pub placement_limit: f64,
    /// ZMP limits relative to the ankle, m (the model's heel and toe less the margin).
    pub heel: f64,
    /// See `heel`.
    pub toe: f64,
    /// Mass, kg, and gravity, m/s^2.
    pub mass: f64,
    /// Gravity, m/s^2.
    pub g: f64,
}

/// One row of `phase.csv`.
#[derive(Debug, Clone, Serialize)]
pub struct PhaseRow {
    /// ipm or fipm.
    pub model: &'static str,
    /// Time, s.
    pub t: f64,
    /// COM relative to the stance ankle, m.
    pub x: f64,
    /// Velocity, m/s.
    pub xdot: f64,
    /// Orbit energy about the pivot, J/kg.
    pub energy: f64,
    /// Stance ZMP relative to the ankle, m.
    pub zmp: f64,
    /// Stance foot, L or R.
    pub stance: &'static str,
    /// A, F, O (a disturbance), TD (touchdown) or empty.
    pub event: &'static str,
    /// COM world position, m.
    pub x_world: f64,
}

/// What happened around one disturbance.
#[derive(Debug, Clone, Serialize)]
pub struct DisturbanceReport {
    /// A, F or O.
    pub name: &'static str,
    /// When it fired, s.
    pub t: f64,
    /// Velocity change, m/s.
    pub dv: f64,
    /// Orbit energy about the ankle just after it, J/kg.
    pub energy_after: f64,
    /// Orbit energy about the pivot just after the ZMP responded (one step later), J/kg.
    pub energy_after_zmp: f64,
    /// Energy about the pivot just before the next touchdown (null if none came), J/kg.
    pub energy_before_touchdown: Option<f64>,
    /// Touchdowns before the next disturbance or the end.
    pub steps: u32,
    /// Largest |x_world - x_world at the disturbance| until the next one, m.
    pub excursion: f64,
    /// |xdot| < 0.01 m/s within 2 s and until the next disturbance.
    pub settled: bool,
    /// Time after the disturbance from which |xdot| < 0.01 m/s until the next one, s.
    pub rest_after: Option<f64>,
    /// Time after the disturbance from which |E| < 0.003 J/kg until the next one, s.
    pub energy_zero_after: Option<f64>,
    /// Largest |E about the pivot| over the last second before the next disturbance, J/kg.
    pub energy_residual: f64,
}

/// The reduced FIPM's stance ZMP (m from the ankle) at state (x, v), by eq. 22 within
/// eq. 16 with the goal "stop over the support point": the E = 0 orbit v_d = -w x, its rate
/// w^2 x fed forward (eq. 21 before the paper approximates x'' by the velocity error), so that
/// on that orbit the ankle does nothing, as in Figure 7(b). Off the orbit the error
/// e = v + w x obeys e' = (w - 1/dT) e: dT must be below 1/w.
pub fn fipm_zmp(x: f64, v: f64, z0: f64, dt_response: f64, laws_: &SharedLaws) -> f64 {
    let plant = Plant {
        mass: laws_.mass,
        g: laws_.g,
        foot_height: 0.0,
    };
    let w = omega(laws_.g, z0);
    let target = laws::VelocityTarget {
        v: -w * x,
        a: w * w * x,
    };
    let (lo, hi) = laws::ankle_torque_range(&plant, laws_.heel, laws_.toe, 0.0, 0.0);
    let t_a = laws::ankle_velocity_law(&plant, z0, dt_response, 0.0, x, target, v).clamp(lo, hi);
    laws::zmp_of_torque(&plant, t_a, 0.0, 0.0)
}

/// Whether the reduced FIPM, from (x, v) with no step, comes to rest (|v| < 1 mm/s) over
/// its foot within `horizon` s.
pub fn ankle_alone_recovers(
    x: f64,
    v: f64,
    cfg: &PhaseConfig,
    laws_: &SharedLaws,
    horizon: f64,
) -> bool {
    let w = omega(laws_.g, cfg.z0);
    let (mut x, mut v) = (x, v);
    for _ in 0..(horizon / cfg.dt) as usize {
        let p = fipm_zmp(x, v, cfg.z0, cfg.ankle_dt, laws_);
        (x, v) = step(x, v, p, w, cfg.dt);
        if x.abs() > 1.0 {
            return false;
        }
    }
    v.abs() < 1e-3 && x > laws_.heel && x < laws_.toe
}

/// The reduced model's state: COM relative to the stance ankle, the ankle in the world, and
/// the swing in progress.
#[derive(Debug, Clone, Copy)]
pub struct Reduced {
    /// COM relative to the stance ankle, m.
    pub x: f64,
    /// Velocity, m/s.
    pub v: f64,
    /// Stance ankle, world, m.
    pub ankle: f64,
    /// Stance foot is the left one.
    pub stance_left: bool,
    swing_clock: Option<f64>,
}

impl Reduced {
    /// At (x, v) over an ankle at `ankle`, no swing under way.
    pub fn new(x: f64, v: f64, ankle: f64) -> Self {
        Reduced {
            x,
            v,
            ankle,
            stance_left: true,
            swing_clock: None,
        }
    }

    /// The control half of a tick: the stance ZMP (the ankle law for the FIPM, the ankle
    /// itself for the IPM) and the stepping: a swing starts while the capture point is outside
    /// what the foot can hold, and lands `swing_time` later just inside the E = 0 orbit (the
    /// paper: "just below 0 for guaranteeing the biped motion reverted"). Returns the ZMP to
    /// integrate with and, at a touchdown, the energy about the pivot just before it.
    pub fn control(
        &mut self,
        mode: Mode,
        cfg: &PhaseConfig,
        laws_: &SharedLaws,
    ) -> (f64, Option<f64>) {
        let w = omega(laws_.g, cfg.z0);
        let (heel, toe) = match mode {
            Mode::Fipm => (laws_.heel, laws_.toe),
            Mode::Ipm => (0.0, 0.0),
        };
        let p = match mode {
            Mode::Fipm => fipm_zmp(self.x, self.v, cfg.z0, cfg.ankle_dt, laws_),
            Mode::Ipm => 0.0,
        };
        let capture = self.x + self.v / w;
        if self.swing_clock.is_none() && (capture < heel - 1e-3 || capture > toe + 1e-3) {
            self.swing_clock = Some(0.0);
        }
        if let Some(c) = self.swing_clock.as_mut() {
            *c += cfg.dt;
            if *c >= cfg.swing_time {
                let before = orbit_energy(self.v, self.x - p, laws_.g, cfg.z0);
                let x_sw = laws::orbit_placement(self.v, w, -cfg.reversal_energy)
                    .clamp(-laws_.placement_limit, laws_.placement_limit);
                self.ankle += self.x + x_sw;
                self.x = -x_sw;
                self.stance_left = !self.stance_left;
                self.swing_clock = None;
                return (0.0, Some(before));
            }
        }
        (p, None)
    }

    /// The integration half: exact over `dt` with the ZMP `p` held.
    pub fn integrate(&mut self, p: f64, cfg: &PhaseConfig, laws_: &SharedLaws) {
        (self.x, self.v) = step(self.x, self.v, p, omega(laws_.g, cfg.z0), cfg.dt);
    }

    fn row(
        &self,
        model: &'static str,
        t: f64,
        p: f64,
        event: &'static str,
        cfg: &PhaseConfig,
        laws_: &SharedLaws,
    ) -> PhaseRow {
        PhaseRow {
            model,
            t,
            x: self.x,
            xdot: self.v,
            energy: orbit_energy(self.v, self.x - p, laws_.g, cfg.z0),
            zmp: p,
            stance: if self.stance_left { "L" } else { "R" },
            event,
            x_world: self.ankle + self.x,
        }
    }
}

/// The reduced model from (x, v) relative to the stance ankle, undisturbed, for `duration` s:
/// its prediction of what the whole robot does from that state.
pub fn episode(
    mode: Mode,
    x: f64,
    v: f64,
    cfg: &PhaseConfig,
    laws_: &SharedLaws,
    duration: f64,
) -> Vec<PhaseRow> {
    let mut r = Reduced::new(x, v, 0.0);
    let mut rows = Vec::new();
    for i in 0..=(duration / cfg.dt).round() as u64 {
        let (p, td) = r.control(mode, cfg, laws_);
        rows.push(r.row(
            mode.label(),
            i as f64 * cfg.dt,
            p,
            if td.is_some() { "TD" } else { "" },
            cfg,
            laws_,
        ));
        r.integrate(p, cfg, laws_);
    }
    rows
}

/// Runs one model through the Figure 7 sequence; returns its rows and reports.
pub fn simulate(
    mode: Mode,
    cfg: &PhaseConfig,
    laws_: &SharedLaws,
) -> (Vec<PhaseRow>, Vec<DisturbanceReport>) {
    let w = omega(laws_.g, cfg.z0);
    let label = mode.label();
    let mut r = Reduced::new(cfg.start_x, -w * cfg.start_x, -cfg.start_x);
    let mut rows = Vec::new();
    let mut reports: Vec<DisturbanceReport> = Vec::new();
    let mut pending = [
        ("A", cfg.a_dv, cfg.a_time),
        ("F", cfg.f_dv, cfg.f_time),
        ("O", cfg.o_dv, cfg.o_time),
    ]
    .into_iter();
    let mut next = pending.next();
    let mut since_last = 0.0;
    let mut rest_since: Option<f64> = None;
    let steps = (cfg.duration / cfg.dt).round() as u64;
    let mut pushed_at = 0.0;
    for i in 0..=steps {
        let t = i as f64 * cfg.dt;
        let mut event = "";
        if let Some((name, dv, at)) = next {
            let approaching = r.v > 0.0 && r.x < 0.0;
            let fire = if at >= 0.0 {
                t >= at
            } else if name == "O" {
                // At rest over the support point, or (a point foot never is) after 3 s.
                (rest_since.is_some_and(|s| t - s > 0.5) && r.x.abs() < 0.005) || since_last > 3.0
            } else {
                approaching && r.v <= cfg.trigger_speed && (since_last > 0.5 || reports.is_empty())
            };
            if fire {
                r.v += dv;
                event = name;
                reports.push(DisturbanceReport {
                    name,
                    t,
                    dv,
                    energy_after: orbit_energy(r.v, r.x, laws_.g, cfg.z0),
                    energy_after_zmp: f64::NAN,
                    energy_before_touchdown: None,
                    steps: 0,
                    excursion: 0.0,
                    settled: false,
                    rest_after: None,
                    energy_zero_after: None,
                    energy_residual: 0.0,
                });
                since_last = 0.0;
                rest_since = None;
                pushed_at = r.ankle + r.x;
                next = pending.next();
            }
        }
        let (p, touchdown) = r.control(mode, cfg, laws_);
        if let Some(before) = touchdown {
            event = "TD";
            if let Some(rep) = reports.last_mut() {
                rep.energy_before_touchdown.get_or_insert(before);
                rep.steps += 1;
            }
        }
        let row = r.row(label, t, p, event, cfg, laws_);
        if let Some(rep) = reports.last_mut() {
            if rep.energy_after_zmp.is_nan() && event != rep.name {
                rep.energy_after_zmp = row.energy;
            }
            rep.excursion = rep.excursion.max((row.x_world - pushed_at).abs());
        }
        rows.push(row);
        if r.v.abs() < 0.01 {
            rest_since.get_or_insert(t);
        } else {
            rest_since = None;
        }
        since_last += cfg.dt;
        r.integrate(p, cfg, laws_);
    }
    // Settling and residual energy per disturbance window.
    let n = reports.len();
    for k in 0..n {
        let t0 = reports[k].t;
        let t1 = if k + 1 < n {
            reports[k + 1].t
        } else {
            cfg.duration + cfg.dt
        };
        let window: Vec<&PhaseRow> = rows.iter().filter(|r| r.t >= t0 && r.t < t1).collect();
        // The last sample that breaks a condition; the condition holds after it.
        let holds_after = |ok: &dyn Fn(&PhaseRow) -> bool| -> Option<f64> {
            match window.iter().rposition(|r| !ok(r)) {
                None => Some(0.0),
                Some(i) if i + 1 < window.len() => Some(window[i + 1].t - t0),
                Some(_) => None,
            }
        };
        let rest = holds_after(&|r| r.xdot.abs() < 0.01);
        reports[k].rest_after = rest;
        reports[k].settled = rest.is_some_and(|t| t <= 2.0);
        reports[k].energy_zero_after = holds_after(&|r| r.energy.abs() < 0.003);
        reports[k].energy_residual = window
            .iter()
            .filter(|r| r.t >= t1 - 1.0)
            .map(|r| r.energy.abs())
            .fold(0.0, f64::max);
    }
    (rows, reports)
}

impl SharedLaws {
    /// The walking controller's laws and the model's foot.
    pub fn from_walk(w: &crate::config::WalkConfig, robot: &crate::robot::RobotParams) -> Self {
        SharedLaws {
            placement_limit: w.placement_limit,
            heel: robot.heel + w.zmp_margin,
            toe: robot.toe - w.zmp_margin,
            mass: robot.mass,
            g: robot.g,
        }
    }
}

/// `summary.json` of `fipm phase-plane`.
#[derive(Debug, Serialize)]
pub struct PhaseSummary {
    /// ZMP limits the FIPM used, m from the ankle, and why.
    pub zmp_limits: [f64; 2],
    /// Where the limits come from.
    pub zmp_limits_source: String,
    /// Pendulum height, m.
    pub z0: f64,
    /// Per model, per disturbance.
    pub ipm: Vec<DisturbanceReport>,
    /// See `ipm`.
    pub fipm: Vec<DisturbanceReport>,
}

/// Runs both models and writes `phase.csv` and `summary.json` into `out`.
pub fn run(
    cfg: &crate::config::Config,
    robot: &crate::robot::RobotParams,
    out: &std::path::Path,
) -> anyhow::Result<PhaseSummary> {
    crate::trace::prepare_out_dir(out)?;
    let shared = SharedLaws::from_walk(&cfg.walk, robot);
    let mut csv = crate::trace::CsvFile::create(out, "phase.csv")?;
    let mut by_mode = Vec::new();
    for mode in [Mode::Ipm, Mode::Fipm] {
        let (rows, reports) = simulate(mode, &cfg.phase, &shared);
        for r in &rows {
            csv.row(r)?;
        }
        by_mode.push(reports);
    }
    let fipm = by_mode.pop().expect("two modes");
    let ipm = by_mode.pop().expect("two modes");
    let summary = PhaseSummary {
        zmp_limits: [shared.heel, shared.toe],
        zmp_limits_source: format!(
            "model foot heel {:+.3} m / toe {:+.3} m less walk.zmp_margin {:.3} m",
            robot.heel, robot.toe, cfg.walk.zmp_margin
        ),
        z0: cfg.phase.z0,
        ipm,
        fipm,
    };
    csv.commit()?;
    crate::trace::write_json(out, "summary.json", &summary)?;
    Ok(summary)
}

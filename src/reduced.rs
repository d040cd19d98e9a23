//! The reduced model of the paper's "Comparative analysis in phase-plane" (Figures 6, 7), the
//! physics only (the Figure 7 experiment is [`crate::experiment::figure7`]):
//! the linear inverted pendulum at z0 with support exchange at touchdown (eq. 29), and for
//! the FIPM a stance ZMP inside the foot driven by the same ankle law as the full controller
//! (eq. 22 within eq. 16, [`crate::controller::laws`]) (eq. 30). Swing-foot placement is the
//! full controller's eq. 24. No MuJoCo.
//!
//! `x` is the COM relative to the current stance ankle, `p` the stance ZMP relative to the
//! same ankle (0 for the IPM): x'' = g / z0 (x - p). The energy logged is taken about the
//! current pivot p: E = x'^2 / 2 - g / (2 z0) (x - p)^2 (eq. 28 for p = 0).

use serde::Serialize;

pub use crate::config::PhaseConfig;
use crate::controller::Mode;
use crate::controller::laws::{self, Plant};
use crate::lipm::{omega, orbit_energy, step};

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
    #[serde(serialize_with = "crate::precision::decimals::<6, _>")]
    pub t: f64,
    /// COM relative to the stance ankle, m.
    #[serde(serialize_with = "crate::precision::decimals::<5, _>")]
    pub x: f64,
    /// Velocity, m/s.
    #[serde(serialize_with = "crate::precision::decimals::<5, _>")]
    pub xdot: f64,
    /// Orbit energy about the pivot, J/kg.
    #[serde(serialize_with = "crate::precision::decimals::<7, _>")]
    pub energy: f64,
    /// Stance ZMP relative to the ankle, m.
    #[serde(serialize_with = "crate::precision::decimals::<5, _>")]
    pub zmp: f64,
    /// Stance foot, L or R.
    pub stance: &'static str,
    /// A, F, O (a disturbance), TD (touchdown) or empty.
    pub event: &'static str,
    /// COM world position, m.
    #[serde(serialize_with = "crate::precision::decimals::<5, _>")]
    pub x_world: f64,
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

    /// The sample of the current state, ZMP `p`, for `phase.csv`.
    pub fn row(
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

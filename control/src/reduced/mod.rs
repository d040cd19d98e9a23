//! The reduced model of the paper's "Comparative analysis in phase-plane" (Figures 6, 7), the
//! physics only (the Figure 7 experiment is `fipm phase-plane`, `fipm::commands::figure7`): the linear
//! inverted pendulum at z0 (eq. 29) run by the walking controller's own laws with the same
//! `walk.*` keys, no MuJoCo:
//! - the FIPM's stance ZMP by the ankle law (eq. 22 clamped by eq. 16; [`laws::velocity_reference`]
//!   adds `walk.position_gain`), the IPM's at the ankle (eq. 30 and 29);
//! - touchdowns timed by the swing foot (eq. 25-26: `walk.swing_timing`, `walk.step_frequency`,
//!   `walk.lift_height`) and placed by eq. 24 ([`laws::swing_placement`], evaluated at the
//!   touchdown), the support exchanged at once.
//!
//! What it leaves out of the full controller: the pitch and height servos (the pendulum has
//! neither), the estimators (it reads its exact state) and the swing leg's travel (the foot
//! lands where eq. 24 says at the moment it touches). The goal is the paper's: stop over the
//! supporting point, so v_d = 0 and the desired position x_d is where the first support ankle
//! stands.
//!
//! `x` is the COM relative to the current stance ankle, `p` the stance ZMP relative to the
//! same ankle (0 for the IPM): x'' = g / z0 (x - p). The energy logged is taken about the
//! current pivot p: E = x'^2 / 2 - g / (2 z0) (x - p)^2 (eq. 28 for p = 0).

pub mod pushes;
pub mod session;

use serde::Serialize;

pub use crate::config::PhaseConfig;
use crate::config::{SwingTiming, WalkConfig};
use crate::controller::Mode;
use crate::controller::gait::{PhaseSwing, TOUCHDOWN_AFTER};
use crate::controller::laws::{self, Plant};
use crate::lipm::{omega, orbit_energy, step};
use crate::robot::RobotParams;

/// The walking controller's laws and the model's foot, as the reduced model runs them.
#[derive(Debug, Clone)]
pub struct ReducedLaws {
    /// Pendulum height, m (`walk.z0`; the MuJoCo overlay uses the robot's mean COM height).
    pub z0: f64,
    /// ZMP limits relative to the ankle, m (the model's heel and toe less `walk.zmp_margin`).
    pub heel: f64,
    /// See `heel`.
    pub toe: f64,
    /// Mass, kg.
    pub mass: f64,
    /// Gravity, m/s^2.
    pub g: f64,
    /// The walking controller's keys.
    pub walk: WalkConfig,
}

impl ReducedLaws {
    /// The walking controller's laws and the model's foot.
    pub fn new(walk: &WalkConfig, robot: &RobotParams) -> Self {
        ReducedLaws {
            z0: walk.z0,
            heel: robot.heel + walk.zmp_margin,
            toe: robot.toe - walk.zmp_margin,
            mass: robot.mass,
            g: robot.g,
            walk: walk.clone(),
        }
    }

    /// sqrt(g / z0), 1/s.
    pub fn omega(&self) -> f64 {
        omega(self.g, self.z0)
    }

    /// Step period, s.
    pub fn period(&self) -> f64 {
        1.0 / self.walk.step_frequency
    }

    /// The FIPM's stance ZMP, m from the ankle, at state (x, v) with displacement error
    /// `x_err` (m): eq. 22 towards `v_des` (m/s, corrected by the displacement error), clamped
    /// by eq. 16 to what the foot can hold, and its ZMP (eq. 9). Unclamped, at v_d = 0 and with
    /// no position gain this is x'' = -v / dT: the body stops at x + v dT.
    pub fn fipm_zmp(&self, x: f64, v: f64, v_des: f64, x_err: f64) -> f64 {
        let plant = Plant {
            mass: self.mass,
            g: self.g,
            foot_height: 0.0,
        };
        let target = laws::VelocityTarget {
            v: laws::velocity_reference(v_des, self.walk.position_gain, x_err),
            a: 0.0,
        };
        let (lo, hi) = laws::ankle_torque_range(&plant, self.heel, self.toe, 0.0, 0.0);
        let t_a = laws::ankle_velocity_law(&plant, self.z0, self.walk.ankle_dt, 0.0, x, target, v)
            .clamp(lo, hi);
        laws::zmp_of_torque(&plant, t_a, 0.0, 0.0)
    }
}

/// One row of `phase.csv`.
#[derive(Debug, Clone, Serialize)]
pub struct PhaseRow {
    /// ipm or fipm.
    pub model: &'static str,
    /// The push of this episode: A, F or O.
    pub push: &'static str,
    /// Time since the push, s.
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
    /// Swing foot height, m.
    #[serde(serialize_with = "crate::precision::decimals::<5, _>")]
    pub swing_z: f64,
    /// Stance foot, L or R.
    pub stance: &'static str,
    /// A, F, O (the push: this row is the state after it, the row before the state before),
    /// TD (touchdown: this row is on the new support) or empty.
    pub event: &'static str,
    /// COM world position relative to the first support ankle, m.
    #[serde(serialize_with = "crate::precision::decimals::<5, _>")]
    pub x_world: f64,
}

/// The reduced model's state: the pendulum on its support and the swing foot.
#[derive(Debug, Clone, Copy)]
pub struct Reduced {
    /// COM relative to the stance ankle, m.
    pub x: f64,
    /// Velocity, m/s.
    pub v: f64,
    /// Stance ankle, world, m (the first support's is 0, where the body should stop).
    pub ankle: f64,
    /// Stance foot is the left one.
    pub stance_left: bool,
    /// Time into the current support, s.
    pub tau: f64,
    /// The swing foot under eq. 25's phase timing.
    pub swing: PhaseSwing,
    /// The desired velocity now, m/s (0 for Figure 7's pushes: stop over the support).
    pub v_des: f64,
    /// Where the body should be, world, m: the integral of `v_des` from the first support.
    pub x_des: f64,
}

impl Reduced {
    /// At (x, v) over the first support ankle, half a step period into the support with the
    /// swing foot at the top of its swing: where both timings of eq. 25 have it in a body that
    /// has been moving towards its support since the last touchdown.
    pub fn new(x: f64, v: f64, laws_: &ReducedLaws) -> Self {
        Reduced {
            x,
            v,
            ankle: 0.0,
            stance_left: true,
            tau: 0.5 * laws_.period(),
            swing: PhaseSwing::at_top(laws_.walk.lift_height),
            v_des: 0.0,
            x_des: 0.0,
        }
    }

    /// Where the body is against where it should be, m.
    pub fn x_err(&self) -> f64 {
        self.ankle + self.x - self.x_des
    }

    /// The stance ZMP now, m from the ankle: the ankle law's for the FIPM, the ankle for the IPM.
    pub fn stance_zmp(&self, mode: Mode, laws_: &ReducedLaws) -> f64 {
        match mode {
            Mode::Fipm => laws_.fipm_zmp(self.x, self.v, self.v_des, self.x_err()),
            Mode::Ipm => 0.0,
        }
    }

    /// The control half of a tick of `dt` s: the swing foot moves (eq. 25), and if it touches
    /// down the support changes to where eq. 24 puts it; then the stance ZMP on the support
    /// in force. Returns that ZMP and, at a touchdown, the energy about the old pivot just
    /// before it.
    ///
    /// A touchdown: by the clock, one step period into the support (the foot reaches the
    /// ground then); by the phase, the foot on the ground after it rose in this support, from
    /// the controller's earliest touchdown on ([`TOUCHDOWN_AFTER`] of a period; a foot down
    /// earlier waits on the ground, as the controller counts it), or with the
    /// `lift_each_support` reading once it has risen to z_sw0 and come back down. A foot that
    /// never rose does not step.
    pub fn control(&mut self, mode: Mode, dt: f64, laws_: &ReducedLaws) -> (f64, Option<f64>) {
        let period = laws_.period();
        let touches = match laws_.walk.swing_timing {
            // Half a tick of slack: tau is a sum of ticks.
            SwingTiming::Clock => self.tau + 0.5 * dt >= period,
            SwingTiming::Phase => {
                let rise =
                    laws::swing_vertical_speed(laws_.walk.lift_height, laws_.walk.step_frequency);
                let horizon = laws_.walk.rest_horizon();
                self.swing.advance(
                    self.x,
                    self.v,
                    rise * dt,
                    laws_.walk.lift_height,
                    0.0,
                    horizon,
                );
                let down = self.swing.z <= 0.0;
                if laws_.walk.lift_each_support {
                    self.swing.risen && down
                } else {
                    self.swing.rose && down && self.tau > TOUCHDOWN_AFTER * period
                }
            }
        };
        let mut before = None;
        if touches {
            let p = self.stance_zmp(mode, laws_);
            before = Some(orbit_energy(self.v, self.x - p, laws_.g, laws_.z0));
            let x_sw = laws::swing_placement(
                &laws_.walk,
                laws_.omega(),
                (self.x, self.v),
                self.v,
                self.v_des,
                self.x_err(),
            );
            self.ankle += self.x + x_sw;
            self.x = -x_sw;
            self.stance_left = !self.stance_left;
            self.tau = 0.0;
            self.swing = PhaseSwing::start(laws_.walk.lift_each_support);
        }
        (self.stance_zmp(mode, laws_), before)
    }

    /// The integration half: exact over `dt` with the ZMP `p` held.
    pub fn integrate(&mut self, p: f64, dt: f64, laws_: &ReducedLaws) {
        (self.x, self.v) = step(self.x, self.v, p, laws_.omega(), dt);
        self.tau += dt;
    }

    /// The sample of the current state, ZMP `p`, for `phase.csv`.
    pub fn row(
        &self,
        (model, push): (&'static str, &'static str),
        t: f64,
        p: f64,
        event: &'static str,
        laws_: &ReducedLaws,
    ) -> PhaseRow {
        PhaseRow {
            model,
            push,
            t,
            x: self.x,
            xdot: self.v,
            energy: orbit_energy(self.v, self.x - p, laws_.g, laws_.z0),
            zmp: p,
            swing_z: self.swing.z,
            stance: if self.stance_left { "L" } else { "R" },
            event,
            x_world: self.ankle + self.x,
        }
    }
}

/// The reduced model from (x, v) relative to the stance ankle, undisturbed, for `duration` s
/// at steps of `dt`: its prediction of what the whole robot does from that state.
pub fn episode(
    mode: Mode,
    (x, v): (f64, f64),
    laws_: &ReducedLaws,
    dt: f64,
    duration: f64,
) -> Vec<PhaseRow> {
    let mut r = Reduced::new(x, v, laws_);
    let mut rows = Vec::new();
    for i in 0..=(duration / dt).round() as u64 {
        let (p, td) = r.control(mode, dt, laws_);
        rows.push(r.row(
            (mode.label(), ""),
            i as f64 * dt,
            p,
            if td.is_some() { "TD" } else { "" },
            laws_,
        ));
        r.integrate(p, dt, laws_);
    }
    rows
}

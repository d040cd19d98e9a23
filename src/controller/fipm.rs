//! The FIPM walking controller (paper sections "Control algorithm", "Step frequency control"
//! and "Joint control of the biped robot"), and its IPM mode (stance ankle torque off).
//!
//! Three separate parts, as the paper decomposes them:
//! - pitch by the stance hip torque (eq. 17, gains from eq. 20);
//! - height by the stance knee angle (eq. 14, 33);
//! - velocity by the stance ankle torque (eq. 22 clamped by eq. 16) and by swing-foot
//!   placement (eq. 24), with step timing by the swing foot's vertical speed (eq. 25-26), the
//!   swing leg by inverse kinematics (eq. 34-35) and zero swing ankle torque (eq. 36).
//!
//! Signs: see [`super::laws`].

use serde::Serialize;

use crate::config::{Neutral, WalkConfig};
use crate::kinematics::LegAngles;
use crate::lipm::orbit_energy;
use crate::profile::Profile;
use crate::robot::{Joint, NJ, RobotParams, SensorSnapshot, Side, jidx};
use crate::sim::{CONTROL_PERIOD, Command, Controller, ControllerView, StepEvent, Support};

use super::estimate::{JointEstimator, LowPass, VelocityEstimator};
use super::laws;

/// Whether the stance ankle helps (the paper's FIPM) or is limp (the point-foot IPM).
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Mode {
    /// Footed inverted pendulum: ankle torque by eq. 22 within eq. 16.
    Fipm,
    /// Inverted pendulum: stance ankle torque zero, balance by foot placement only.
    Ipm,
}

impl Mode {
    /// Lower-case name.
    pub fn label(self) -> &'static str {
        match self {
            Mode::Fipm => "fipm",
            Mode::Ipm => "ipm",
        }
    }
}

/// Derived gains, computed once from the configuration and the model.
#[derive(Debug, Clone, Copy)]
struct Gains {
    pitch_kp: f64,
    pitch_kd: f64,
    /// Stance knee servo, N m/rad and N m s/rad.
    knee_kp: f64,
    knee_kd: f64,
    /// Step period, s.
    period: f64,
    /// Swing foot vertical speed (eq. 26), m/s.
    lift_speed: f64,
    /// ZMP limits used for the clamp (foot edges minus the margin), m.
    heel: f64,
    toe: f64,
}

/// The walking controller.
pub struct Fipm {
    params: RobotParams,
    cfg: WalkConfig,
    mode: Mode,
    profile: Profile,
    gains: Gains,
    joints: JointEstimator,
    velocity: VelocityEstimator,
    accel_x: LowPass,
    accel_z: LowPass,
    stance: Side,
    /// Time of the last support exchange, s.
    exchange_t: f64,
    /// Swing ankle relative to the stance ankle when it lifted off, m.
    lift_x: f64,
    /// World x of the stance ankle as the controller dead-reckons it, m.
    ankle_x: f64,
    /// Integral of v_d: where the body should be, m.
    x_des: f64,
    last_x_sw_cmd: f64,
    event: Option<StepEvent>,
    view: ControllerView,
    started: bool,
}

/// How far below the ground the swing foot target may go while waiting for touchdown, m.
const TOUCHDOWN_REACH: f64 = 0.01;

fn smoothstep(s: f64) -> f64 {
    let s = s.clamp(0.0, 1.0);
    s * s * (3.0 - 2.0 * s)
}

impl Fipm {
    /// A controller for the robot `params`, starting on the left foot with both feet together.
    pub fn new(params: RobotParams, cfg: WalkConfig, mode: Mode, profile: Profile) -> Self {
        let (pitch_kp, pitch_kd) =
            laws::pitch_gains(params.trunk_inertia, cfg.pitch_wn, cfg.pitch_xi);
        let (knee_kp, knee_kd) = laws::height_gains(&params, cfg.z0, cfg.height_wn, cfg.height_xi);
        let gains = Gains {
            pitch_kp,
            pitch_kd,
            knee_kp,
            knee_kd,
            period: 1.0 / cfg.step_frequency,
            lift_speed: laws::swing_vertical_speed(cfg.lift_height, cfg.step_frequency),
            heel: params.heel + cfg.zmp_margin,
            toe: params.toe - cfg.zmp_margin,
        };
        Fipm {
            joints: JointEstimator::new(cfg.joint_velocity_cutoff),
            velocity: VelocityEstimator::new(cfg.velocity_cutoff, cfg.velocity_crossover),
            accel_x: LowPass::new(cfg.accel_cutoff),
            accel_z: LowPass::new(cfg.accel_cutoff),
            params,
            cfg,
            mode,
            profile,
            gains,
            stance: Side::L,
            exchange_t: 0.0,
            lift_x: 0.0,
            ankle_x: 0.0,
            x_des: 0.0,
            last_x_sw_cmd: 0.0,
            event: None,
            view: ControllerView::initial(Support::Single(Side::L)),
            started: false,
        }
    }

    /// ZMP limits the ankle law uses (foot edges less the margin), m from the ankle.
    pub fn zmp_limits(&self) -> (f64, f64) {
        (self.gains.heel, self.gains.toe)
    }

    /// Where the controller believes the body is, m (dead-reckoned over the steps).
    pub fn x_est(&self) -> f64 {
        self.ankle_x + self.view.x_st
    }

    /// Where the body should be by the profile, m.
    pub fn x_des(&self) -> f64 {
        self.x_des
    }

    fn angles(&self, side: Side) -> LegAngles {
        LegAngles {
            hip: self.joints.q[jidx(side, Joint::Hip)],
            knee: self.joints.q[jidx(side, Joint::Knee)],
        }
    }

    /// Levelling torque on a foot, N m: PD on its world angle and rate.
    fn foot_level(&self, side: Side, pitch: f64, pitch_rate: f64) -> f64 {
        let q = &self.joints;
        let (h, k, a) = (
            jidx(side, Joint::Hip),
            jidx(side, Joint::Knee),
            jidx(side, Joint::Ankle),
        );
        let angle = pitch + q.q[h] + q.q[k] + q.q[a];
        let rate = pitch_rate + q.qd[h] + q.qd[k] + q.qd[a];
        -self.cfg.foot_level_kp * angle - self.cfg.foot_level_kd * rate
    }

    /// Swing foot height above the ground it left, m: up at the eq. 26 speed for half a
    /// period, then down at the same speed until it touches (the target goes on below the
    /// ground so that a late touchdown still comes).
    fn swing_height(&self, tau: f64) -> f64 {
        let half = 0.5 * self.gains.period;
        let v = self.gains.lift_speed;
        if tau <= half {
            (v * tau).min(self.cfg.lift_height)
        } else {
            (self.cfg.lift_height - v * (tau - half)).max(-TOUCHDOWN_REACH)
        }
    }
}

impl Controller for Fipm {
    fn tick(&mut self, s: &SensorSnapshot) -> Command {
        let p = &self.params;
        let m = p.mass;
        let g = p.g;
        let t = s.t;
        self.joints.update(p, s);
        let pitch = s.pitch();
        let pitch_rate = s.gyro[1];
        // World-frame COM acceleration from the IMU (specific force rotated by the pitch).
        let (sp, cp) = pitch.sin_cos();
        let ax_raw = cp * s.accel[0] + sp * s.accel[2];
        let xdd = self.accel_x.update(ax_raw);
        // Impacts spike the accelerometer; beyond these bounds the reading says nothing the
        // ZMP model (eq. 9, 16) can use.
        let zdd = self
            .accel_z
            .update(-sp * s.accel[0] + cp * s.accel[2] - g)
            .clamp(-0.5 * g, g);

        let v_des = self.profile.at(t);
        // The profile's own acceleration, fed forward (eq. 21 before the paper approximates
        // x'' by the velocity error).
        let a_des = if self.cfg.accel_feedforward {
            (self.profile.at(t + CONTROL_PERIOD) - v_des) / CONTROL_PERIOD
        } else {
            0.0
        };
        // The pendulum point is the whole robot's COM, from the joint angles and the model's
        // mass distribution: the paper's eq. 31 treats the legs as massless, but ours carry a
        // quarter of the mass and ignoring them biases every velocity law.
        let com = |side: Side| p.mass_model.com_from_ankle(side, pitch, &self.joints.q);
        if !self.started {
            self.started = true;
            self.ankle_x = -com(self.stance).0;
            self.lift_x = com(self.stance).0 - com(self.stance.other()).0;
        }
        self.x_des += v_des * CONTROL_PERIOD;

        // Support exchange at swing-foot touchdown.
        let swing = self.stance.other();
        let tau = t - self.exchange_t;
        if tau > 0.6 * self.gains.period && s.touch[swing.index()] > self.cfg.touchdown_force {
            let (x_old, _) = com(self.stance);
            let (x_new, _) = com(swing);
            self.velocity.rebase(x_new - x_old);
            let step_length = x_old - x_new;
            self.ankle_x += step_length;
            self.event = Some(StepEvent {
                t,
                foot: swing,
                x_sw_cmd: self.last_x_sw_cmd,
                foot_error: -x_new - x_old,
                step_length,
                vx_est: self.velocity.velocity(),
            });
            self.lift_x = -step_length;
            self.stance = swing;
            self.exchange_t = t;
        }
        let stance = self.stance;
        let swing = stance.other();
        let tau = t - self.exchange_t;
        let q_st = self.angles(stance);
        let q_sw = self.angles(swing);
        let (x_st, z_st) = com(stance);
        // The trunk point of eq. 31, which the height servo and the leg kinematics use.
        let (x_tr, z_tr) = p.leg.forward(pitch, q_st);
        let v = self.velocity.update(x_st, ax_raw);
        let x_err = self.ankle_x + x_st - self.x_des;

        // Pitch (eq. 17), plus the moment the leg force makes about the trunk COM, which the
        // paper's model (hip at the COM) does not have.
        let t_h_servo = laws::pitch_servo(
            self.gains.pitch_kp,
            self.gains.pitch_kd,
            self.cfg.pitch_des,
            pitch,
            pitch_rate,
        );
        let (fx, fz) = (m * xdd, m * (g + zdd));
        let leg_moment = -p.leg.l_h * (cp * fx - sp * fz);
        let t_h = t_h_servo - leg_moment;

        // Stance ankle (eq. 22 within eq. 16), or nothing in IPM mode.
        let plant = laws::Plant {
            mass: m,
            g,
            foot_height: p.foot_height,
        };
        let (lo, hi) = laws::ankle_torque_range(&plant, self.gains.heel, self.gains.toe, xdd, zdd);
        let t_a = match self.mode {
            Mode::Fipm => {
                // The ankle aims at v_d corrected by the displacement error: eq. 22 alone
                // holds the body wherever a push left it (it cancels gravity), so eq. 24's
                // integral term could never bring a FIPM body back once it is at rest.
                let v_ref = v_des - self.cfg.position_gain * x_err;
                laws::ankle_velocity_law(
                    &plant,
                    z_st,
                    self.cfg.ankle_dt,
                    t_h_servo,
                    x_st,
                    laws::VelocityTarget { v: v_ref, a: a_des },
                    v,
                )
                .clamp(lo, hi)
            }
            Mode::Ipm => 0.0,
        };

        let mut torque = [0.0; NJ];

        // Stance knee holds the height (eq. 33), with the static load as feedforward.
        let knee_target = p
            .leg
            .inverse(x_tr, self.cfg.z0, pitch)
            .map(|q| q.knee)
            .unwrap_or(q_st.knee);
        // The static knee torque for the body's weight.
        let phi_c = pitch + q_st.hip + q_st.knee;
        let knee_ff = -t_a + p.leg.l_c * (phi_c.cos() * fx - phi_c.sin() * fz);
        let k = jidx(stance, Joint::Knee);
        torque[k] = self.gains.knee_kp * (knee_target - self.joints.q[k])
            - self.gains.knee_kd * self.joints.qd[k]
            + knee_ff;
        torque[jidx(stance, Joint::Ankle)] = -t_a;

        // Swing foot placement (eq. 24), evaluated for the state expected at touchdown (the
        // pendulum run on about the commanded ZMP for the rest of the step), and the swing
        // foot's path to it in the stance-ankle frame; the swing leg follows by inverse
        // kinematics (eq. 34-35).
        let remaining = (self.gains.period - tau).max(0.0);
        let w = crate::lipm::omega(g, z_st);
        let zmp_cmd = laws::zmp_of_torque(&plant, t_a, xdd, zdd);
        let (x_td, v_td) = crate::lipm::step(x_st, v, zmp_cmd, w, remaining);
        let neutral = match self.cfg.placement_neutral {
            Neutral::Mirror => x_td,
            Neutral::Orbit => laws::orbit_placement(v_td, w, 0.5 * v_des * v_des.abs()),
        };
        let x_sw_cmd = laws::foot_placement(
            neutral,
            self.cfg.placement_kp,
            self.cfg.placement_ki,
            v,
            v_des,
            x_err,
        )
        .clamp(-self.cfg.placement_limit, self.cfg.placement_limit);
        self.last_x_sw_cmd = x_sw_cmd;
        let reach = smoothstep(tau / (self.cfg.swing_fraction * self.gains.period));
        let foot_x = self.lift_x + (x_td + x_sw_cmd - self.lift_x) * reach;
        let foot_z = self.swing_height(tau);
        // The IK places the trunk point relative to the swing ankle.
        let q_target = p
            .leg
            .inverse(x_tr - foot_x, z_tr - foot_z, pitch)
            .unwrap_or(q_sw);
        let (h, kn, an) = (
            jidx(swing, Joint::Hip),
            jidx(swing, Joint::Knee),
            jidx(swing, Joint::Ankle),
        );
        torque[h] = self.cfg.swing_kp * (q_target.hip - self.joints.q[h])
            - self.cfg.swing_kd * self.joints.qd[h];
        torque[kn] = self.cfg.swing_kp * (q_target.knee - self.joints.q[kn])
            - self.cfg.swing_kd * self.joints.qd[kn];
        // Eq. 36 asks for no swing ankle torque; a free foot lags the swinging leg and lands
        // on its heel, so both feet get a levelling term on their world angle (zero for a
        // foot flat on the ground).
        torque[an] = self.foot_level(swing, pitch, pitch_rate);
        // IPM: a point foot, so no stance ankle torque at all.
        if self.mode == Mode::Fipm {
            torque[jidx(stance, Joint::Ankle)] += self.foot_level(stance, pitch, pitch_rate);
        }

        // Stance hip: the trunk gets t_h net of the swing hip's reaction.
        torque[jidx(stance, Joint::Hip)] = -t_h - torque[h];

        self.view = ControllerView {
            x_st,
            z_st,
            pitch,
            vx: v,
            vx_des: v_des,
            support: Support::Single(stance),
            zmp_cmd,
            energy: orbit_energy(v, x_st, g, z_st),
            t_hip: t_h,
            t_ankle: t_a,
        };
        Command { torque }
    }

    fn view(&self) -> ControllerView {
        self.view
    }

    fn take_step(&mut self) -> Option<StepEvent> {
        self.event.take()
    }
}

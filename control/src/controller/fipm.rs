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

use crate::config::{PendulumPoint, SwingPath, SwingTiming, WalkConfig, ZmpLoad};
use crate::kinematics::LegAngles;
use crate::lipm::orbit_energy;
use crate::profile::Profile;
use crate::robot::{Joint, LinkDirections, NJ, RobotParams, SensorSnapshot, Side, jidx};

use super::capture::CaptureLaw;
use super::estimate::{JointEstimator, LowPass, VelocityEstimator};
use super::gait::{Phase, PhaseSwing, SwingStage};
use super::laws;
use super::{
    CONTROL_PERIOD, Channel, Command, Controller, ControllerView, Mode, StepEvent, Support,
};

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

/// The balance laws of the stance ankle and the swing placement: the paper's (eq. 22 within
/// 16 and eq. 24, or the IPM's limp ankle), or the capture point's
/// ([`super::capture`]). Everything else (sensors, estimators, phases, pitch, height, swing
/// leg) is the same walker's.
#[derive(Debug, Clone, Copy)]
pub(crate) enum Law {
    /// The paper's controller in this mode.
    Paper(Mode),
    /// The capture-point baseline.
    Capture(CaptureLaw),
}

impl Law {
    /// Whether the stance foot holds an ankle torque (every law but the IPM's point foot).
    fn has_ankle(self) -> bool {
        !matches!(self, Law::Paper(Mode::Ipm))
    }
}

/// The walking controller: what it was built from (robot, settings, profile, derived gains),
/// and its state.
#[derive(Debug, Clone)]
pub struct Fipm {
    params: RobotParams,
    cfg: WalkConfig,
    law: Law,
    profile: Profile,
    gains: Gains,
    state: FipmState,
}

/// What the FIPM carries from one tick to the next: its filters, phase, dead reckoning and
/// swing foot. All of it, and nothing it was built from: the bytes of
/// [`Controller::save_state`].
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
struct FipmState {
    joints: JointEstimator,
    velocity: VelocityEstimator,
    accel_x: LowPass,
    accel_z: LowPass,
    phase: Phase,
    /// World x of the stance ankle as the controller dead-reckons it, m.
    ankle_x: f64,
    /// Integral of v_d: where the body should be, m.
    x_des: f64,
    last_x_sw_cmd: f64,
    /// The swing foot under eq. 25's phase-triggered timing.
    swing: PhaseSwing,
    /// The swing foot's touch sensor has read it unloaded in this support.
    swing_unloaded: bool,
    /// How far the swing foot's height target has risen in this support, share of z_sw0
    /// (the horizontal path of `walk.swing_path = "lift"`).
    lift_progress: f64,
    /// This tick's touchdown, until taken. Empty between ticks once the loop has taken it
    /// (where a state is saved), so not saved.
    #[serde(skip)]
    event: Option<StepEvent>,
    view: ControllerView,
}

/// What the IMU says this tick, in world axes.
#[derive(Debug, Clone, Copy)]
struct Imu {
    /// Trunk pitch, rad, and its rate, rad/s.
    pitch: f64,
    pitch_rate: f64,
    /// sin and cos of the pitch.
    sp: f64,
    cp: f64,
    /// Unfiltered horizontal COM acceleration, m/s^2 (for the velocity estimate).
    ax_raw: f64,
    /// Filtered COM acceleration, horizontal and vertical (gravity removed), m/s^2.
    xdd: f64,
    zdd: f64,
}

/// The pendulum as the controller sees it this tick, and where it should be.
#[derive(Debug, Clone, Copy)]
struct Pendulum {
    /// Whole-robot COM relative to the stance ankle, m.
    x: f64,
    z: f64,
    /// Estimated and desired velocity, m/s.
    v: f64,
    v_des: f64,
    /// Displacement error x - x_d (the integral of the velocity error), m.
    x_err: f64,
}

/// The stance leg's part of a tick: pitch and velocity (eq. 17, 22 within 16).
#[derive(Debug, Clone, Copy)]
struct StanceOutput {
    /// Hip torque on the trunk, N m.
    t_h: f64,
    /// Ankle torque on the leg, N m, and the ZMP it implies (eq. 9), m.
    t_a: f64,
    zmp_cmd: f64,
    /// The ZMP of the ankle law's torque before the clamp, m.
    zmp_demand: f64,
}

/// The least vertical force the ZMP limit divides by, N: a stance foot that its touch sensor
/// says is unloaded holds (almost) no torque, and its ZMP stays a number.
const MIN_LOAD: f64 = 1.0;

/// A foot whose touch sensor reads less than this carries no load, N (the least load the
/// ZMP limit divides by): both so, the robot is in flight (`walk.ballistic_flight`).
const FLIGHT_LOAD: f64 = MIN_LOAD;

/// How far below the ground the swing foot target may go while waiting for touchdown, m.
const TOUCHDOWN_REACH: f64 = 0.01;

fn smoothstep(s: f64) -> f64 {
    let s = s.clamp(0.0, 1.0);
    s * s * (3.0 - 2.0 * s)
}

impl Fipm {
    /// A controller for the robot `params`, starting on the left foot with both feet together.
    pub fn new(params: RobotParams, cfg: WalkConfig, mode: Mode, profile: Profile) -> Self {
        Fipm::with_law(params, cfg, Law::Paper(mode), profile)
    }

    /// The same walker on the balance laws `law`.
    pub(crate) fn with_law(
        params: RobotParams,
        cfg: WalkConfig,
        law: Law,
        profile: Profile,
    ) -> Self {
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
        let state = FipmState {
            swing: PhaseSwing::start(cfg.lift_each_support),
            joints: JointEstimator::new(cfg.joint_velocity_cutoff),
            velocity: VelocityEstimator::new(cfg.velocity_cutoff, cfg.velocity_crossover),
            accel_x: LowPass::new(cfg.accel_cutoff),
            accel_z: LowPass::new(cfg.accel_cutoff),
            phase: Phase::Start,
            ankle_x: 0.0,
            x_des: 0.0,
            last_x_sw_cmd: 0.0,
            swing_unloaded: false,
            lift_progress: 0.0,
            event: None,
            view: ControllerView::initial(Support::Single(Side::L)),
        };
        Fipm {
            params,
            cfg,
            law,
            profile,
            gains,
            state,
        }
    }

    /// ZMP limits the ankle law uses (foot edges less the margin), m from the ankle.
    pub fn zmp_limits(&self) -> (f64, f64) {
        (self.gains.heel, self.gains.toe)
    }

    fn angles(&self, side: Side) -> LegAngles {
        LegAngles {
            hip: self.state.joints.q[jidx(side, Joint::Hip)],
            knee: self.state.joints.q[jidx(side, Joint::Knee)],
        }
    }

    /// Levelling torque on a foot, N m: PD on its world angle and rate.
    fn foot_level(&self, side: Side, pitch: f64, pitch_rate: f64) -> f64 {
        let q = &self.state.joints;
        let (h, k, a) = (
            jidx(side, Joint::Hip),
            jidx(side, Joint::Knee),
            jidx(side, Joint::Ankle),
        );
        let angle = pitch + q.q[h] + q.q[k] + q.q[a];
        let rate = pitch_rate + q.qd[h] + q.qd[k] + q.qd[a];
        -self.cfg.foot_level_kp * angle - self.cfg.foot_level_kd * rate
    }

    /// Swing foot height above the ground it left, m: by the clock, up at the eq. 26 speed
    /// for half a period, then down at the same speed until it touches (the target goes on
    /// below the ground so that a late touchdown still comes); by eq. 25's phase, the height
    /// [`Fipm::advance_swing`] integrates.
    fn swing_height(&self, tau: f64) -> f64 {
        if self.cfg.swing_timing == SwingTiming::Phase {
            return self.state.swing.z;
        }
        let half = 0.5 * self.gains.period;
        let v = self.gains.lift_speed;
        match Phase::swing_stage(tau, self.gains.period) {
            SwingStage::Lift => (v * tau).min(self.cfg.lift_height),
            SwingStage::Lower => (self.cfg.lift_height - v * (tau - half)).max(-TOUCHDOWN_REACH),
        }
    }

    /// Eq. 25's phase-triggered swing height, one tick on ([`PhaseSwing`]).
    fn advance_swing(&mut self, pend: &Pendulum) {
        self.state.swing.advance(
            pend.x,
            pend.v,
            self.gains.lift_speed * CONTROL_PERIOD,
            self.cfg.lift_height,
            -TOUCHDOWN_REACH,
            self.cfg.rest_horizon(),
        );
    }

    /// Whether the swing foot's contact now is a touchdown: with eq. 25's timing and the
    /// `lift_each_support` reading, once its target has risen to z_sw0 and its touch sensor
    /// has read it off the ground; otherwise from [`super::gait::TOUCHDOWN_AFTER`] of the
    /// clock's period on.
    fn touches_down(&self, t: f64, swing_touch: f64) -> bool {
        let threshold = self.cfg.touchdown_force;
        if self.cfg.swing_timing == SwingTiming::Phase && self.cfg.lift_each_support {
            self.state.phase != Phase::Start
                && self.state.swing.risen
                && self.state.swing_unloaded
                && swing_touch > threshold
        } else {
            self.state
                .phase
                .touches_down(t, swing_touch, self.gains.period, threshold)
        }
    }

    /// The stance foot, the time its support began and where the swing foot lifted off
    /// (m from the stance ankle).
    fn support(&self) -> (Side, f64, f64) {
        match self.state.phase {
            Phase::Single {
                stance,
                since,
                lift_x,
            } => (stance, since, lift_x),
            Phase::Start => (Side::L, 0.0, 0.0),
        }
    }

    /// The pendulum point relative to the ankle of `side`, m: by default the whole robot's
    /// COM. The paper's eq. 31 takes the trunk COM, treating the legs as massless, but ours
    /// carry a quarter of the mass and ignoring them biases every velocity law
    /// (`walk.pendulum_point = "trunk_com"` restores it).
    fn com(&self, side: Side, dirs: &LinkDirections) -> (f64, f64) {
        match self.cfg.pendulum_point {
            PendulumPoint::RobotCom => self.params.mass_model.com_along(side, dirs),
            PendulumPoint::TrunkCom => self.params.leg.forward_along(dirs.chain(side)),
        }
    }

    /// Pitch and COM acceleration from the IMU; `trunk`: the direction of its `pitch`.
    fn read_imu(&mut self, s: &SensorSnapshot, pitch: f64, trunk: (f64, f64)) -> Imu {
        let g = self.params.g;
        // World-frame COM acceleration from the IMU (specific force rotated by the pitch).
        let (sp, cp) = trunk;
        let ax_raw = cp * s.accel[0] + sp * s.accel[2];
        let xdd = self.state.accel_x.update(ax_raw);
        // Impacts spike the accelerometer; beyond these bounds the reading says nothing the
        // ZMP model (eq. 9, 16) can use.
        let zdd = self
            .state
            .accel_z
            .update(-sp * s.accel[0] + cp * s.accel[2] - g)
            .clamp(-0.5 * g, g);
        Imu {
            pitch,
            pitch_rate: s.gyro[1],
            sp,
            cp,
            ax_raw,
            xdd,
            zdd,
        }
    }

    /// The phase transitions: the first support at the first tick, a support exchange when
    /// the swing foot touches down (with its [`StepEvent`]).
    fn advance_phase(&mut self, s: &SensorSnapshot, dirs: &LinkDirections) {
        let t = s.t;
        if self.state.phase == Phase::Start {
            let (x_st, _) = self.com(Side::L, dirs);
            let (x_sw, _) = self.com(Side::R, dirs);
            self.state.ankle_x = -x_st;
            self.state.phase = Phase::begin(Side::L, x_st - x_sw, t);
        }
        let (stance, _, _) = self.support();
        let swing = stance.other();
        let swing_touch = s.touch[swing.index()];
        if self.touches_down(t, swing_touch) {
            let (x_old, _) = self.com(stance, dirs);
            let (x_new, _) = self.com(swing, dirs);
            self.state.velocity.rebase(x_new - x_old);
            let step_length = x_old - x_new;
            self.state.ankle_x += step_length;
            self.state.event = Some(StepEvent {
                t,
                foot: swing,
                x_sw_cmd: self.state.last_x_sw_cmd,
                foot_error: -x_new - x_old,
                step_length,
                vx_est: self.state.velocity.velocity(),
            });
            self.state.phase = self.state.phase.exchange(t, step_length);
            self.state.swing = PhaseSwing::start(self.cfg.lift_each_support);
            self.state.swing_unloaded = false;
            self.state.lift_progress = 0.0;
        } else {
            self.state.swing_unloaded |= swing_touch < self.cfg.touchdown_force;
        }
    }

    /// Pitch by the stance hip (eq. 17 with the leg force's moment about the trunk COM) and
    /// velocity by the stance ankle (eq. 22 within eq. 16; nothing in IPM mode).
    /// `touch`: the stance foot's measured load, N, used when `walk.zmp_load = "touch"`.
    /// `tau`: the time into this support, s (the capture point's nominal trajectory).
    fn stance_laws(
        &self,
        imu: &Imu,
        pend: &Pendulum,
        (a_des, tau): (f64, f64),
        touch: f64,
    ) -> StanceOutput {
        let p = &self.params;
        let (m, g) = (p.mass, p.g);
        let t_h_servo = laws::pitch_servo(
            self.gains.pitch_kp,
            self.gains.pitch_kd,
            self.cfg.pitch_des,
            imu.pitch,
            imu.pitch_rate,
        );
        // The moment the leg force makes about the trunk COM, which the paper's model (hip at
        // the COM) does not have.
        let (fx, fz) = (m * imu.xdd, m * (g + imu.zdd));
        let leg_moment = if self.cfg.pitch_leg_moment {
            -p.leg.l_h * (imu.cp * fx - imu.sp * fz)
        } else {
            0.0
        };
        let t_h = t_h_servo - leg_moment;
        let plant = self.plant();
        let (heel, toe) = (self.gains.heel, self.gains.toe);
        let (lo, hi) = match self.cfg.zmp_load {
            ZmpLoad::Model => laws::ankle_torque_range(&plant, heel, toe, imu.xdd, imu.zdd),
            ZmpLoad::Touch => {
                laws::ankle_torque_range_on(&plant, heel, toe, (imu.xdd, imu.zdd), touch)
            }
        };
        let demand = match self.law {
            Law::Paper(Mode::Fipm) => {
                let v_ref =
                    laws::velocity_reference(pend.v_des, self.cfg.position_gain, pend.x_err);
                // k = m z / dT (eq. 22): the paper's z0, or the height measured now.
                let z = if self.cfg.ankle_gain_measured {
                    pend.z
                } else {
                    self.cfg.z0
                };
                laws::ankle_velocity_law(
                    &plant,
                    z,
                    self.cfg.ankle_dt,
                    t_h_servo,
                    pend.x,
                    laws::VelocityTarget { v: v_ref, a: a_des },
                    pend.v,
                )
            }
            Law::Paper(Mode::Ipm) => 0.0,
            Law::Capture(c) => {
                let w = super::capture::omega(g, pend.z, self.cfg.z0);
                let cop = c.cop_demand(
                    pend.x,
                    pend.v,
                    w,
                    (pend.v_des, pend.x_err),
                    (tau, self.gains.period),
                );
                self.torque_of(&plant, cop, imu, touch)
            }
        };
        // A point foot holds no torque: the IPM's zero is not clamped into a foot's range.
        let t_a = if self.law.has_ankle() {
            demand.clamp(lo, hi)
        } else {
            0.0
        };
        StanceOutput {
            t_h,
            t_a,
            zmp_cmd: self.zmp_of(&plant, t_a, imu, touch),
            zmp_demand: self.zmp_of(&plant, demand, imu, touch),
        }
    }

    /// Eq. 9's ZMP of an ankle torque, on the vertical force of the ZMP limit (`touch`, N, the
    /// measured one, or the model's m (g + z'')).
    fn zmp_of(&self, plant: &laws::Plant, t_a: f64, imu: &Imu, touch: f64) -> f64 {
        match self.cfg.zmp_load {
            ZmpLoad::Model => laws::zmp_of_torque(plant, t_a, imu.xdd, imu.zdd),
            ZmpLoad::Touch => laws::zmp_of_torque_on(plant, t_a, (imu.xdd, imu.zdd), touch),
        }
    }

    /// The ankle torque whose ZMP (eq. 9) is `zmp`, m, on the same load as [`Fipm::zmp_of`].
    fn torque_of(&self, plant: &laws::Plant, zmp: f64, imu: &Imu, touch: f64) -> f64 {
        match self.cfg.zmp_load {
            ZmpLoad::Model => laws::torque_of_zmp(plant, zmp, imu.xdd, imu.zdd),
            ZmpLoad::Touch => laws::torque_of_zmp_on(plant, zmp, (imu.xdd, imu.zdd), touch),
        }
    }

    fn plant(&self) -> laws::Plant {
        laws::Plant {
            mass: self.params.mass,
            g: self.params.g,
            foot_height: self.params.foot_height,
        }
    }

    /// The stance knee holds the height (eq. 33), with the static load as feedforward, N m;
    /// `calf`: the stance calf's direction.
    fn knee_torque(&self, imu: &Imu, stance: Side, x_tr: f64, t_a: f64, calf: (f64, f64)) -> f64 {
        let p = &self.params;
        let q_st = self.angles(stance);
        let knee_target = p
            .leg
            .inverse(x_tr, self.cfg.z0, imu.pitch)
            .map(|q| q.knee)
            .unwrap_or(q_st.knee);
        let (fx, fz) = (p.mass * imu.xdd, p.mass * (p.g + imu.zdd));
        let (s_c, c_c) = calf;
        let knee_ff = -t_a + p.leg.l_c * (c_c * fx - s_c * fz);
        let k = jidx(stance, Joint::Knee);
        self.gains.knee_kp * (knee_target - self.state.joints.q[k])
            - self.gains.knee_kd * self.state.joints.qd[k]
            + knee_ff
    }

    /// Where the swing foot lands (eq. 24), m from the COM, evaluated for the state now or,
    /// with `walk.placement_predict` (and always on the capture point's law), for the state
    /// expected at the clock's touchdown (the pendulum run on the commanded ZMP for the rest
    /// of the step); also returns the COM at that state, m from the stance ankle.
    fn placement(&self, tau: f64, pend: &Pendulum, zmp_cmd: f64) -> (f64, f64) {
        let Pendulum { v, v_des, .. } = *pend;
        let w = match self.law {
            Law::Paper(_) => crate::lipm::omega(self.params.g, pend.z),
            Law::Capture(_) => super::capture::omega(self.params.g, pend.z, self.cfg.z0),
        };
        // The capture point is a prediction by its definition: its stepping law always
        // looks ahead to the touchdown (`walk.placement_predict` is a departure of eq. 24's).
        let predict = self.cfg.placement_predict || matches!(self.law, Law::Capture(_));
        let (x_td, v_td) = if predict {
            let remaining = (self.gains.period - tau).max(0.0);
            crate::lipm::step(pend.x, v, zmp_cmd, w, remaining)
        } else {
            (pend.x, v)
        };
        let x_sw_cmd = match self.law {
            Law::Paper(_) => {
                laws::swing_placement(&self.cfg, w, (x_td, v_td), v, v_des, pend.x_err)
            }
            Law::Capture(c) => c
                .placement(x_td, v_td, w, (v_des, pend.x_err), self.gains.period)
                .clamp(-self.cfg.placement_limit, self.cfg.placement_limit),
        };
        (x_sw_cmd, x_td)
    }

    /// The swing hip and knee follow the foot's path to its placement by inverse kinematics
    /// (eq. 34-35) in the stance-ankle frame, N m.
    fn swing_torques(
        &self,
        imu: &Imu,
        swing: Side,
        tau: f64,
        path: (f64, f64),
        trunk: (f64, f64),
    ) -> (f64, f64) {
        let (lift_x, target_x) = path;
        let foot_z = self.swing_height(tau);
        let reach = match self.cfg.swing_path {
            SwingPath::Clock => smoothstep(tau / (self.cfg.swing_fraction * self.gains.period)),
            SwingPath::Lift => smoothstep(self.state.lift_progress),
        };
        let foot_x = lift_x + (target_x - lift_x) * reach;
        let q_sw = self.angles(swing);
        // The IK places the trunk point relative to the swing ankle.
        let q_target = self
            .params
            .leg
            .inverse(trunk.0 - foot_x, trunk.1 - foot_z, imu.pitch)
            .unwrap_or(q_sw);
        let (h, kn) = (jidx(swing, Joint::Hip), jidx(swing, Joint::Knee));
        let q = &self.state.joints;
        (
            self.cfg.swing_kp * (q_target.hip - q.q[h]) - self.cfg.swing_kd * q.qd[h],
            self.cfg.swing_kp * (q_target.knee - q.q[kn]) - self.cfg.swing_kd * q.qd[kn],
        )
    }
}

impl Controller for Fipm {
    fn channels(&self) -> &'static [Channel] {
        &ControllerView::CHANNELS
    }

    fn channel_values(&self, out: &mut [f64]) {
        self.state.view.channel_values(out)
    }

    fn snapshot(&self) -> Option<Box<dyn Controller + Send>> {
        Some(Box::new(self.clone()))
    }

    fn save_state(&self) -> Option<Vec<u8>> {
        // The loop takes a touchdown in the tick it happens, before a state is saved.
        debug_assert!(self.state.event.is_none(), "a touchdown not taken");
        crate::state_bytes::encode(&self.state)
    }

    fn load_state(&mut self, bytes: &[u8]) -> anyhow::Result<()> {
        self.state = crate::state_bytes::decode(bytes, "FIPM's state")?;
        Ok(())
    }

    // One tick of the paper's control in the order it runs (sensors, phase, stance laws,
    // placement, swing, torques): kept in one piece so it reads as the paper's sequence.
    fn tick(&mut self, s: &SensorSnapshot) -> Command {
        let t = s.t;
        self.state.joints.update(&self.params, s);
        let pitch = s.pitch();
        let dirs = LinkDirections::new(pitch, &self.state.joints.q);
        let imu = self.read_imu(s, pitch, dirs.trunk);
        let v_des = self.profile.at(t);
        // The profile's own acceleration, fed forward (eq. 21 before the paper approximates
        // x'' by the velocity error).
        let a_des = if self.cfg.accel_feedforward {
            (self.profile.at(t + CONTROL_PERIOD) - v_des) / CONTROL_PERIOD
        } else {
            0.0
        };
        self.advance_phase(s, &dirs);
        self.state.x_des += v_des * CONTROL_PERIOD;
        let (stance, since, lift_x) = self.support();
        let swing = stance.other();
        let tau = t - since;
        let (x_st, z_st) = self.com(stance, &dirs);
        // The trunk point of eq. 31, which the height servo and the leg kinematics use.
        let (x_tr, z_tr) = self.params.leg.forward_along(dirs.chain(stance));
        // Eq. 31 measures the body from a stance foot on the ground; in flight (an impact
        // or a bounce lifted both feet) the stance foot is no fixed point, and the kinematics
        // from it see the legs swing, not the body move over the ground.
        let flight = s.touch.iter().all(|&f| f < FLIGHT_LOAD);
        let v = if self.cfg.ballistic_flight && flight {
            let (v, shift) = self.state.velocity.coast(x_st);
            self.state.ankle_x += shift;
            v
        } else {
            self.state.velocity.update(x_st, imu.ax_raw)
        };
        let pend = Pendulum {
            x: x_st,
            z: z_st,
            v,
            v_des,
            x_err: self.state.ankle_x + x_st - self.state.x_des,
        };

        // What the stance foot carries by its touch sensor, for `walk.zmp_load = "touch"`.
        let touch = s.touch[stance.index()].max(MIN_LOAD);
        let st = self.stance_laws(&imu, &pend, (a_des, tau), touch);
        if self.cfg.swing_timing == SwingTiming::Phase {
            self.advance_swing(&pend);
        }
        self.state.lift_progress = self
            .state
            .lift_progress
            .max(self.swing_height(tau) / self.cfg.lift_height);
        let (x_sw_cmd, x_td) = self.placement(tau, &pend, st.zmp_cmd);
        self.state.last_x_sw_cmd = x_sw_cmd;
        let (swing_hip, swing_knee) =
            self.swing_torques(&imu, swing, tau, (lift_x, x_td + x_sw_cmd), (x_tr, z_tr));

        let mut torque = [0.0; NJ];
        let calf = dirs.legs[stance.index()][1];
        torque[jidx(stance, Joint::Knee)] = self.knee_torque(&imu, stance, x_tr, st.t_a, calf);
        torque[jidx(stance, Joint::Ankle)] = -st.t_a;
        torque[jidx(swing, Joint::Hip)] = swing_hip;
        torque[jidx(swing, Joint::Knee)] = swing_knee;
        // Eq. 36 asks for no swing ankle torque; a free foot lags the swinging leg and lands
        // on its heel, so the swing_attitude reading holds it level on its world angle (zero
        // torque for a level foot), and the foot_levelling departure does the same in stance.
        if self.cfg.swing_foot_level {
            torque[jidx(swing, Joint::Ankle)] = self.foot_level(swing, imu.pitch, imu.pitch_rate);
        }
        // IPM: a point foot, so no stance ankle torque at all.
        if self.law.has_ankle() && self.cfg.stance_foot_level {
            torque[jidx(stance, Joint::Ankle)] +=
                self.foot_level(stance, imu.pitch, imu.pitch_rate);
        }
        // Stance hip: with the trunk_torque reading, the trunk gets t_h net of the swing
        // hip's reaction.
        let reaction = if self.cfg.hip_reaction {
            swing_hip
        } else {
            0.0
        };
        torque[jidx(stance, Joint::Hip)] = -st.t_h - reaction;

        self.state.view = ControllerView {
            x_st,
            z_st,
            pitch: imu.pitch,
            vx: v,
            vx_des: v_des,
            support: Support::Single(stance),
            zmp_cmd: st.zmp_cmd,
            zmp_demand: st.zmp_demand,
            energy: orbit_energy(v, x_st, self.params.g, z_st),
            t_hip: st.t_h,
            t_ankle: st.t_a,
        };
        Command { torque }
    }

    fn view(&self) -> ControllerView {
        self.state.view
    }

    fn take_step(&mut self) -> Option<StepEvent> {
        self.state.event.take()
    }
}

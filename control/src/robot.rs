//! The biped as the controller knows it: geometry, masses and cylinders read from the loaded
//! model, and the sensor layout. Nothing here is a constant repeated from the XML.

use serde::Serialize;

use crate::kinematics::{LegGeometry, dir};

/// A leg.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, serde::Deserialize)]
pub enum Side {
    /// Left leg (suffix `_L` in the model).
    L,
    /// Right leg (suffix `_R`).
    R,
}

impl Side {
    /// Both legs, left first: the order of every per-leg array.
    pub const BOTH: [Side; 2] = [Side::L, Side::R];
    /// Index into per-leg arrays.
    pub fn index(self) -> usize {
        self as usize
    }
    /// The other leg.
    pub fn other(self) -> Side {
        match self {
            Side::L => Side::R,
            Side::R => Side::L,
        }
    }
    /// Suffix used in model names.
    pub fn suffix(self) -> &'static str {
        match self {
            Side::L => "L",
            Side::R => "R",
        }
    }
}

/// A joint of a leg.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Joint {
    /// Hip.
    Hip,
    /// Knee.
    Knee,
    /// Ankle.
    Ankle,
}

impl Joint {
    /// Hip, knee, ankle: the order within a leg.
    pub const ALL: [Joint; 3] = [Joint::Hip, Joint::Knee, Joint::Ankle];
    /// Name prefix in the model.
    pub fn name(self) -> &'static str {
        match self {
            Joint::Hip => "hip",
            Joint::Knee => "knee",
            Joint::Ankle => "ankle",
        }
    }
}

/// Number of driven joints.
pub const NJ: usize = 6;

/// Index of a (leg, joint) pair in our 6-element arrays: left hip, knee, ankle, then right.
pub fn jidx(side: Side, joint: Joint) -> usize {
    side.index() * 3 + joint as usize
}

/// A hydraulic cylinder as the MuJoCo `<cylinder>` actuator describes it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Cylinder {
    /// Moment arm about the joint, m (transmission gear).
    pub arm: f64,
    /// Piston area, m^2.
    pub area: f64,
    /// Servo-valve time constant, s.
    pub timeconst: f64,
    /// Largest force magnitude (area x supply pressure), N.
    pub max_force: f64,
    /// Largest command (load pressure) magnitude, Pa.
    pub max_pressure: f64,
}

impl Cylinder {
    /// Largest joint torque, N m.
    pub fn max_torque(&self) -> f64 {
        self.max_force * self.arm
    }
    /// Load pressure command for a joint torque, Pa, clipped to the supply.
    pub fn pressure_for(&self, torque: f64) -> f64 {
        (torque / (self.arm * self.area)).clamp(-self.max_pressure, self.max_pressure)
    }
    /// Joint angle from the rod displacement, rad.
    pub fn angle(&self, displacement: f64) -> f64 {
        displacement / self.arm
    }
    /// Joint torque from the rod force, N m.
    pub fn torque(&self, force: f64) -> f64 {
        force * self.arm
    }
}

/// Everything the controller needs to know about the robot. Plain numbers: a real robot's
/// description fills it as well as a MuJoCo model does (the co-simulation's `fipm::robot_reader`,
/// through [`DescribesRobot`]).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RobotParams {
    /// Link lengths (both legs are checked to be equal), m.
    #[serde(flatten)]
    pub leg: LegGeometry,
    /// Ankle height above the sole (foot height H), m.
    pub foot_height: f64,
    /// Heel edge relative to the ankle, m (negative: behind).
    pub heel: f64,
    /// Toe edge relative to the ankle, m.
    pub toe: f64,
    /// Whole-robot mass, kg.
    pub mass: f64,
    /// Trunk mass, kg.
    pub trunk_mass: f64,
    /// Trunk pitch inertia about its COM, kg m^2 (J of eq. 15).
    pub trunk_inertia: f64,
    /// Gravity, m/s^2 (positive).
    pub g: f64,
    /// Cylinders in [`jidx`] order.
    pub cylinders: [Cylinder; NJ],
    /// Joint limits in [`jidx`] order, rad.
    pub joint_range: [[f64; 2]; NJ],
    /// Physics timestep, s.
    pub timestep: f64,
    /// Mass distribution, for the whole-robot COM.
    #[serde(skip)]
    pub mass_model: MassModel,
}

/// A description of the robot that [`RobotParams`] can be read from: the co-simulation's
/// MuJoCo model (`fipm::mujoco::Model`, in `fipm::robot_reader`), or anything else a program
/// describes its robot with. It keeps `RobotParams::from_model(&model)` one call where the
/// model's type lives in a crate that this one does not depend on.
pub trait DescribesRobot {
    /// Why the description does not give a robot.
    type Error;
    /// The robot's parameters as this description gives them.
    fn robot_params(&self) -> Result<RobotParams, Self::Error>;
}

impl RobotParams {
    /// Reads the parameters from a description of the robot (a MuJoCo model laid out as
    /// `models/biped.xml`, for the co-simulation).
    pub fn from_model<M: DescribesRobot + ?Sized>(m: &M) -> Result<Self, M::Error> {
        m.robot_params()
    }

    /// Trunk COM height above the floor with the feet flat and the trunk COM `z0` above the
    /// ankles, m.
    pub fn com_height(&self, z0: f64) -> f64 {
        self.foot_height + z0
    }
}

/// Rotates a planar vector (x, z) about +y by the angle whose (sine, cosine) is given: each
/// angle's pair is computed once and shared by the vectors it turns.
fn rot((s, c): (f64, f64), (x, z): (f64, f64)) -> (f64, f64) {
    (x * c + z * s, -x * s + z * c)
}

/// Where the mass is: each link's COM and joint offsets in its parent's frame (x, z), read
/// from the model, so the whole robot's COM can be found from the joint angles alone.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MassModel {
    trunk: (f64, (f64, f64)),
    /// Per leg: (hip in trunk, thigh COM, knee in thigh, calf COM, ankle in calf, foot COM),
    /// with the masses of thigh, calf, foot.
    legs: [LegMass; 2],
    total: f64,
}

/// One leg's mass distribution, each (x, z) in its parent's frame, m.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct LegMass {
    /// The hip in the trunk's frame.
    pub hip: (f64, f64),
    /// The knee in the thigh's frame.
    pub knee: (f64, f64),
    /// The ankle in the calf's frame.
    pub ankle: (f64, f64),
    /// The thigh's, calf's and foot's COM, each in its own frame.
    pub com: [(f64, f64); 3],
    /// The thigh's, calf's and foot's mass, kg.
    pub mass: [f64; 3],
}

/// Joint angles for the whole robot, [`jidx`] order, rad.
pub type JointAngles = [f64; NJ];

impl MassModel {
    /// From its parts: the trunk's mass (kg) and COM in its frame (x, z, m), each leg's
    /// ([`Side::index`] order), and the whole robot's mass (kg). For a robot described
    /// without a MuJoCo model; the co-simulation's `fipm::robot_reader` reads one from a model.
    pub fn from_parts(trunk: (f64, (f64, f64)), legs: [LegMass; 2], total: f64) -> Self {
        MassModel { trunk, legs, total }
    }

    /// Whole-robot COM relative to the ankle of `side`, m, in world axes, from the trunk
    /// pitch and the joint angles.
    pub fn com_from_ankle(&self, side: Side, pitch: f64, q: &JointAngles) -> (f64, f64) {
        self.com_along(side, &LinkDirections::new(pitch, q))
    }

    /// [`MassModel::com_from_ankle`] from the links' directions.
    pub fn com_along(&self, side: Side, dirs: &LinkDirections) -> (f64, f64) {
        let add = |a: (f64, f64), b: (f64, f64)| (a.0 + b.0, a.1 + b.1);
        let mut moment = (0.0, 0.0);
        let mut ankles = [(0.0, 0.0); 2];
        // Positions relative to the trunk frame origin first.
        let (mt, ct) = self.trunk;
        let trunk = dirs.trunk;
        let c = rot(trunk, ct);
        moment = add(moment, (mt * c.0, mt * c.1));
        for s in Side::BOTH {
            let l = &self.legs[s.index()];
            let [thigh, calf, foot] = dirs.legs[s.index()];
            let hip = rot(trunk, l.hip);
            let knee = add(hip, rot(thigh, l.knee));
            let ankle = add(knee, rot(calf, l.ankle));
            ankles[s.index()] = ankle;
            for (base, a, com, m) in [
                (hip, thigh, l.com[0], l.mass[0]),
                (knee, calf, l.com[1], l.mass[1]),
                (ankle, foot, l.com[2], l.mass[2]),
            ] {
                let p = add(base, rot(a, com));
                moment = add(moment, (m * p.0, m * p.1));
            }
        }
        let a = ankles[side.index()];
        (moment.0 / self.total - a.0, moment.1 / self.total - a.1)
    }
}

/// The direction ([`dir`], (sin, cos)) of every link's world angle at one instant: the
/// trunk's pitch, and each leg's thigh, calf and foot. The controller's kinematics of a tick
/// (COM, trunk point, knee load, IMU axes) all turn by these angles: computed once, they
/// take seven `sincos` calls a tick where they took eleven.
#[derive(Debug, Clone, Copy)]
pub struct LinkDirections {
    /// The trunk's.
    pub trunk: (f64, f64),
    /// Per leg ([`Side::index`]): the thigh's, the calf's and the foot's.
    pub legs: [[(f64, f64); 3]; 2],
}

impl LinkDirections {
    /// At trunk pitch `pitch` and joint angles `q`, rad.
    pub fn new(pitch: f64, q: &JointAngles) -> Self {
        let leg = |s: Side| {
            let a_t = pitch + q[jidx(s, Joint::Hip)];
            let a_c = a_t + q[jidx(s, Joint::Knee)];
            let a_f = a_c + q[jidx(s, Joint::Ankle)];
            [dir(a_t), dir(a_c), dir(a_f)]
        };
        LinkDirections {
            trunk: dir(pitch),
            legs: [leg(Side::L), leg(Side::R)],
        }
    }

    /// The trunk's, thigh's and calf's directions of leg `side`, for
    /// [`LegGeometry::forward_along`].
    pub fn chain(&self, side: Side) -> [(f64, f64); 3] {
        let [thigh, calf, _] = self.legs[side.index()];
        [self.trunk, thigh, calf]
    }
}

/// What the real robot's sensors report at one control tick. No simulator state.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct SensorSnapshot {
    /// Time of the reading, s.
    pub t: f64,
    /// Cylinder rod displacements in [`jidx`] order, m.
    pub displacement: [f64; NJ],
    /// Cylinder forces in [`jidx`] order, N.
    pub force: [f64; NJ],
    /// Foot contact normal forces, left and right, N.
    pub touch: [f64; 2],
    /// Trunk orientation quaternion (w, x, y, z).
    pub quat: [f64; 4],
    /// Trunk angular velocity in the IMU frame, rad/s: `gyro[1]` is the pitch rate, about
    /// +y, of the sign of [`SensorSnapshot::pitch`] (positive: tipping forward).
    pub gyro: [f64; 3],
    /// Specific force in the IMU frame, m/s^2 (reads +g upward at rest).
    pub accel: [f64; 3],
}

impl SensorSnapshot {
    /// Trunk pitch from the IMU quaternion, rad (positive: leaning forward).
    pub fn pitch(&self) -> f64 {
        let [w, x, y, z] = self.quat;
        // Rotation about y of a planar body: q = (cos a/2, 0, sin a/2, 0).
        (2.0 * (w * y - z * x)).clamp(-1.0, 1.0).asin()
    }
}

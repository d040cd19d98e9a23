//! The biped as the controller knows it: geometry, masses and cylinders read from the loaded
//! model, and the sensor layout. Nothing here is a constant repeated from the XML.

use serde::Serialize;

use crate::kinematics::{LegGeometry, dir};
use crate::mujoco::{Data, Id, MjError, Model, kind};

/// A leg.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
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

/// Everything the controller needs to know about the robot, from the model.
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

impl RobotParams {
    /// Reads the parameters from a model laid out as `models/biped.xml`.
    // Long because it reads every part of the robot (links, masses, foot, cylinders,
    // sensors), each a few lines against the model's arrays.
    pub fn from_model(m: &Model) -> Result<Self, MjError> {
        let ids = RobotIds::resolve(m)?;
        let z_of = |b: Id<kind::Body>| m.body_pos_of(b.index())[2];
        let leg_of = |s: Side| {
            let l = &ids.legs[s.index()];
            (-z_of(l.calf), -z_of(l.foot))
        };
        let (l_t, l_c) = leg_of(Side::L);
        let (l_t_r, l_c_r) = leg_of(Side::R);
        let wrong = |name: &str, problem: String| MjError::WrongObject {
            kind: "body",
            name: name.to_string(),
            problem,
        };
        if (l_t - l_t_r).abs() > 1e-9 || (l_c - l_c_r).abs() > 1e-9 {
            return Err(wrong(
                "calf_R",
                format!("legs differ: L ({l_t}, {l_c}) m, R ({l_t_r}, {l_c_r}) m"),
            ));
        }
        if !(l_t > 0.0 && l_c > 0.0) {
            return Err(wrong(
                "calf_L",
                format!(
                    "link lengths must be positive (thigh {l_t} m, calf {l_c} m): links hang along -z"
                ),
            ));
        }
        let l_h = m.body_ipos_of(ids.trunk.index())[2];
        let left = &ids.legs[0];
        let heel = m.site_pos_of(left.heel.index())[0];
        let toe = m.site_pos_of(left.toe.index())[0];
        let foot_height = -m.site_pos_of(left.heel.index())[2];
        if !(heel < 0.0 && toe > 0.0 && foot_height > 0.0) {
            return Err(MjError::WrongObject {
                kind: "site",
                name: "heel_L/toe_L".into(),
                problem: format!(
                    "heel {heel} m must be behind and toe {toe} m ahead of the ankle, both below it ({foot_height} m)"
                ),
            });
        }
        let mut cylinders = [Cylinder {
            arm: 0.0,
            area: 0.0,
            timeconst: 0.0,
            max_force: 0.0,
            max_pressure: 0.0,
        }; NJ];
        let mut joint_range = [[0.0; 2]; NJ];
        for s in Side::BOTH {
            for j in Joint::ALL {
                let k = jidx(s, j);
                let a = ids.legs[s.index()].actuators[j as usize].index();
                let jt = ids.legs[s.index()].joints[j as usize].index();
                let (fr, cr) = (m.actuator_forcerange_of(a), m.actuator_ctrlrange_of(a));
                let c = Cylinder {
                    arm: m.actuator_gear_of(a)[0],
                    area: m.actuator_gainprm_of(a)[0],
                    timeconst: m.actuator_dynprm_of(a)[0],
                    max_force: fr[1].min(-fr[0]),
                    max_pressure: cr[1].min(-cr[0]),
                };
                if !(c.arm > 0.0 && c.area > 0.0 && c.max_force > 0.0 && c.max_pressure > 0.0) {
                    return Err(MjError::WrongObject {
                        kind: "actuator",
                        name: format!("{}_{}", j.name(), s.suffix()),
                        problem: format!(
                            "needs a positive gear, area, forcerange and ctrlrange, found {c:?}"
                        ),
                    });
                }
                cylinders[k] = c;
                let r = m.jnt_range_of(jt);
                joint_range[k] = [r[0], r[1]];
            }
        }
        Ok(RobotParams {
            leg: LegGeometry { l_c, l_t, l_h },
            foot_height,
            heel,
            toe,
            mass: m.total_mass(),
            trunk_mass: m.body_mass()[ids.trunk.index()],
            trunk_inertia: m.body_inertia_of(ids.trunk.index())[1],
            g: -m.gravity()[2],
            cylinders,
            joint_range,
            timestep: m.timestep(),
            mass_model: MassModel::from_model(m, &ids),
        })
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

#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
struct LegMass {
    hip: (f64, f64),
    knee: (f64, f64),
    ankle: (f64, f64),
    com: [(f64, f64); 3],
    mass: [f64; 3],
}

/// Joint angles for the whole robot, [`jidx`] order, rad.
pub type JointAngles = [f64; NJ];

impl MassModel {
    /// Reads the mass distribution of a model laid out as `models/biped.xml`.
    pub fn from_model(m: &Model, ids: &RobotIds) -> Self {
        let mass = m.body_mass();
        // A body's frame (`pos`) and COM (`ipos`) in its parent's and its own frame, (x, z).
        let pos = |b: Id<kind::Body>| {
            let p = m.body_pos_of(b.index());
            (p[0], p[2])
        };
        let ipos = |b: Id<kind::Body>| {
            let p = m.body_ipos_of(b.index());
            (p[0], p[2])
        };
        let leg = |l: &LegIds| LegMass {
            hip: pos(l.thigh),
            knee: pos(l.calf),
            ankle: pos(l.foot),
            com: [ipos(l.thigh), ipos(l.calf), ipos(l.foot)],
            mass: [
                mass[l.thigh.index()],
                mass[l.calf.index()],
                mass[l.foot.index()],
            ],
        };
        MassModel {
            trunk: (mass[ids.trunk.index()], ipos(ids.trunk)),
            legs: [leg(&ids.legs[0]), leg(&ids.legs[1])],
            total: m.total_mass(),
        }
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

/// Ids of one leg's parts.
#[derive(Debug, Clone, Copy)]
pub struct LegIds {
    /// Thigh, calf and foot bodies.
    pub thigh: Id<kind::Body>,
    /// Calf body.
    pub calf: Id<kind::Body>,
    /// Foot body (its frame origin is the ankle).
    pub foot: Id<kind::Body>,
    /// Foot geom (the one that touches the ground).
    pub foot_geom: Id<kind::Geom>,
    /// Heel and toe sites.
    pub heel: Id<kind::Site>,
    /// Toe site.
    pub toe: Id<kind::Site>,
    /// Hip, knee, ankle joints.
    pub joints: [Id<kind::Joint>; 3],
    /// Hip, knee, ankle actuators.
    pub actuators: [Id<kind::Actuator>; 3],
}

/// Every named object the co-simulation uses, resolved once.
#[derive(Debug, Clone)]
pub struct RobotIds {
    /// Trunk body (the bracket's root).
    pub trunk: Id<kind::Body>,
    /// Root slide x, slide z and pitch joints.
    pub root: [Id<kind::Joint>; 3],
    /// Left, right.
    pub legs: [LegIds; 2],
}

impl RobotIds {
    /// Looks every name up; the first missing one is the error.
    pub fn resolve(m: &Model) -> Result<Self, MjError> {
        let leg = |s: Side| -> Result<LegIds, MjError> {
            let n = |p: &str| format!("{p}_{}", s.suffix());
            Ok(LegIds {
                thigh: m.id(&n("thigh"))?,
                calf: m.id(&n("calf"))?,
                foot: m.id(&n("foot"))?,
                foot_geom: m.id(&n("foot"))?,
                heel: m.id(&n("heel"))?,
                toe: m.id(&n("toe"))?,
                joints: [m.id(&n("hip"))?, m.id(&n("knee"))?, m.id(&n("ankle"))?],
                actuators: [m.id(&n("hip"))?, m.id(&n("knee"))?, m.id(&n("ankle"))?],
            })
        };
        Ok(RobotIds {
            trunk: m.id("body")?,
            root: [m.id("root_x")?, m.id("root_z")?, m.id("root_pitch")?],
            legs: [leg(Side::L)?, leg(Side::R)?],
        })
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
    /// Trunk angular velocity in the IMU frame, rad/s.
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

/// Where each sensor's values sit in `sensordata`.
#[derive(Debug, Clone)]
pub struct SensorLayout {
    displacement: [usize; NJ],
    force: [usize; NJ],
    touch: [usize; 2],
    quat: usize,
    gyro: usize,
    accel: usize,
}

impl SensorLayout {
    /// Resolves the sensor names of `models/biped.xml`, checking each one's dimension.
    pub fn resolve(m: &Model) -> Result<Self, MjError> {
        let adr = m.sensor_adr();
        let dim = m.sensor_dim();
        let find = |name: &str, want: i32| -> Result<usize, MjError> {
            let id: Id<kind::Sensor> = m.id(name)?;
            if dim[id.index()] != want {
                return Err(MjError::WrongObject {
                    kind: "sensor",
                    name: name.into(),
                    problem: format!("has dimension {}, expected {want}", dim[id.index()]),
                });
            }
            Ok(adr[id.index()] as usize)
        };
        let mut displacement = [0; NJ];
        let mut force = [0; NJ];
        for s in Side::BOTH {
            for j in Joint::ALL {
                let n = format!("{}_{}", j.name(), s.suffix());
                displacement[jidx(s, j)] = find(&format!("disp_{n}"), 1)?;
                force[jidx(s, j)] = find(&format!("force_{n}"), 1)?;
            }
        }
        Ok(SensorLayout {
            displacement,
            force,
            touch: [find("touch_L", 1)?, find("touch_R", 1)?],
            quat: find("imu_quat", 4)?,
            gyro: find("imu_gyro", 3)?,
            accel: find("imu_accel", 3)?,
        })
    }

    /// Copies the current sensor values.
    pub fn read(&self, d: &Data) -> SensorSnapshot {
        let s = d.sensordata();
        let three = |a: usize| [s[a], s[a + 1], s[a + 2]];
        SensorSnapshot {
            t: d.time(),
            displacement: self.displacement.map(|a| s[a]),
            force: self.force.map(|a| s[a]),
            touch: self.touch.map(|a| s[a]),
            quat: [
                s[self.quat],
                s[self.quat + 1],
                s[self.quat + 2],
                s[self.quat + 3],
            ],
            gyro: three(self.gyro),
            accel: three(self.accel),
        }
    }
}

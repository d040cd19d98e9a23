//! The MuJoCo side of the robot's description: reads [`RobotParams`] and [`MassModel`] from a
//! model laid out as `models/biped.xml`, resolves the names the co-simulation uses
//! ([`RobotIds`]) and copies the sensors into a [`SensorSnapshot`] ([`SensorLayout`]). The
//! controller never imports this module: it sees only the plain types of [`crate::robot`].

use crate::kinematics::LegGeometry;
use crate::mujoco::{Data, Id, MjError, Model, kind};
use crate::robot::{
    Cylinder, DescribesRobot, Joint, LegMass, MassModel, NJ, RobotParams, SensorSnapshot, Side,
    jidx,
};

impl DescribesRobot for Model {
    type Error = MjError;

    /// Reads the parameters from a model laid out as `models/biped.xml`
    /// (`RobotParams::from_model(&model)`).
    // Long because it reads every part of the robot (links, masses, foot, cylinders,
    // sensors), each a few lines against the model's arrays.
    fn robot_params(&self) -> Result<RobotParams, MjError> {
        let m = self;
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
            mass_model: mass_model(m, &ids),
        })
    }
}

/// Reads the mass distribution of a model laid out as `models/biped.xml`.
fn mass_model(m: &Model, ids: &RobotIds) -> MassModel {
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
    MassModel::from_parts(
        (mass[ids.trunk.index()], ipos(ids.trunk)),
        [leg(&ids.legs[0]), leg(&ids.legs[1])],
        m.total_mass(),
    )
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

#[cfg(test)]
mod tests {
    // The height servo's gains (`controller::laws`, in fipm-control) on the shipped robot.
    #[test]
    fn height_gains_scale_with_the_lever() {
        let m = crate::mujoco::Model::from_xml(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/models/biped.xml"
        ))
        .unwrap();
        let p = crate::robot::RobotParams::from_model(&m).unwrap();
        let (kp, kd) = crate::controller::laws::height_gains(&p, 0.7, 30.0, 0.8);
        // Symmetric links: dz/dknee = l sin(a) / 1 with the knee at 2a... for equal links the
        // lever is l_c sin(knee / 2).
        let q = p.leg.inverse(0.0, 0.7, 0.0).unwrap();
        let lever = p.leg.l_c * (q.knee / 2.0).sin();
        assert!(
            (kp - p.mass * 900.0 * lever * lever).abs() / kp < 1e-4,
            "{kp}"
        );
        assert!((kd / kp - 2.0 * 0.8 / 30.0).abs() < 1e-9);
    }
}

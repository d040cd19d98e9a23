//! `fipm info`: the MuJoCo library, the model's counts, the robot as the controller reads it
//! and the sensor layout.

use std::io::Write;
use std::path::Path;

use anyhow::Result;
use serde::Serialize;

use crate::mujoco::{Model, ObjKind, kind, version};
use crate::robot::RobotParams;
use crate::sim::CoSim;

/// What `fipm info` reports.
#[derive(Debug, Serialize)]
pub struct Info {
    /// `mj_version()`, e.g. 222.
    pub mujoco_version: i32,
    /// Model file.
    pub model: String,
    /// Compile warnings.
    pub warnings: Vec<String>,
    /// Counts.
    pub nq: usize,
    /// DOFs.
    pub nv: usize,
    /// Actuators.
    pub nu: usize,
    /// Bodies (world included).
    pub nbody: usize,
    /// Joints.
    pub njnt: usize,
    /// Sensors.
    pub nsensor: usize,
    /// Physics timestep in the file, s.
    pub timestep: f64,
    /// Total mass, kg.
    pub total_mass: f64,
    /// The z0 of the standing posture below (`stand.z0` default), m.
    pub standing_z0: f64,
    /// Trunk COM height above the floor standing at `standing_z0`, m.
    pub standing_com_height: f64,
    /// Height of the trunk's top (site `top`) above the trunk frame origin (the hip), m:
    /// for drawing the robot.
    pub trunk_top: f64,
    /// Passive damping of each ankle, N m s/rad: its cylinder's leakage (the bias force's
    /// velocity term, N per m/s, times the moment arm squared) plus the joint's damping.
    /// The FIPM's ankle carries it; the IPM's runs without it (`walk.limp_ankles`, a free
    /// pivot), and `model.ankle_passive_scale` scales it.
    pub ankle_passive_damping: f64,
    /// The robot as the controller reads it.
    pub robot: RobotParams,
    /// Length of `sensordata`, values.
    pub nsensordata: usize,
    /// The sensor layout, in the model's order (which is `sensordata`'s).
    pub sensors: Vec<SensorInfo>,
}

/// One sensor as the model declares it, and where its values sit in `sensordata`.
#[derive(Debug, Serialize)]
pub struct SensorInfo {
    /// Its name in the model (`null`: unnamed).
    pub name: Option<String>,
    /// The MJCF element that declares it (`touch`, `actuatorpos`, ...).
    #[serde(rename = "type")]
    pub kind: String,
    /// Its first value's index in `sensordata`.
    pub adr: usize,
    /// How many values it has: `sensordata[adr..adr + dim]`.
    pub dim: usize,
    /// The unit of its values.
    pub unit: &'static str,
}

/// The sensors of `model` in its order.
fn sensors(model: &Model) -> Vec<SensorInfo> {
    let (adr, dim) = (model.sensor_adr(), model.sensor_dim());
    (0..model.nsensor())
        .map(|i| {
            let kind = model.sensor_type_name(i);
            SensorInfo {
                name: model.name_of(ObjKind::Sensor, i),
                kind: kind.map_or_else(
                    || format!("mjtSensor {}", model.sensor_type()[i]),
                    str::to_string,
                ),
                adr: adr[i] as usize,
                dim: dim[i] as usize,
                unit: kind.map_or("unknown", unit),
            }
        })
        .collect()
}

/// The unit of a sensor's values, by its MJCF type, in SI as the model's own units are.
/// An actuator's length, velocity and force are in the units of its gear times its joint's
/// coordinate: fipm's cylinders have a hinge transmission whose gear is the moment arm in m
/// (models/README.md), so rod displacement in m and rod force in N, as the controller reads
/// them. Where the unit depends on the joint (hinge or slide), both are given.
fn unit(kind: &str) -> &'static str {
    match kind {
        "touch" | "force" | "actuatorfrc" | "tendonlimitfrc" => "N",
        "torque" => "N m",
        "accelerometer" | "framelinacc" => "m/s^2",
        "frameangacc" => "rad/s^2",
        "velocimeter" | "framelinvel" | "subtreelinvel" | "tendonvel" | "actuatorvel"
        | "tendonlimitvel" => "m/s",
        "gyro" | "frameangvel" | "ballangvel" => "rad/s",
        "rangefinder" | "framepos" | "subtreecom" | "tendonpos" | "actuatorpos"
        | "tendonlimitpos" => "m",
        "framequat" | "ballquat" => "1 (quaternion w x y z)",
        "framexaxis" | "frameyaxis" | "framezaxis" => "1 (unit vector)",
        "jointpos" | "jointlimitpos" => "rad or m (hinge or slide)",
        "jointvel" | "jointlimitvel" => "rad/s or m/s (hinge or slide)",
        "jointlimitfrc" => "N m or N (hinge or slide)",
        "subtreeangmom" => "kg m^2/s",
        "clock" => "s",
        "magnetometer" => "the model's (option magnetic)",
        _ => "user-defined",
    }
}

/// Gathers [`Info`] for a model file.
pub fn gather(path: &Path) -> Result<Info> {
    let model = Model::from_xml(path)?;
    let mut sim = CoSim::new(&model)?;
    let z0 = crate::config::StandConfig::default().z0;
    sim.place_standing(0.0, z0, 0.0, 0.0)?;
    let b = sim.ids().trunk.index();
    let standing = sim.data().xipos_of(b)[2];
    Ok(Info {
        mujoco_version: version(),
        model: path.display().to_string(),
        warnings: model.warnings().to_vec(),
        nq: model.nq(),
        nv: model.nv(),
        nu: model.nu(),
        nbody: model.nbody(),
        njnt: model.njnt(),
        nsensor: model.nsensor(),
        timestep: model.timestep(),
        total_mass: model.total_mass(),
        standing_z0: z0,
        standing_com_height: standing,
        trunk_top: model.site_pos_of(model.index_of(model.id::<kind::Site>("top")?)?)[2],
        ankle_passive_damping: {
            let leg = &sim.ids().legs[0];
            let a = leg.actuators[2].index();
            let arm = model.actuator_gear_of(a)[0];
            let leakage = -model.actuator_biasprm_of(a)[2];
            let dof = model.jnt_dofadr()[leg.joints[2].index()] as usize;
            leakage * arm * arm + model.dof_damping()[dof]
        },
        robot: RobotParams::from_model(&model)?,
        nsensordata: model.nsensordata(),
        sensors: sensors(&model),
    })
}

/// Prints [`Info`] as text or JSON.
pub fn print(path: &Path, json: bool, out: &mut dyn Write) -> Result<()> {
    let i = gather(path)?;
    if json {
        writeln!(out, "{}", serde_json::to_string_pretty(&i)?)?;
        return Ok(());
    }
    let r = &i.robot;
    writeln!(
        out,
        "MuJoCo {}.{}.{}",
        i.mujoco_version / 100,
        i.mujoco_version / 10 % 10,
        i.mujoco_version % 10
    )?;
    writeln!(out, "model {}", i.model)?;
    for w in &i.warnings {
        writeln!(out, "  warning: {w}")?;
    }
    writeln!(
        out,
        "nq {} nv {} nu {} nbody {} njnt {} nsensor {}, timestep {} s",
        i.nq, i.nv, i.nu, i.nbody, i.njnt, i.nsensor, i.timestep
    )?;
    writeln!(
        out,
        "total mass {:.3} kg (trunk {:.3} kg, trunk pitch inertia {:.3} kg m^2)",
        i.total_mass, r.trunk_mass, r.trunk_inertia
    )?;
    writeln!(
        out,
        "standing trunk COM height {:.4} m (ankle height {:.3} m + z0 {:.2} m)",
        i.standing_com_height, r.foot_height, i.standing_z0
    )?;
    writeln!(
        out,
        "links: calf l_c {:.3} m, thigh l_t {:.3} m, hip-COM l_h {:.3} m",
        r.leg.l_c, r.leg.l_t, r.leg.l_h
    )?;
    writeln!(
        out,
        "foot: heel {:+.3} m, toe {:+.3} m from the ankle, height H {:.3} m",
        r.heel, r.toe, r.foot_height
    )?;
    writeln!(
        out,
        "ankle passive damping {:.2} N m s/rad (cylinder leakage x arm^2 + joint damping)",
        i.ankle_passive_damping
    )?;
    for (k, c) in r.cylinders.iter().enumerate() {
        writeln!(
            out,
            "cylinder {k}: arm {:.3} m, area {:.2e} m^2, valve {:.4} s, max force {:.0} N, max torque {:.0} N m",
            c.arm,
            c.area,
            c.timeconst,
            c.max_force,
            c.max_torque()
        )?;
    }
    writeln!(
        out,
        "sensors: {} of them, sensordata {} values (name, type, slice of sensordata, unit)",
        i.sensors.len(),
        i.nsensordata
    )?;
    let name_width = i
        .sensors
        .iter()
        .map(|s| s.name.as_deref().map_or(9, str::len))
        .max()
        .unwrap_or(0);
    for s in &i.sensors {
        // Half-open, as Rust and Python slice it: [14..18] is 14, 15, 16 and 17.
        let slice = if s.dim == 1 {
            format!("[{}]", s.adr)
        } else {
            format!("[{}..{}]", s.adr, s.adr + s.dim)
        };
        writeln!(
            out,
            "  {:<name_width$}  {:<13}  {:<8}  {}",
            s.name.as_deref().unwrap_or("(unnamed)"),
            s.kind,
            slice,
            s.unit
        )?;
    }
    Ok(())
}

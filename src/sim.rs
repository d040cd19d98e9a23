//! The co-simulation loop: physics at the model's timestep, the controller at 1 kHz, each
//! seeing only the sensors, commands held over the physics substeps.
//!
//! One control tick at time t:
//! 1. `mj_step1` computes positions, velocities and their sensors for the state at t;
//! 2. the controller reads a [`SensorSnapshot`] (acceleration-stage sensors, i.e. touch,
//!    accelerometer and cylinder force, date from the previous physics substep, as a real
//!    sensor bus would deliver them) and returns joint torques;
//! 3. the torques become cylinder pressure commands, `mj_step2` integrates, and the remaining
//!    substeps of the millisecond run with the same commands;
//! 4. ground truth is read from the simulator for the log, never for the controller.

use crate::kinematics::LegAngles;
use crate::mujoco::{Data, MjError, Model};
use crate::robot::{Joint, NJ, RobotIds, RobotParams, SensorLayout, SensorSnapshot, Side, jidx};

/// Control period, s (the paper's 1000 Hz).
pub const CONTROL_PERIOD: f64 = 0.001;

/// Joint torques a controller asks for, N m, in [`jidx`] order. Sign: torque on the distal
/// link about +y (the model's joint convention).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Command {
    /// Desired joint torques, N m.
    pub torque: [f64; NJ],
}

/// Which feet the controller treats as supporting.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub enum Support {
    /// Both feet.
    Double,
    /// Single support on this leg.
    Single(Side),
}

impl Support {
    /// `D`, `L` or `R`, for the trace.
    pub fn label(self) -> &'static str {
        match self {
            Support::Double => "D",
            Support::Single(Side::L) => "L",
            Support::Single(Side::R) => "R",
        }
    }
}

/// The controller's own view of the robot at a tick, logged beside the ground truth.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ControllerView {
    /// Estimated COM x relative to the stance ankle, m.
    pub x_st: f64,
    /// Estimated COM height above the stance ankle, m.
    pub z_st: f64,
    /// Estimated pitch, rad.
    pub pitch: f64,
    /// Estimated forward velocity, m/s.
    pub vx: f64,
    /// Desired forward velocity, m/s.
    pub vx_des: f64,
    /// Support the controller assumes.
    pub support: Support,
    /// ZMP implied by the commanded stance ankle torque (eq. 9), relative to the ankle, m.
    pub zmp_cmd: f64,
    /// Orbit energy about the stance ankle (eq. 28), J/kg.
    pub energy: f64,
    /// Commanded stance hip torque on the trunk (paper's t_h), N m.
    pub t_hip: f64,
    /// Commanded stance ankle torque on the leg (paper's t_a), N m.
    pub t_ankle: f64,
}

/// A swing-foot touchdown: one row of `steps.csv`.
#[derive(Debug, Clone, Copy, serde::Serialize)]
pub struct StepEvent {
    /// Time, s.
    pub t: f64,
    /// The foot that touched down.
    pub foot: Side,
    /// Commanded placement x_sw (eq. 24), swing ankle relative to the COM, m.
    pub x_sw_cmd: f64,
    /// Achieved placement (swing ankle relative to the COM at touchdown) minus the neutral
    /// point x_st: the two-foot position error of the paper's Figure 14d, m. Positive brakes.
    pub foot_error: f64,
    /// New ankle minus old ankle, as the controller measures it, m.
    pub step_length: f64,
    /// Controller's velocity estimate at touchdown, m/s.
    pub vx_est: f64,
}

impl ControllerView {
    /// Nothing estimated or commanded yet.
    pub fn initial(support: Support) -> Self {
        ControllerView {
            x_st: 0.0,
            z_st: 0.0,
            pitch: 0.0,
            vx: 0.0,
            vx_des: 0.0,
            support,
            zmp_cmd: 0.0,
            energy: 0.0,
            t_hip: 0.0,
            t_ankle: 0.0,
        }
    }
}

/// A controller stepping at [`CONTROL_PERIOD`].
pub trait Controller {
    /// One control tick: sensors in, joint torques out.
    fn tick(&mut self, sensors: &SensorSnapshot) -> Command;
    /// What the controller currently believes, for the log.
    fn view(&self) -> ControllerView;
    /// The support exchange of the last tick, if there was one (taken once).
    fn take_step(&mut self) -> Option<StepEvent> {
        None
    }
}

/// Simulator state at a tick, for the log and the metrics only.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GroundTruth {
    /// Time, s.
    pub t: f64,
    /// Trunk COM position, world, m.
    pub x: f64,
    /// Trunk COM height above the floor, m.
    pub z: f64,
    /// Trunk pitch, rad.
    pub pitch: f64,
    /// Trunk COM velocity, m/s.
    pub vx: f64,
    /// Trunk COM vertical velocity, m/s.
    pub vz: f64,
    /// Hip position (trunk frame origin), world, m.
    pub hip: [f64; 2],
    /// Joint angles in [`jidx`] order, rad.
    pub q: [f64; NJ],
    /// Ankle positions (x, z), world, m, left then right.
    pub ankle: [[f64; 2]; 2],
    /// Vertical ground reaction per foot, N (from the last physics substep).
    pub grf: [f64; 2],
    /// Centre of pressure per foot relative to its ankle, m (NaN when the foot is unloaded).
    pub cop: [f64; 2],
    /// A geom other than a foot touches the floor.
    pub body_on_floor: bool,
}

/// The physics side of the loop.
pub struct CoSim<'m> {
    data: Data<'m>,
    ids: RobotIds,
    /// Which geoms belong to the robot (the rest: floor, stones, dumbbell).
    robot_geom: Vec<bool>,
    layout: SensorLayout,
    params: RobotParams,
    substeps: usize,
}

impl<'m> CoSim<'m> {
    /// Prepares a simulation of `model` (laid out as `models/biped.xml`).
    pub fn new(model: &'m Model) -> Result<Self, MjError> {
        let ids = RobotIds::resolve(model)?;
        let layout = SensorLayout::resolve(model)?;
        let params = RobotParams::from_model(model)?;
        let substeps = (CONTROL_PERIOD / model.timestep()).round().max(1.0) as usize;
        let robot_body = |b: usize| {
            let mut b = b;
            // Walk up to the child of the world: the robot's root is the trunk.
            while b != 0 && b != ids.trunk.index() {
                b = model.body_parentid()[b] as usize;
            }
            b == ids.trunk.index()
        };
        let robot_geom = model
            .geom_bodyid()
            .iter()
            .map(|&b| robot_body(b as usize))
            .collect();
        Ok(CoSim {
            data: Data::new(model),
            ids,
            robot_geom,
            layout,
            params,
            substeps,
        })
    }

    /// Robot parameters read from the model.
    pub fn params(&self) -> &RobotParams {
        &self.params
    }

    /// Names resolved in the model.
    pub fn ids(&self) -> &RobotIds {
        &self.ids
    }

    /// Physics substeps per control tick.
    pub fn substeps(&self) -> usize {
        self.substeps
    }

    /// The simulator state, for scenarios (initial conditions, external forces).
    pub fn data_mut(&mut self) -> &mut Data<'m> {
        &mut self.data
    }

    /// Whether geom `g` belongs to the robot.
    pub fn is_robot_geom(&self, g: usize) -> bool {
        self.robot_geom[g]
    }

    /// The simulator state.
    pub fn data(&self) -> &Data<'m> {
        &self.data
    }

    /// Places the robot with both feet flat on the floor, the trunk COM `x_st` ahead of and
    /// `z0` above the ankles, at pitch `pitch`, and at rest. Returns the leg angles used.
    pub fn place_standing(
        &mut self,
        x_st: f64,
        z0: f64,
        pitch: f64,
        x_world: f64,
    ) -> anyhow::Result<LegAngles> {
        let geo = self.params.leg;
        let q = geo.inverse(x_st, z0, pitch)?;
        let ankle = crate::kinematics::LegGeometry::flat_foot_ankle(pitch, q);
        let m = self.data.model();
        let trunk_z0 = m.body_pos()[3 * self.ids.trunk.index() + 2];
        let qadr = m.jnt_qposadr();
        let adr = |j: crate::mujoco::Id<crate::mujoco::kind::Joint>| qadr[j.index()] as usize;
        let hip_x = x_world - geo.l_h * pitch.sin();
        let hip_z = self.params.foot_height + z0 - geo.l_h * pitch.cos();
        let root = self.ids.root;
        let legs = self.ids.legs;
        self.data.reset();
        let qpos = self.data.qpos_mut();
        qpos[adr(root[0])] = hip_x;
        qpos[adr(root[1])] = hip_z - trunk_z0;
        qpos[adr(root[2])] = pitch;
        for leg in &legs {
            qpos[adr(leg.joints[0])] = q.hip;
            qpos[adr(leg.joints[1])] = q.knee;
            qpos[adr(leg.joints[2])] = ankle;
        }
        self.data.forward();
        Ok(q)
    }

    /// Runs one control tick (see the module docs). Returns what the sensors showed the
    /// controller and the ground truth at the tick's start.
    pub fn tick(
        &mut self,
        controller: &mut dyn Controller,
    ) -> Result<(SensorSnapshot, GroundTruth), MjError> {
        self.data.step1()?;
        let sensors = self.layout.read(&self.data);
        let mut truth = self.truth_kinematics();
        let cmd = controller.tick(&sensors);
        let ctrl = self.data.ctrl_mut();
        for s in Side::BOTH {
            for j in Joint::ALL {
                let k = jidx(s, j);
                let a = self.ids.legs[s.index()].actuators[j as usize].index();
                ctrl[a] = self.params.cylinders[k].pressure_for(cmd.torque[k]);
            }
        }
        self.data.step2()?;
        for _ in 1..self.substeps {
            self.data.step()?;
        }
        self.truth_contacts(&mut truth);
        Ok((sensors, truth))
    }

    /// Physics only: sets `ctrl` and makes `substeps` bare `mj_step` calls. Replaying the
    /// controls of a co-simulated run reproduces its trajectory, so the benchmark compares the
    /// same physics with and without our loop around it.
    pub fn bare_tick(&mut self, ctrl: &[f64]) -> Result<(), MjError> {
        self.data.ctrl_mut().copy_from_slice(ctrl);
        for _ in 0..self.substeps {
            self.data.step()?;
        }
        Ok(())
    }

    fn truth_kinematics(&self) -> GroundTruth {
        let d = &self.data;
        let m = d.model();
        let b = self.ids.trunk.index();
        let xi = d.xipos();
        let xp = d.xpos();
        let vel = d.body_com_velocity(self.ids.trunk);
        let qadr = m.jnt_qposadr();
        let qpos = d.qpos();
        let mut q = [0.0; NJ];
        let mut ankle = [[0.0; 2]; 2];
        for s in Side::BOTH {
            let leg = &self.ids.legs[s.index()];
            for j in Joint::ALL {
                q[jidx(s, j)] = qpos[qadr[leg.joints[j as usize].index()] as usize];
            }
            let f = leg.foot.index();
            ankle[s.index()] = [xp[3 * f], xp[3 * f + 2]];
        }
        GroundTruth {
            t: d.time(),
            x: xi[3 * b],
            z: xi[3 * b + 2],
            pitch: qpos[qadr[self.ids.root[2].index()] as usize],
            vx: vel[3],
            vz: vel[5],
            hip: [xp[3 * b], xp[3 * b + 2]],
            q,
            ankle,
            grf: [0.0; 2],
            cop: [f64::NAN; 2],
            body_on_floor: false,
        }
    }

    /// Contact forces are only consistent with the contact list after the acceleration stage,
    /// so they are read at the end of the tick (its last substep).
    fn truth_contacts(&self, truth: &mut GroundTruth) {
        let d = &self.data;
        let floor = self.ids.floor.index();
        let mut fz = [0.0; 2];
        let mut moment = [0.0; 2];
        for i in 0..d.ncon() {
            let c = d.contact(i);
            let other = match c.geom {
                [g, o] | [o, g] if g == floor => o,
                _ => continue,
            };
            let Some(s) = Side::BOTH
                .into_iter()
                .find(|s| self.ids.legs[s.index()].foot_geom.index() == other)
            else {
                truth.body_on_floor |= self.robot_geom[other];
                continue;
            };
            let f = d.contact_force(i);
            // World z of the contact-frame force: frame rows are the axes.
            let z = (f[0] * c.frame[2] + f[1] * c.frame[5] + f[2] * c.frame[8]).abs();
            fz[s.index()] += z;
            moment[s.index()] += z * c.pos[0];
        }
        for s in 0..2 {
            truth.grf[s] = fz[s];
            if fz[s] > 1.0 {
                truth.cop[s] = moment[s] / fz[s] - truth.ankle[s][0];
            }
        }
    }
}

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

use nalgebra::Vector3;

use crate::config::NoiseConfig;
use crate::controller::{CONTROL_PERIOD, Controller};
use crate::kinematics::LegAngles;
use crate::mujoco::{Data, MjError, Model};
use crate::rng::SplitMix;
use crate::robot::{Joint, NJ, RobotParams, SensorSnapshot, Side, jidx};
use crate::robot_reader::{RobotIds, SensorLayout};

/// Simulator state at a tick, for the log and the metrics only.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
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
    /// Horizontal (world x) ground reaction per foot, N (from the last physics substep):
    /// with `grf`, how far inside its friction cone a foot stands.
    pub grf_x: [f64; 2],
    /// Middle of each sole (halfway between the model's `heel_*` and `toe_*` sites), world
    /// x, m: where a foot is on the floor, nearly unmoved by the foot's tilt (the sites lie
    /// on the sole, the ankle 0.07 m above it), so its motion under load is slip.
    pub sole_x: [f64; 2],
    /// Centre of pressure per foot relative to its ankle, m (NaN when the foot is unloaded).
    pub cop: [f64; 2],
    /// World x velocity of the foot's own point at its centre of pressure, m/s, from the
    /// tick's last substep (NaN when the foot is unloaded): zero for a sole that holds or
    /// rocks about where it presses (over a stone's edge), the slide speed of one that
    /// slides. `sole_x` cannot tell the two apart: a rocking sole's middle moves.
    pub cop_vx: [f64; 2],
    /// A geom other than a foot touches the ground (any geom of the world body: the floor,
    /// the stones).
    pub body_on_ground: bool,
    /// Joint torques the controller asked for this tick, [`jidx`] order, N m.
    pub torque_cmd: [f64; NJ],
    /// Joint torques the cylinders delivered at the tick's last substep (MuJoCo's
    /// actuator force x moment arm: pressure, valve lag, leakage and limits included), N m.
    pub torque_out: [f64; NJ],
}

/// The physics side of the loop.
pub struct CoSim<'m> {
    data: Data<'m>,
    ids: RobotIds,
    /// Which geoms belong to the robot (the rest: floor, stones, dumbbell).
    robot_geom: Vec<bool>,
    /// Which geoms are the ground: the world body's (the floor, with the snow's contact
    /// parameters on snow, and the stones).
    ground_geom: Vec<bool>,
    layout: SensorLayout,
    params: RobotParams,
    substeps: usize,
    noise: Option<SensorNoise>,
    force_loop: ForceLoop,
}

/// What a [`CoSim`] carries from one tick to the next: MuJoCo's whole state, the force
/// loop's integrators and the noise generator's state. Restored into a co-simulation of the
/// same model and settings ([`CoSim::restore`]), the run goes on exactly as it did.
#[derive(Debug)]
pub struct SimState {
    data: crate::mujoco::SavedData,
    force_integral: [f64; NJ],
    noise_rng: Option<SplitMix>,
}

/// [`CoSim::state_bytes`]'s layout.
#[derive(serde::Serialize, serde::Deserialize)]
struct SimStateBytes {
    data: Vec<u8>,
    force_integral: [f64; NJ],
    noise_rng: Option<SplitMix>,
}

/// The cylinders' force loop ([`crate::config::ValveConfig`]): each cylinder's pressure
/// command is the one for the wanted force plus a PI correction on the force sensor's error,
/// as a hydraulic robot's valve controller closes it. Zero gains: feedforward pressure only.
#[derive(Debug, Clone)]
struct ForceLoop {
    kp: f64,
    ki: f64,
    integral: [f64; NJ],
}

/// Gaussian noise on the controller's readings ([`NoiseConfig`]).
struct SensorNoise {
    cfg: NoiseConfig,
    rng: SplitMix,
}

impl SensorNoise {
    fn apply(&mut self, s: &mut SensorSnapshot) {
        let c = &self.cfg;
        let rng = &mut self.rng;
        let mut add = |x: &mut f64, sd: f64| {
            if sd > 0.0 {
                *x += sd * rng.normal();
            }
        };
        for d in &mut s.displacement {
            add(d, c.displacement);
        }
        for f in &mut s.force {
            add(f, c.force);
        }
        for t in &mut s.touch {
            add(t, c.touch);
        }
        for g in &mut s.gyro {
            add(g, c.gyro);
        }
        for a in &mut s.accel {
            add(a, c.accel);
        }
        // Attitude error: the reading rotated by a small angle about the pitch axis (y).
        let mut e = 0.0;
        add(&mut e, c.imu_angle);
        if e != 0.0 {
            let [w, x, y, z] = s.quat;
            let (cw, sy) = ((0.5 * e).cos(), (0.5 * e).sin());
            // q_err * q, q_err = (cos e/2, 0, sin e/2, 0).
            s.quat = [
                cw * w - sy * y,
                cw * x + sy * z,
                cw * y + sy * w,
                cw * z - sy * x,
            ];
        }
    }
}

impl<'m> CoSim<'m> {
    /// Prepares a simulation of `model` (laid out as `models/biped.xml`), whose timestep
    /// must divide the control period.
    pub fn new(model: &'m Model) -> anyhow::Result<Self> {
        Self::believing(model, RobotParams::from_model(model)?)
    }

    /// [`CoSim::new`] with the robot the controller believes in given apart from the model
    /// simulated (model error): `params` convert torques into cylinder commands and place the
    /// robot, as they would on the real machine.
    pub fn believing(model: &'m Model, params: RobotParams) -> anyhow::Result<Self> {
        let ids = RobotIds::resolve(model)?;
        let layout = SensorLayout::resolve(model)?;
        let dt = model.timestep();
        let ratio = CONTROL_PERIOD / dt;
        if !(dt > 0.0 && dt <= CONTROL_PERIOD && (ratio - ratio.round()).abs() < 1e-9) {
            anyhow::bail!(
                "physics timestep {dt} s (sim.timestep) must divide the {} ms control period (e.g. 0.001, 0.0005, 0.00025)",
                CONTROL_PERIOD * 1e3
            );
        }
        let substeps = ratio.round() as usize;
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
        let ground_geom = model.geom_bodyid().iter().map(|&b| b == 0).collect();
        Ok(CoSim {
            data: Data::new(model),
            ids,
            robot_geom,
            ground_geom,
            layout,
            params,
            substeps,
            noise: None,
            force_loop: ForceLoop {
                kp: 0.0,
                ki: 0.0,
                integral: [0.0; NJ],
            },
        })
    }

    /// Closes the cylinders' force loop with these gains (1, and 1/s).
    pub fn set_force_loop(&mut self, kp: f64, ki: f64) {
        self.force_loop = ForceLoop {
            kp,
            ki,
            integral: [0.0; NJ],
        };
    }

    /// Adds `noise` to every reading the controller gets from now on (none if it is silent).
    pub fn set_noise(&mut self, noise: &NoiseConfig) {
        self.noise = (!noise.is_silent()).then(|| SensorNoise {
            cfg: noise.clone(),
            rng: SplitMix::new(noise.seed),
        });
    }

    /// Its state between two ticks ([`SimState`]).
    pub fn save(&self) -> SimState {
        SimState {
            data: self.data.save(),
            force_integral: self.force_loop.integral,
            noise_rng: self.noise.as_ref().map(|n| n.rng.clone()),
        }
    }

    /// Puts a saved state back. `self` must simulate the model the state was saved on, with
    /// the same noise and force-loop settings (what a branch of the same run has).
    pub fn restore(&mut self, state: &SimState) -> Result<(), crate::mujoco::OtherModel> {
        self.data.restore(&state.data)?;
        self.force_loop.integral = state.force_integral;
        if let (Some(n), Some(rng)) = (self.noise.as_mut(), &state.noise_rng) {
            n.rng = rng.clone();
        }
        Ok(())
    }

    /// Its whole state as bytes, for a file ([`CoSim::set_state_bytes`], in another process
    /// too): MuJoCo's ([`crate::mujoco::Data::state_bytes`]), the force loop's integrators
    /// and the noise generator's state.
    pub fn state_bytes(&self) -> Vec<u8> {
        let state = SimStateBytes {
            data: self.data.state_bytes(),
            force_integral: self.force_loop.integral,
            noise_rng: self.noise.as_ref().map(|n| n.rng.clone()),
        };
        crate::state_bytes::encode(&state).expect("plain values encode")
    }

    /// Puts back what [`CoSim::state_bytes`] wrote, on a co-simulation of the same model
    /// (checked by its digest) and settings; refused, with this one left as it was, for
    /// anything else.
    pub fn set_state_bytes(&mut self, bytes: &[u8]) -> anyhow::Result<()> {
        let state: SimStateBytes = crate::state_bytes::decode(bytes, "simulation state")?;
        anyhow::ensure!(
            state.noise_rng.is_some() == self.noise.is_some(),
            "the state was saved with sensor noise {} and this run has it {}",
            if state.noise_rng.is_some() {
                "on"
            } else {
                "off"
            },
            if self.noise.is_some() { "on" } else { "off" },
        );
        self.data.set_state_bytes(&state.data)?;
        self.force_loop.integral = state.force_integral;
        if let (Some(n), Some(rng)) = (self.noise.as_mut(), state.noise_rng) {
            n.rng = rng;
        }
        Ok(())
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
        let trunk_z0 = m.body_pos_of(self.ids.trunk.index())[2];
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
        let mut sensors = self.layout.read(&self.data);
        if let Some(n) = self.noise.as_mut() {
            n.apply(&mut sensors);
        }
        let mut truth = self.truth_kinematics()?;
        let cmd = controller.tick(&sensors);
        truth.torque_cmd = cmd.torque;
        let fl = &mut self.force_loop;
        let ctrl = self.data.ctrl_mut();
        for s in Side::BOTH {
            for j in Joint::ALL {
                let k = jidx(s, j);
                let a = self.ids.legs[s.index()].actuators[j as usize].index();
                let c = &self.params.cylinders[k];
                let mut torque = cmd.torque[k];
                if fl.kp != 0.0 || fl.ki != 0.0 {
                    // The error on the measured rod force, as a joint torque.
                    let err = torque - c.torque(sensors.force[k]);
                    fl.integral[k] = (fl.integral[k] + err * CONTROL_PERIOD)
                        .clamp(-c.max_torque(), c.max_torque());
                    torque += fl.kp * err + fl.ki * fl.integral[k];
                }
                ctrl[a] = c.pressure_for(torque);
            }
        }
        self.data.step2()?;
        for _ in 1..self.substeps {
            self.data.step()?;
        }
        self.truth_contacts(&mut truth)?;
        let force = self.data.actuator_force();
        for s in Side::BOTH {
            for j in Joint::ALL {
                let k = jidx(s, j);
                let a = self.ids.legs[s.index()].actuators[j as usize].index();
                truth.torque_out[k] = self.params.cylinders[k].torque(force[a]);
            }
        }
        Ok((sensors, truth))
    }

    /// For a replay: takes a run's inputs of its last tick from `run` (its `ctrl`, and the
    /// disturbance's `xfrc_applied`), for [`CoSim::bare_tick`].
    pub fn copy_inputs(&mut self, run: &Data) {
        self.data.ctrl_mut().copy_from_slice(run.ctrl());
        self.data
            .xfrc_applied_mut()
            .copy_from_slice(run.xfrc_applied());
    }

    /// Physics only: `substeps` bare `mj_step` calls. Replaying a co-simulated run's inputs
    /// ([`CoSim::copy_inputs`]) reproduces its trajectory, so the benchmark compares the
    /// same physics with and without our loop around it.
    pub fn bare_tick(&mut self) -> Result<(), MjError> {
        for _ in 0..self.substeps {
            self.data.step()?;
        }
        Ok(())
    }

    fn truth_kinematics(&self) -> Result<GroundTruth, MjError> {
        let d = &self.data;
        let m = d.model();
        let b = self.ids.trunk.index();
        let (com, hip) = (d.xipos_of(b), d.xpos_of(b));
        let vel = d.body_com_velocity(self.ids.trunk)?;
        let qadr = m.jnt_qposadr();
        let qpos = d.qpos();
        let mut q = [0.0; NJ];
        let mut ankle = [[0.0; 2]; 2];
        let mut sole_x = [0.0; 2];
        for s in Side::BOTH {
            let leg = &self.ids.legs[s.index()];
            for j in Joint::ALL {
                q[jidx(s, j)] = qpos[qadr[leg.joints[j as usize].index()] as usize];
            }
            let f = leg.foot.index();
            let xp = d.xpos_of(f);
            ankle[s.index()] = [xp[0], xp[2]];
            sole_x[s.index()] =
                0.5 * (d.site_xpos_of(leg.heel.index())[0] + d.site_xpos_of(leg.toe.index())[0]);
        }
        Ok(GroundTruth {
            t: d.time(),
            x: com[0],
            z: com[2],
            pitch: qpos[qadr[self.ids.root[2].index()] as usize],
            vx: vel[3],
            vz: vel[5],
            hip: [hip[0], hip[2]],
            q,
            ankle,
            grf: [0.0; 2],
            grf_x: [0.0; 2],
            sole_x,
            cop: [f64::NAN; 2],
            cop_vx: [f64::NAN; 2],
            body_on_ground: false,
            torque_cmd: [0.0; NJ],
            torque_out: [0.0; NJ],
        })
    }

    /// Contact forces are only consistent with the contact list after the acceleration stage,
    /// so they are read at the end of the tick (its last substep).
    fn truth_contacts(&self, truth: &mut GroundTruth) -> Result<(), MjError> {
        let d = &self.data;
        let mut fz = [0.0; 2];
        let mut fx = [0.0; 2];
        // Per foot, the contact points weighted by their normal force: the centre of pressure.
        let mut moment = [Vector3::zeros(); 2];
        for c in d.contacts() {
            let other = match c.geom {
                [g, o] | [o, g] if self.ground_geom[g] && !self.ground_geom[o] => o,
                _ => continue,
            };
            let Some(s) = Side::BOTH
                .into_iter()
                .find(|s| self.ids.legs[s.index()].foot_geom.index() == other)
            else {
                truth.body_on_ground |= self.robot_geom[other];
                continue;
            };
            let f = d.contact_force(&c);
            let z = f.z.abs();
            fz[s.index()] += z;
            // The force on geom[1]; on the foot, the floor's push is the same sign when the
            // foot is geom[1], the opposite when it is geom[0].
            fx[s.index()] += if c.geom[1] == other { f.x } else { -f.x };
            moment[s.index()] += z * c.pos;
        }
        for side in Side::BOTH {
            let s = side.index();
            truth.grf[s] = fz[s];
            truth.grf_x[s] = fx[s];
            if fz[s] > 1.0 {
                let p = moment[s] / fz[s];
                truth.cop[s] = p.x - truth.ankle[s][0];
                // The foot's velocity at its COM ([angular; linear], world axes, from the
                // same substep as the contacts), carried to the centre of pressure.
                let foot = self.ids.legs[s].foot;
                let v = d.body_com_velocity(foot)?;
                let (w, lin) = (
                    Vector3::new(v[0], v[1], v[2]),
                    Vector3::new(v[3], v[4], v[5]),
                );
                let r = p - Vector3::from_column_slice(d.xipos_of(foot.index()));
                truth.cop_vx[s] = (lin + w.cross(&r)).x;
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::CoSim;
    use crate::mujoco::Model;

    /// A unit test because the keyframe's positions are read by a crate-private accessor:
    /// the models' `stand` keyframe (what MuJoCo's viewer and `mujoco-testxml` start from)
    /// must be the pose `place_standing` puts every run in.
    #[test]
    fn the_stand_keyframe_is_the_pose_every_run_starts_from() {
        let cfg = crate::config::Config::default();
        for file in ["biped.xml", "dumbbell.xml"] {
            let path = concat!(env!("CARGO_MANIFEST_DIR"), "/models/").to_string() + file;
            let m = Model::from_xml(&path).unwrap();
            let key = m
                .keyframe_qpos("stand")
                .expect("a `stand` keyframe")
                .to_vec();
            let mut sim = CoSim::new(&m).unwrap();
            sim.place_standing(0.0, cfg.stand.z0, 0.0, 0.0).unwrap();
            // The robot's 9 coordinates; the dumbbell's 2 hang at rest (0) in the keyframe.
            for (i, (k, q)) in key.iter().zip(sim.data().qpos()).take(9).enumerate() {
                assert!((k - q).abs() < 1e-4, "{file} qpos[{i}]: key {k}, run {q}");
            }
            assert!(key[9..].iter().all(|&q| q == 0.0), "{file}: {key:?}");
        }
    }
}

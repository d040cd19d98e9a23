//! A stander that never steps: a PD servo per joint holds the walking start posture, and a
//! hip strategy (the trunk pitch servo, eq. 17 and 20, on both hips) replaces `ankle_stand`'s
//! ankle strategy. `cargo run --release --example hip_hold [-- OUT_DIR]` runs one `push`
//! (100 N, 3 s) into OUT_DIR/hip-hold-push and prints whether it fell and its excursion.

use std::array::from_fn;
use std::path::PathBuf;

use anyhow::Result;
use fipm::config::Config;
use fipm::controller::estimate::JointEstimator;
use fipm::controller::{Channel, Command, Controller, ControllerView, Support};
use fipm::experiment::registry::Registry;
use fipm::experiment::scenario::{self, Built, RunOptions, Scenario};
use fipm::kinematics::{LegAngles, LegGeometry};
use fipm::precision::Format;
use fipm::robot::{Joint, NJ, RobotParams, SensorSnapshot, Side, jidx};

const NAME: &str = "hip-hold";

struct HipHold {
    robot: RobotParams,
    /// Per-joint servo: stiffness N m/rad, damping N m s/rad.
    joint_gains: (f64, f64),
    /// Trunk pitch servo (eq. 20): stiffness N m/rad, damping N m s/rad.
    pitch_gains: (f64, f64),
    pitch_des: f64,
    /// The joint angles held, rad, `jidx` order.
    target: [f64; NJ],
    joints: JointEstimator,
    view: ControllerView,
    /// Its own log: the pitch error its hip servo acts on, rad, and the t_h it commands, N m.
    pitch_error: f64,
}

impl HipHold {
    fn new(robot: &RobotParams, cfg: &Config) -> Result<Self> {
        // The walking start posture (the pose the scenario places the robot in): the
        // pendulum point z0 right above each ankle, the trunk at pitch_des, feet flat.
        let (z0, pitch) = (cfg.walk.z0, cfg.walk.pitch_des);
        let leg = robot.leg.inverse(0.0, z0, pitch)?;
        let mut target = [0.0; NJ];
        for side in Side::BOTH {
            target[jidx(side, Joint::Hip)] = leg.hip;
            target[jidx(side, Joint::Knee)] = leg.knee;
            target[jidx(side, Joint::Ankle)] = LegGeometry::flat_foot_ankle(pitch, leg);
        }
        // Documented keys, not new magic numbers: the `stand` servo's joint gains, and
        // eq. 20 on the trunk's inertia J for the pitch servo (kp = J wn^2, kd = 2 xi J wn).
        let (j, wn, xi) = (robot.trunk_inertia, cfg.walk.pitch_wn, cfg.walk.pitch_xi);
        Ok(HipHold {
            robot: robot.clone(),
            joint_gains: (cfg.stand.kp, cfg.stand.kd),
            pitch_gains: (j * wn * wn, 2.0 * xi * j * wn),
            pitch_des: pitch,
            target,
            joints: JointEstimator::new(cfg.stand.velocity_cutoff),
            view: ControllerView::initial(Support::Double),
            pitch_error: 0.0,
        })
    }
}

impl Controller for HipHold {
    fn tick(&mut self, s: &SensorSnapshot) -> Command {
        // Sensors only: joint angles and rates from the cylinder displacements, pitch from
        // the IMU quaternion, pitch rate from the gyro (a planar robot turns about IMU y).
        self.joints.update(&self.robot, s);
        let (q, qd) = (self.joints.q, self.joints.qd);
        let (pitch, pitch_rate) = (s.pitch(), s.gyro[1]);

        // A PD servo per joint towards the held posture.
        let (kp, kd) = self.joint_gains;
        let mut torque: [f64; NJ] = from_fn(|i| kp * (self.target[i] - q[i]) - kd * qd[i]);

        // The hip strategy: t_h, the stance hip torque on the trunk (eq. 17, J pitch'' =
        // t_h), opposes the pitch error and its rate. Both feet are down, so both hips share
        // it, and a hip cylinder applies -t_h to its thigh (commands act on the distal link).
        let (pkp, pkd) = self.pitch_gains;
        self.pitch_error = pitch - self.pitch_des;
        let t_h = -pkp * self.pitch_error - pkd * pitch_rate;
        for side in Side::BOTH {
            torque[jidx(side, Joint::Hip)] -= 0.5 * t_h;
        }

        // What it believes, for trace.csv: the pendulum point from the left ankle (eq. 31),
        // and the torques in the paper's signs (t_a is minus the sum of the ankle commands).
        let (hip, knee) = (q[jidx(Side::L, Joint::Hip)], q[jidx(Side::L, Joint::Knee)]);
        (self.view.x_st, self.view.z_st) = self.robot.leg.forward(pitch, LegAngles { hip, knee });
        self.view.pitch = pitch;
        self.view.t_hip = t_h;
        let ankles = torque[jidx(Side::L, Joint::Ankle)] + torque[jidx(Side::R, Joint::Ankle)];
        self.view.t_ankle = -ankles;
        Command { torque }
    }

    fn view(&self) -> ControllerView {
        self.view
    }

    // Its own columns of trace.csv, after the loop's (time, truth, contact forces, joints).
    fn channels(&self) -> &'static [Channel] {
        &[
            ("pitch_error", Format::Fixed(5)),
            ("t_hip", Format::Fixed(2)),
        ]
    }

    fn channel_values(&self, out: &mut [f64]) {
        out.copy_from_slice(&[self.pitch_error, self.view.t_hip]);
    }
    // No `take_step`: it never steps, so steps.csv holds only its header.
}

fn main() -> Result<()> {
    let arg = std::env::args_os().nth(1).map(PathBuf::from);
    let folder = arg.unwrap_or_else(std::env::temp_dir).join("hip-hold-push");

    // Registered beside the built-ins, so a study's `modes` could name it next to "fipm".
    // No zmp_limits: it commands no ZMP range, so the CoP metrics use the foot's own edges.
    let controllers = Registry::builtin().with(NAME, |robot, cfg, _profile| {
        Ok(Built {
            controller: Box::new(HipHold::new(robot, cfg)?),
            zmp_limits: None,
        })
    })?;

    // Typed settings; `scenario::run` checks them (ranges) before anything runs.
    let mut cfg = Config::default();
    cfg.push.force = 100.0; // N, at push.time (2 s by default) for push.duration (0.1 s)
    cfg.sim.duration = 3.0; // s

    let opts = RunOptions {
        out: Some(&folder),
        ..RunOptions::default()
    };
    let make = controllers.find(NAME)?;
    let s = scenario::run(Scenario::PUSH, NAME, make, &cfg, opts)?;
    let excursion = s.disturbance.recovery().map_or(f64::NAN, |r| r.excursion);
    let fell = s.fell;
    println!("{NAME} push 100 N: fell {fell}, excursion {excursion:.4} m");
    Ok(())
}

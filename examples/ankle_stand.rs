//! A controller of one's own, written against fipm's public API only, run in a scenario and
//! in a study beside the FIPM: `cargo run --release --example ankle_stand [-- OUT_DIR]`.
//! The controller is registered by name ([`Registry`]), so a study's `modes` name it as they
//! name `fipm` and `ipm`.
//!
//! The controller never steps. It holds the walking start posture on both feet with a PD
//! servo per joint (on the angles the cylinder displacements give) and adds the ankle
//! strategy: both ankles push the pendulum point back over the feet, tau = kx x_st + kv
//! xdot_st (N m; x_st in m, xdot_st in m/s, from the left leg's kinematics). Against the
//! FIPM, which also steps, in the `push` scenario (a 0.1 s push on the trunk while the FIPM
//! steps in place) at three forces: the stander takes small pushes and falls to large ones.

use std::path::PathBuf;

use anyhow::Result;
use fipm::config::Config;
use fipm::controller::estimate::{FilteredDerivative, JointEstimator};
use fipm::controller::{Command, Controller, ControllerView, Support};
use fipm::experiment::registry::Registry;
use fipm::experiment::scenario::{self, Built, RunOptions, Scenario};
use fipm::kinematics::{LegAngles, LegGeometry};
use fipm::robot::{Joint, NJ, RobotParams, SensorSnapshot, Side, jidx};
use fipm::study::driver;
use fipm::study::spec::Study;

/// Joint servo and ankle-strategy gains.
struct Gains {
    /// Joint stiffness, N m/rad.
    kp: f64,
    /// Joint damping, N m s/rad.
    kd: f64,
    /// Ankle torque per metre of pendulum offset, N m/m.
    kx: f64,
    /// Ankle torque per m/s of pendulum velocity, N m s/m.
    kv: f64,
}

struct AnkleStand {
    robot: RobotParams,
    gains: Gains,
    /// Joint angles held, rad, in `jidx` order.
    target: [f64; NJ],
    joints: JointEstimator,
    x_rate: FilteredDerivative,
    view: ControllerView,
}

impl AnkleStand {
    fn new(robot: &RobotParams, z0: f64, pitch: f64, gains: Gains) -> Result<Self> {
        let q = robot.leg.inverse(0.0, z0, pitch)?;
        let mut target = [0.0; NJ];
        for s in Side::BOTH {
            target[jidx(s, Joint::Hip)] = q.hip;
            target[jidx(s, Joint::Knee)] = q.knee;
            target[jidx(s, Joint::Ankle)] = LegGeometry::flat_foot_ankle(pitch, q);
        }
        Ok(AnkleStand {
            robot: robot.clone(),
            gains,
            target,
            joints: JointEstimator::new(30.0),
            x_rate: FilteredDerivative::new(15.0),
            view: ControllerView::initial(Support::Double),
        })
    }
}

impl Controller for AnkleStand {
    fn tick(&mut self, s: &SensorSnapshot) -> Command {
        self.joints.update(&self.robot, s);
        let g = &self.gains;
        let pitch = s.pitch();
        let l = |j| self.joints.q[jidx(Side::L, j)];
        let (x_st, z_st) = self.robot.leg.forward(
            pitch,
            LegAngles {
                hip: l(Joint::Hip),
                knee: l(Joint::Knee),
            },
        );
        let xdot = self.x_rate.update(x_st);
        let mut torque = [0.0; NJ];
        for (k, tau) in torque.iter_mut().enumerate() {
            *tau = g.kp * (self.target[k] - self.joints.q[k]) - g.kd * self.joints.qd[k];
        }
        // Each ankle carries half; the sign: a body ahead of the ankle (x_st > 0) needs the
        // foot to press its toe, torque on the foot about +y positive ([`Command`]'s
        // convention: on the distal link).
        let ankle = 0.5 * (g.kx * x_st + g.kv * xdot);
        for s in Side::BOTH {
            torque[jidx(s, Joint::Ankle)] += ankle;
        }
        self.view.x_st = x_st;
        self.view.z_st = z_st;
        self.view.pitch = pitch;
        self.view.vx = xdot;
        // The view's t_ankle is the paper's t_a, the torque on the leg: minus the foot's.
        self.view.t_ankle = -2.0 * ankle;
        Command { torque }
    }

    fn view(&self) -> ControllerView {
        self.view
    }
}

/// The controllers by name: the built-in ones and this one, as a study's `modes` name them.
fn controllers() -> Result<Registry> {
    Registry::builtin().with("ankle-stand", |robot, cfg, _profile| {
        let gains = Gains {
            kp: 3000.0,
            kd: 60.0,
            kx: 1500.0,
            kv: 300.0,
        };
        Ok(Built {
            controller: Box::new(AnkleStand::new(
                robot,
                cfg.walk.z0,
                cfg.walk.pitch_des,
                gains,
            )?),
            zmp_limits: None,
        })
    })
}

/// A study of both, as `fipm study run` would run it with this controller known.
const STUDY: &str = r#"# The stander against the FIPM under three pushes (examples/ankle_stand.rs).
scenario = "push"
modes = ["ankle-stand", "fipm"]
duration = 5

[grid]
"push.force" = [50, 150, 400]
"#;

fn main() -> Result<()> {
    let out: PathBuf = std::env::args_os().nth(1).map_or_else(
        || std::env::temp_dir().join("fipm-ankle-stand"),
        PathBuf::from,
    );
    std::fs::create_dir_all(&out)?;
    let controllers = controllers()?;

    // One run each, in the scenario, into a run folder as `fipm run` writes it.
    println!("| push (N) | controller | fell | excursion (m) |");
    println!("|---|---|---|---|");
    for force in [50.0, 150.0, 400.0] {
        // Settings as typed values: the defaults, then the fields this run changes.
        let mut cfg = Config::default();
        cfg.push.force = force;
        cfg.sim.duration = 5.0;
        for name in ["ankle-stand", "fipm"] {
            let folder = out.join(format!("{name}-{force}"));
            let options = RunOptions {
                out: Some(&folder),
                ..RunOptions::default()
            };
            let s = scenario::run(Scenario::PUSH, name, controllers.find(name)?, &cfg, options)?;
            let excursion = s.disturbance.recovery().map_or(f64::NAN, |r| r.excursion);
            println!(
                "| {force} | {name} | {} | {excursion:.3} |",
                if s.fell { "yes" } else { "no" }
            );
        }
    }

    // The same comparison as a study: results.csv, a record per run, resumable.
    let file = out.join("study.toml");
    std::fs::write(&file, STUDY)?;
    let study = Study::load_with(&file, &controllers)?;
    let done = driver::run(
        &study,
        &out.join("study"),
        &driver::RunOptions::new(&controllers),
    )?;
    println!("study: {}", done.summary);
    println!("run folders and the study in {}", out.display());
    Ok(())
}

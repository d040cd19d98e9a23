//! The whole `fipm` command line with a controller of one's own beside the built-in ones:
//! `cargo build --release --example my_fipm`, then `target/release/examples/my_fipm` takes
//! every command and option `fipm` takes (`my_fipm --help`), and its `run --mode`, a study's
//! `modes`, `sweep --modes` and `bench` name `servo-stand` as they name `fipm`. So do
//! `study run --shard K/N`, `study merge`, `compare` and `render`, and
//! `scripts/slurm/submit.sh --fipm target/release/examples/my_fipm` runs its studies as a
//! Slurm job array (docs/controller.md, "Your controller in the whole command line").
//!
//! `servo-stand` never steps: it holds the walking start posture on both feet with a PD
//! servo per joint at `[stand]`'s gains (on the angles the cylinder displacements give), and
//! logs its pendulum point x_st (the left leg's kinematics) as the FIPM does. It declares the
//! configuration it reads, `stand.` ([`Registry::with_reads`]): `fipm compare` labels its
//! runs with the `stand.*` keys that differ, not with the FIPM's `walk.*` ones.
//!
//!     my_fipm run push --mode servo-stand --out push-servo --duration 4
//!     my_fipm run push --mode fipm --out push-fipm --duration 4
//!     my_fipm compare push-servo push-fipm --out cmp

use std::process::ExitCode;

use anyhow::Result;
use fipm::config::Config;
use fipm::controller::estimate::JointEstimator;
use fipm::controller::{Command, Controller, ControllerView, Support};
use fipm::experiment::registry::{Built, Registry};
use fipm::kinematics::{LegAngles, LegGeometry};
use fipm::robot::{Joint, NJ, RobotParams, SensorSnapshot, Side, jidx};

/// Its name, as a study's `modes` and `run --mode` give it.
const NAME: &str = "servo-stand";

struct ServoStand {
    robot: RobotParams,
    /// Joint stiffness, N m/rad, and damping, N m s/rad.
    gains: (f64, f64),
    /// Joint angles held, rad, in `jidx` order.
    target: [f64; NJ],
    joints: JointEstimator,
    view: ControllerView,
}

impl ServoStand {
    fn new(robot: &RobotParams, cfg: &Config) -> Result<Self> {
        // The walking start posture the scenario places the robot in: the pendulum point
        // walk.z0 above each ankle, the trunk at walk.pitch_des, the feet flat.
        let (z0, pitch) = (cfg.walk.z0, cfg.walk.pitch_des);
        let q = robot.leg.inverse(0.0, z0, pitch)?;
        let mut target = [0.0; NJ];
        for s in Side::BOTH {
            target[jidx(s, Joint::Hip)] = q.hip;
            target[jidx(s, Joint::Knee)] = q.knee;
            target[jidx(s, Joint::Ankle)] = LegGeometry::flat_foot_ankle(pitch, q);
        }
        Ok(ServoStand {
            robot: robot.clone(),
            gains: (cfg.stand.kp, cfg.stand.kd),
            target,
            joints: JointEstimator::new(cfg.stand.velocity_cutoff),
            view: ControllerView::initial(Support::Double),
        })
    }
}

impl Controller for ServoStand {
    fn tick(&mut self, s: &SensorSnapshot) -> Command {
        self.joints.update(&self.robot, s);
        let (kp, kd) = self.gains;
        let mut torque = [0.0; NJ];
        for (k, tau) in torque.iter_mut().enumerate() {
            *tau = kp * (self.target[k] - self.joints.q[k]) - kd * self.joints.qd[k];
        }
        let l = |j| self.joints.q[jidx(Side::L, j)];
        let (x_st, z_st) = self.robot.leg.forward(
            s.pitch(),
            LegAngles {
                hip: l(Joint::Hip),
                knee: l(Joint::Knee),
            },
        );
        self.view.x_st = x_st;
        self.view.z_st = z_st;
        self.view.pitch = s.pitch();
        Command { torque }
    }

    fn view(&self) -> ControllerView {
        self.view
    }
}

/// The built-in controllers and `servo-stand`, which reads `[stand]` (and the start pose,
/// which the scenario reads for every controller).
fn controllers() -> Result<Registry> {
    Registry::builtin().with_reads(NAME, &["stand."], |robot, cfg, _profile| {
        Ok(Built {
            controller: Box::new(ServoStand::new(robot, cfg)?),
            zmp_limits: None,
        })
    })
}

fn main() -> ExitCode {
    match controllers() {
        Ok(registry) => fipm::cli::main(registry),
        Err(e) => {
            eprintln!("my_fipm: error: {e:#}");
            ExitCode::FAILURE
        }
    }
}

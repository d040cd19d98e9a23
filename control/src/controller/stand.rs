//! `stand`: hold the nominal posture (COM over the ankles at z0, trunk upright, feet flat)
//! on both feet with a PID servo per joint on the displacement-sensor angles.

use super::{CONTROL_PERIOD, Channel, Command, Controller, ControllerView, Support};
use crate::config::StandConfig;
use crate::kinematics::LegGeometry;
use crate::robot::{Joint, NJ, RobotParams, SensorSnapshot, Side, jidx};

use super::estimate::JointEstimator;

/// The standing controller: what it was built from (robot, gains, the posture it holds)
/// and its state.
#[derive(Debug, Clone)]
pub struct Stand {
    params: RobotParams,
    gains: StandConfig,
    target: [f64; NJ],
    state: StandState,
}

/// What the joint servos carry from one tick to the next (the bytes of
/// [`Controller::save_state`]).
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
struct StandState {
    joints: JointEstimator,
    /// Each servo's integral of its angle error, rad s.
    integral: [f64; NJ],
    view: ControllerView,
}

impl Stand {
    /// A controller holding z0 = `gains.z0` with the model's geometry.
    pub fn new(params: RobotParams, gains: StandConfig) -> anyhow::Result<Self> {
        let q = params.leg.inverse(0.0, gains.z0, 0.0)?;
        let ankle = LegGeometry::flat_foot_ankle(0.0, q);
        let mut target = [0.0; NJ];
        for s in Side::BOTH {
            target[jidx(s, Joint::Hip)] = q.hip;
            target[jidx(s, Joint::Knee)] = q.knee;
            target[jidx(s, Joint::Ankle)] = ankle;
        }
        let state = StandState {
            joints: JointEstimator::new(gains.velocity_cutoff),
            integral: [0.0; NJ],
            view: ControllerView::initial(Support::Double),
        };
        Ok(Stand {
            params,
            gains,
            target,
            state,
        })
    }
}

impl Controller for Stand {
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
        crate::state_bytes::encode(&self.state)
    }

    fn load_state(&mut self, bytes: &[u8]) -> anyhow::Result<()> {
        self.state = crate::state_bytes::decode(bytes, "joint servos' state")?;
        Ok(())
    }

    fn tick(&mut self, s: &SensorSnapshot) -> Command {
        self.state.joints.update(&self.params, s);
        let g = &self.gains;
        let mut torque = [0.0; NJ];
        for (k, tau) in torque.iter_mut().enumerate() {
            let e = self.target[k] - self.state.joints.q[k];
            let limit = self.params.cylinders[k].max_torque();
            // Clamp the integral so that it alone can never saturate the cylinder.
            self.state.integral[k] = (self.state.integral[k] + e * CONTROL_PERIOD)
                .clamp(-0.5 * limit / g.ki.max(1e-9), 0.5 * limit / g.ki.max(1e-9));
            *tau = g.kp * e - g.kd * self.state.joints.qd[k] + g.ki * self.state.integral[k];
        }
        // What this posture means for the pendulum, seen through the left leg.
        let pitch = s.pitch();
        let l = |j| self.state.joints.q[jidx(Side::L, j)];
        let (x_st, z_st) = self.params.leg.forward(
            pitch,
            crate::kinematics::LegAngles {
                hip: l(Joint::Hip),
                knee: l(Joint::Knee),
            },
        );
        self.state.view.x_st = x_st;
        self.state.view.z_st = z_st;
        self.state.view.pitch = pitch;
        self.state.view.energy = crate::lipm::orbit_energy(0.0, x_st, self.params.g, z_st);
        self.state.view.t_hip =
            -(torque[jidx(Side::L, Joint::Hip)] + torque[jidx(Side::R, Joint::Hip)]);
        self.state.view.t_ankle =
            -(torque[jidx(Side::L, Joint::Ankle)] + torque[jidx(Side::R, Joint::Ankle)]);
        Command { torque }
    }

    fn view(&self) -> ControllerView {
        self.state.view
    }
}

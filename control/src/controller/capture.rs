//! The capture-point baseline (`--mode capture-point`): the field's standard push-recovery
//! controller on the same robot, sensors and estimators as the FIPM, for comparison.
//!
//! The instantaneous capture point of the linear inverted pendulum (eq. 15 with the ZMP at
//! `p`) is xi = x + x' / w, w = sqrt(g / z) at the measured height z ([`omega`]), and it runs away from the ZMP,
//! xi' = w (xi - p). The baseline balances it in two ways, as the FIPM balances its body:
//!
//! - **ankle** (inside the sole): the stance ankle torque puts the CoP at
//!   p = (1 + k) (xi - xi_nom), clamped between the heel and the toe less `walk.zmp_margin`
//!   (eq. 16's range, the model's foot). xi_nom = b e^(w tau) is where the capture point is
//!   `tau` into a support of the nominal gait at the velocity target (the CoP on the ankle),
//!   so the error xi - xi_nom decays at k w;
//! - **stepping**: the swing foot lands at the capture point predicted at touchdown (the
//!   pendulum run on the commanded CoP for the rest of the step period, whatever
//!   `walk.placement_predict` says), less the step offset
//!   b = v T / (e^(w T) - 1): the capture point's distance ahead of the new ankle at
//!   touchdown in periodic walking at v with step period T. With v = 0 the foot lands on the
//!   capture point and the body comes to rest over it.
//!
//! The velocity target is v = v_d - k_x (x - x_d), the desired velocity less the
//! displacement error through `capture.position_gain`, which brings a pushed body back to
//! where it should be (the role of eq. 24's integral term).
//!
//! Pitch (eq. 17), height (eq. 33), the support phases, the swing leg (eq. 34-35) and every
//! estimator are the FIPM's: [`CapturePoint`] is the FIPM's walker ([`super::fipm`]) on these
//! two laws, and every `[walk]` key that is not one of the FIPM's balance laws applies to it
//! as to the FIPM. Its own keys are `[capture]`'s.

use crate::config::{CaptureConfig, WalkConfig};
use crate::profile::Profile;
use crate::robot::{RobotParams, SensorSnapshot};

use super::fipm::{Fipm, Law};
use super::{Channel, Command, Controller, ControllerView, StepEvent};

/// The instantaneous capture point of a pendulum at `x` (m) moving at `v` (m/s), natural
/// frequency `w` (1/s): x + v / w, m, in the frame of `x`.
pub fn capture_point(x: f64, v: f64, w: f64) -> f64 {
    x + v / w
}

/// The step offset b of periodic walking at `v` (m/s) with the step period `period` (s) and
/// the CoP on the ankle: the capture point's distance ahead of the new ankle at touchdown,
/// v T / (e^(w T) - 1), m. The step length is then v T, and the capture point at the end of
/// the step is b e^(w T) ahead of the stance ankle.
pub fn step_offset(v: f64, w: f64, period: f64) -> f64 {
    v * period / (w * period).exp_m1()
}

/// The least pendulum height the capture point's natural frequency is taken at, share of
/// `walk.z0`: a robot falling (or its estimate in a wild impact) may measure a height near or
/// below zero, where sqrt(g / z) has no meaning; walking, the height is far above it.
pub const MIN_HEIGHT_SHARE: f64 = 0.5;

/// The natural frequency the capture point's laws use, 1/s: sqrt(g / z) at the measured
/// pendulum height `z` (m), or at [`MIN_HEIGHT_SHARE`] of `z0` (m) if it is lower.
pub fn omega(g: f64, z: f64, z0: f64) -> f64 {
    crate::lipm::omega(g, z.max(MIN_HEIGHT_SHARE * z0))
}

/// The capture point `dt` (s) on, with the CoP held at `p` (m): p + (xi - p) e^(w dt), m.
pub fn predicted_capture_point(xi: f64, p: f64, w: f64, dt: f64) -> f64 {
    p + (xi - p) * (w * dt).exp()
}

/// The capture point's laws and gains (`[capture]`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CaptureLaw {
    /// Ankle feedback gain k, 1.
    pub cop_gain: f64,
    /// Displacement feedback into the velocity target, 1/s.
    pub position_gain: f64,
    /// Share of the LIPM's step offset, 1.
    pub offset_scale: f64,
}

impl CaptureLaw {
    /// The laws of the configuration `[capture]`.
    pub fn new(cfg: &CaptureConfig) -> Self {
        CaptureLaw {
            cop_gain: cfg.cop_gain,
            position_gain: cfg.position_gain,
            offset_scale: cfg.offset_scale,
        }
    }

    /// The velocity the gait is made for, m/s: the desired one less the displacement error
    /// `x_err` (m) through the position gain.
    pub fn velocity_target(&self, v_des: f64, x_err: f64) -> f64 {
        v_des - self.position_gain * x_err
    }

    /// The step offset b for the target (`v_des` m/s, displacement error `x_err` m), m.
    pub fn offset(&self, w: f64, (v_des, x_err): (f64, f64), period: f64) -> f64 {
        self.offset_scale * step_offset(self.velocity_target(v_des, x_err), w, period)
    }

    /// The CoP the ankle asks for, m from the stance ankle (before the sole's clamp): the
    /// pendulum at `x` (m from the ankle) moving at `v` (m/s), `tau` (s) into a support of
    /// period `period` (s).
    pub fn cop_demand(
        &self,
        x: f64,
        v: f64,
        w: f64,
        target: (f64, f64),
        (tau, period): (f64, f64),
    ) -> f64 {
        let b = self.offset(w, target, period);
        let nominal = b * (w * tau.clamp(0.0, period)).exp();
        (1.0 + self.cop_gain) * (capture_point(x, v, w) - nominal)
    }

    /// The swing ankle relative to the COM at touchdown, m (the FIPM's `x_sw`, before
    /// `walk.placement_limit`), for the state expected at touchdown (`x_td` m from the
    /// stance ankle, `v_td` m/s): on the capture point then, less the offset b.
    pub fn placement(&self, x_td: f64, v_td: f64, w: f64, target: (f64, f64), period: f64) -> f64 {
        capture_point(x_td, v_td, w) - self.offset(w, target, period) - x_td
    }
}

/// The capture-point controller: the FIPM's walker on [`CaptureLaw`].
#[derive(Debug, Clone)]
pub struct CapturePoint(Fipm);

impl CapturePoint {
    /// A controller for the robot `params`, starting on the left foot with both feet
    /// together, as the FIPM does.
    pub fn new(
        params: RobotParams,
        walk: WalkConfig,
        capture: &CaptureConfig,
        profile: Profile,
    ) -> Self {
        CapturePoint(Fipm::with_law(
            params,
            walk,
            Law::Capture(CaptureLaw::new(capture)),
            profile,
        ))
    }

    /// The CoP limits the ankle commands within (foot edges less `walk.zmp_margin`), m from
    /// the ankle.
    pub fn zmp_limits(&self) -> (f64, f64) {
        self.0.zmp_limits()
    }
}

impl Controller for CapturePoint {
    fn tick(&mut self, sensors: &SensorSnapshot) -> Command {
        self.0.tick(sensors)
    }

    fn view(&self) -> ControllerView {
        self.0.view()
    }

    fn take_step(&mut self) -> Option<StepEvent> {
        self.0.take_step()
    }

    fn channels(&self) -> &'static [Channel] {
        self.0.channels()
    }

    fn channel_values(&self, out: &mut [f64]) {
        self.0.channel_values(out)
    }

    fn snapshot(&self) -> Option<Box<dyn Controller + Send>> {
        Some(Box::new(self.clone()))
    }

    fn save_state(&self) -> Option<Vec<u8>> {
        self.0.save_state()
    }

    fn load_state(&mut self, bytes: &[u8]) -> anyhow::Result<()> {
        self.0.load_state(bytes)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const LAW: CaptureLaw = CaptureLaw {
        cop_gain: 1.0,
        position_gain: 1.0,
        offset_scale: 1.0,
    };

    #[test]
    fn the_offset_makes_a_periodic_gait_at_the_target() {
        // With the CoP on the ankle, the capture point b ahead of the new ankle grows to
        // b e^(wT) by the next touchdown, and the next foot lands b behind it: one step
        // length v T on, the same state about the new ankle.
        let (v, w, t) = (0.3, (9.81f64 / 0.7).sqrt(), 0.4);
        let b = step_offset(v, w, t);
        let end = predicted_capture_point(b, 0.0, w, t);
        assert!(((end - b) - v * t).abs() < 1e-12);
        assert_eq!(step_offset(0.0, w, t), 0.0, "at rest: on the capture point");
    }

    #[test]
    fn a_too_fast_body_gets_its_foot_placed_further_ahead() {
        let w = (9.81f64 / 0.7).sqrt();
        let at = |v: f64, x_err: f64| LAW.placement(0.05, v, w, (0.3, x_err), 0.4);
        assert!(at(0.4, 0.0) > at(0.3, 0.0));
        assert!(at(0.2, 0.0) < at(0.3, 0.0));
        // Ahead of where it should be: further ahead too, to brake.
        assert!(at(0.3, 0.05) > at(0.3, 0.0));
    }

    #[test]
    fn the_ankle_moves_the_cop_toward_a_runaway_capture_point() {
        let w = (9.81f64 / 0.7).sqrt();
        // At rest over the ankle: the CoP stays under it.
        assert_eq!(LAW.cop_demand(0.0, 0.0, w, (0.0, 0.0), (0.1, 0.4)), 0.0);
        // Pushed forward: the CoP goes toward the toe, ahead of the capture point, so that
        // the capture point comes back.
        let xi = capture_point(0.0, 0.1, w);
        let p = LAW.cop_demand(0.0, 0.1, w, (0.0, 0.0), (0.1, 0.4));
        assert!(p > xi && xi > 0.0, "{p} {xi}");
        assert!(predicted_capture_point(xi, p, w, 0.01) < xi);
    }
}

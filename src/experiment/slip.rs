//! Ground-truth slip of the feet: how far a foot moves on the floor while it carries load.
//!
//! The controller measures the body through the stance leg's kinematics from a foot it
//! takes to be fixed, so a sliding foot moves the robot without moving the estimate: no
//! feedback can correct it, and every position figure rests on it. These metrics watch it
//! from MuJoCo's own positions and contact forces, in every walking and standing run.

use serde::{Deserialize, Serialize};

use crate::sim::GroundTruth;

/// Vertical load above which a foot counts as carrying the robot, N: about 5 % of its
/// weight, above the touchdown and lift-off transients in which a foot brushes the floor.
pub const SLIP_LOAD: f64 = 30.0;

/// Speed of a loaded sole above which a tick counts as slipping, m/s: 1 mm/s, well below a
/// landing foot's creep on a soft contact (tests/floor.rs) and above the sub-micrometre
/// motion of a sole that holds.
pub const SLIP_SPEED: f64 = 1e-3;

/// What the feet did on the floor while loaded.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, Default, PartialEq)]
pub struct SlipMetrics {
    /// Largest |distance| a sole's middle moved over one loaded interval (from the tick its
    /// vertical load rose above [`SLIP_LOAD`] to the last tick it stayed above), m.
    pub slip_stance_max: f64,
    /// The feet's net slide over the run: per foot the signed sum of its loaded intervals'
    /// motions, the larger |value| of the two, m.
    pub slip_net_max_abs: f64,
    /// Mean of |horizontal| / vertical ground reaction over the loaded ticks on which the
    /// sole moved faster than [`SLIP_SPEED`] (null if none did), 1: below the floor's
    /// friction coefficient the foot slides inside its friction cone (contact softness),
    /// above it the controller asks for more than the floor can give.
    pub slip_force_ratio_mean: Option<f64>,
    /// Share of the loaded ticks on which a sole moved faster than [`SLIP_SPEED`], 1.
    pub slip_ticks: f64,
    /// Largest |distance| a foot slid over one loaded interval where it pressed: the
    /// foot's own velocity at its centre of pressure integrated over the interval, m. A
    /// sole rocking over a stone's edge moves its middle ([`SlipMetrics::slip_stance_max`])
    /// and not this; a sliding one moves both.
    pub slide_stance_max: f64,
    /// Per foot the signed sum of those slides over the run, the larger |value| of the two, m.
    pub slide_net_max_abs: f64,
}

/// Watches both feet, tick by tick.
#[derive(Debug, Clone, Serialize, Deserialize, Default)]
pub struct SlipObserver {
    /// Per foot: the sole's x when its loaded interval began, and at the last tick.
    start: [Option<f64>; 2],
    last: [f64; 2],
    net: [f64; 2],
    stance_max: f64,
    /// Per foot: the slide at its centre of pressure over the open interval, and the run's.
    slide: [f64; 2],
    slide_net: [f64; 2],
    slide_max: f64,
    loaded_ticks: u64,
    slipping_ticks: u64,
    ratio_sum: f64,
}

impl SlipObserver {
    /// One tick of ground truth, `dt` s after the previous one.
    pub fn observe(&mut self, g: &GroundTruth, dt: f64) {
        for i in 0..2 {
            let x = g.sole_x[i];
            if g.grf[i] > SLIP_LOAD {
                if self.start[i].is_some() {
                    self.loaded_ticks += 1;
                    // The interval's first tick only opens it, as for the sole's middle.
                    if g.cop_vx[i].is_finite() {
                        self.slide[i] += g.cop_vx[i] * dt;
                    }
                    if (x - self.last[i]).abs() > SLIP_SPEED * dt {
                        self.slipping_ticks += 1;
                        self.ratio_sum += g.grf_x[i].abs() / g.grf[i];
                    }
                } else {
                    self.start[i] = Some(x);
                }
                self.last[i] = x;
            } else {
                self.end_interval(i);
            }
        }
    }

    fn end_interval(&mut self, i: usize) {
        if let Some(x0) = self.start[i].take() {
            let d = self.last[i] - x0;
            self.net[i] += d;
            self.stance_max = self.stance_max.max(d.abs());
            let slide = std::mem::take(&mut self.slide[i]);
            self.slide_net[i] += slide;
            self.slide_max = self.slide_max.max(slide.abs());
        }
    }

    /// The metrics, every interval still open closed at its last tick.
    pub fn finish(mut self) -> SlipMetrics {
        self.end_interval(0);
        self.end_interval(1);
        SlipMetrics {
            slip_stance_max: self.stance_max,
            slip_net_max_abs: self.net[0].abs().max(self.net[1].abs()),
            slip_force_ratio_mean: (self.slipping_ticks > 0)
                .then(|| self.ratio_sum / self.slipping_ticks as f64),
            slip_ticks: self.slipping_ticks as f64 / self.loaded_ticks.max(1) as f64,
            slide_stance_max: self.slide_max,
            slide_net_max_abs: self.slide_net[0].abs().max(self.slide_net[1].abs()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn truth(sole_x: [f64; 2], grf: [f64; 2]) -> GroundTruth {
        rocking(sole_x, grf, [0.0; 2])
    }

    /// A tick whose feet move `cop_vx` m/s where they press.
    fn rocking(sole_x: [f64; 2], grf: [f64; 2], cop_vx: [f64; 2]) -> GroundTruth {
        GroundTruth {
            t: 0.0,
            x: 0.0,
            z: 0.0,
            pitch: 0.0,
            vx: 0.0,
            vz: 0.0,
            hip: [0.0; 2],
            q: [0.0; crate::robot::NJ],
            ankle: [[0.0; 2]; 2],
            grf,
            grf_x: [0.5 * grf[0], 0.0],
            sole_x,
            cop: [f64::NAN; 2],
            cop_vx,
            body_on_ground: false,
            torque_cmd: [0.0; crate::robot::NJ],
            torque_out: [0.0; crate::robot::NJ],
        }
    }

    #[test]
    fn a_foot_counts_only_what_it_moves_while_loaded() {
        let mut s = SlipObserver::default();
        // Left loaded, sliding 1 mm a tick for 10 ticks; then lifted and moved 0.3 m in the
        // air (a step, not slip); then loaded again and sliding back 2 mm in all.
        for k in 0..=10 {
            s.observe(&truth([k as f64 * 1e-3, 0.0], [400.0, 0.0]), 1e-3);
        }
        s.observe(&truth([0.31, 0.0], [0.0, 0.0]), 1e-3);
        for k in 0..=4 {
            s.observe(&truth([0.31 - k as f64 * 5e-4, 0.0], [400.0, 0.0]), 1e-3);
        }
        let m = s.finish();
        assert!((m.slip_stance_max - 0.010).abs() < 1e-12, "{m:?}");
        assert!((m.slip_net_max_abs - 0.008).abs() < 1e-12, "{m:?}");
        // Every loaded tick after the first of its interval moved faster than 1 mm/s.
        assert_eq!(m.slip_ticks, 1.0);
        assert!((m.slip_force_ratio_mean.unwrap() - 0.5).abs() < 1e-12);
    }

    #[test]
    fn a_sole_that_rocks_moves_its_middle_and_slides_nothing() {
        // Left loaded, its middle swept 2 mm a tick for 10 ticks (a sole rolling over an
        // edge), its pressed point still; right loaded and sliding 0.5 m/s for 10 ticks.
        let mut s = SlipObserver::default();
        for k in 0..=10 {
            let kx = k as f64 * 1e-3;
            s.observe(
                &rocking([2.0 * kx, 0.5 * kx], [400.0, 400.0], [0.0, 0.5]),
                1e-3,
            );
        }
        let m = s.finish();
        assert!((m.slip_stance_max - 0.020).abs() < 1e-12, "{m:?}");
        // The right foot's 10 ticks after the one that opened its interval, 0.5 mm each.
        assert!((m.slide_stance_max - 0.005).abs() < 1e-12, "{m:?}");
        assert!((m.slide_net_max_abs - 0.005).abs() < 1e-12, "{m:?}");
    }

    #[test]
    fn a_foot_that_holds_has_no_slip_and_no_ratio() {
        let mut s = SlipObserver::default();
        for _ in 0..100 {
            s.observe(&truth([0.1, -0.1], [300.0, 300.0]), 1e-3);
        }
        let m = s.finish();
        assert_eq!(m.slip_stance_max, 0.0);
        assert_eq!(m.slip_net_max_abs, 0.0);
        assert_eq!(m.slip_ticks, 0.0);
        assert_eq!(m.slip_force_ratio_mean, None);
        assert_eq!(m.slide_stance_max, 0.0);
    }
}

//! State estimation from sensors only.

use super::CONTROL_PERIOD;
use crate::robot::{NJ, RobotParams, SensorSnapshot};

/// A first-order low-pass on a finite-difference derivative: the velocity a real controller
/// gets from a displacement sensor.
#[derive(Debug, Clone, Copy, serde::Serialize, serde::Deserialize)]
pub struct FilteredDerivative {
    filter: LowPass,
    last: Option<f64>,
    rate: f64,
}

impl FilteredDerivative {
    /// A filter with the given cut-off frequency, Hz, at the control rate.
    pub fn new(cutoff_hz: f64) -> Self {
        FilteredDerivative {
            filter: LowPass::starting_at(cutoff_hz, 0.0),
            last: None,
            rate: 0.0,
        }
    }

    /// Feeds one sample; returns the filtered rate (0 on the first sample).
    pub fn update(&mut self, value: f64) -> f64 {
        if let Some(last) = self.last {
            self.rate = self.filter.update((value - last) / CONTROL_PERIOD);
        }
        self.last = Some(value);
        self.rate
    }

    /// Shifts the remembered sample by `offset` without disturbing the rate: used when the
    /// measured quantity is re-referenced (a new stance ankle) rather than moved.
    pub fn rebase(&mut self, offset: f64) {
        if let Some(last) = self.last.as_mut() {
            *last += offset;
        }
    }

    /// Takes `value` as the sample and `rate` as the filtered rate without differentiating:
    /// the quantity moved by something the sensor does not see, so that the next
    /// [`FilteredDerivative::update`] goes on from here without a jump. Returns the sample it
    /// replaced (`value` itself on the first sample).
    pub fn hold(&mut self, value: f64, rate: f64) -> f64 {
        let last = self.last.unwrap_or(value);
        self.filter.value = Some(rate);
        self.last = Some(value);
        self.rate = rate;
        last
    }
}

/// Joint angles and rates from the cylinder displacement sensors.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct JointEstimator {
    rates: [FilteredDerivative; NJ],
    /// Joint angles, rad, in [`crate::robot::jidx`] order.
    pub q: [f64; NJ],
    /// Joint rates, rad/s.
    pub qd: [f64; NJ],
}

impl JointEstimator {
    /// An estimator whose rate filter cuts off at `cutoff_hz`.
    pub fn new(cutoff_hz: f64) -> Self {
        JointEstimator {
            rates: [FilteredDerivative::new(cutoff_hz); NJ],
            q: [0.0; NJ],
            qd: [0.0; NJ],
        }
    }

    /// Updates from one snapshot.
    pub fn update(&mut self, p: &RobotParams, s: &SensorSnapshot) {
        for k in 0..NJ {
            self.q[k] = p.cylinders[k].angle(s.displacement[k]);
            self.qd[k] = self.rates[k].update(self.q[k]);
        }
    }
}

/// A first-order low-pass filter at the control rate.
#[derive(Debug, Clone, Copy, serde::Serialize, serde::Deserialize)]
pub struct LowPass {
    alpha: f64,
    value: Option<f64>,
}

impl LowPass {
    /// A filter with the given cut-off, Hz, that starts at its first sample.
    pub fn new(cutoff_hz: f64) -> Self {
        let tau = 1.0 / (2.0 * std::f64::consts::PI * cutoff_hz);
        LowPass {
            alpha: CONTROL_PERIOD / (tau + CONTROL_PERIOD),
            value: None,
        }
    }

    /// A filter with the given cut-off, Hz, whose state starts at `value`.
    pub fn starting_at(cutoff_hz: f64, value: f64) -> Self {
        LowPass {
            value: Some(value),
            ..LowPass::new(cutoff_hz)
        }
    }

    /// Feeds a sample; returns the filtered value (the sample itself at first).
    pub fn update(&mut self, x: f64) -> f64 {
        let v = match self.value {
            None => x,
            Some(v) => v + self.alpha * (x - v),
        };
        self.value = Some(v);
        v
    }
}

/// Body velocity from the stance-leg kinematics, blended with the integrated accelerometer:
/// the kinematic velocity is right on average but jumps when a foot rolls or lands; the
/// accelerometer is smooth but drifts. Below `crossover_hz` the estimate follows the
/// kinematics, above it the accelerometer.
#[derive(Debug, Clone, Copy, serde::Serialize, serde::Deserialize)]
pub struct VelocityEstimator {
    kinematic: FilteredDerivative,
    gain: f64,
    v: f64,
}

impl VelocityEstimator {
    /// `kinematic_cutoff_hz` filters the differentiated position; `crossover_hz` sets the blend.
    pub fn new(kinematic_cutoff_hz: f64, crossover_hz: f64) -> Self {
        VelocityEstimator {
            kinematic: FilteredDerivative::new(kinematic_cutoff_hz),
            gain: 2.0 * std::f64::consts::PI * crossover_hz,
            v: 0.0,
        }
    }

    /// One tick: COM position relative to the stance ankle (m) and world horizontal
    /// acceleration (m/s^2). Returns the velocity, m/s.
    pub fn update(&mut self, x: f64, accel: f64) -> f64 {
        let v_kin = self.kinematic.update(x);
        self.v += CONTROL_PERIOD * (accel + self.gain * (v_kin - self.v));
        self.v
    }

    /// One tick in flight (no foot on the ground), where the stance-leg kinematics no longer
    /// measure the body's motion over the ground and no ground force changes the whole
    /// robot's horizontal COM velocity: the estimate holds its velocity, and the kinematic derivative is
    /// re-referenced to `x`, the COM relative to the stance ankle (m), so that it resumes
    /// without a jump once a foot is down. Returns the velocity, m/s, and how far the stance
    /// ankle moved this tick if the body moved at that velocity, m.
    pub fn coast(&mut self, x: f64) -> (f64, f64) {
        let last = self.kinematic.hold(x, self.v);
        (self.v, last + CONTROL_PERIOD * self.v - x)
    }

    /// Re-references the position to a new stance ankle (see [`FilteredDerivative::rebase`]).
    pub fn rebase(&mut self, offset: f64) {
        self.kinematic.rebase(offset);
    }

    /// Last estimate, m/s.
    pub fn velocity(&self) -> f64 {
        self.v
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn coasting_holds_the_velocity_and_resumes_without_a_jump() {
        // A body at 0.3 m/s over a planted foot, then 50 ticks in flight while the legs swing
        // (x relative to the stance ankle runs back at 1 m/s), then planted again.
        let mut e = VelocityEstimator::new(30.0, 3.0);
        let mut x = 0.0;
        for _ in 0..2000 {
            x += 0.3 * CONTROL_PERIOD;
            e.update(x, 0.0);
        }
        let v0 = e.velocity();
        assert!((v0 - 0.3).abs() < 1e-6, "{v0}");
        let mut moved = 0.0;
        for _ in 0..50 {
            x -= 1.0 * CONTROL_PERIOD;
            let (v, shift) = e.coast(x);
            assert_eq!(v, v0);
            moved += shift;
        }
        // The ankle moved by the body's 50 ms at v0 less the kinematics' 50 ms at -1 m/s.
        assert!((moved - 0.05 * (v0 + 1.0)).abs() < 1e-12, "{moved}");
        x += 0.3 * CONTROL_PERIOD;
        let v = e.update(x, 0.0);
        assert!((v - 0.3).abs() < 1e-3, "resumed at {v}");
    }
}

//! Planar leg kinematics between the pendulum and the joints (paper eq. 31-35).
//!
//! Angles follow the model's convention (models/README.md): all hinges about +y, a positive
//! angle tips the distal link's top forward. The pendulum point is the trunk COM; `(x, z)` is
//! its position relative to an ankle (the stance ankle for eq. 31-33, the swing ankle for
//! eq. 34-35), x forward, z up, m.

use std::fmt;

/// Link lengths of one leg and the trunk, m.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct LegGeometry {
    /// Ankle to knee (calf), m.
    pub l_c: f64,
    /// Knee to hip (thigh), m.
    pub l_t: f64,
    /// Hip to trunk COM, m.
    pub l_h: f64,
}

/// Hip and knee angles of one leg, rad.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LegAngles {
    /// Thigh relative to trunk, rad.
    pub hip: f64,
    /// Calf relative to thigh, rad (positive: bent forward).
    pub knee: f64,
}

/// An inverse-kinematics target the leg cannot reach.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub struct Unreachable {
    /// Requested COM x relative to the ankle, m.
    pub x: f64,
    /// Requested COM z relative to the ankle, m.
    pub z: f64,
    /// Hip-to-ankle distance this needs, m.
    pub distance: f64,
    /// Shortest reachable distance, m.
    pub min: f64,
    /// Longest reachable distance, m.
    pub max: f64,
}

impl fmt::Display for Unreachable {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "COM at ({:.4}, {:.4}) m from the ankle needs a hip-ankle distance of {:.4} m, outside [{:.4}, {:.4}] m",
            self.x, self.z, self.distance, self.min, self.max
        )
    }
}

/// (sin a, cos a): the direction at angle `a` (rad) from vertical, forward positive.
pub fn dir(a: f64) -> (f64, f64) {
    (a.sin(), a.cos())
}

impl LegGeometry {
    /// Eq. 31: COM position relative to the ankle from pitch, hip and knee angles, m.
    pub fn forward(&self, pitch: f64, q: LegAngles) -> (f64, f64) {
        self.forward_along([dir(pitch), dir(pitch + q.hip), dir(pitch + q.hip + q.knee)])
    }

    /// [`LegGeometry::forward`] from the directions ([`dir`]) of the trunk, thigh and calf,
    /// for a caller that already has them ([`crate::robot::LinkDirections`]).
    pub fn forward_along(&self, [trunk, thigh, calf]: [(f64, f64); 3]) -> (f64, f64) {
        let ((s_b, c_b), (s_t, c_t), (s_c, c_c)) = (trunk, thigh, calf);
        (
            self.l_h * s_b + self.l_t * s_t + self.l_c * s_c,
            self.l_h * c_b + self.l_t * c_t + self.l_c * c_c,
        )
    }

    /// Eq. 32-35: hip and knee angles that put the COM at `(x, z)` from the ankle with the
    /// given trunk pitch, knee bent forward. An unreachable target is an error, never NaN.
    pub fn inverse(&self, x: f64, z: f64, pitch: f64) -> Result<LegAngles, Unreachable> {
        let (s_b, c_b) = dir(pitch);
        // Ankle-to-hip vector.
        let (px, pz) = (x - self.l_h * s_b, z - self.l_h * c_b);
        let d = px.hypot(pz);
        let (min, max) = ((self.l_t - self.l_c).abs(), self.l_t + self.l_c);
        let cos_k =
            (d * d - self.l_t * self.l_t - self.l_c * self.l_c) / (2.0 * self.l_t * self.l_c);
        if !(d > min && d < max && cos_k.is_finite()) {
            return Err(Unreachable {
                x,
                z,
                distance: d,
                min,
                max,
            });
        }
        let knee = cos_k.clamp(-1.0, 1.0).acos();
        // The ankle-hip line leans by `alpha`; the thigh is `beta` behind it.
        let alpha = px.atan2(pz);
        let beta = (self.l_c * knee.sin()).atan2(self.l_t + self.l_c * knee.cos());
        Ok(LegAngles {
            hip: alpha - beta - pitch,
            knee,
        })
    }

    /// Ankle angle that keeps the foot flat on level ground, rad.
    pub fn flat_foot_ankle(pitch: f64, q: LegAngles) -> f64 {
        -(pitch + q.hip + q.knee)
    }
}

/// Figure 11: the range of the swing foot placement x_sw (m, the ankle relative to the
/// pendulum point, as in eq. 24) over which a leg of geometry `leg` can put its ankle `z` m
/// below the pendulum point with the trunk at `pitch` (rad) and the foot flat on level ground,
/// its hip, knee and ankle within `limits` (rad, [lo, hi] each). The feasible placements
/// are scanned every `resolution` m from -1 m to 1 m; the range is the unbroken run of them
/// nearest x_sw = 0, or None when no placement is feasible.
pub fn swing_range(
    leg: &LegGeometry,
    limits: &[[f64; 2]; 3],
    pitch: f64,
    z: f64,
    resolution: f64,
) -> Option<(f64, f64)> {
    let within = |v: f64, [lo, hi]: [f64; 2]| (lo..=hi).contains(&v);
    let feasible = |x_sw: f64| {
        // The pendulum point relative to the swing ankle is (-x_sw, z).
        leg.inverse(-x_sw, z, pitch).is_ok_and(|q| {
            within(q.hip, limits[0])
                && within(q.knee, limits[1])
                && within(LegGeometry::flat_foot_ankle(pitch, q), limits[2])
        })
    };
    let n = (1.0 / resolution).round() as i64;
    let xs: Vec<f64> = (-n..=n).map(|i| i as f64 * resolution).collect();
    let ok: Vec<bool> = xs.iter().map(|&x| feasible(x)).collect();
    let centre = (0..xs.len())
        .filter(|&i| ok[i])
        .min_by(|&a, &b| xs[a].abs().total_cmp(&xs[b].abs()))?;
    let lo = (0..=centre).rev().take_while(|&i| ok[i]).last()?;
    let hi = (centre..xs.len()).take_while(|&i| ok[i]).last()?;
    Some((xs[lo], xs[hi]))
}

#[cfg(test)]
mod tests {
    #[test]
    fn the_swing_range_is_the_reach_of_a_straight_leg_when_nothing_else_binds() {
        // Wide limits: the range ends where the hip-ankle distance reaches l_t + l_c.
        let leg = super::LegGeometry {
            l_c: 0.38,
            l_t: 0.38,
            l_h: 0.08,
        };
        let wide = [[-3.0, 3.0], [0.0, 3.0], [-3.0, 3.0]];
        let (lo, hi) = super::swing_range(&leg, &wide, 0.0, 0.70, 1e-3).unwrap();
        let reach = (0.76f64.powi(2) - 0.62f64.powi(2)).sqrt();
        assert!(
            (hi - reach).abs() < 2e-3 && (lo + reach).abs() < 2e-3,
            "{lo} {hi} {reach}"
        );
        // A knee that cannot bend past 1.0 rad cannot bring the foot under the hip.
        let stiff = [[-3.0, 3.0], [0.0, 1.0], [-3.0, 3.0]];
        let (lo, hi) = super::swing_range(&leg, &stiff, 0.0, 0.55, 1e-3).unwrap();
        assert!(lo > 0.0 || hi < 0.0, "{lo} {hi}");
    }
    use super::*;

    const LEG: LegGeometry = LegGeometry {
        l_c: 0.38,
        l_t: 0.38,
        l_h: 0.08,
    };

    #[test]
    fn forward_of_inverse_is_identity_over_the_workspace() {
        let mut worst: f64 = 0.0;
        for i in 0..=40 {
            for j in 0..=30 {
                for pitch in [-0.3, -0.1, 0.0, 0.15, 0.3] {
                    let x = -0.3 + 0.6 * i as f64 / 40.0;
                    let z = 0.45 + 0.35 * j as f64 / 30.0;
                    match LEG.inverse(x, z, pitch) {
                        Ok(q) => {
                            assert!(q.knee >= 0.0, "knee bends forward");
                            let (fx, fz) = LEG.forward(pitch, q);
                            worst = worst.max((fx - x).abs()).max((fz - z).abs());
                        }
                        Err(e) => assert!(e.distance >= e.max - 1e-12 || e.distance <= e.min),
                    }
                }
            }
        }
        assert!(worst < 1e-12, "round trip error {worst}");
    }

    #[test]
    fn inverse_of_forward_recovers_angles() {
        let q = LegAngles {
            hip: -0.6,
            knee: 1.1,
        };
        let (x, z) = LEG.forward(0.1, q);
        let back = LEG.inverse(x, z, 0.1).unwrap();
        assert!((back.hip - q.hip).abs() < 1e-12 && (back.knee - q.knee).abs() < 1e-12);
    }

    #[test]
    fn unreachable_target_is_an_error_not_nan() {
        let e = LEG.inverse(0.0, 1.0, 0.0).unwrap_err();
        assert!(e.distance > e.max);
        assert!(LEG.inverse(0.0, 0.08, 0.0).is_err(), "hip on the ankle");
        assert!(LEG.inverse(f64::NAN, 0.7, 0.0).is_err());
    }
}

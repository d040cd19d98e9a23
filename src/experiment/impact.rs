//! The dumbbell's contact with the robot as a spring-damper of a stated restitution.
//!
//! The paper does not say how hard the dumbbell bounces off the robot, and MuJoCo 2.2.2 has
//! no restitution parameter: its soft contact is a spring-damper in acceleration space. In
//! the direct form (`solref` = -k, -b) with a constant impedance d (`solimp[0] ==
//! solimp[1]` = dmax), MuJoCo's reference acceleration is -b v / d - k x / d and the contact
//! reaches d of it, so the contact's normal distance x obeys x'' = -b x' - k x for as long as
//! the contact pushes (mj_makeImpedance, engine_core_constraint.c at 2.2.2; the small
//! remainder (1 - d) of the unconstrained acceleration aside). The force is released when it
//! falls to zero, before the bodies part. The restitution of that law depends on the damping
//! ratio alone ([`restitution`]), which [`damping_ratio`] inverts: `[dumbbell]`'s
//! `restitution` and `contact_time` set k and b ([`contact_solref`]), and the run measures
//! the restitution MuJoCo gave (`DumbbellSummary::restitution_measured`).

/// The constant impedance of the dumbbell's contact. Near 1 so that the share of the
/// reference acceleration the contact reaches depends little on MuJoCo's diagonal estimate
/// of the contact's effective mass (R = (1 - d) / d x that estimate).
pub const IMPEDANCE: f64 = 0.99;

/// Coefficient of restitution of the unilateral spring-damper x'' = -2 zeta x' - x (unit
/// natural frequency) that starts at x = 0 with x' = 1 and lets go once its force
/// x + 2 zeta x' falls to zero: minus the velocity at that moment. 1 at zeta = 0, exp(-2)
/// at zeta = 1 (there x = t e^-t and the force vanishes at t = 2); it falls toward 0 as
/// zeta grows, and never reaches it.
pub fn restitution(zeta: f64) -> f64 {
    // Fourth-order Runge-Kutta in steps of 1e-4 / w (the release comes near pi / w): the
    // release time is found within one step, over which the velocity changes by about 1e-4
    // of the impact's, and interpolated inside it.
    let h = 1e-4;
    let f = |x: f64, v: f64| -2.0 * zeta * v - x;
    let (mut x, mut v) = (0.0_f64, 1.0_f64);
    for _ in 0..20_000_000 {
        let (k1x, k1v) = (v, f(x, v));
        let (k2x, k2v) = (v + 0.5 * h * k1v, f(x + 0.5 * h * k1x, v + 0.5 * h * k1v));
        let (k3x, k3v) = (v + 0.5 * h * k2v, f(x + 0.5 * h * k2x, v + 0.5 * h * k2v));
        let (k4x, k4v) = (v + h * k3v, f(x + h * k3x, v + h * k3v));
        let (x1, v1) = (
            x + h / 6.0 * (k1x + 2.0 * k2x + 2.0 * k3x + k4x),
            v + h / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v),
        );
        let (g0, g1) = (x + 2.0 * zeta * v, x1 + 2.0 * zeta * v1);
        if g1 <= 0.0 || x1 <= 0.0 {
            // Interpolate the release between the two steps.
            let s = if g1 <= 0.0 {
                g0 / (g0 - g1)
            } else {
                x / (x - x1)
            };
            return -(v + s * (v1 - v));
        }
        (x, v) = (x1, v1);
    }
    0.0
}

/// The damping ratio whose [`restitution`] is `e` (0 < e < 1), by bisection: the
/// restitution falls monotonically with the damping ratio.
pub fn damping_ratio(e: f64) -> f64 {
    // `dumbbell.restitution`'s range (0.05-0.95) is checked where the configuration loads.
    assert!(e > 0.0 && e < 1.0, "a restitution in (0, 1), not {e}");
    let (mut lo, mut hi) = (0.0_f64, 1.0_f64);
    while restitution(hi) > e {
        hi *= 2.0;
    }
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if restitution(mid) > e {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// MuJoCo's direct-form `solref` (-k, -b) for a contact of restitution `e` whose undamped
/// half-period is `contact_time` (s): k = w^2, b = 2 zeta w with w = pi / contact_time.
pub fn contact_solref(e: f64, contact_time: f64) -> [f64; 2] {
    let w = std::f64::consts::PI / contact_time;
    let zeta = damping_ratio(e);
    [-w * w, -2.0 * zeta * w]
}

/// The constant-impedance `solimp` that makes [`contact_solref`]'s law the contact's.
pub fn contact_solimp() -> [f64; 5] {
    [IMPEDANCE, IMPEDANCE, 0.001, 0.5, 2.0]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn restitution_matches_the_closed_forms() {
        // Undamped: the spring gives the velocity back whole.
        assert!((restitution(0.0) - 1.0).abs() < 1e-6);
        // Critically damped: x = t e^-t, the force x + 2x' = (2 - t) e^-t vanishes at t = 2,
        // where x' = -e^-2.
        assert!((restitution(1.0) - (-2.0_f64).exp()).abs() < 1e-5);
        // Lightly damped, under-damped closed form: the force vanishes where x'' = 0,
        // at w_d t = atan2(2 zeta sqrt(1 - zeta^2), 2 zeta^2 - 1).
        let z: f64 = 0.2;
        let wd = (1.0 - z * z).sqrt();
        let t = (2.0 * z * wd).atan2(2.0 * z * z - 1.0) / wd;
        let v = (-z * t).exp() * ((wd * t).cos() - z / wd * (wd * t).sin());
        assert!(
            (restitution(z) + v).abs() < 1e-5,
            "{} vs {}",
            restitution(z),
            -v
        );
    }

    #[test]
    fn damping_ratio_inverts_restitution() {
        for e in [0.1, 0.3, 0.5, 0.8, 0.95] {
            let z = damping_ratio(e);
            assert!((restitution(z) - e).abs() < 1e-6, "e {e}: zeta {z}");
        }
        assert!(damping_ratio(0.3) > damping_ratio(0.6));
    }
}

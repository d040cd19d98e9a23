//! The control laws of the paper, as pure functions shared by the full controller
//! ([`super::fipm`]) and the reduced phase-plane model ([`crate::reduced`]).
//!
//! Sign conventions, written once (and tested below and in `tests/walk.rs`):
//! - x forward, z up; `x_st` is the COM relative to the stance ankle (positive: COM ahead).
//! - `t_a` is the stance ankle torque the foot applies to the leg about +y, so a positive
//!   `t_a` pushes the COM forward (eq. 15: m x'' = m g x / z0 + (t_a - t_h) / z0). The ankle
//!   cylinder applies `-t_a` to the foot.
//! - `t_h` is the stance hip torque on the trunk about +y (eq. 17: J pitch'' = t_h). The hip
//!   cylinder applies `-t_h` to the trunk's reaction, i.e. `-t_h` to the thigh.
//! - `x_sw` is the swing ankle relative to the COM at touchdown (positive: foot ahead). The
//!   neutral point is `x_sw = x_st`: the COM then leaves the new foot as it arrived over the old
//!   one. A body faster than desired gets the foot further ahead, so eq. 24 reads here
//!   `x_sw = x_st + kp (v - v_d) + ki (x - x_d)`, the paper's form with `x_sw` measured as the
//!   foot relative to the body (the paper's `v_d - v` sign fits the body relative to the foot).
//!   The integral of the velocity error is the displacement error `x - x_d`.

use crate::config::{Neutral, WalkConfig};

/// The reduced plant the laws are written for: the pendulum mass on a foot of height H.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Plant {
    /// Mass m, kg.
    pub mass: f64,
    /// Gravity g, m/s^2.
    pub g: f64,
    /// Ankle height above the sole H, m.
    pub foot_height: f64,
}

/// Pitch servo gains from the trunk inertia, natural frequency and damping ratio (eq. 20):
/// `kp = J wn^2` (N m/rad), `kd = 2 xi sqrt(J kp)` (N m s/rad).
pub fn pitch_gains(inertia: f64, wn: f64, xi: f64) -> (f64, f64) {
    let kp = inertia * wn * wn;
    (kp, 2.0 * xi * (inertia * kp).sqrt())
}

/// Stance knee servo gains (N m/rad, N m s/rad) that make the body mass on the stance leg a
/// second-order system of natural frequency `wn` (rad/s) and damping `xi` in height, at the
/// nominal posture (COM over the ankle at `z0`): the knee stiffness is the vertical stiffness
/// `m wn^2` seen through the squared lever dz/dknee.
pub fn height_gains(params: &crate::robot::RobotParams, z0: f64, wn: f64, xi: f64) -> (f64, f64) {
    // dz/dknee along the motion the height servo makes (COM kept over the ankle, trunk
    // upright), by central differences of the inverse kinematics.
    let h = 1e-4;
    let knee = |z: f64| params.leg.inverse(0.0, z, 0.0).map(|q| q.knee);
    let lever = match (knee(z0 + h), knee(z0 - h)) {
        (Ok(up), Ok(down)) => (2.0 * h / (down - up)).abs(),
        _ => params.leg.l_c.min(params.leg.l_t) * 0.5,
    };
    let m = params.mass;
    let lever2 = lever * lever;
    (m * wn * wn * lever2, 2.0 * xi * m * wn * lever2)
}

/// Eq. 17: stance hip torque on the trunk, N m.
pub fn pitch_servo(kp: f64, kd: f64, pitch_des: f64, pitch: f64, pitch_rate: f64) -> f64 {
    kp * (pitch_des - pitch) - kd * pitch_rate
}

/// Eq. 16: the range of stance ankle torque (on the leg, N m) that keeps the ZMP between
/// `heel` and `toe` (m, relative to the ankle), with the COM accelerating at `xdd`, `zdd`.
pub fn ankle_torque_range(p: &Plant, heel: f64, toe: f64, xdd: f64, zdd: f64) -> (f64, f64) {
    torque_range(
        p.mass * (p.g + zdd),
        p.mass * p.foot_height * xdd,
        heel,
        toe,
    )
}

/// The torques that put the ZMP on `toe` and `heel` for a foot carrying `fz` (N) whose
/// horizontal force makes the moment `shift` (N m) about the sole.
fn torque_range(fz: f64, shift: f64, heel: f64, toe: f64) -> (f64, f64) {
    // An unloaded foot (free fall) can hold no torque: the range collapses, never inverts.
    let fz = fz.max(0.0);
    (-fz * toe - shift, -fz * heel - shift)
}

/// [`ankle_torque_range`] for a foot carrying the vertical force `fz` (N), as its touch
/// sensor measures it. The foot's horizontal force is taken along the whole ground force,
/// `fz xdd / (g + zdd)`, not the whole robot's `m xdd`: a foot that carries a tenth of the
/// weight carries a tenth of the horizontal force too, and its moment about the sole (the
/// ankle height H times it) must not be charged in full to the little load it holds.
pub fn ankle_torque_range_on(
    p: &Plant,
    heel: f64,
    toe: f64,
    (xdd, zdd): (f64, f64),
    fz: f64,
) -> (f64, f64) {
    let fz = fz.max(0.0);
    torque_range(fz, fz * p.foot_height * xdd / (p.g + zdd), heel, toe)
}

/// What the ankle law tracks: a desired velocity and its rate of change.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VelocityTarget {
    /// Desired velocity v_d, m/s.
    pub v: f64,
    /// Its rate of change, m/s^2 (0 in the paper's eq. 21-22, which approximates the desired
    /// acceleration by the velocity error alone).
    pub a: f64,
}

/// Eq. 22 before the clamp, N m: `t_a = t_h - m g x_st + m z0 (a_d + (v_d - v) / dT)`; with
/// `a_d = 0` this is the paper's `t_h - m g x_st + k (v_d - v)`, `k = m z0 / dT`. Then eq. 15
/// gives x'' = a_d + (v_d - v) / dT.
pub fn ankle_velocity_law(
    p: &Plant,
    z0: f64,
    dt_response: f64,
    t_h: f64,
    x_st: f64,
    target: VelocityTarget,
    v: f64,
) -> f64 {
    t_h - p.mass * p.g * x_st + p.mass * z0 * (target.a + (target.v - v) / dt_response)
}

/// The swing ankle position relative to the COM (m) that, at touchdown with velocity `v`,
/// puts the state on the orbit of energy `energy_after` (eq. 28) about the new ankle:
/// `x_sw = sign(v) sqrt(v^2 - 2 E') / w`. With `E' = 0` the body comes to rest over the new
/// ankle (the capture point); this is the map C -> D of the paper's Figure 7, which eq. 24
/// approximates linearly.
pub fn orbit_placement(v: f64, w: f64, energy_after: f64) -> f64 {
    v.signum() * (v * v - 2.0 * energy_after).max(0.0).sqrt() / w
}

/// The ankle law's velocity target, m/s: v_d corrected by the displacement error `x_err` (m)
/// through `position_gain` (1/s). With 0 this is eq. 22 as written, which holds a body at rest
/// wherever a push left it (it cancels gravity), so eq. 24's integral term could never bring a
/// FIPM body back once it is at rest.
pub fn velocity_reference(v_des: f64, position_gain: f64, x_err: f64) -> f64 {
    v_des - position_gain * x_err
}

/// Eq. 24 as the walking controller runs it: the swing ankle relative to the COM at touchdown,
/// m, from the state expected at touchdown (`x_td` m from the stance ankle, `v_td` m/s), the
/// velocity now `v` (m/s) against `v_des`, and the displacement error `x_err` (m); the neutral
/// point by `walk.placement_neutral`, the result within `walk.placement_limit`.
pub fn swing_placement(
    cfg: &WalkConfig,
    w: f64,
    (x_td, v_td): (f64, f64),
    v: f64,
    v_des: f64,
    x_err: f64,
) -> f64 {
    let neutral = match cfg.placement_neutral {
        Neutral::Mirror => x_td,
        Neutral::Orbit => orbit_placement(v_td, w, 0.5 * v_des * v_des.abs()),
    };
    foot_placement(neutral, cfg.placement_kp, cfg.placement_ki, v, v_des, x_err)
        .clamp(-cfg.placement_limit, cfg.placement_limit)
}

/// Eq. 9: the ZMP (m, relative to the ankle) that an ankle torque on the leg implies.
pub fn zmp_of_torque(p: &Plant, t_a: f64, xdd: f64, zdd: f64) -> f64 {
    -t_a / (p.mass * (p.g + zdd)) - xdd / (p.g + zdd) * p.foot_height
}

/// [`zmp_of_torque`] for a foot carrying the vertical force `fz` (N), its horizontal force
/// along the whole ground force ([`ankle_torque_range_on`]).
pub fn zmp_of_torque_on(p: &Plant, t_a: f64, (xdd, zdd): (f64, f64), fz: f64) -> f64 {
    -t_a / fz - xdd / (p.g + zdd) * p.foot_height
}

/// Eq. 9 solved for the torque: the ankle torque on the leg (N m) that puts the ZMP at `zmp`
/// (m, relative to the ankle), the inverse of [`zmp_of_torque`].
pub fn torque_of_zmp(p: &Plant, zmp: f64, xdd: f64, zdd: f64) -> f64 {
    -p.mass * (p.g + zdd) * zmp - p.mass * p.foot_height * xdd
}

/// [`torque_of_zmp`] for a foot carrying the vertical force `fz` (N), the inverse of
/// [`zmp_of_torque_on`].
pub fn torque_of_zmp_on(p: &Plant, zmp: f64, (xdd, zdd): (f64, f64), fz: f64) -> f64 {
    -fz * (zmp + xdd / (p.g + zdd) * p.foot_height)
}

/// Eq. 24 in our sign convention (module docs): swing ankle relative to the COM at touchdown,
/// m, before limits.
pub fn foot_placement(x_st: f64, kp: f64, ki: f64, v: f64, v_des: f64, x_err: f64) -> f64 {
    x_st + kp * (v - v_des) + ki * x_err
}

/// Eq. 26: swing foot vertical speed for a step frequency, m/s.
pub fn swing_vertical_speed(lift_height: f64, step_frequency: f64) -> f64 {
    2.0 * lift_height * step_frequency
}

#[cfg(test)]
mod tests {
    use super::*;

    const P: Plant = Plant {
        mass: 65.0,
        g: 9.81,
        foot_height: 0.07,
    };

    #[test]
    fn the_pitch_servo_rings_at_its_natural_frequency_with_its_damping() {
        // J th'' = t_h (eq. 17) under the eq. 20 gains, from a 0.1 rad tilt: the response
        // overshoots by exp(-pi xi / sqrt(1 - xi^2)) and crosses zero at the damped period.
        let (j, wn, xi) = (1.27, 15.0, 0.3);
        let (kp, kd) = pitch_gains(j, wn, xi);
        let dt = 1e-5;
        let (mut th, mut w) = (0.1, 0.0);
        let (mut t, mut first_zero, mut undershoot) = (0.0, None, 0.0f64);
        while t < 1.0 {
            let acc = pitch_servo(kp, kd, 0.0, th, w) / j;
            w += acc * dt;
            let before = th;
            th += w * dt;
            t += dt;
            if before > 0.0 && th <= 0.0 && first_zero.is_none() {
                first_zero = Some(t);
            }
            undershoot = undershoot.min(th);
        }
        let wd = wn * (1.0 - xi * xi).sqrt();
        let overshoot = (-std::f64::consts::PI * xi / (1.0 - xi * xi).sqrt()).exp();
        assert!((-undershoot / 0.1 - overshoot).abs() < 0.01, "{undershoot}");
        // x(t) = e^(-xi wn t) (cos wd t + xi wn / wd sin wd t) is first zero at
        // wd t = pi - atan(wd / (xi wn)).
        let zero = (std::f64::consts::PI - (wd / (xi * wn)).atan()) / wd;
        assert!(
            (first_zero.unwrap() - zero).abs() < 1e-3,
            "{first_zero:?} vs {zero}"
        );
    }

    #[test]
    fn ankle_torque_decelerates_a_too_fast_body() {
        // COM over the ankle, hip idle, body faster than desired: the torque must push the
        // COM backward (negative t_a), i.e. the ZMP moves ahead of the ankle.
        let t_a = ankle_velocity_law(
            &P,
            0.7,
            0.2,
            0.0,
            0.0,
            VelocityTarget { v: 0.0, a: 0.0 },
            0.1,
        );
        assert!(t_a < 0.0);
        assert!(zmp_of_torque(&P, t_a, 0.0, 0.0) > 0.0);
        // And in eq. 15 the resulting acceleration is (v_d - v) / dT.
        let xdd = (t_a - 0.0) / (P.mass * 0.7);
        assert!((xdd - (0.0 - 0.1) / 0.2).abs() < 1e-12);
    }

    #[test]
    fn torque_at_the_range_limits_puts_the_zmp_on_heel_and_toe() {
        for (xdd, zdd) in [(0.0, 0.0), (0.8, -0.3), (-1.2, 0.5)] {
            let (lo, hi) = ankle_torque_range(&P, -0.05, 0.06, xdd, zdd);
            assert!((zmp_of_torque(&P, lo, xdd, zdd) - 0.06).abs() < 1e-12);
            assert!((zmp_of_torque(&P, hi, xdd, zdd) + 0.05).abs() < 1e-12);
        }
    }

    #[test]
    fn on_a_measured_load_the_limits_still_put_the_zmp_on_heel_and_toe() {
        for (xdd, zdd, fz) in [(0.0, 0.0, 300.0), (0.8, -0.3, 60.0), (-1.2, 0.5, 900.0)] {
            let (lo, hi) = ankle_torque_range_on(&P, -0.05, 0.06, (xdd, zdd), fz);
            assert!((zmp_of_torque_on(&P, lo, (xdd, zdd), fz) - 0.06).abs() < 1e-12);
            assert!((zmp_of_torque_on(&P, hi, (xdd, zdd), fz) + 0.05).abs() < 1e-12);
            // With the model's load m (g + z'') the two forms agree.
            let m = P.mass * (P.g + zdd);
            let (a, b) = (
                ankle_torque_range(&P, -0.05, 0.06, xdd, zdd),
                ankle_torque_range_on(&P, -0.05, 0.06, (xdd, zdd), m),
            );
            assert!((a.0 - b.0).abs() < 1e-9 && (a.1 - b.1).abs() < 1e-9);
        }
        // A tenth of the load holds a tenth of the torque range.
        let full = ankle_torque_range_on(&P, -0.05, 0.06, (0.5, 0.0), 637.0);
        let tenth = ankle_torque_range_on(&P, -0.05, 0.06, (0.5, 0.0), 63.7);
        assert!(((full.1 - full.0) / (tenth.1 - tenth.0) - 10.0).abs() < 1e-9);
    }

    #[test]
    fn torque_of_zmp_inverts_eq_9() {
        for (zmp, xdd, zdd, fz) in [(0.03, 0.0, 0.0, 600.0), (-0.04, 0.8, -0.3, 90.0)] {
            let t = torque_of_zmp(&P, zmp, xdd, zdd);
            assert!((zmp_of_torque(&P, t, xdd, zdd) - zmp).abs() < 1e-12);
            let t = torque_of_zmp_on(&P, zmp, (xdd, zdd), fz);
            assert!((zmp_of_torque_on(&P, t, (xdd, zdd), fz) - zmp).abs() < 1e-12);
        }
    }

    #[test]
    fn a_too_fast_body_gets_its_foot_placed_further_ahead() {
        let neutral = foot_placement(0.1, 0.25, 0.1, 0.3, 0.3, 0.0);
        assert_eq!(neutral, 0.1, "no error: the neutral point x_sw = x_st");
        assert!(foot_placement(0.1, 0.25, 0.1, 0.4, 0.3, 0.0) > neutral);
        assert!(foot_placement(0.1, 0.25, 0.1, 0.2, 0.3, 0.0) < neutral);
        // Ahead of where it should be: also further ahead, to brake.
        assert!(foot_placement(0.1, 0.25, 0.1, 0.3, 0.3, 0.05) > neutral);
    }

    #[test]
    fn orbit_placement_lands_on_the_requested_energy() {
        let w = (9.81f64 / 0.7).sqrt();
        for (v, e) in [(0.5, 0.0), (0.3, -0.003), (-0.4, 0.0)] {
            let x_sw = orbit_placement(v, w, e);
            // After touchdown the COM is -x_sw from the new ankle.
            let after = crate::lipm::orbit_energy(v, -x_sw, 9.81, 0.7);
            assert!((after - e).abs() < 1e-12, "{v} {e}: {after}");
            assert_eq!(
                x_sw.signum(),
                v.signum(),
                "the foot goes where the body goes"
            );
        }
    }
}

//! Figure 12's walking session on the reduced model: the paper's laws alone (no MuJoCo, no
//! estimator, no swing leg, an exact state) walking a desired-velocity profile on the same
//! foot and ZMP limits as the robot. Where the whole robot misses Figure 12's displacement
//! target and the laws alone meet it, the gap is in the robot or its estimate; where the
//! laws miss it too, it is the laws and the profile (issue 38, "If targets still
//! conflict: why").

use serde::Serialize;

use crate::controller::Mode;
use crate::profile::Profile;

use super::{Reduced, ReducedLaws};

/// What the laws alone did over a session.
#[derive(Debug, Clone, Copy, Default, Serialize, PartialEq)]
pub struct SessionReport {
    /// Largest |x - x_d| over the session, x_d the profile's integral from the first
    /// support, m (Figure 12's "displacement tracking error about 0.1 m").
    pub displacement_error_max: f64,
    /// Share of the FIPM's ticks on which the ankle law's ZMP sits at a limit of the foot
    /// (eq. 16's clamp), 1 (0 for the IPM, whose ZMP is its ankle).
    pub zmp_at_limit: f64,
    /// Touchdowns.
    pub steps: u32,
}

/// The reduced model in `mode` walking `profile` for `duration` s at steps of `dt` s, from
/// rest over its first support (the swing foot at the top of its swing, as Figure 7's
/// episodes start).
pub fn walk(
    mode: Mode,
    laws: &ReducedLaws,
    profile: &Profile,
    dt: f64,
    duration: f64,
) -> SessionReport {
    let mut r = Reduced::new(0.0, 0.0, laws);
    let mut rep = SessionReport::default();
    let n = (duration / dt).round() as u64;
    let mut at_limit = 0u64;
    for i in 0..n {
        let t = i as f64 * dt;
        r.v_des = profile.at(t);
        let (p, touchdown) = r.control(mode, dt, laws);
        rep.steps += touchdown.is_some() as u32;
        // Eq. 16's clamp holds the ZMP exactly at a limit.
        at_limit += (mode == Mode::Fipm && (p <= laws.heel || p >= laws.toe)) as u64;
        r.integrate(p, dt, laws);
        r.x_des += r.v_des * dt;
        rep.displacement_error_max = rep.displacement_error_max.max(r.x_err().abs());
    }
    rep.zmp_at_limit = at_limit as f64 / n.max(1) as f64;
    rep
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::WalkConfig;

    fn laws(heel: f64, toe: f64) -> ReducedLaws {
        ReducedLaws {
            z0: 0.7,
            heel,
            toe,
            mass: 65.0,
            g: 9.81,
            walk: WalkConfig::default(),
        }
    }

    #[test]
    fn standing_still_the_laws_stay_where_they_stood() {
        let r = walk(
            Mode::Fipm,
            &laws(-0.085, 0.085),
            &Profile::zero(),
            1e-3,
            10.0,
        );
        assert!(r.displacement_error_max < 1e-9, "{r:?}");
        assert_eq!(r.zmp_at_limit, 0.0);
    }

    #[test]
    fn a_foot_too_short_for_the_profile_rides_its_limits_and_falls_behind() {
        // The same session on a long and on a very short foot: the short one's ankle law sits
        // on its clamp far more often, and the body tracks the profile worse.
        let s = Profile::paper_session();
        let long = walk(Mode::Fipm, &laws(-0.085, 0.085), &s, 1e-3, 40.0);
        let short = walk(Mode::Fipm, &laws(-0.01, 0.01), &s, 1e-3, 40.0);
        assert!(long.steps > 50, "{long:?}");
        assert!(
            short.zmp_at_limit > 2.0 * long.zmp_at_limit,
            "{long:?} {short:?}"
        );
        assert!(
            short.displacement_error_max > long.displacement_error_max,
            "{long:?} {short:?}"
        );
    }
}

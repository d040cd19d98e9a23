//! The walking controller's support phases and their transitions.
//!
//! ```text
//!   Start --first tick--> Single(L) --touchdown of R--> Single(R) --touchdown of L--> ...
//! ```
//! A touchdown is the swing foot's contact force above a threshold once the step is well
//! under way (so that the foot leaving the ground does not count). Within a single support,
//! the swing foot lifts at the eq. 26 speed for half a step period, then lowers at the same
//! speed until it touches ([`SwingStage`]).

use crate::robot::Side;

/// Share of the step period before which a swing foot's contact is not a touchdown.
pub const TOUCHDOWN_AFTER: f64 = 0.6;

/// Where the walking controller is in the gait.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum Phase {
    /// Before the first tick: nothing measured yet.
    Start,
    /// Single support.
    Single {
        /// The supporting foot.
        stance: Side,
        /// When this support began, s.
        since: f64,
        /// Swing ankle relative to the stance ankle when it lifted off, m.
        lift_x: f64,
    },
}

/// The two halves of a swing (eq. 25).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum SwingStage {
    /// Rising at the eq. 26 speed to the lift height.
    Lift,
    /// Coming down at the same speed until the foot touches.
    Lower,
}

impl Phase {
    /// The first support: on `stance`, the other foot `lift_x` from it, at time `t`.
    pub fn begin(stance: Side, lift_x: f64, t: f64) -> Self {
        Phase::Single {
            stance,
            since: t,
            lift_x,
        }
    }

    /// Whether the swing foot's contact force `swing_touch` (N) at time `t` is a touchdown,
    /// for a step `period` (s) and a contact `threshold` (N).
    pub fn touches_down(&self, t: f64, swing_touch: f64, period: f64, threshold: f64) -> bool {
        match *self {
            Phase::Start => false,
            Phase::Single { since, .. } => {
                t - since > TOUCHDOWN_AFTER * period && swing_touch > threshold
            }
        }
    }

    /// The support after a touchdown at `t` of a foot that landed `step_length` (m) ahead
    /// of the old stance ankle: the old stance foot becomes the swing foot, `-step_length`
    /// from the new one.
    pub fn exchange(self, t: f64, step_length: f64) -> Self {
        match self {
            Phase::Start => self,
            Phase::Single { stance, .. } => Phase::Single {
                stance: stance.other(),
                since: t,
                lift_x: -step_length,
            },
        }
    }

    /// The stage of the swing `tau` s into a step of `period` s.
    pub fn swing_stage(tau: f64, period: f64) -> SwingStage {
        if tau <= 0.5 * period {
            SwingStage::Lift
        } else {
            SwingStage::Lower
        }
    }
}

/// Eq. 25 as the paper words it, one tick of it: the swing foot height `z` (m) rises by `dz`
/// while the body moves toward the supporting point (x v < 0: COM `x` m from the stance ankle,
/// velocity `v`) until `lift_height`, and otherwise comes down by `dz`, to `floor` at the lowest.
/// With a finite `horizon` (s; the `rest_descent` reading: one step period), a body that at
/// its speed would not reach the support within it counts as at rest, not approaching, and
/// the foot comes down: on the pendulum's E = 0 line the body approaches its support for
/// ever, and eq. 25 alone would hold the foot up for ever. `f64::INFINITY`: eq. 25 alone.
pub fn phase_swing_height(
    z: f64,
    x: f64,
    v: f64,
    dz: f64,
    lift_height: f64,
    floor: f64,
    horizon: f64,
) -> f64 {
    if x * v < 0.0 && x.abs() < v.abs() * horizon {
        (z + dz).min(lift_height)
    } else {
        (z - dz).max(floor)
    }
}

/// The swing foot under eq. 25's phase timing, with the `lift_each_support` reading
/// (`walk.lift_each_support`): at the start of each support the foot first rises to z_sw0,
/// then follows [`phase_swing_height`]. Without the reading it follows eq. 25 from the start.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PhaseSwing {
    /// Height target above the ground the foot left, m.
    pub z: f64,
    /// In the first rise of this support.
    rising: bool,
    /// The target has been above the ground in this support.
    pub rose: bool,
    /// The target has reached z_sw0 in this support.
    pub risen: bool,
}

impl PhaseSwing {
    /// At the start of a support, the foot on the ground.
    pub fn start(lift_each_support: bool) -> Self {
        PhaseSwing {
            z: 0.0,
            rising: lift_each_support,
            rose: false,
            risen: false,
        }
    }

    /// At the top of a swing, under way (the reduced model's episodes start here).
    pub fn at_top(lift_height: f64) -> Self {
        PhaseSwing {
            z: lift_height,
            rising: false,
            rose: true,
            risen: true,
        }
    }

    /// One tick on: rise by `dz` (m) while in the first rise, else eq. 25 with the body at
    /// `x` (m from the stance ankle) moving at `v` (m/s) and `horizon` as
    /// [`phase_swing_height`] takes it; never below `floor`.
    pub fn advance(&mut self, x: f64, v: f64, dz: f64, lift_height: f64, floor: f64, horizon: f64) {
        if self.rising {
            self.z = (self.z + dz).min(lift_height);
            self.rising = self.z < lift_height;
        } else {
            self.z = phase_swing_height(self.z, x, v, dz, lift_height, floor, horizon);
        }
        self.rose |= self.z > 0.0;
        self.risen |= self.z >= lift_height;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_foot_still_on_the_ground_at_lift_off_is_not_a_touchdown() {
        let p = Phase::begin(Side::L, 0.0, 1.0);
        assert!(!p.touches_down(1.1, 500.0, 0.4, 100.0), "too early");
        assert!(!p.touches_down(1.3, 50.0, 0.4, 100.0), "too light");
        assert!(p.touches_down(1.3, 500.0, 0.4, 100.0));
        assert!(!Phase::Start.touches_down(9.0, 500.0, 0.4, 100.0));
    }

    #[test]
    fn with_the_lift_reading_a_foot_rises_first_even_when_the_body_moves_away() {
        // x v > 0 (moving away from the support): eq. 25 alone keeps the foot down; the
        // reading lifts it to z_sw0 first, then lowers it.
        let (dz, top) = (0.001, 0.04);
        let mut literal = PhaseSwing::start(false);
        let mut read = PhaseSwing::start(true);
        let inf = f64::INFINITY;
        for _ in 0..40 {
            literal.advance(0.01, 0.1, dz, top, -0.01, inf);
            read.advance(0.01, 0.1, dz, top, -0.01, inf);
        }
        assert!(literal.z < 0.0 && !literal.risen, "{literal:?}");
        assert!((read.z - top).abs() < 1e-12 && read.risen, "{read:?}");
        read.advance(0.01, 0.1, dz, top, -0.01, inf);
        assert!(read.z < top, "then eq. 25 lowers it: {read:?}");
        // Held at the top while the body approaches its support.
        let mut held = PhaseSwing::at_top(top);
        held.advance(-0.01, 0.1, dz, top, -0.01, inf);
        assert_eq!(held.z, top);
    }

    #[test]
    fn with_the_rest_reading_a_body_that_will_not_arrive_within_a_step_lets_the_foot_down() {
        let (dz, top, period) = (0.001, 0.04, 0.4);
        // 36 mm from the support, approaching at 8 mm/s (the paper preset after the
        // dumbbell): 4.5 s away. Eq. 25 alone holds the foot up; the reading lowers it.
        let (mut literal, mut read) = (PhaseSwing::at_top(top), PhaseSwing::at_top(top));
        for _ in 0..10 {
            literal.advance(0.036, -0.008, dz, top, -0.01, f64::INFINITY);
            read.advance(0.036, -0.008, dz, top, -0.01, period);
        }
        assert_eq!(literal.z, top);
        assert!((read.z - (top - 10.0 * dz)).abs() < 1e-12, "{read:?}");
        // A body that passes within the period holds it up under both: 50 mm at 0.3 m/s.
        let mut walking = PhaseSwing::at_top(top);
        walking.advance(-0.05, 0.3, dz, top, -0.01, period);
        assert_eq!(walking.z, top);
        // Moving away lowers it under both.
        walking.advance(0.05, 0.3, dz, top, -0.01, period);
        assert!(walking.z < top);
    }

    #[test]
    fn supports_alternate() {
        let p = Phase::begin(Side::L, 0.0, 0.0).exchange(0.4, 0.1);
        assert_eq!(
            p,
            Phase::Single {
                stance: Side::R,
                since: 0.4,
                lift_x: -0.1
            }
        );
        match p.exchange(0.8, 0.05) {
            Phase::Single { stance, .. } => assert_eq!(stance, Side::L),
            Phase::Start => panic!("a support never goes back to the start"),
        }
    }
}

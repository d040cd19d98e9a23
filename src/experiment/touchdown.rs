//! Ground-truth steps: the touchdowns MuJoCo's contact forces show and where each foot landed
//! by MuJoCo's positions, for every controller (what the controller reports of its own steps,
//! [`crate::controller::StepEvent`], is kept apart as the controller's).
//!
//! A step is a swing: a foot leaves the floor (its vertical ground reaction below
//! [`LIFT_LOAD`]), stays off it for at least [`MIN_SWING`], the other foot carries the robot
//! (above [`TOUCHDOWN_LOAD`]) at some tick meanwhile, and it lands: on the tick its vertical
//! ground reaction rises above [`TOUCHDOWN_LOAD`]. A foot off the floor only while the other
//! is off it too (both feet thrown up by an impact, a robot settling onto the floor) has not
//! stepped when it comes down again; nor has a foot that rolls on its heel or toe, which
//! keeps its contact.

use serde::{Deserialize, Serialize};

use crate::robot::Side;
use crate::sim::GroundTruth;

/// Vertical ground reaction above which a foot has landed, and above which the other foot
/// carries the robot when one lifts, N: the load of [`super::slip::SLIP_LOAD`], about 5 % of
/// the robot's weight.
pub const TOUCHDOWN_LOAD: f64 = super::slip::SLIP_LOAD;

/// Vertical ground reaction below which a foot is off the floor, N.
pub const LIFT_LOAD: f64 = 1.0;

/// Shortest time off the floor that counts as a swing, s: longer than a contact's chatter,
/// far shorter than any step.
pub const MIN_SWING: f64 = 0.02;

/// A touchdown by MuJoCo: when, which foot, and where it landed.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Touchdown {
    /// Time at the start of the tick whose contact forces first exceeded
    /// [`TOUCHDOWN_LOAD`], s.
    pub t: f64,
    /// The foot that landed.
    pub foot: Side,
    /// Placement: the landed ankle's world x minus the trunk COM's, m (the achieved x_sw;
    /// positive: the foot is ahead of the COM).
    pub placement: f64,
    /// The two-foot position error of the paper's Figure 14d: the placement minus the trunk
    /// COM's x relative to the other (stance) ankle, m (positive brakes).
    pub foot_error: f64,
    /// The landed ankle's world x minus the other ankle's, m.
    pub step_length: f64,
}

/// One foot's time off the floor.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq)]
struct Lift {
    /// When it left the floor, s.
    t: f64,
    /// Whether the other foot carried the robot at some tick since.
    swing: bool,
}

/// Watches both feet's contact forces, tick by tick.
#[derive(Debug, Clone, Default, Serialize, Deserialize, PartialEq)]
pub struct TouchdownDetector {
    /// Per foot: off the floor since, or on it (`None`).
    lifted: [Option<Lift>; 2],
}

impl TouchdownDetector {
    /// One tick of ground truth: the touchdowns on it (at most one a foot), left first.
    pub fn observe(&mut self, g: &GroundTruth) -> [Option<Touchdown>; 2] {
        let mut landed = [None, None];
        for s in Side::BOTH {
            let (i, o) = (s.index(), s.other().index());
            match self.lifted[i] {
                None if g.grf[i] < LIFT_LOAD => {
                    self.lifted[i] = Some(Lift {
                        t: g.t,
                        swing: g.grf[o] > TOUCHDOWN_LOAD,
                    });
                }
                Some(lift) if g.grf[i] > TOUCHDOWN_LOAD => {
                    self.lifted[i] = None;
                    if lift.swing && g.t - lift.t >= MIN_SWING {
                        let (a, b) = (g.ankle[i][0], g.ankle[o][0]);
                        landed[i] = Some(Touchdown {
                            t: g.t,
                            foot: s,
                            placement: a - g.x,
                            foot_error: (a - g.x) - (g.x - b),
                            step_length: a - b,
                        });
                    }
                }
                Some(ref mut lift) if g.grf[o] > TOUCHDOWN_LOAD => lift.swing = true,
                _ => {}
            }
        }
        landed
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn truth(t: f64, grf: [f64; 2]) -> GroundTruth {
        GroundTruth {
            t,
            x: 0.1,
            z: 0.0,
            pitch: 0.0,
            vx: 0.0,
            vz: 0.0,
            hip: [0.0; 2],
            q: [0.0; crate::robot::NJ],
            ankle: [[0.0, 0.07], [0.25, 0.07]],
            grf,
            grf_x: [0.0; 2],
            sole_x: [0.0; 2],
            cop_vx: [f64::NAN; 2],
            cop: [f64::NAN; 2],
            body_on_ground: false,
            torque_cmd: [0.0; crate::robot::NJ],
            torque_out: [0.0; crate::robot::NJ],
        }
    }

    fn run(loads: &[(f64, [f64; 2])]) -> Vec<Touchdown> {
        let mut d = TouchdownDetector::default();
        loads
            .iter()
            .flat_map(|&(t, grf)| d.observe(&truth(t, grf)).into_iter().flatten())
            .collect()
    }

    #[test]
    fn a_swing_lands_where_the_ankle_is() {
        // Both feet down, then the right lifts for 0.3 s while the left carries, and lands.
        let steps = run(&[
            (0.0, [300.0, 300.0]),
            (0.1, [600.0, 0.0]),
            (0.4, [550.0, 20.0]),
            (0.401, [500.0, 80.0]),
            (0.402, [400.0, 200.0]),
        ]);
        assert_eq!(steps.len(), 1, "{steps:?}");
        let s = steps[0];
        assert_eq!((s.t, s.foot), (0.401, Side::R));
        // Right ankle at 0.25, left at 0, trunk COM at 0.1.
        assert!((s.placement - 0.15).abs() < 1e-12);
        assert!((s.foot_error - 0.05).abs() < 1e-12);
        assert!((s.step_length - 0.25).abs() < 1e-12);
    }

    #[test]
    fn a_foot_thrown_up_with_the_other_or_off_for_a_moment_has_not_stepped() {
        // Both feet off together (an impact), then down: no step.
        assert!(run(&[(0.0, [0.0, 0.0]), (0.05, [300.0, 300.0])]).is_empty());
        // But a foot that lifted in a flight and landed after the other carried: a step.
        let steps = run(&[
            (0.0, [0.0, 0.0]),
            (0.05, [300.0, 0.0]),
            (0.3, [300.0, 300.0]),
        ]);
        assert_eq!(steps.len(), 1, "{steps:?}");
        assert_eq!(steps[0].foot, Side::R);
        // Off for 10 ms while the other carries: chatter, not a swing.
        assert!(run(&[(0.0, [600.0, 0.0]), (0.01, [300.0, 300.0])]).is_empty());
        // A foot rolling on its edge keeps some load: never off the floor.
        assert!(run(&[(0.0, [600.0, 5.0]), (0.3, [300.0, 300.0])]).is_empty());
    }
}

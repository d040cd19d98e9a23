//! The step metrics are MuJoCo's, not the controller's: the touchdowns come from the contact
//! forces the trace logs, the same for a controller that reports its steps and for one that
//! reports none, and the controller's own report is kept apart (`ctrl_*`).

mod common;

use fipm::config::Config;
use fipm::controller::{Command, Controller, ControllerView, Mode, StepEvent};
use fipm::experiment::metrics::WalkMetrics;
use fipm::experiment::registry::built_in;
use fipm::experiment::scenario::{self, Built, RunOptions, Scenario};
use fipm::experiment::touchdown::{LIFT_LOAD, MIN_SWING, TOUCHDOWN_LOAD};
use fipm::profile::Profile;
use fipm::robot::{RobotParams, SensorSnapshot};

/// The FIPM, with its touchdown reports thrown away: it walks exactly as the FIPM does and
/// says nothing of its steps.
struct Silent(Box<dyn Controller>);

impl Controller for Silent {
    fn tick(&mut self, s: &SensorSnapshot) -> Command {
        self.0.tick(s)
    }
    fn view(&self) -> ControllerView {
        self.0.view()
    }
    fn take_step(&mut self) -> Option<StepEvent> {
        self.0.take_step();
        None
    }
}

/// The touchdowns in a trace's `grf_l`, `grf_r` columns (N, to 0.1 N), by the rule
/// `fipm::experiment::touchdown` documents, written again here from its words: (t, foot 0/1).
fn touchdowns_in_trace(dir: &std::path::Path) -> Vec<(f64, usize)> {
    let t = common::floats(dir, "trace.csv", "t");
    let grf = [
        common::floats(dir, "trace.csv", "grf_l"),
        common::floats(dir, "trace.csv", "grf_r"),
    ];
    // Per foot: off the floor since (s), and whether the other carried meanwhile.
    let mut off: [Option<(f64, bool)>; 2] = [None, None];
    let mut found = Vec::new();
    for k in 0..t.len() {
        for i in 0..2 {
            let other_carries = grf[1 - i][k] > TOUCHDOWN_LOAD;
            match off[i].as_mut() {
                None if grf[i][k] < LIFT_LOAD => off[i] = Some((t[k], other_carries)),
                None => {}
                Some(&mut (since, carried)) if grf[i][k] > TOUCHDOWN_LOAD => {
                    off[i] = None;
                    if carried && t[k] - since >= MIN_SWING {
                        found.push((t[k], i));
                    }
                }
                Some(lift) => lift.1 |= other_carries,
            }
        }
    }
    found
}

#[test]
fn the_steps_are_the_touchdowns_mujoco_shows_for_a_controller_that_reports_none() {
    // The FIPM on the trunk COM as its pendulum point (eq. 31, the paper's), the point
    // MuJoCo's placements are measured from.
    let sets = [
        "sim.duration=12".to_string(),
        "walk.pendulum_point=trunk_com".to_string(),
    ];
    let cfg = Config::load(None, &sets).unwrap();
    let profile = Profile::paper_session();
    let run = |name: &str, silent: bool| -> (WalkMetrics, std::path::PathBuf) {
        let dir = common::out(name);
        let options = RunOptions {
            out: Some(&dir),
            profile: Some(profile.clone()),
            ..RunOptions::default()
        };
        let make =
            |robot: &RobotParams, cfg: &Config, profile: &Profile| -> anyhow::Result<Built> {
                let b = built_in(Mode::Fipm, robot, cfg, profile);
                Ok(if silent {
                    Built {
                        controller: Box::new(Silent(b.controller)),
                        ..b
                    }
                } else {
                    b
                })
            };
        let s = scenario::run(Scenario::WALK, name, make, &cfg, options)
            .unwrap()
            .into_walk()
            .unwrap();
        assert!(!s.fell, "{name}: {:?}", s.fall_reason);
        (s.metrics, dir)
    };
    let (fipm, dir) = run("td-fipm", false);
    let (silent, silent_dir) = run("td-silent", true);

    // MuJoCo's touchdowns, recounted from the contact forces in the trace.
    let seen = touchdowns_in_trace(&dir);
    assert!(seen.len() >= 20, "{seen:?}");
    assert_eq!(fipm.steps, seen.len() as u64);
    // Each touchdown the FIPM reported (its touch sensors, its own threshold) is one of
    // them: the same foot, within 20 ms (a tenth of a swing).
    let (t, foot) = (
        common::floats(&dir, "steps.csv", "t"),
        std::fs::read_to_string(dir.join("steps.csv")).unwrap(),
    );
    let feet: Vec<usize> = foot
        .lines()
        .skip(1)
        .map(|l| usize::from(l.split(',').nth(1) == Some("R")))
        .collect();
    assert_eq!(fipm.ctrl_steps, t.len() as u64);
    assert_eq!(t.len(), seen.len(), "{t:?} against {seen:?}");
    for ((tc, fc), (tm, fm)) in t.iter().zip(&feet).zip(&seen) {
        assert!(
            fc == fm && (tc - tm).abs() <= 0.020,
            "{tc} {fc} against {tm} {fm}"
        );
    }

    // The controller that says nothing of its steps walks the same walk: the same step
    // metrics, to the bit, and no `ctrl_*` of its steps.
    assert_eq!(touchdowns_in_trace(&silent_dir), seen);
    assert_eq!(silent.steps, fipm.steps);
    assert_eq!(
        (silent.x_sw_min, silent.x_sw_max, silent.foot_error_max_abs),
        (fipm.x_sw_min, fipm.x_sw_max, fipm.foot_error_max_abs)
    );
    assert_eq!(silent.velocity_error_rms, fipm.velocity_error_rms);
    assert!(fipm.velocity_error_rms.is_some());
    assert_eq!(silent.ctrl_steps, 0);
    assert_eq!(
        (silent.ctrl_x_sw_cmd_min, silent.ctrl_foot_error_max_abs),
        (None, None)
    );

    // Where the feet landed by MuJoCo against where the FIPM measured them, from its own
    // joint estimates and kinematics: the largest two-foot error agrees within 5 mm.
    let (truth, own) = (
        fipm.foot_error_max_abs.unwrap(),
        fipm.ctrl_foot_error_max_abs.unwrap(),
    );
    assert!(
        (truth - own).abs() < 0.005,
        "MuJoCo {truth} m, FIPM {own} m"
    );
    std::fs::remove_dir_all(dir).unwrap();
    std::fs::remove_dir_all(silent_dir).unwrap();
}

//! The robot's own sole (`[robot]`, issue 38): a key that changes the robot as MuJoCo and
//! the controller both see it, not model error. Checked on what each of them uses: the
//! controller's support region read from the edited model, MuJoCo's foot box, and where the
//! floor's contact forces put the centre of pressure in a walk.

mod common;

use fipm::config::Config;
use fipm::controller::Support;
use fipm::experiment::observe::{Observer, Tick};
use fipm::experiment::scenario::Scenario;
use fipm::mujoco::{Model, kind};
use fipm::profile::Profile;
use fipm::robot::RobotParams;

/// Lowest and highest centre of pressure of a loaded stance foot (over 200 N, 20 ms after a
/// support change) relative to its ankle, by MuJoCo's contact forces, m.
#[derive(Default)]
struct CopRange {
    since: f64,
    last: Option<Support>,
    lo: f64,
    hi: f64,
}

impl Observer for CopRange {
    fn observe(&mut self, tick: &Tick) {
        let g = tick.truth;
        if self.last != Some(tick.view.support) {
            self.last = Some(tick.view.support);
            self.since = g.t;
        }
        let Support::Single(side) = tick.view.support else {
            return;
        };
        let i = side.index();
        if g.t - self.since > 0.02 && g.grf[i] > 200.0 && g.cop[i].is_finite() {
            self.lo = self.lo.min(g.cop[i]);
            self.hi = self.hi.max(g.cop[i]);
        }
    }
}

/// The first 12 s of the paper's session (standing, then 0.3 m/s) on the FIPM: the CoP range
/// of its stance feet.
fn walk_cop(model: &Model, cfg: &Config) -> CopRange {
    let mut probe = CopRange::default();
    let o = common::run_on(
        Scenario::WALK,
        "fipm",
        model,
        cfg,
        Some(Profile::paper_session()),
        None,
        Some(&mut probe),
    );
    let s = o.into_walk().unwrap();
    assert!(!s.fell, "{:?}", s.fall_reason);
    probe
}

#[test]
fn the_sole_robot_sets_is_the_one_mujoco_and_the_controller_use() {
    let file = common::model_path("biped.xml");
    let sets = |extra: &[&str]| {
        let mut s = common::sets(extra);
        s.push("sim.duration=12".into());
        Config::load(None, &s).unwrap()
    };
    let (cfg0, cfg) = (
        sets(&[]),
        sets(&["robot.heel_scale=0.6", "robot.toe_scale=0.5"]),
    );
    let nominal = Scenario::WALK.prepare_model(&file, &cfg0).unwrap();
    let edited = Scenario::WALK.prepare_model(&file, &cfg).unwrap();
    let (p0, p) = (
        RobotParams::from_model(&nominal).unwrap(),
        RobotParams::from_model(&edited).unwrap(),
    );
    // The controller's support region is the edited sole's.
    assert!(
        (p.heel - 0.6 * p0.heel).abs() < 1e-12,
        "{} {}",
        p.heel,
        p0.heel
    );
    assert!((p.toe - 0.5 * p0.toe).abs() < 1e-12, "{} {}", p.toe, p0.toe);
    // MuJoCo's foot box spans it: half its length from heel to toe.
    for (m, r) in [(&nominal, &p0), (&edited, &p)] {
        let g = m.index_of(m.id::<kind::Geom>("foot_L").unwrap()).unwrap();
        let half = m.geom_size_of(g)[0];
        assert!(
            (2.0 * half - (r.toe - r.heel)).abs() < 1e-12,
            "half {half}, {r:?}"
        );
    }
    // And the floor carries the edited foot where it is: in the same walk its loaded CoP
    // stays on the edited sole, where the file's foot puts it beyond that sole's ends.
    let (c0, c) = (walk_cop(&nominal, &cfg0), walk_cop(&edited, &cfg));
    eprintln!(
        "CoP: file's foot {:.4}..{:.4} m, edited {:.4}..{:.4} m (sole {:.4}..{:.4})",
        c0.lo, c0.hi, c.lo, c.hi, p.heel, p.toe
    );
    assert!(c.lo >= p.heel - 1e-3 && c.hi <= p.toe + 1e-3);
    assert!(c0.lo < p.heel - 5e-3 || c0.hi > p.toe + 5e-3);
}

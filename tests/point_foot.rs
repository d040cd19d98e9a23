//! The IPM is a point foot (issue 40): its ankles are limp (`walk.limp_ankles`, its mode's
//! own value), so the stance foot carries no moment the controller did not ask for, and it
//! asks for none. Observed in MuJoCo: the delivered ankle torque and the ground's moment
//! about the stance ankle from the contact forces, against the same run on the passive
//! ankle (the ablation's variant).

mod common;

use fipm::config::Config;
use fipm::controller::{Mode, Support};
use fipm::experiment::metrics::WalkMetrics;
use fipm::experiment::observe::{Observer, Tick};
use fipm::experiment::scenario::Scenario;
use fipm::profile::Profile;
use fipm::robot::RobotParams;

/// RMS of the ground's moment about the stance ankle over single-support ticks with the
/// stance foot loaded over 200 N and flat (its CoP inside the sole, 20 ms after a support
/// change), N m. The contact force (Fx, Fz) acts at the CoP, `cop` ahead of the ankle and
/// H below it: moment cop Fz + H Fx. On a foot at rest with no ankle moment it is the foot's
/// own weight's, m_foot g d (d its COM's offset from the ankle, ~0.1 N m here).
struct AnkleMoment {
    h: f64,
    sole: (f64, f64),
    since: f64,
    last: Option<Support>,
    sum_sq: f64,
    n: usize,
}

impl Observer for AnkleMoment {
    fn observe(&mut self, tick: &Tick) {
        let g = tick.truth;
        let support = tick.view.support;
        if self.last != Some(support) {
            self.last = Some(support);
            self.since = g.t;
        }
        let Support::Single(side) = support else {
            return;
        };
        let i = side.index();
        let (cop, fz, fx) = (g.cop[i], g.grf[i], g.grf_x[i]);
        let inside = cop > self.sole.0 + 0.005 && cop < self.sole.1 - 0.005;
        if g.t - self.since > 0.02 && fz > 200.0 && inside {
            self.sum_sq += (cop * fz + self.h * fx).powi(2);
            self.n += 1;
        }
    }
}

#[test]
fn the_ipms_stance_foot_carries_no_moment() {
    let model = fipm::mujoco::Model::from_xml(common::model_path("biped.xml")).unwrap();
    let robot = RobotParams::from_model(&model).unwrap();
    let run = |sets: &[&str]| -> (WalkMetrics, f64) {
        // The paper's session up to 12 s: standing, then walking at 0.3 m/s.
        let mut s = common::sets(sets);
        s.push("sim.duration=12".into());
        let cfg = Config::load(None, &s).unwrap();
        let mut probe = AnkleMoment {
            h: robot.foot_height,
            sole: (robot.heel, robot.toe),
            since: 0.0,
            last: None,
            sum_sq: 0.0,
            n: 0,
        };
        let o = common::run_on(
            Scenario::WALK,
            Mode::Ipm.label(),
            &model,
            &cfg,
            Some(Profile::paper_session()),
            None,
            Some(&mut probe),
        );
        let summary = o.into_walk().unwrap();
        assert!(!summary.fell, "{sets:?}: {:?}", summary.fall_reason);
        assert!(probe.n > 2000, "{} ticks", probe.n);
        (summary.metrics, (probe.sum_sq / probe.n as f64).sqrt())
    };
    let (point, point_moment) = run(&[]);
    let (passive, passive_moment) = run(&["walk.limp_ankles=false"]);
    // The IPM asks no stance torque on either foot...
    assert_eq!(point.ankle_torque_rms, Some(0.0), "{point:?}");
    assert_eq!(passive.ankle_torque_rms, Some(0.0), "{passive:?}");
    // ... MuJoCo's ankle cylinder (its actuator force x arm, against the 0 asked) delivers
    // almost none on the limp ankle, where the passive one's leakage resists the ankle's
    // turning...
    let delivered = point.ankle_torque_error_rms.unwrap();
    let leak = passive.ankle_torque_error_rms.unwrap();
    assert!(
        delivered < 0.1 * leak,
        "limp {delivered} N m, passive {leak} N m"
    );
    // ... and the floor, by MuJoCo's contact forces, puts no moment on the limp foot but its
    // own weight's: the CoP is where a pivot's is, -H Fx / Fz from the ankle.
    assert!(
        point_moment < 0.5 && point_moment < 0.2 * passive_moment,
        "ground moment about the ankle rms: limp {point_moment} N m, passive {passive_moment} N m"
    );
}

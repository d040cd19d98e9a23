//! The anti-disturbance tests on short runs (Figures 13-15): FIPM targets, IPM comparison.

use std::path::PathBuf;

use fipm::controller::Mode;
use fipm::experiment::disturbance::{DisturbanceReport, DumbbellSummary, Recovery};
use fipm::experiment::metrics::WalkMetrics;
use fipm::experiment::runner::Summary;
use fipm::experiment::scenario::Scenario;
use fipm::profile::Profile;

const PROFILES: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/profiles");

mod common;
use common::{floats, run};

fn recovery(s: &Summary<WalkMetrics>) -> &Recovery {
    s.disturbance.recovery().expect("a disturbance acted")
}

fn dumbbell_report(s: &Summary<WalkMetrics>) -> &DumbbellSummary {
    match &s.disturbance {
        DisturbanceReport::Dumbbell(d) => d,
        other => panic!("not a dumbbell report: {other:?}"),
    }
}

fn dumbbell(mode: Mode, extra: &[&str], name: &str) -> (Summary<WalkMetrics>, PathBuf) {
    let mut sets = vec!["sim.duration=7.5".to_string()];
    sets.extend(extra.iter().map(|s| s.to_string()));
    run(Scenario::DUMBBELL, mode, Profile::zero(), &sets, name)
}

#[test]
fn dumbbell_pushes_the_fipm_back_and_it_returns() {
    let (s, dir) = dumbbell(Mode::Fipm, &[], "dumbbell");
    assert!(!s.fell, "{:?}", s.fall_reason);
    let d = dumbbell_report(&s);
    let impact = d.first_contact_time.expect("the dumbbell hits");
    let impulse = d.first_impulse_on_robot_x.unwrap();
    assert!(impulse < -5.0, "a real, backward impact: {impulse} N s");
    // Pushed backward...
    let (t, x) = (
        floats(&dir, "trace.csv", "t"),
        floats(&dir, "trace.csv", "x"),
    );
    let x0 = recovery(&s).x_at.unwrap();
    let lowest = t
        .iter()
        .zip(&x)
        .filter(|(t, _)| **t > impact && **t < impact + 1.5)
        .map(|(_, x)| x - x0)
        .fold(0.0, f64::min);
    assert!(lowest < -0.02, "carried back only {lowest} m");
    // ...and back within 0.05 m within 5 s.
    let back = recovery(&s).back_within_5cm_after.expect("comes back");
    assert!(back < 5.0, "back after {back} s");
    // Stance centre of pressure inside the foot (the model's heel and toe), plus 1 mm for a
    // rolled foot whose edge sits a little ahead of its flat position.
    let model = fipm::mujoco::Model::from_xml(common::model_path("dumbbell.xml")).unwrap();
    let robot = fipm::robot::RobotParams::from_model(&model).unwrap();
    let (zmp, cmd) = (
        (s.metrics.zmp_min, s.metrics.zmp_max),
        (
            s.metrics.ctrl_zmp_cmd_min.unwrap(),
            s.metrics.ctrl_zmp_cmd_max.unwrap(),
        ),
    );
    assert!(
        zmp.0 >= robot.heel - 1e-3 && zmp.1 <= robot.toe + 1e-3,
        "CoP {zmp:?}, foot {} .. {} m",
        robot.heel,
        robot.toe
    );
    // The ZMP of eq. 9 on the controller's data (the quantity of the paper's Figure 14c,
    // which swings +-50 mm there) inside the foot less its margin: the estimate agrees with
    // the clamp it was built from.
    let [lo, hi] = s.metrics.zmp_limits;
    assert!(
        cmd.0 >= lo - 1e-9 && cmd.1 <= hi + 1e-9,
        "eq. 9 ZMP {cmd:?}"
    );
    // Two-foot position error: large at the impact, then near the ZMP's size again. (The
    // paper has it larger than the ZMP's range: the swing foot takes greater action than the
    // stance foot. With the fitted robot's 200 mm foot the ankle's range, 85 mm, is larger
    // than the two-foot error's peak: models/README.md, "Foot".)
    let (peak, late) = foot_error_peak_and_late(&dir, impact);
    assert!(late < 0.03, "late two-foot error {late}");
    // Its size: more than the capture step of the velocity the impact gave, dv / w with
    // dv = impulse / mass and w = sqrt(g / z) for the pendulum height z the controller uses
    // (45 mm), and below the issue's 150 mm. Not the paper's ~100 mm (the issue's 70-150 mm
    // window): our defaults measure 55 mm (`fipm run dumbbell`). The 72 mm they measured
    // before `walk.ballistic_flight` came from the impact lifting both feet for 43 ms, after
    // which the kinematics from the re-landed stance foot read -0.40 m/s against the body's
    // -0.17 m/s; the paper preset (kinematics throughout) misses the window too.
    let z = floats(&dir, "trace.csv", "z_st")[t.iter().position(|&u| u >= impact).unwrap()];
    let capture = impulse.abs() / robot.mass / (robot.g / z).sqrt();
    assert!(
        peak > capture && peak <= 0.15,
        "two-foot error {peak} m, capture step {capture} m"
    );
    std::fs::remove_dir_all(dir).unwrap();
}

/// The largest |two-foot error| within 1.5 s after the impact and after 3.5 s, m.
fn foot_error_peak_and_late(dir: &std::path::Path, impact: f64) -> (f64, f64) {
    let (st, fe) = (
        floats(dir, "steps.csv", "t"),
        floats(dir, "steps.csv", "foot_error"),
    );
    let largest = |keep: &dyn Fn(f64) -> bool| {
        st.iter()
            .zip(&fe)
            .filter(|(t, _)| keep(**t))
            .map(|(_, e)| e.abs())
            .fold(0.0, f64::max)
    };
    (
        largest(&|t| t > impact && t < impact + 1.5),
        largest(&|t| t > impact + 3.5),
    )
}

#[test]
fn dumbbell_variations_hold() {
    // Lighter, heavier and higher than the paper's 10 kg at 30 deg: back within 5 cm within
    // 5 s, no fall. Every one lifts both feet at the impact (10 kg: 43 ms); without
    // `walk.ballistic_flight` (the kinematics from the lifted foot) the 14 kg one took
    // 8.2 s and the 45 deg one fell.
    for (i, extra) in [
        ["dumbbell.angle_deg=20"],
        ["dumbbell.angle_deg=40"],
        ["dumbbell.angle_deg=45"],
        ["dumbbell.mass=5"],
        ["dumbbell.mass=12"],
        ["dumbbell.mass=14"],
    ]
    .iter()
    .enumerate()
    {
        let (s, dir) = dumbbell(Mode::Fipm, extra, &format!("var{i}"));
        assert!(!s.fell, "{extra:?}: {:?}", s.fall_reason);
        let back = recovery(&s).back_within_5cm_after;
        assert!(
            back.is_some_and(|b| b < 5.0),
            "{extra:?}: back after {back:?}"
        );
        std::fs::remove_dir_all(dir).unwrap();
    }
}

/// The largest |vx_est - vx| (m/s) from the first tick after `after` at which MuJoCo's ground
/// reaction is zero on both feet to 0.1 s after the last such tick (every flight and what
/// lies between them), and how many ticks were in flight.
fn estimate_error_through_flight(dir: &std::path::Path, after: f64) -> (f64, usize) {
    let t = floats(dir, "trace.csv", "t");
    let (l, r) = (
        floats(dir, "trace.csv", "grf_l"),
        floats(dir, "trace.csv", "grf_r"),
    );
    let (v, v_est) = (
        floats(dir, "trace.csv", "vx"),
        floats(dir, "trace.csv", "vx_est"),
    );
    let flight: Vec<usize> = (0..t.len())
        .filter(|&i| t[i] > after && l[i] == 0.0 && r[i] == 0.0)
        .collect();
    let (Some(&first), Some(&last)) = (flight.first(), flight.last()) else {
        panic!(
            "{}: no tick with both feet off the ground after {after} s",
            dir.display()
        );
    };
    let worst = (first..t.len())
        .take_while(|&i| t[i] <= t[last] + 0.1)
        .map(|i| (v_est[i] - v[i]).abs())
        .fold(0.0, f64::max);
    (worst, flight.len())
}

#[test]
fn in_flight_the_velocity_estimate_follows_the_body_not_the_lifted_foot() {
    // A 14 kg dumbbell lifts both feet for about 60 ms. With `walk.ballistic_flight` (the
    // default) the estimate holds through it and re-anchors where the foot lands: within
    // 0.2 m/s of the trunk's velocity as MuJoCo computes it (measured 0.15; the estimate is
    // of the whole robot's COM, whose velocity differs from the trunk's by the legs' swing).
    // Kinematics from the lifted stance foot (the paper's eq. 31 throughout) read the legs'
    // swing as speed: measured 1.1 m/s off, and that robot is not back within 5 cm in 5 s.
    let (on, on_dir) = dumbbell(Mode::Fipm, &["dumbbell.mass=14"], "flight-on");
    let (off, off_dir) = dumbbell(
        Mode::Fipm,
        &["dumbbell.mass=14", "walk.ballistic_flight=false"],
        "flight-off",
    );
    let impact = dumbbell_report(&on).first_contact_time.unwrap();
    let (e_on, n_on) = estimate_error_through_flight(&on_dir, impact);
    let (e_off, n_off) = estimate_error_through_flight(&off_dir, impact);
    assert!(
        n_on >= 20 && n_off >= 20,
        "flights of {n_on} and {n_off} ticks"
    );
    assert!(e_on < 0.2, "with ballistic_flight: {e_on} m/s off");
    assert!(
        e_off > 0.5,
        "kinematics from the lifted foot: {e_off} m/s off"
    );
    assert!(recovery(&on).back_within_5cm_after.is_some_and(|b| b < 5.0));
    assert!(
        !recovery(&off)
            .back_within_5cm_after
            .is_some_and(|b| b < 5.0),
        "{:?}",
        recovery(&off).back_within_5cm_after
    );
    std::fs::remove_dir_all(on_dir).unwrap();
    std::fs::remove_dir_all(off_dir).unwrap();
}

#[test]
fn the_ipm_ends_further_from_where_it_stood_after_the_same_dumbbell() {
    // How far each is carried depends on the phase of its gait the dumbbell meets and on
    // the restitution, and over the reading's range neither is always carried further: a
    // sharp blow is over before the ankle acts. What the
    // FIPM's ankle and eq. 24's integral do and the IPM's free pivot cannot is bring the body
    // back where it stood (Figure 14 (a); the IPM "cannot stay stopped", Figure 7 (a)).
    let (f, fd) = dumbbell(Mode::Fipm, &[], "cmp-fipm");
    let (i, id) = dumbbell(Mode::Ipm, &[], "cmp-ipm");
    let off = |s: &Summary<WalkMetrics>| recovery(s).final_offset;
    assert!(!f.fell, "{:?}", f.fall_reason);
    assert!(
        i.fell || off(&i) > off(&f),
        "IPM {} m off vs FIPM {} m off",
        off(&i),
        off(&f)
    );
    std::fs::remove_dir_all(fd).unwrap();
    std::fs::remove_dir_all(id).unwrap();
}

#[test]
fn pushes_of_150_n_forward_and_backward_at_three_phases() {
    // The robot steps at 2.5 Hz with touchdowns near 0.4 s multiples: early, middle and late
    // stance of the step that starts at 2.0 s.
    for force in [150.0, -150.0] {
        for time in [2.03, 2.17, 2.32] {
            let sets = [
                "sim.duration=8".to_string(),
                format!("push.force={force}"),
                format!("push.time={time}"),
            ];
            let (s, dir) = run(
                Scenario::PUSH,
                Mode::Fipm,
                Profile::zero(),
                &sets,
                &format!("push{force}-{time}"),
            );
            assert!(!s.fell, "{force} N at {time} s: {:?}", s.fall_reason);
            let speed = s.metrics.final_speed.expect("steps in the last 2 s");
            assert!(speed < 0.03, "{force} N at {time} s: still moving {speed}");
            std::fs::remove_dir_all(dir).unwrap();
        }
    }
}

#[test]
fn a_kick_on_the_calf_is_no_fall() {
    let (s, dir) = run(
        Scenario::KICK,
        Mode::Fipm,
        Profile::zero(),
        &["sim.duration=5".into()],
        "kick",
    );
    assert!(!s.fell, "{:?}", s.fall_reason);
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn snow_and_stones_twenty_seconds_stepping_and_walking() {
    let onto = Profile::from_csv(format!("{PROFILES}/onto-stones-then-step.csv").as_ref()).unwrap();
    let walk = Profile::from_csv(format!("{PROFILES}/walk-0.3.csv").as_ref()).unwrap();
    for kind in [Scenario::SNOW, Scenario::STONES] {
        for (name, p, dur) in [("step", onto.clone(), 25.0), ("walk", walk.clone(), 22.0)] {
            let (s, dir) = run(
                kind,
                Mode::Fipm,
                p,
                &[format!("sim.duration={dur}")],
                &format!("{kind:?}-{name}"),
            );
            assert!(
                !s.fell,
                "{kind:?} {name}: {:?} at {:?}",
                s.fall_reason, s.fall_time
            );
            std::fs::remove_dir_all(dir).unwrap();
        }
    }
}

#[test]
fn a_dumbbell_resized_at_run_time_moves_as_one_compiled_at_that_size() {
    // models/dumbbell.xml edited to 5 kg, against the 10 kg file resized by the scenario:
    // the same --set, so the same physics only if MuJoCo's derived constants follow the edit.
    let models = common::model_path("");
    let dir = common::out("dumbbell-5kg-model");
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::copy(models.join("robot.xml"), dir.join("robot.xml")).unwrap();
    let xml = std::fs::read_to_string(models.join("dumbbell.xml")).unwrap();
    let edited = xml.replace(r#"mass="10""#, r#"mass="5""#);
    assert_ne!(xml, edited, "the dumbbell's mass is written as mass=\"10\"");
    std::fs::write(dir.join("dumbbell.xml"), edited).unwrap();
    let sets = ["sim.duration=4".to_string(), "dumbbell.mass=5".to_string()];
    let cfg = fipm::config::Config::load(None, &sets).unwrap();
    let trace = |path: &std::path::Path, name: &str| {
        let model = Scenario::DUMBBELL.prepare_model(path, &cfg).unwrap();
        let out = common::out(name);
        common::run_on(
            Scenario::DUMBBELL,
            "fipm",
            &model,
            &cfg,
            Some(Profile::zero()),
            Some(&out),
            None,
        );
        let bytes = std::fs::read(out.join("trace.csv")).unwrap();
        std::fs::remove_dir_all(out).unwrap();
        bytes
    };
    let compiled = trace(&dir.join("dumbbell.xml"), "dumbbell-5kg-compiled");
    let edited = trace(&models.join("dumbbell.xml"), "dumbbell-5kg-edited");
    assert!(compiled == edited, "the resized dumbbell moves differently");
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn ground_truth_sees_the_feet_on_every_surface() {
    // The trace's ground reaction and CoP come from MuJoCo's contacts of the feet with any
    // ground geom: on the floor, on snow (the floor, softer) and on the stones alike, a
    // loaded tick has its force and its CoP inside the foot, and over the run the ground
    // carries the robot's weight on average (the trunk starts and ends at rest vertically).
    let walk = Profile::from_csv(format!("{PROFILES}/walk-0.3.csv").as_ref()).unwrap();
    let model = fipm::mujoco::Model::from_xml(common::model_path("biped.xml")).unwrap();
    let robot = fipm::robot::RobotParams::from_model(&model).unwrap();
    for kind in [Scenario::WALK, Scenario::SNOW, Scenario::STONES] {
        let (s, dir) = run(
            kind,
            Mode::Fipm,
            walk.clone(),
            &["sim.duration=10".into()],
            &format!("truth-{kind:?}"),
        );
        assert!(!s.fell, "{kind:?}: {:?}", s.fall_reason);
        let col = |n: &str| floats(&dir, "trace.csv", n);
        let (grf_l, grf_r, zmp) = (col("grf_l"), col("grf_r"), col("zmp"));
        std::fs::remove_dir_all(dir).unwrap();
        let n = zmp.len();
        let unloaded = (0..n).filter(|&i| grf_l[i] + grf_r[i] < 1.0).count();
        let no_cop = zmp.iter().filter(|z| !z.is_finite()).count();
        // Both feet off the ground on a few ticks is real on stones (a foot landing on an
        // edge bounces: 95 of 10 000 ticks); the ground truth that saw only the floor missed
        // the feet on 7 353.
        assert!(
            unloaded * 50 < n && no_cop * 50 < n,
            "{kind:?}: {unloaded} of {n} ticks with no ground force, {no_cop} with no CoP"
        );
        let weight = robot.mass * robot.g;
        let mean = (0..n).map(|i| grf_l[i] + grf_r[i]).sum::<f64>() / n as f64;
        assert!(
            (mean / weight - 1.0).abs() < 0.05,
            "{kind:?}: mean ground force {mean} N against the weight {weight} N"
        );
        // A foot rolled by theta onto its toe puts the toe's edge H sin(theta) ahead of its
        // flat position: allow up to 0.05 rad of roll (3.5 mm).
        let roll = robot.foot_height * 0.05f64.sin();
        let outside = zmp
            .iter()
            .filter(|z| z.is_finite() && !(robot.heel - roll..=robot.toe + roll).contains(*z))
            .count();
        let worst = zmp
            .iter()
            .filter(|z| z.is_finite())
            .fold(0.0f64, |a, z| a.max(z.abs()));
        assert!(
            outside == 0,
            "{kind:?}: CoP outside the foot on {outside} ticks, worst {worst} m"
        );
    }
}

/// Figure 14's metrics (the return, the ZMP after the impact, the two-foot error at the
/// impact) are what the run's own files show: recomputed here from trace.csv (MuJoCo's
/// trunk COM, the controller's zmp_cmd) and steps.csv (its touchdowns), on our defaults,
/// whose commanded ZMP rides its limits after the impact.
#[test]
fn figure_14s_metrics_are_what_the_trace_shows() {
    let (s, dir) = dumbbell(Mode::Fipm, &["sim.duration=20"], "fig14-metrics");
    assert!(!s.fell);
    let r = recovery(&s);
    let (t0, x0) = (r.t.unwrap(), r.x_at.unwrap());
    let (t, x, zmp) = (
        floats(&dir, "trace.csv", "t"),
        floats(&dir, "trace.csv", "x"),
        floats(&dir, "trace.csv", "zmp_cmd"),
    );
    let (st, err) = (
        floats(&dir, "steps.csv", "t"),
        floats(&dir, "steps.csv", "foot_error"),
    );
    std::fs::remove_dir_all(&dir).unwrap();
    let back = t
        .iter()
        .zip(&x)
        .filter(|(t, _)| **t >= t0 + 8.0 - 1e-9)
        .map(|(_, x)| (x - x0).abs())
        .fold(0.0, f64::max);
    // trace.csv rounds x to 0.01 mm.
    let got = r.offset_after_8s_max.unwrap();
    assert!(
        (got - back).abs() < 2e-5,
        "offset after 8 s {got} m, trace {back} m"
    );
    let mut after: Vec<f64> = t
        .iter()
        .zip(&zmp)
        .filter(|(t, _)| **t >= t0 - 1e-9)
        .map(|(_, z)| z.abs())
        .collect();
    after.sort_by(f64::total_cmp);
    let p99 = after[((0.99 * after.len() as f64).ceil() as usize).max(1) - 1];
    let m = &s.metrics;
    let got = m.ctrl_zmp_cmd_p99_after_disturbance.unwrap();
    // The metric is a histogram's bin edge (0.05 mm) over unrounded values.
    assert!(
        got >= p99 - 1e-4 && got <= p99 + 1.5e-4,
        "ZMP p99 {got} m, trace {p99} m"
    );
    let first = st
        .iter()
        .zip(&err)
        .find(|(t, _)| **t >= t0 - 1e-9)
        .map(|(_, e)| e.abs())
        .unwrap();
    let got = m.ctrl_foot_error_first_after_disturbance.unwrap();
    assert!(
        (got - first).abs() < 1e-5,
        "first error after {got} m, steps {first} m"
    );
    let before = st
        .iter()
        .zip(&err)
        .filter(|(t, _)| **t < t0 - 1e-9)
        .map(|(_, e)| e.abs())
        .fold(0.0, f64::max);
    let got = m.ctrl_foot_error_max_abs_before_disturbance.unwrap();
    assert!(
        (got - before).abs() < 1e-5,
        "error before {got} m, steps {before} m"
    );
    // On our defaults the commanded ZMP spends more than 1 % of the time after the impact
    // beyond 50 mm (its limits are the foot less the margin), where before the impact the
    // two-foot error stayed within the ZMP's size (Figure 14 (d)).
    assert!(m.ctrl_zmp_cmd_p99_after_disturbance.unwrap() > 0.05);
    assert!(before < 0.05, "error before the impact {before} m");
}

#[test]
fn the_dumbbell_bounces_off_the_trunk_with_the_restitution_asked_for() {
    // MuJoCo's velocities as the dumbbell meets the trunk and as they part (the summary's
    // restitution_measured), against the restitution set through the contact's
    // spring-damper: a reading, so the value MuJoCo gives must be the one stated.
    let (mut impulses, mut speed, mut mass) = (Vec::new(), 0.0, 0.0);
    for e in [0.2, 0.5, 0.8] {
        let (s, _) = dumbbell(
            Mode::Fipm,
            &["sim.duration=2.4", &format!("dumbbell.restitution={e}")],
            &format!("dumbbell-restitution-{e}"),
        );
        let d = dumbbell_report(&s);
        let measured = d.restitution_measured.expect("one contact that ended");
        assert!(
            (measured - e).abs() < 0.03,
            "asked {e}, MuJoCo gave {measured}"
        );
        impulses.push(-d.first_impulse_on_robot_x.unwrap());
        speed = d.impact_speed.unwrap();
        mass = d.config.mass;
    }
    // A bouncier dumbbell gives the robot more of its momentum, and never more than the
    // (1 + e) m v of a mass bouncing off an immovable wall.
    let p = mass * speed;
    for (e, j) in [0.2, 0.5, 0.8].iter().zip(&impulses) {
        assert!(*j < (1.0 + e) * p, "e {e}: impulse {j} N s");
    }
    assert!(impulses.windows(2).all(|w| w[1] > w[0]), "{impulses:?}");
}

#[test]
fn a_dumbbell_contact_too_short_for_the_step_is_refused() {
    let cfg = fipm::config::Config::load(None, &["dumbbell.contact_time=0.002".into()]).unwrap();
    let err = Scenario::DUMBBELL
        .prepare_model(&common::model_path("dumbbell.xml"), &cfg)
        .err()
        .expect("refused");
    let msg = format!("{err:#}");
    assert!(
        msg.contains("dumbbell.contact_time = 0.002") && msg.contains("at least 0.005"),
        "{msg}"
    );
}

#[test]
fn the_dumbbell_file_carries_the_defaults_contact() {
    // models/dumbbell.xml's pairs hold what the scenario sets for the default [dumbbell], so
    // the file alone (mujoco-simulate) behaves as a default run.
    let path = common::model_path("dumbbell.xml");
    let file = fipm::mujoco::Model::from_xml(&path).unwrap();
    let cfg = fipm::config::Config::default();
    let set = Scenario::DUMBBELL.prepare_model(&path, &cfg).unwrap();
    assert!(!file.pair_solref().is_empty());
    for (a, b) in file.pair_solref().iter().zip(set.pair_solref()) {
        assert!((a - b).abs() < 1e-3 * b.abs(), "file {a}, scenario {b}");
    }
    assert_eq!(file.pair_solimp(), set.pair_solimp());
}

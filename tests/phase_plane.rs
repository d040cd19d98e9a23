//! The reduced model of Figures 6-7: analytic checks and the paper's numbers.

use fipm::config::Config;
use fipm::controller::Mode;
use fipm::experiment::figure7;
use fipm::lipm::{omega, orbit_energy, step as lipm_step};
use fipm::mujoco::Model;
use fipm::reduced::{PhaseConfig, SharedLaws, ankle_alone_recovers};
use fipm::robot::RobotParams;

const MODEL: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/models/biped.xml");

fn shared() -> SharedLaws {
    let m = Model::from_xml(MODEL).unwrap();
    SharedLaws::from_walk(
        &Config::default().walk,
        &RobotParams::from_model(&m).unwrap(),
    )
}

#[test]
fn passive_orbit_energy_is_conserved() {
    let w = omega(9.81, 0.7);
    for (x0, v0, p) in [(-0.1, 0.3, 0.0), (0.05, -0.1, 0.02), (0.0, 0.08, -0.03)] {
        let e0 = orbit_energy(v0, x0 - p, 9.81, 0.7);
        let (mut x, mut v) = (x0, v0);
        for _ in 0..2000 {
            (x, v) = lipm_step(x, v, p, w, 1e-3);
        }
        let e = orbit_energy(v, x - p, 9.81, 0.7);
        assert!((e - e0).abs() <= 1e-6 * e0.abs().max(1e-3), "{e0} -> {e}");
    }
}

#[test]
fn a_push_raises_the_energy_by_v_dv_plus_half_dv_squared() {
    let cfg = PhaseConfig::default();
    let (_, reports) = figure7::simulate(Mode::Ipm, &cfg, &shared());
    let a = &reports[0];
    assert_eq!(a.name, "A");
    // Pushed on the E = 0 line at the trigger speed v: E = v dv + dv^2 / 2.
    let (v, dv) = (cfg.trigger_speed, cfg.a_dv);
    assert!(
        (a.energy_after - (v * dv + dv * dv / 2.0)).abs() < 2e-3,
        "{}",
        a.energy_after
    );
}

#[test]
fn the_ankle_alone_recovers_when_the_capture_point_is_inside_the_foot() {
    let cfg = PhaseConfig::default();
    let s = shared();
    let w = omega(s.g, cfg.z0);
    let mut inside = 0;
    for i in 0..=20 {
        for j in 0..=20 {
            let x = -0.1 + 0.2 * i as f64 / 20.0;
            let v = -0.4 + 0.8 * j as f64 / 20.0;
            let c = x + v / w;
            if c > s.heel + 0.002 && c < s.toe - 0.002 && x > -0.1 && x < 0.1 {
                inside += 1;
                assert!(
                    ankle_alone_recovers(x, v, &cfg, &s, 4.0),
                    "x {x} v {v} capture {c}"
                );
            } else if c < s.heel - 0.002 || c > s.toe + 0.002 {
                assert!(
                    !ankle_alone_recovers(x, v, &cfg, &s, 4.0),
                    "x {x} v {v} capture {c}"
                );
            }
        }
    }
    assert!(inside > 20);
}

#[test]
fn figure_7_numbers() {
    let cfg = PhaseConfig::default();
    let s = shared();
    let (_, ipm) = figure7::simulate(Mode::Ipm, &cfg, &s);
    let (_, fipm) = figure7::simulate(Mode::Fipm, &cfg, &s);
    for reports in [&ipm, &fipm] {
        let names: Vec<_> = reports.iter().map(|r| r.name).collect();
        assert_eq!(names, ["A", "F", "O"]);
        assert!((reports[0].energy_after - 0.1).abs() <= 0.02);
        assert!((reports[1].energy_after - 0.03).abs() <= 0.006);
    }
    let (a, f, o) = (&fipm[0], &fipm[1], &fipm[2]);
    // A: the ZMP shift takes E to 0.035-0.065, then it coasts there until the touchdown.
    assert!(
        a.energy_after_zmp > 0.035 && a.energy_after_zmp < 0.065,
        "{}",
        a.energy_after_zmp
    );
    let before = a.energy_before_touchdown.unwrap();
    assert!((before - a.energy_after_zmp).abs() < 0.005);
    assert!(a.steps >= 1);
    // F: the ankle alone, no step, |E| < 0.003 within 1 s.
    assert_eq!(f.steps, 0);
    assert!(f.energy_zero_after.unwrap() < 1.0);
    // O: from rest over the support, E = dv^2 / 2; the FIPM comes to rest within 2 s.
    assert!(
        (o.energy_after - 0.003).abs() <= 0.001,
        "{}",
        o.energy_after
    );
    assert_eq!(o.steps, 0);
    assert!(o.rest_after.unwrap() < 2.0);
    // The IPM cannot stop: it keeps stepping after O and travels back and forth.
    let io = &ipm[2];
    assert!(io.steps >= 4, "{}", io.steps);
    assert!(!io.settled);
    assert!(io.excursion > 0.1, "{}", io.excursion);
    // Measured as a cycle over whole steps in the window's second half: still stepping at the
    // swing time, with a real amplitude.
    let c = io.cycle.expect("the IPM still steps late after O");
    assert!(c.steps >= 4, "{c:?}");
    assert!((c.period - cfg.swing_time).abs() < 2.0 * cfg.dt, "{c:?}");
    assert!(c.x_peak_to_peak > 0.01, "{c:?}");
    // The FIPM, at rest after O, has no cycle.
    assert!(o.cycle.is_none());
}

#[test]
fn the_whole_robot_under_the_figure_7_pushes() {
    // The same velocity changes applied to the robot in MuJoCo while it steps in place.
    let cfg = Config::default();
    let model = Model::from_xml(MODEL).unwrap();
    let robot = RobotParams::from_model(&model).unwrap();
    let dir = std::env::temp_dir().join(format!("fipm-phase-mujoco-{}", std::process::id()));
    let reports = fipm::experiment::figure7_mujoco::run(&model, &cfg, &robot, &dir).unwrap();
    assert_eq!(reports.len(), 6);
    for push in ["A", "F", "O"] {
        let get = |m: &str| {
            reports
                .iter()
                .find(|r| r.push == push && r.model == m)
                .unwrap()
        };
        let (ipm, fipm) = (get("ipm"), get("fipm"));
        assert!(!ipm.fell && !fipm.fell, "{push}");
        // The foot is what the paper claims: the FIPM robot is carried less far.
        assert!(
            fipm.excursion[0] < ipm.excursion[0],
            "{push}: FIPM {} vs IPM {}",
            fipm.excursion[0],
            ipm.excursion[0]
        );
    }
    std::fs::remove_dir_all(dir).unwrap();
}

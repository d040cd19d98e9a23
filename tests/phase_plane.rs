//! The reduced model of Figures 6-7: analytic checks and the paper's numbers.

use fipm::commands::figure7;
use fipm::config::Config;
use fipm::controller::Mode;
use fipm::lipm::{omega, orbit_energy, step as lipm_step};
use fipm::mujoco::Model;
use fipm::reduced::{Reduced, ReducedLaws};
use fipm::robot::RobotParams;

const MODEL: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/models/biped.xml");

/// The reduced model's laws on the robot `cfg` makes of the model file (its `[robot]` sole
/// too, as the `reduced` scenario's run reads it).
fn laws(cfg: &Config) -> ReducedLaws {
    let m = fipm::experiment::scenario::Scenario::REDUCED
        .prepare_model(std::path::Path::new(MODEL), cfg)
        .unwrap();
    ReducedLaws::new(&cfg.walk, &RobotParams::from_model(&m).unwrap())
}

fn paper() -> Config {
    Config::load(None, &["preset=paper".into()]).unwrap()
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
    let cfg = Config::default();
    let (_, reports) = figure7::simulate(Mode::Ipm, &cfg.phase, &laws(&cfg));
    let a = &reports[0];
    assert_eq!(a.name, "A");
    // Pushed on the E = 0 line at the trigger speed v: E = v dv + dv^2 / 2.
    let (v, dv) = (cfg.phase.trigger_speed, cfg.phase.a_dv);
    assert!(
        (a.energy_after - (v * dv + dv * dv / 2.0)).abs() < 1e-9,
        "{}",
        a.energy_after
    );
}

#[test]
fn unsaturated_eq_22_stops_the_body_one_response_time_of_travel_on() {
    // With v_d = 0 and no position gain, eq. 15 under eq. 22 is x'' = -v / dT: v decays with
    // time constant dT and the body stops at x0 + v0 dT, wherever that is (gravity cancelled).
    let cfg = paper();
    let l = laws(&cfg);
    let dt_r = cfg.walk.ankle_dt;
    for (x0, v0) in [(0.0, 0.05), (-0.03, 0.08), (0.02, -0.06)] {
        let mut r = Reduced::new(x0, v0, &l);
        for _ in 0..6000 {
            let p = r.stance_zmp(Mode::Fipm, &l);
            assert!(p > l.heel && p < l.toe, "{x0} {v0}: saturated at {p}");
            r.integrate(p, 1e-3, &l);
        }
        assert!(r.v.abs() < 1e-6, "{}", r.v);
        // Within one tick of travel: the ZMP is held over each 1 ms tick.
        assert!(
            (r.x - (x0 + v0 * dt_r)).abs() < v0.abs() * 1e-3,
            "{x0} {v0}: {}",
            r.x
        );
    }
}

/// Whether the reduced FIPM, from (x, v) over its first support with its swing foot held up
/// (no step), comes to rest (|v| < 1 mm/s) within `horizon` s with the COM over the foot.
/// Here, not in the library: only these tests ask it, and the reduced model's public steps
/// (`Reduced::stance_zmp`, `integrate`) are all it needs.
fn ankle_alone_recovers(x: f64, v: f64, laws_: &ReducedLaws, dt: f64, horizon: f64) -> bool {
    let mut r = Reduced::new(x, v, laws_);
    for _ in 0..(horizon / dt) as usize {
        let p = r.stance_zmp(Mode::Fipm, laws_);
        r.integrate(p, dt, laws_);
        if r.x.abs() > 1.0 {
            return false;
        }
    }
    r.v.abs() < 1e-3 && r.x > laws_.heel && r.x < laws_.toe
}

/// Over a grid of states on the first support, whether the ankle alone (no step) recovers,
/// with the capture point x + v / w of each.
fn recoveries(cfg: &Config) -> Vec<(f64, f64, f64, bool)> {
    let s = laws(cfg);
    let mut out = Vec::new();
    for i in 0..=20 {
        for j in 0..=20 {
            let x = -0.04 + 0.08 * i as f64 / 20.0;
            let v = -0.4 + 0.8 * j as f64 / 20.0;
            let c = x + v / s.omega();
            out.push((x, v, c, ankle_alone_recovers(x, v, &s, 1e-3, 6.0)));
        }
    }
    out
}

#[test]
fn with_dt_below_one_over_w_the_ankle_alone_recovers_every_capture_point_inside_the_foot() {
    // Unsaturated, eq. 22 moves the capture point c = x + v / w at c' = v (1 - 1 / (w dT)):
    // backwards for dT < 1 / w, so every state with c inside the foot is recovered; saturated
    // at the toe, c' = w (c - toe) < 0 as well. The default dT (0.2 s) is below 1 / w.
    for dt in [Config::default().walk.ankle_dt, 0.15] {
        let mut cfg = paper();
        cfg.walk.ankle_dt = dt;
        let s = laws(&cfg);
        assert!(cfg.walk.ankle_dt < 1.0 / s.omega());
        let mut inside = 0;
        for (x, v, c, ok) in recoveries(&cfg) {
            if c > s.heel + 0.002 && c < s.toe - 0.002 {
                inside += 1;
                assert!(ok, "dT {dt}: x {x} v {v} capture {c}");
            } else if c < s.heel - 0.002 || c > s.toe + 0.002 {
                assert!(!ok, "dT {dt}: x {x} v {v} capture {c}");
            }
        }
        assert!(inside > 20);
    }
}

#[test]
fn with_dt_above_one_over_w_the_ankle_wastes_part_of_the_foot() {
    // dT = 0.3 s (our default before the force loop) > 1 / w = 0.267 s: unsaturated, eq. 22
    // pushes the capture point forward as the body moves, so some states the foot could hold
    // are lost; none outside is ever recovered.
    for mut cfg in [Config::default(), paper()] {
        cfg.walk.ankle_dt = 0.3;
        let s = laws(&cfg);
        assert!(cfg.walk.ankle_dt > 1.0 / s.omega());
        let all = recoveries(&cfg);
        let lost = all
            .iter()
            .filter(|(_, _, c, ok)| !ok && *c > s.heel + 0.002 && *c < s.toe - 0.002)
            .count();
        assert!(lost > 0);
        for (x, v, c, ok) in all {
            assert!(
                !ok || (c > s.heel - 0.002 && c < s.toe + 0.002),
                "x {x} v {v} capture {c}"
            );
        }
    }
}

#[test]
fn figure_7_numbers_under_the_papers_laws() {
    // Each mode at its own [walk] values, as `fipm phase-plane` runs it.
    let cfg = paper();
    let ipm_cfg = cfg.for_mode("ipm").unwrap();
    let s = laws(&cfg);
    let (_, ipm) = figure7::simulate(Mode::Ipm, &ipm_cfg.phase, &laws(&ipm_cfg));
    let (_, fipm) = figure7::simulate(Mode::Fipm, &cfg.phase, &s);
    for reports in [&ipm, &fipm] {
        let names: Vec<_> = reports.iter().map(|r| r.name).collect();
        assert_eq!(names, ["A", "F", "O"]);
    }
    let (a, f, o) = (&fipm[0], &fipm[1], &fipm[2]);
    // A: the ZMP jumps to the toe's limit and E about it is the pendulum's energy about
    // that point. The paper's 0.05 (where the body then coasts to the touchdown) is this
    // energy for a ZMP limit of 47 mm (a 124 mm foot with our 15 mm margin); the fitted
    // robot's 200 mm foot takes E below 0 at once, and the ankle's demand comes back
    // inside the limit before the touchdown (models/README.md, "Foot").
    assert!((a.energy_after - 0.1).abs() < 0.002);
    let inputs = figure7::PhaseInputs::of(&cfg.phase, s.omega());
    let [x, v] = inputs.start[0];
    let at_toe = orbit_energy(v + inputs.dv[0], x - s.toe, s.g, s.z0);
    assert!(
        (a.energy_after_zmp - at_toe).abs() < 0.003,
        "{} against {at_toe} about the toe limit {}",
        a.energy_after_zmp,
        s.toe
    );
    assert!(a.energy_before_touchdown.is_some(), "{a:?}");
    // F: the ankle alone balances it before any touchdown (the paper's G -> H), and the
    // first touchdown finds it on E = 0 already.
    assert!(f.energy_before_touchdown.unwrap().abs() < 0.003, "{f:?}");
    assert!(f.rest_after.unwrap() < 2.0, "{f:?}");
    // O: the FIPM is at rest within 2 s.
    assert!(o.rest_after.unwrap() < 2.0, "{o:?}");
    // At rest it steps in place (the rest_descent reading: a body that will not reach its
    // support within a step lets the foot down, so each step ends), on the spot: the late
    // cycle moves the body by less than 0.1 mm.
    for r in [f, o] {
        let c = r.cycle.as_ref().expect("stepping in place at rest");
        assert!(c.x_peak_to_peak < 1e-4, "{r:?}");
    }
    // The IPM pushed at O from rest over its support: E = dv^2 / 2, and it never stops.
    let io = &ipm[2];
    assert!((io.energy_after - 0.003).abs() <= 0.001, "{io:?}");
    for r in &ipm {
        assert!(r.rest_after.is_none(), "{r:?}");
        // With the lift_each_support and rest_descent readings each step is a full rise
        // and descent, so the IPM steps every 0.40-0.47 s: 3 or 4 whole steps in the
        // measured window.
        let c = r
            .cycle
            .as_ref()
            .expect("the IPM still steps late in the episode");
        assert!(c.steps >= 3 && c.x_peak_to_peak > 0.01, "{r:?}");
    }
}

#[test]
fn the_capture_point_neutral_lets_the_reduced_ipm_stop() {
    // Our default eq. 24 neutral point (the orbit of v_d: the capture point at v_d = 0) puts
    // each touchdown on E = 0, so the point-foot model, reading its state exactly, comes to
    // rest, which the paper says the IPM cannot; the mirror neutral (the paper's) keeps it
    // stepping (previous test).
    let cfg = Config::default();
    let (_, ipm) = figure7::simulate(Mode::Ipm, &cfg.phase, &laws(&cfg));
    for r in &ipm {
        assert!(r.rest_after.is_some_and(|t| t < 3.5), "{r:?}");
        assert!(r.final_offset.abs() < 0.01, "{r:?}");
    }
}

#[test]
fn the_whole_robot_under_the_figure_7_pushes() {
    // The same velocity changes applied to the robot in MuJoCo, each from the paper's state.
    let cfg = Config::default();
    let model = Model::from_xml(MODEL).unwrap();
    let robot = RobotParams::from_model(&model).unwrap();
    let dir = std::env::temp_dir().join(format!("fipm-phase-mujoco-{}", std::process::id()));
    let reports = fipm::commands::figure7_mujoco::run(&model, &cfg, &robot, &dir).unwrap();
    assert_eq!(reports.len(), 6);
    for push in ["A", "F", "O"] {
        let get = |m: &str| {
            reports
                .iter()
                .find(|r| r.push == push && r.mode == m)
                .unwrap()
        };
        let (ipm, fipm) = (get("ipm"), get("fipm"));
        for r in [ipm, fipm] {
            let [x, v] = r.before_push;
            if push == "O" {
                // The paper's O: at rest over the support, as the controller saw it.
                assert_eq!(r.paper_state, [0.0, 0.0]);
                assert!(
                    x.abs() < 0.005 && v.abs() < 0.01,
                    "{push} {}: {x} m, {v} m/s",
                    r.mode
                );
            } else {
                // The paper's A and F: moving at trigger_speed towards the support on E = 0,
                // reached (as near as the robot comes) during a walk told to stop: pushed
                // while behind its support and moving towards it.
                let speed = cfg.phase.trigger_speed;
                let w = (robot.g / cfg.walk.z0).sqrt();
                assert!((r.paper_state[0] + speed / w).abs() < 1e-6 && r.paper_state[1] == speed);
                assert!(x < 0.0 && v > 0.0, "{push} {}: {x} m, {v} m/s", r.mode);
                assert!(
                    r.push_time > 4.0,
                    "{push} {}: pushed at {} s, before the stop",
                    r.mode,
                    r.push_time
                );
            }
        }
        assert!(!fipm.fell, "{push}");
        // The pendulum's scaled distance of a start from the paper's state.
        let off = |r: &fipm::commands::figure7_mujoco::Comparison| {
            let w = (robot.g / cfg.walk.z0).sqrt();
            let [x, v] = r.before_push;
            (w * (x - r.paper_state[0])).hypot(v - r.paper_state[1])
        };
        // Each from the paper's state as near as its own walk comes (its own step
        // frequency and gains: the distance below, in the pendulum's scaled units, is in
        // the failure message).
        // The foot is what the paper claims: the FIPM robot is carried less far.
        assert!(
            fipm.excursion[0] < ipm.excursion[0],
            "{push}: FIPM {} vs IPM {} (from {} and {} of the paper's state)",
            fipm.excursion[0],
            ipm.excursion[0],
            off(fipm),
            off(ipm)
        );
    }
    // A's larger velocity change leaves more energy than F's, from the same state, by
    // MuJoCo's state (A lifts the stance foot, and the controller's flight estimate does
    // not see a push until a foot is down: `energy_after` may not say it).
    for m in ["ipm", "fipm"] {
        let e = |p: &str| {
            reports
                .iter()
                .find(|r| r.push == p && r.mode == m)
                .unwrap()
                .energy_after_truth
        };
        assert!(e("A") > e("F"), "{m}: A {} F {}", e("A"), e("F"));
    }
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn the_reduced_scenario_is_figure_7s_pushes_in_one_mode_and_a_study_scores_it() {
    use fipm::experiment::scenario::{RunMetrics, RunOptions, Scenario, run_named};
    let cfg = paper();
    for mode in Mode::BOTH {
        let own = cfg.for_mode(mode.label()).unwrap();
        let (_, reports) = figure7::simulate(mode, &own.phase, &laws(&own));
        let s = run_named(
            Scenario::REDUCED,
            Some(mode.label()),
            &cfg,
            RunOptions::default(),
        )
        .unwrap();
        let RunMetrics::Reduced(m) = &s.metrics else {
            panic!("not the reduced model's metrics: {:?}", s.metrics)
        };
        for (r, p) in reports.iter().zip(&m.pushes) {
            assert_eq!(
                p.energy_before_touchdown, r.energy_before_touchdown,
                "{mode} {}",
                r.name
            );
            assert_eq!(p.rest_after, r.rest_after, "{mode} {}", r.name);
            assert_eq!(p.steps, r.steps, "{mode} {}", r.name);
            assert_eq!(p.cycle_x_peak_to_peak, r.cycle.map(|c| c.x_peak_to_peak));
        }
        // The pushes' sizes are inputs, apart from the results.
        let v = serde_json::to_value(&s).unwrap();
        let sized = v["disturbance"]["sized_for"][0].as_f64().unwrap();
        assert!((sized - reports[0].energy_after).abs() < 1e-9, "{sized}");
        assert!(v["metrics"]["a_energy_after"].is_null());
    }
    // A study runs it and reports its metrics by name, as any scenario's.
    let d = std::env::temp_dir().join(format!("fipm-reduced-study-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    let file = d.join("s.toml");
    std::fs::write(
        &file,
        "scenario = \"reduced\"\npreset = \"paper\"\nmodes = [\"fipm\"]\n[grid]\n\"walk.zmp_margin\" = [0.015, 0.045]\n",
    )
    .unwrap();
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_fipm"))
        .args(["study", "run", file.to_str().unwrap(), "--out"])
        .arg(d.join("out"))
        .env(
            "FIPM_MODELS",
            concat!(env!("CARGO_MANIFEST_DIR"), "/models"),
        )
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let mut r = csv::Reader::from_path(d.join("out/results.csv")).unwrap();
    let h = r.headers().unwrap().clone();
    let col = h
        .iter()
        .position(|c| c == "a_energy_before_touchdown")
        .unwrap();
    let margin = h.iter().position(|c| c == "walk.zmp_margin").unwrap();
    for row in r.records() {
        let row = row.unwrap();
        let m: f64 = row[margin].parse().unwrap();
        let sets = [format!("walk.zmp_margin={m}")];
        let cfg = Config::load(None, &["preset=paper".into(), sets[0].clone()]).unwrap();
        let (_, reports) = figure7::simulate(
            Mode::Fipm,
            &cfg.phase,
            &laws(&cfg.for_mode("fipm").unwrap()),
        );
        let want = reports[0].energy_before_touchdown.unwrap();
        let got: f64 = row[col].parse().unwrap();
        assert!(
            (got - want).abs() <= 1e-5 * want.abs().max(1e-3),
            "margin {m}: {got} vs {want}"
        );
    }
    // A larger margin is a shorter foot: the ankle absorbs less of A before the step.
    std::fs::remove_dir_all(d).unwrap();
}

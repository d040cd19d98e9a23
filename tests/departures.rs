//! The paper preset and each departure from the paper as a switch: what they set, and that
//! the controller really runs the law they name.

mod common;

use fipm::config::{Config, DEPARTURES, Preset, READINGS, departures_on, readings_on};
use fipm::controller::Mode;
use fipm::experiment::perturb;
use fipm::experiment::scenario::Scenario;
use fipm::mujoco::{Model, kind};
use fipm::profile::Profile;

#[test]
fn the_paper_preset_switches_every_departure_off_and_later_keys_still_win() {
    let ours = Config::default();
    assert!(
        departures_on(&ours).iter().all(|d| d.1),
        "{:?}",
        departures_on(&ours)
    );
    let paper = Config::load(None, &common::sets(&["preset=paper"])).unwrap();
    assert_eq!(paper.preset, Preset::Paper);
    assert!(
        departures_on(&paper).iter().all(|d| !d.1),
        "{:?}",
        departures_on(&paper)
    );
    assert_eq!(paper.walk.position_gain, 0.0);
    assert!(!paper.walk.stance_foot_level);
    // Every reading on in the paper preset.
    assert!(
        readings_on(&paper).iter().all(|r| r.1),
        "{:?}",
        readings_on(&paper)
    );
    assert!(paper.walk.lift_each_support && paper.walk.swing_foot_level);
    // A file naming the preset: the preset first, then the file's own keys.
    let path = std::env::temp_dir().join(format!("fipm-preset-{}.toml", std::process::id()));
    std::fs::write(
        &path,
        "preset = \"paper\"\n[walk]\nstance_foot_level = true\n",
    )
    .unwrap();
    let mixed = Config::load(Some(&path), &[]).unwrap();
    std::fs::remove_file(&path).unwrap();
    assert_eq!(mixed.preset, Preset::Paper);
    assert!(mixed.walk.stance_foot_level);
    let on: Vec<_> = departures_on(&mixed)
        .into_iter()
        .filter(|d| d.1)
        .map(|d| d.0)
        .collect();
    assert_eq!(on, vec!["foot_levelling"]);
    // Each departure alone.
    for d in DEPARTURES {
        let s: Vec<String> = d.paper.iter().map(|(k, v)| format!("{k}={v}")).collect();
        let c = Config::load(None, &s).unwrap();
        let off: Vec<_> = departures_on(&c)
            .into_iter()
            .filter(|x| !x.1)
            .map(|x| x.0)
            .collect();
        assert_eq!(off, vec![d.name]);
    }
    // Each reading switched off alone, from the paper preset.
    for r in READINGS {
        let mut s = common::sets(&["preset=paper"]);
        s.extend(r.off.iter().map(|(k, v)| format!("{k}={v}")));
        let c = Config::load(None, &s).unwrap();
        let off: Vec<_> = readings_on(&c)
            .into_iter()
            .filter(|x| !x.1)
            .map(|x| x.0)
            .collect();
        assert_eq!(off, vec![r.name]);
        assert!(departures_on(&c).iter().all(|d| !d.1), "{}", r.name);
    }
    let e = Config::load(None, &common::sets(&["preset=papr"]))
        .unwrap_err()
        .to_string();
    assert!(e.contains("unknown preset") && e.contains("paper"), "{e}");
}

#[test]
fn the_trunk_com_pendulum_is_the_trunk_com_of_eq_31() {
    // Standing at z0 = 0.70 m the trunk COM is 0.70 m above the ankle; the whole robot's COM
    // is lower (the legs carry a quarter of the mass). The trace's z_st is the controller's.
    let z_st = |extra: &[&str]| {
        let mut s = common::sets(&["sim.duration=0.01"]);
        s.extend(common::sets(extra));
        let (_, dir) = common::run(
            Scenario::STEP,
            Mode::Fipm,
            Profile::zero(),
            &s,
            &format!("pend-{}", extra.len()),
        );
        let z = common::floats(&dir, "trace.csv", "z_st")[0];
        std::fs::remove_dir_all(dir).unwrap();
        z
    };
    let trunk = z_st(&["walk.pendulum_point=trunk_com"]);
    let robot = z_st(&[]);
    assert!((trunk - 0.70).abs() < 1e-3, "{trunk}");
    assert!(
        robot < trunk - 0.08,
        "whole-robot COM {robot} m, trunk {trunk} m"
    );
}

#[test]
fn phase_triggered_swing_is_not_the_clock() {
    // Eq. 25's timing replaces the clock: stepping in place, the feet land at other times.
    // (That the height follows the phase is in `Fipm::advance_swing`; this checks the switch
    // reaches the robot.)
    let run = |extra: &[&str]| {
        // Eq. 25's phases last longer than the clock's period near rest: 8 s for steps.
        let mut s = common::sets(&["sim.duration=8"]);
        s.extend(common::sets(extra));
        let (summary, dir) = common::run(
            Scenario::STEP,
            Mode::Fipm,
            Profile::zero(),
            &s,
            &format!("swing-{}", extra.len()),
        );
        let t = common::floats(&dir, "steps.csv", "t");
        std::fs::remove_dir_all(dir).unwrap();
        (summary, t)
    };
    let (_, clock) = run(&[]);
    let (_, phase) = run(&["walk.swing_timing=phase"]);
    assert!(!phase.is_empty(), "it steps");
    assert_ne!(
        clock.first(),
        phase.first(),
        "clock {clock:?}, phase {phase:?}"
    );
}

#[test]
fn a_limp_ankle_has_no_passive_damping_in_the_simulated_model() {
    let nominal = Model::from_xml(common::model_path("biped.xml")).unwrap();
    let cfg = Config::load(None, &common::sets(&["model.ankle_passive_scale=0"])).unwrap();
    let m = perturb::physics_model(&nominal, &cfg.model)
        .unwrap()
        .unwrap();
    let nbias = 10; // mjNBIAS in MuJoCo 2.2
    for (joint, limp) in [
        ("ankle_L", true),
        ("ankle_R", true),
        ("hip_L", false),
        ("knee_R", false),
    ] {
        let j = m.index_of(m.id::<kind::Joint>(joint).unwrap()).unwrap();
        let a = m.index_of(m.id::<kind::Actuator>(joint).unwrap()).unwrap();
        let dof = m.jnt_dofadr()[j] as usize;
        let (damping, leakage) = (m.dof_damping()[dof], m.actuator_biasprm()[nbias * a + 2]);
        if limp {
            assert_eq!((damping, leakage), (0.0, 0.0), "{joint}");
        } else {
            assert_eq!(damping, nominal.dof_damping()[dof], "{joint}");
            assert_eq!(
                leakage,
                nominal.actuator_biasprm()[nbias * a + 2],
                "{joint}"
            );
            assert!(leakage < 0.0, "{joint}: the cylinders do leak");
        }
    }
}

#[test]
fn a_fall_before_the_push_is_reported_by_phase_plane_not_an_error() {
    // With the paper's laws and a pitch servo too soft to hold the trunk (1 rad/s), both
    // modes fall while stepping in place, before the push of Figure 7's MuJoCo overlay comes:
    // the command reports it and exits 0.
    let dir = std::env::temp_dir().join(format!("fipm-paper-phase-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_fipm"))
        .args(["phase-plane", "--mujoco", "--preset", "paper"])
        .args(["--set", "walk.pitch_wn=1", "--out"])
        .arg(&dir)
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(text.contains("MuJoCo A ipm : fell at t = "), "{text}");
    assert!(text.contains("before the push"), "{text}");
    let summary = std::fs::read_to_string(dir.join("mujoco-summary.json")).unwrap();
    assert!(summary.contains("\"fall_time\""), "{summary}");
    std::fs::remove_dir_all(dir).unwrap();
}

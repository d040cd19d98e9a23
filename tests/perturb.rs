//! Model error and sensor noise act where they claim: on MuJoCo's model and on what the
//! controller reads, never on the controller's beliefs or the log's ground truth.

mod common;

use fipm::config::{Config, ModelErrorConfig, NoiseConfig};
use fipm::controller::{Command, Controller, ControllerView, Support};
use fipm::experiment::perturb;
use fipm::mujoco::{Model, kind};
use fipm::robot::{NJ, RobotParams, SensorSnapshot};
use fipm::sim::CoSim;

#[test]
fn model_error_edits_the_simulated_model_and_not_the_believed_one() {
    let nominal = Model::from_xml(common::model_path("biped.xml")).unwrap();
    let err = ModelErrorConfig {
        trunk_mass_scale: 1.1,
        leg_mass_scale: 0.9,
        valve_timeconst_scale: 2.0,
        leakage_scale: 0.5,
        friction_scale: 0.7,
        foot_length_scale: 1.0,
        ankle_passive_scale: 1.0,
    };
    let physics = perturb::physics_model(&nominal, &err).unwrap().unwrap();
    let trunk = nominal
        .index_of(nominal.id::<kind::Body>("body").unwrap())
        .unwrap();
    let thigh = nominal
        .index_of(nominal.id::<kind::Body>("thigh_L").unwrap())
        .unwrap();
    let floor = nominal
        .index_of(nominal.id::<kind::Geom>("floor").unwrap())
        .unwrap();
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * b.abs().max(1.0);
    assert!(close(
        physics.body_mass()[trunk],
        1.1 * nominal.body_mass()[trunk]
    ));
    assert!(close(
        physics.body_inertia()[3 * trunk + 1],
        1.1 * nominal.body_inertia()[3 * trunk + 1]
    ));
    assert!(close(
        physics.body_mass()[thigh],
        0.9 * nominal.body_mass()[thigh]
    ));
    let ndyn = 10; // mjNDYN in MuJoCo 2.2
    let nbias = 10; // mjNBIAS
    assert!(close(
        physics.actuator_dynprm()[0],
        2.0 * nominal.actuator_dynprm()[0]
    ));
    assert!(close(
        physics.actuator_dynprm()[ndyn],
        2.0 * nominal.actuator_dynprm()[ndyn]
    ));
    assert!(close(
        physics.actuator_biasprm()[2],
        0.5 * nominal.actuator_biasprm()[2]
    ));
    assert!(close(
        physics.actuator_biasprm()[nbias + 2],
        0.5 * nominal.actuator_biasprm()[nbias + 2]
    ));
    // mj_setConst followed: the subtree mass MuJoCo derives from the body masses.
    assert!(close(
        physics.body_subtreemass()[trunk],
        physics.body_mass()[trunk..].iter().sum::<f64>()
    ));
    assert!(physics.body_subtreemass()[trunk] > 1.03 * nominal.body_subtreemass()[trunk]);
    // The robot the controller believes in is the nominal model's.
    let believed = RobotParams::from_model(&nominal).unwrap();
    let sim = CoSim::believing(&physics, believed.clone()).unwrap();
    assert_eq!(sim.params(), &believed);
    assert_ne!(RobotParams::from_model(&physics).unwrap(), believed);
    assert!(close(
        physics.geom_friction()[3 * floor],
        0.7 * nominal.geom_friction()[3 * floor]
    ));
    assert!(
        perturb::physics_model(&nominal, &ModelErrorConfig::default())
            .unwrap()
            .is_none()
    );
}

#[test]
fn a_longer_foot_is_longer_for_the_contacts_the_touch_sensor_and_the_broad_phase() {
    let nominal = Model::from_xml(common::model_path("biped.xml")).unwrap();
    let err = ModelErrorConfig {
        foot_length_scale: 1.5,
        ..ModelErrorConfig::default()
    };
    let physics = perturb::physics_model(&nominal, &err).unwrap().unwrap();
    let geom = nominal
        .index_of(nominal.id::<kind::Geom>("foot_R").unwrap())
        .unwrap();
    let site = |name: &str| {
        nominal
            .index_of(nominal.id::<kind::Site>(name).unwrap())
            .unwrap()
    };
    assert!((physics.geom_size()[3 * geom] - 1.5 * nominal.geom_size()[3 * geom]).abs() < 1e-12);
    let size = &physics.geom_size()[3 * geom..3 * geom + 3];
    let r = size.iter().map(|x| x * x).sum::<f64>().sqrt();
    assert!((physics.geom_rbound()[geom] - r).abs() < 1e-12);
    assert!(physics.geom_rbound()[geom] > nominal.geom_rbound()[geom]);
    for name in ["heel_R", "toe_R"] {
        let s = site(name);
        assert!(
            (physics.site_pos()[3 * s] - 1.5 * nominal.site_pos()[3 * s]).abs() < 1e-12,
            "{name}"
        );
    }
    // The controller still believes the nominal foot.
    let believed = RobotParams::from_model(&nominal).unwrap();
    let seen = RobotParams::from_model(&physics).unwrap();
    assert!((seen.toe - 1.5 * believed.toe).abs() < 1e-12);
}

/// Records what it is shown; commands nothing, so the physics cannot depend on the noise.
struct Recorder(Vec<SensorSnapshot>);
impl Controller for Recorder {
    fn tick(&mut self, s: &SensorSnapshot) -> Command {
        self.0.push(*s);
        Command { torque: [0.0; NJ] }
    }
    fn view(&self) -> ControllerView {
        ControllerView::initial(Support::Double)
    }
}

#[test]
fn noise_reaches_the_controllers_readings_with_the_configured_spread() {
    let model = Model::from_xml(common::model_path("biped.xml")).unwrap();
    let cfg = Config::default();
    let noise = NoiseConfig {
        seed: 5,
        gyro: 0.01,
        force: 20.0,
        displacement: 1e-5,
        ..NoiseConfig::default()
    };
    let shown = |noise: &NoiseConfig| {
        let mut sim = CoSim::new(&model).unwrap();
        sim.place_standing(0.0, cfg.stand.z0, 0.0, 0.0).unwrap();
        sim.set_noise(noise);
        let mut rec = Recorder(Vec::new());
        let mut truth = Vec::new();
        for _ in 0..2000 {
            truth.push(sim.tick(&mut rec).unwrap().1);
        }
        (rec.0, truth)
    };
    let (clean, truth_clean) = shown(&NoiseConfig::default());
    let (noisy, truth_noisy) = shown(&noise);
    // Same physics, same ground truth: the noise is on the readings only (compared as text:
    // an unloaded foot's centre of pressure is NaN, which equals nothing).
    assert_eq!(format!("{truth_clean:?}"), format!("{truth_noisy:?}"));
    let spread = |f: &dyn Fn(&SensorSnapshot) -> f64| {
        let d: Vec<f64> = clean.iter().zip(&noisy).map(|(a, b)| f(b) - f(a)).collect();
        let mean = d.iter().sum::<f64>() / d.len() as f64;
        let sd = (d.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / d.len() as f64).sqrt();
        (mean, sd)
    };
    for (name, f, want) in [
        (
            "gyro y",
            Box::new(|s: &SensorSnapshot| s.gyro[1]) as Box<dyn Fn(&SensorSnapshot) -> f64>,
            0.01,
        ),
        ("force 0", Box::new(|s: &SensorSnapshot| s.force[0]), 20.0),
        (
            "displacement 3",
            Box::new(|s: &SensorSnapshot| s.displacement[3]),
            1e-5,
        ),
    ] {
        let (mean, sd) = spread(&*f);
        // 2000 samples: the sd's standard error is 1.6 %, the mean's 2.2 % of sd.
        assert!(
            (sd / want - 1.0).abs() < 0.06,
            "{name}: sd {sd}, want {want}"
        );
        assert!(mean.abs() < 0.08 * want, "{name}: mean {mean}");
    }
    // Silent channels stay exact.
    assert!(
        clean
            .iter()
            .zip(&noisy)
            .all(|(a, b)| a.accel == b.accel && a.touch == b.touch)
    );
}

#[test]
fn the_ipms_limp_ankles_are_the_model_error_it_simulates_and_keep_it_off_the_loaded_model() {
    let cfg = fipm::config::Config::default();
    let (ipm, fipm) = (cfg.for_mode("ipm").unwrap(), cfg.for_mode("fipm").unwrap());
    assert_eq!(perturb::simulated_error(&ipm).ankle_passive_scale, 0.0);
    assert_eq!(perturb::simulated_error(&fipm), fipm.model);
    // A branch saves its state on the loaded model: only the FIPM's runs simulate it.
    assert!(!perturb::simulates_loaded(&ipm) && perturb::simulates_loaded(&fipm));
}

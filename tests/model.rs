//! The biped model: mass, counts, sensors, geometry as the controller reads it.

use fipm::mujoco::{Model, kind};
use fipm::robot::RobotParams;
use fipm::robot_reader::SensorLayout;
use fipm::sim::CoSim;

const MODEL: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/models/biped.xml");

#[test]
fn mass_and_counts() {
    let m = Model::from_xml(MODEL).unwrap();
    assert!(
        (m.total_mass() - 65.0).abs() <= 0.5,
        "mass {}",
        m.total_mass()
    );
    assert_eq!(m.nbody(), 8, "world + body + 2 thighs + 2 calves + 2 feet");
    assert_eq!(m.njnt(), 9, "slide x, slide z, pitch + 6 leg hinges");
    assert_eq!(m.nu(), 6, "one cylinder per leg joint");
    assert_eq!(m.na(), 6, "each cylinder has its valve state");
}

#[test]
fn every_sensor_is_present() {
    let m = Model::from_xml(MODEL).unwrap();
    for side in ["L", "R"] {
        for j in ["hip", "knee", "ankle"] {
            m.id::<kind::Sensor>(&format!("disp_{j}_{side}")).unwrap();
            m.id::<kind::Sensor>(&format!("force_{j}_{side}")).unwrap();
        }
        m.id::<kind::Sensor>(&format!("touch_{side}")).unwrap();
    }
    for s in ["imu_quat", "imu_gyro", "imu_accel"] {
        m.id::<kind::Sensor>(s).unwrap();
    }
    SensorLayout::resolve(&m).unwrap();
}

#[test]
fn geometry_allows_z0_with_bent_knees_and_the_paper_swing_range() {
    let m = Model::from_xml(MODEL).unwrap();
    let p = RobotParams::from_model(&m).unwrap();
    let leg = p.leg;
    let q = leg.inverse(0.0, 0.70, 0.0).unwrap();
    assert!(q.knee > 0.3, "knees bent at z0 = 0.70 m: {}", q.knee);
    // Swing foot 200 mm behind and ahead of the COM, lifted 50 mm: reachable within limits.
    for x in [-0.2, 0.2] {
        let s = leg.inverse(x, 0.65, 0.0).unwrap();
        for (k, v) in [(0, s.hip), (1, s.knee)] {
            let [lo, hi] = p.joint_range[k];
            assert!(
                v > lo && v < hi,
                "joint {k} at {v} outside [{lo}, {hi}] for x = {x}"
            );
        }
    }
    assert!(p.heel < 0.0 && p.toe > 0.0);
}

#[test]
fn standing_height_is_1_3_m() {
    let m = Model::from_xml(MODEL).unwrap();
    let mut sim = CoSim::new(&m).unwrap();
    // Straight legs: the full height of the robot.
    let p = sim.params().clone();
    let reach = p.leg.l_t + p.leg.l_c + p.leg.l_h - 1e-6;
    sim.place_standing(0.0, reach, 0.0, 0.0).unwrap();
    let top: fipm::mujoco::Id<kind::Site> = m.id("top").unwrap();
    let z_top = sim.data().site_xpos()[3 * top.index() + 2];
    assert!((z_top - 1.30).abs() < 0.01, "top of the robot at {z_top} m");
}

#[test]
fn loads_cleanly_in_mujoco_testxml() {
    // mujoco-testxml (libmujoco-samples, installed by scripts/setup.sh) compiles the model,
    // saves it, reloads the saved copy and compares every field. It exits 0 even on errors,
    // so its report is what we check.
    let out = std::process::Command::new("mujoco-testxml")
        .arg(MODEL)
        .current_dir(std::env::temp_dir())
        .stdin(std::process::Stdio::null())
        .output()
        .expect("mujoco-testxml runs (scripts/setup.sh installs libmujoco-samples)");
    let text =
        String::from_utf8_lossy(&out.stdout).to_string() + &String::from_utf8_lossy(&out.stderr);
    assert!(text.contains("Max difference : 0"), "{text}");
    assert!(!text.to_lowercase().contains("error"), "{text}");
}

#[test]
fn the_shipped_robots_swing_range_is_figure_11s() {
    // Figure 11: at zero pitch and z0 = 0.7 m the joint limits let the swing foot land from
    // about -0.2 to +0.2 m of the COM; the target: 0.17-0.25 m each way. From the model's own
    // geometry and joint ranges (the legs are checked equal at load), and the range shrinks
    // as the pitch leaves 0 (the figure's other half).
    let m = fipm::mujoco::Model::from_xml(MODEL).unwrap();
    let p = fipm::robot::RobotParams::from_model(&m).unwrap();
    let d = std::env::temp_dir().join(format!("fipm-figure11-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    let (lo, hi) = fipm::commands::workspace::run(&p, 0.7, &d)
        .unwrap()
        .expect("a range at the nominal posture");
    assert!((-0.25..=-0.17).contains(&lo), "x_sw from {lo} m");
    assert!((0.17..=0.25).contains(&hi), "x_sw to {hi} m");
    let text = std::fs::read_to_string(d.join("figure11.csv")).unwrap();
    let width = |pitch: &str| {
        let row = text
            .lines()
            .find(|l| l.starts_with(&format!("pitch,{pitch},")))
            .unwrap();
        let f: Vec<f64> = row.split(',').skip(3).map(|v| v.parse().unwrap()).collect();
        f[1] - f[0]
    };
    assert!(width("0.300") < width("0.000") && width("-0.300") < width("0.000"));
    std::fs::remove_dir_all(d).unwrap();
}

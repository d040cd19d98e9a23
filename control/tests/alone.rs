//! The controller without the physics: the FIPM built from a robot described by hand and
//! stepped on hand-made sensor readings, with no MuJoCo model loaded, from the controller's
//! crate alone (`cargo test -p fipm-control`); the last test walks Cargo.lock to show that
//! nothing this crate builds leads to MuJoCo or bindgen.

use fipm_control::config::WalkConfig;
use fipm_control::controller::fipm::Fipm;
use fipm_control::controller::{Controller, Mode};
use fipm_control::kinematics::LegGeometry;
use fipm_control::profile::Profile;
use fipm_control::robot::{
    Cylinder, Joint, LegMass, MassModel, NJ, RobotParams, SensorSnapshot, Side, jidx,
};

/// A robot like models/biped.xml, written out: 65 kg, 0.326 m links, a 0.2 m foot.
fn robot() -> RobotParams {
    let cylinder = Cylinder {
        arm: 0.05,
        area: 5e-4,
        timeconst: 0.002,
        max_force: 10_500.0,
        max_pressure: 21e6,
    };
    let leg = LegMass {
        hip: (0.0, -0.08),
        knee: (0.0, -0.326),
        ankle: (0.0, -0.326),
        com: [(0.0, -0.163), (0.0, -0.163), (0.03, -0.05)],
        mass: [3.5, 2.5, 2.0],
    };
    RobotParams {
        leg: LegGeometry {
            l_c: 0.326,
            l_t: 0.326,
            l_h: 0.08,
        },
        foot_height: 0.07,
        heel: -0.1,
        toe: 0.1,
        mass: 65.0,
        trunk_mass: 49.0,
        trunk_inertia: 1.27,
        g: 9.81,
        cylinders: [cylinder; NJ],
        joint_range: [
            [-1.8, 1.2],
            [0.0, 2.4],
            [-0.56, 0.56],
            [-1.8, 1.2],
            [0.0, 2.4],
            [-0.56, 0.56],
        ],
        timestep: 0.0005,
        mass_model: MassModel::from_parts((49.0, (0.0, 0.0)), [leg; 2], 65.0),
    }
}

/// Both legs posed so that the trunk point is `x` m ahead of the ankles at z0, trunk level,
/// feet flat, each foot carrying half the weight; the robot at rest.
fn standing(r: &RobotParams, x: f64, t: f64) -> SensorSnapshot {
    let q = r.leg.inverse(x, 0.7, 0.0).unwrap();
    let mut displacement = [0.0; NJ];
    for s in Side::BOTH {
        let angles = [q.hip, q.knee, LegGeometry::flat_foot_ankle(0.0, q)];
        for j in Joint::ALL {
            displacement[jidx(s, j)] = angles[j as usize] * r.cylinders[jidx(s, j)].arm;
        }
    }
    SensorSnapshot {
        t,
        displacement,
        force: [0.0; NJ],
        touch: [0.5 * r.mass * r.g; 2],
        quat: [1.0, 0.0, 0.0, 0.0],
        gyro: [0.0; 3],
        accel: [0.0, 0.0, r.g],
    }
}

/// The stance ankle torque (t_a) and the estimated x_st after 50 ticks held at `x`.
fn ankle_at(mode: Mode, x: f64) -> (f64, f64) {
    let r = robot();
    let mut c = Fipm::new(r.clone(), WalkConfig::default(), mode, Profile::zero());
    let mut last = None;
    for k in 0..50 {
        let cmd = c.tick(&standing(&r, x, k as f64 * 1e-3));
        assert!(cmd.torque.iter().all(|t| t.is_finite()), "{cmd:?}");
        for (k, t) in cmd.torque.iter().enumerate() {
            assert!(
                t.abs() <= r.cylinders[k].max_torque() * 1.0001,
                "{t} N m at joint {k}"
            );
        }
        last = Some(c.view());
    }
    let v = last.unwrap();
    (v.t_ankle, v.x_st)
}

#[test]
fn the_fipm_steps_on_sensor_readings_alone_and_its_ankle_pushes_the_body_back_over_the_foot() {
    let (ahead, x_ahead) = ankle_at(Mode::Fipm, 0.03);
    let (behind, x_behind) = ankle_at(Mode::Fipm, -0.03);
    assert!(x_ahead > x_behind + 0.04, "x_st {x_ahead} vs {x_behind}");
    // eq. 22: t_a = t_h - m g x + k (v_d - v): a body ahead gets a torque that pushes it back.
    assert!(
        ahead < 0.0 && behind > 0.0,
        "t_a {ahead} ahead, {behind} behind"
    );
    // The IPM's stance ankle is limp: no torque, whatever the offset.
    let (ipm, _) = ankle_at(Mode::Ipm, 0.03);
    assert_eq!(ipm, 0.0);
}

/// Everything `package` depends on in `lock` (Cargo.lock's text), itself included, by name.
fn tree(lock: &str, package: &str) -> std::collections::BTreeSet<String> {
    // Each [[package]] block: its name and the names in its `dependencies` list (an entry is
    // "name" or "name version" when the lock holds two versions of it).
    let mut deps = std::collections::BTreeMap::<String, Vec<String>>::new();
    for block in lock.split("[[package]]").skip(1) {
        let name = block
            .lines()
            .find_map(|l| l.strip_prefix("name = "))
            .expect("a package has a name")
            .trim_matches('"')
            .to_string();
        let list = block
            .split_once("dependencies = [")
            .map(|(_, rest)| rest.split_once(']').expect("a closed list").0)
            .unwrap_or("");
        let names = list
            .split(',')
            .map(|d| d.trim().trim_matches('"'))
            .filter(|d| !d.is_empty())
            .map(|d| d.split(' ').next().unwrap().to_string());
        deps.entry(name).or_default().extend(names);
    }
    let mut seen = std::collections::BTreeSet::new();
    let mut todo = vec![package.to_string()];
    while let Some(p) = todo.pop() {
        if seen.insert(p.clone()) {
            todo.extend(deps.get(&p).into_iter().flatten().cloned());
        }
    }
    seen
}

/// The crate boundary is the check: nothing this crate builds leads to MuJoCo or bindgen
/// (`cargo tree -p fipm-control` says the same), and it has no build script that could look
/// for MuJoCo's headers.
#[test]
fn nothing_in_the_controllers_crate_leads_to_mujoco_or_bindgen() {
    let here = env!("CARGO_MANIFEST_DIR");
    // The workspace's lock; the crate's own when it is built outside the workspace.
    let lock = std::fs::read_to_string(format!("{here}/../Cargo.lock"))
        .or_else(|_| std::fs::read_to_string(format!("{here}/Cargo.lock")))
        .unwrap();
    if lock.contains("name = \"fipm\"\n") {
        let all = tree(&lock, "fipm");
        assert!(
            all.contains("mujoco-rs-sys") && all.contains("bindgen"),
            "the lock reads: the co-simulation's tree has both"
        );
    }
    let ours = tree(&lock, "fipm-control");
    assert!(ours.contains("serde"), "{ours:?}");
    for forbidden in ["mujoco-rs-sys", "bindgen", "clang-sys", "fipm"] {
        assert!(
            !ours.contains(forbidden),
            "fipm-control depends on {forbidden}: {ours:?}"
        );
    }
    assert!(!std::path::Path::new(&format!("{here}/build.rs")).exists());
}

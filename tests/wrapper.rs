//! The MuJoCo wrapper: loading, names, divergence, version.

use fipm::mujoco::{Data, MjError, Model, kind, version};

const MODEL: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/models/biped.xml");
const BROKEN: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/broken.xml");
const UNSTABLE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/unstable.xml");

#[test]
fn good_model_loads_without_warnings() {
    let m = Model::from_xml(MODEL).unwrap();
    assert!(m.warnings().is_empty(), "{:?}", m.warnings());
    assert_eq!(version() / 10, 22, "linked against MuJoCo 2.2");
}

#[test]
fn broken_xml_error_carries_mujocos_message_and_the_path() {
    let e = Model::from_xml(BROKEN).err().unwrap();
    let text = e.to_string();
    assert!(matches!(e, MjError::Load { .. }));
    assert!(text.contains("broken.xml"), "{text}");
    // MuJoCo's XML parser names the problem (a mismatched or unclosed element).
    assert!(text.to_lowercase().contains("error"), "{text}");
    assert!(
        text.len() > "cannot load model ".len() + BROKEN.len() + 10,
        "{text}"
    );
}

#[test]
fn missing_file_is_a_load_error() {
    let e = Model::from_xml("/nonexistent/biped.xml")
        .err()
        .unwrap()
        .to_string();
    assert!(
        e.contains("/nonexistent/biped.xml") && e.contains("No such file"),
        "{e}"
    );
}

#[test]
fn a_symlink_loop_is_reported_as_one() {
    let d = std::env::temp_dir().join(format!("fipm-loop-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    std::os::unix::fs::symlink(d.join("b.xml"), d.join("a.xml")).unwrap();
    std::os::unix::fs::symlink(d.join("a.xml"), d.join("b.xml")).unwrap();
    let e = Model::from_xml(d.join("a.xml")).err().unwrap().to_string();
    assert!(e.contains("symbolic links"), "{e}");
    std::fs::remove_dir_all(d).unwrap();
}

#[test]
fn missing_name_is_named() {
    let m = Model::from_xml(MODEL).unwrap();
    let e = m.id::<kind::Joint>("elbow_L").unwrap_err().to_string();
    assert!(e.contains("joint") && e.contains("elbow_L"), "{e}");
    // Ids are per kind: a body name is not a joint.
    assert!(m.id::<kind::Joint>("thigh_L").is_err());
    assert!(m.id::<kind::Body>("thigh_L").is_ok());
}

#[test]
fn slices_are_sized_from_the_model() {
    let m = Model::from_xml(MODEL).unwrap();
    let d = Data::new(&m);
    assert_eq!(d.qpos().len(), m.nq());
    assert_eq!(d.qvel().len(), m.nv());
    assert_eq!(d.ctrl().len(), m.nu());
    assert_eq!(d.act().len(), m.na());
    assert_eq!(d.sensordata().len(), m.nsensordata());
    assert_eq!(d.xfrc_applied().len(), 6 * m.nbody());
}

#[test]
fn divergence_is_an_error_not_a_silent_reset() {
    let m = Model::from_xml(UNSTABLE).unwrap();
    let mut d = Data::new(&m);
    d.qpos_mut()[0] = 0.1;
    let mut result = Ok(());
    for _ in 0..1000 {
        result = d.step();
        if result.is_err() {
            break;
        }
    }
    match result {
        Err(MjError::Diverged { time, joint, .. }) => {
            assert!(time > 0.0, "time of the last good step is reported");
            assert_eq!(joint.as_deref(), Some("spring"));
        }
        other => panic!("expected divergence, got {other:?}"),
    }
}

#[test]
fn model_is_shared_by_threads_one_data_each() {
    let m = Model::from_xml(MODEL).unwrap();
    let run = || {
        let mut d = Data::new(&m);
        for _ in 0..200 {
            d.step().unwrap();
        }
        d.qpos().to_vec()
    };
    let (a, b) = std::thread::scope(|s| {
        let a = s.spawn(run);
        let b = s.spawn(run);
        (a.join().unwrap(), b.join().unwrap())
    });
    assert_eq!(a, b, "same model, same inputs, same state");
}

const DUMBBELL: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/models/dumbbell.xml");

#[test]
fn an_id_from_another_model_is_an_error_not_a_read() {
    let biped = Model::from_xml(MODEL).unwrap();
    let scene = Model::from_xml(DUMBBELL).unwrap();
    // The dumbbell is body 9 of its scene; the biped has fewer bodies.
    let dumbbell = scene.id::<kind::Body>("dumbbell").unwrap();
    assert!(dumbbell.index() >= biped.nbody());
    let d = Data::new(&biped);
    match d.body_com_velocity(dumbbell) {
        Err(MjError::ForeignId { kind, index, .. }) => {
            assert_eq!((kind, index), ("body", dumbbell.index()))
        }
        other => panic!("expected a foreign-id error, got {other:?}"),
    }
    // Even an id that is in range on both (the trunk) is refused on the other model.
    let trunk = scene.id::<kind::Body>("body").unwrap();
    assert!(d.body_com_velocity(trunk).is_err());
    assert!(
        d.body_com_velocity(biped.id::<kind::Body>("body").unwrap())
            .is_ok()
    );
}

#[test]
fn mj_set_const_follows_a_model_edit() {
    // Moving the dumbbell's hook changes the rope's rest length, which MuJoCo derives at
    // compile time; the edit must recompute it.
    let mut m = Model::from_xml(DUMBBELL).unwrap();
    let hook = m.index_of(m.id::<kind::Site>("hook").unwrap()).unwrap();
    let rope = m.index_of(m.id::<kind::Tendon>("rope").unwrap()).unwrap();
    let before = m.tendon_length0()[rope];
    m.edit(|e| e.site_pos_mut()[3 * hook + 2] += 0.1);
    let after = m.tendon_length0()[rope];
    assert!(
        (after - before - 0.1).abs() < 1e-9,
        "rope rest length {before} -> {after}"
    );
}

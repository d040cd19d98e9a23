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

/// Steps `d` with a constant control on every actuator.
fn drive(d: &mut Data, steps: usize) {
    for _ in 0..steps {
        d.ctrl_mut().iter_mut().for_each(|c| *c = 0.3);
        d.step().unwrap();
    }
}

/// A state written as bytes on the model file `model`, put into a state of another load of
/// it, goes on bit for bit.
fn state_bytes_go_on_bit_for_bit(model: &str) {
    let m = Model::from_xml(model).unwrap();
    let mut a = Data::new(&m);
    drive(&mut a, 300);
    let bytes = a.state_bytes();
    // Another state of another load of the same file (as in another process).
    let m2 = Model::from_xml(model).unwrap();
    let mut b = Data::new(&m2);
    b.set_state_bytes(&bytes).unwrap();
    assert_eq!(b.time().to_bits(), a.time().to_bits());
    assert_eq!(b.state_bytes(), bytes, "the same state, the same bytes");
    drive(&mut a, 200);
    drive(&mut b, 200);
    // What MuJoCo computed from there on: positions, velocities, sensors.
    let bits = |d: &Data| -> Vec<u64> {
        let mut v: Vec<u64> = d.qpos().iter().map(|x| x.to_bits()).collect();
        v.extend(d.qvel().iter().map(|x| x.to_bits()));
        v.extend(d.sensordata().iter().map(|x| x.to_bits()));
        v
    };
    assert_eq!(bits(&a), bits(&b));
    assert!(a.time() > 0.2, "it stepped");
}

#[test]
fn a_state_written_as_bytes_goes_on_bit_for_bit_in_another_state() {
    state_bytes_go_on_bit_for_bit(MODEL);
}

#[test]
fn a_state_of_a_model_with_elliptic_cones_is_not_refused() {
    // An elliptic cone's contact takes dim constraint rows, not a pyramid's 2 (dim - 1): a
    // state whose last contact sits at the end of the rows was refused as damaged. The
    // shipped model's cone is elliptic (models/README.md, "Ground").
    let models = concat!(env!("CARGO_MANIFEST_DIR"), "/models");
    let text = std::fs::read_to_string(format!("{models}/robot.xml")).unwrap();
    assert!(text.contains("cone=\"elliptic\""));
    state_bytes_go_on_bit_for_bit(&format!("{models}/biped.xml"));
}

#[test]
fn a_state_of_another_model_or_damaged_bytes_is_refused_and_changes_nothing() {
    let m = Model::from_xml(MODEL).unwrap();
    let mut a = Data::new(&m);
    drive(&mut a, 100);
    let bytes = a.state_bytes();
    // The same file with one mass edited (mj_setConst after) is another model.
    let mut edited = Model::from_xml(MODEL).unwrap();
    assert_eq!(
        edited.digest(),
        m.digest(),
        "the same file, the same digest"
    );
    edited.edit(|e| e.body_mass_mut()[1] += 0.5);
    assert_ne!(edited.digest(), m.digest());
    let mut b = Data::new(&edited);
    let before = b.state_bytes();
    let e = b.set_state_bytes(&bytes).unwrap_err().to_string();
    assert!(e.contains("another model"), "{e}");
    let mut c = Data::new(&m);
    for cut in [0, 10, bytes.len() / 2, bytes.len() - 1] {
        assert!(c.set_state_bytes(&bytes[..cut]).is_err(), "cut at {cut}");
    }
    let mut longer = bytes.clone();
    longer.push(0);
    assert!(c.set_state_bytes(&longer).is_err(), "a byte too many");
    assert_eq!(
        b.state_bytes(),
        before,
        "a refused state leaves it as it was"
    );
    assert_eq!(c.time(), 0.0);
}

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
        e.contains("/nonexistent/biped.xml") && e.contains("no such file"),
        "{e}"
    );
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

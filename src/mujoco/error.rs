//! Errors of the MuJoCo wrapper. Each carries the value that caused it.

use std::path::PathBuf;

/// What can go wrong between us and MuJoCo.
#[derive(Debug, thiserror::Error)]
pub enum MjError {
    /// `mj_loadXML` refused the file; `message` is MuJoCo's own text.
    #[error("cannot load model {path}: {message}")]
    Load {
        /// The model file given.
        path: PathBuf,
        /// MuJoCo's compiler message (or ours, for a missing or non-UTF-8 path).
        message: String,
    },
    /// A name the code needs is not in the model.
    #[error("model has no {kind} named {name:?} (names are defined in the model's XML)")]
    MissingName {
        /// Object kind: body, joint, actuator, sensor, site or geom.
        kind: &'static str,
        /// The name looked up.
        name: String,
    },
    /// A named object exists but is not what the code expects.
    #[error("{kind} {name:?}: {problem}")]
    WrongObject {
        /// Object kind.
        kind: &'static str,
        /// Its name.
        name: String,
        /// What is wrong with it.
        problem: String,
    },
    /// The simulation state blew up: MuJoCo flagged a bad qpos, qvel or qacc (and would
    /// silently reset), or time went backwards.
    #[error(
        "simulation diverged at t = {time:.6} s: {what} (dof {dof}, joint {joint:?}); lower the timestep or check gains"
    )]
    Diverged {
        /// Simulation time of the last good step, s.
        time: f64,
        /// Which check fired (BADQACC, BADQPOS, BADQVEL, time went backwards).
        what: &'static str,
        /// Index of the offending DOF as MuJoCo reports it (-1 when unknown).
        dof: i32,
        /// Name of the joint owning that DOF, when known.
        joint: Option<String>,
    },
    /// MuJoCo raised a runtime warning other than divergence while stepping.
    #[error("MuJoCo warning at t = {time:.6} s: {what} (info {info}); {fix}")]
    Warning {
        /// Simulation time at the start of the failing step, s.
        time: f64,
        /// The warning (contact or constraint buffer full, bad control, singular inertia).
        what: &'static str,
        /// MuJoCo's info for it (the buffer size, or the offending index).
        info: i32,
        /// How to fix it.
        fix: &'static str,
    },
    /// An id resolved on one model was handed to another.
    #[error(
        "{kind} id {index} was resolved on another model, not on {model} (resolve names on the model you simulate)"
    )]
    ForeignId {
        /// Object kind.
        kind: &'static str,
        /// The id's index.
        index: usize,
        /// The model it was used on.
        model: PathBuf,
    },
    /// The library we are linked against is not the one the bindings were made for.
    #[error(
        "MuJoCo library version {found} does not match the headers (2.2.x expected, built for {expected}); reinstall libmujoco-dev 2.2.2"
    )]
    Version {
        /// `mj_version()` of the loaded library.
        found: i32,
        /// `mjVERSION_HEADER` of the headers we were built against.
        expected: i32,
    },
}

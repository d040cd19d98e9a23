//! A small safe layer over the raw `mujoco-rs-sys` bindings (MuJoCo 2.2.2).
//!
//! [`Model`] owns a compiled model and is shared read-only; [`Data`] owns one simulation
//! state and borrows its model. Arrays come out as slices sized from the model, names are
//! resolved once into typed [`Id`]s, and a diverging state is an [`MjError::Diverged`]
//! instead of MuJoCo's silent reset.

mod data;
mod error;
pub mod handlers;
mod model;
pub mod render;

pub use data::{Contact, Data, OtherModel, SavedData, StateBytesError};
pub use error::MjError;
pub use model::{Id, Kind, Model, ModelEdit, ObjKind, check_version, kind, version};

//! The commands over the run framework ([`crate::experiment`]), but the studies: each a
//! module, called from `src/cli.rs` (and [`run`](mod@run) also from `python/`).
//!
//! - [`figure7`], [`figure7_mujoco`]: `fipm phase-plane`, the pushes of Figure 7 on the
//!   reduced model and on the whole robot;
//! - [`workspace`]: `fipm workspace`, Figure 11 from the joint limits;
//! - `compare`: `fipm compare`, run folders side by side, labelled by what differs;
//! - `render`: `fipm render`, a run folder through MuJoCo's renderer into a video or stills;
//! - [`cosim_speed`]: `fipm bench`, one scenario's co-simulation against bare `mj_step`
//!   (a study's is [`crate::study::throughput`]);
//! - `info`: `fipm info`, what a model holds and what the controller reads from it;
//! - [`run`](mod@run): `fipm run` from its inputs, for the command line and the Python package.

pub(crate) mod compare;
pub mod cosim_speed;
pub mod figure7;
pub mod figure7_mujoco;
pub(crate) mod info;
pub(crate) mod render;
pub mod run;
pub mod workspace;

//! Experiments on the co-simulation: the scenarios of `fipm run` and what each command
//! builds on them.
//!
//! - [`scenario`]: a scenario as one value, and the one call that runs any scenario with
//!   any controller;
//! - [`scenarios`]: the built-in scenarios;
//! - [`folder`]: a run folder's files by name;
//! - [`runner`]: the run loop, fall detection, `trace.csv`, `steps.csv`, `summary.json`;
//! - [`observe`]: what observers of a run see, and their interface;
//! - [`metrics`]: observers that end in a summary's metrics;
//! - [`disturbance`]: dumbbell, force pulses, snow, stones;
//! - [`perturb`]: model error (the simulated robot against the believed one);
//! - [`models`]: where the model files are found at run time;
//! - [`registry`]: controllers by name, for `fipm run --mode`, a study's modes and the bench;
//! - [`figure7`], [`figure7_mujoco`]: the phase-plane experiment on the reduced model and on
//!   the whole robot;
//! - [`compare`]: run folders side by side, labelled by what differs;
//! - [`render`]: replays a run folder through MuJoCo's renderer into a video or stills;
//! - [`bench`](mod@bench), [`info`]: the benchmark and model-report commands;
//! - [`replay`]: bare `mj_step` in lock step beside a run, the benchmark's reference;
//! - [`workspace`]: Figure 11, the swing foot's placement range from the joint limits.

pub mod bench;
pub mod compare;
pub mod disturbance;
pub mod figure7;
pub mod figure7_mujoco;
pub mod folder;
pub mod info;
pub mod metrics;
pub mod models;
pub mod observe;
pub mod perturb;
pub mod registry;
pub mod render;
pub mod replay;
pub mod runner;
pub mod scenario;
pub mod scenarios;
pub mod workspace;

//! The run framework: scenarios, the run loop, its observers, metrics and disturbances,
//! controllers by name. The commands built on it are in [`crate::commands`]; the studies in
//! [`crate::study`].
//!
//! - [`scenario`]: a scenario as one value, and the one call that runs any scenario with
//!   any controller;
//! - `scenarios`: the built-in scenarios;
//! - `folder`: a run folder's files by name;
//! - [`runner`]: the run loop, fall detection, `trace.csv`, `steps.csv`, `summary.json`;
//! - [`observe`]: what observers of a run see, and their interface;
//! - [`metrics`]: observers that end in a summary's metrics;
//! - [`slip`]: the feet's ground-truth slip on the floor, in every MuJoCo run's summary;
//! - [`touchdown`]: the steps by MuJoCo's contact forces and positions, for every controller;
//! - [`disturbance`]: dumbbell, force pulses, snow, stones;
//! - [`impact`]: the dumbbell's contact as a spring-damper of a stated restitution;
//! - `phase`: the `reduced` scenario's run (Figure 7's pushes on the reduced model);
//! - [`perturb`]: model error (the simulated robot against the believed one);
//! - `feet`: the robot's own sole (`[robot]`), which MuJoCo and the controller both see;
//! - [`models`]: where the model files are found at run time;
//! - [`registry`]: controllers by name, for `fipm run --mode`, a study's modes and the bench;
//! - `replay`: bare `mj_step` in lock step beside a run, the benchmark's reference;

pub mod disturbance;
pub(crate) mod feet;
pub(crate) mod folder;
pub mod impact;
pub mod metrics;
pub mod models;
pub mod observe;
pub mod perturb;
pub(crate) mod phase;
pub mod registry;
pub(crate) mod replay;
pub mod runner;
pub(crate) mod saved;
pub mod scenario;
pub(crate) mod scenarios;
pub mod slip;
pub(crate) mod task;
pub mod touchdown;

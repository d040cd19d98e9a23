//! fipm: co-simulation of the planar hydraulic biped of Li et al. (2016), "A simple control
//! algorithm for controlling biped dynamic walking with stopping ability based on the footed
//! inverted pendulum model", in MuJoCo 2.2.2.
//!
//! # The loop
//!
//! The physics steps at `sim.timestep` (0.5 ms by default), the controller at 1 kHz
//! ([`controller::CONTROL_PERIOD`]). Each tick [`sim::CoSim`] reads the model's sensors into a
//! [`robot::SensorSnapshot`] and hands it to a [`controller::Controller`]; the controller
//! returns a [`controller::Command`], joint torques; the cylinders turn them into pressure
//! commands (feedforward `torque / (arm x area)` plus a PI loop on each rod force sensor,
//! `[valve]`), and the physics runs the rest of the millisecond on them. Observers
//! ([`experiment::observe::Observer`]) see each [`experiment::observe::Tick`]: the sensors, the
//! simulator's ground truth and what the controller believed; they never feed the controller.
//!
//! # What a controller sees and returns (units)
//!
//! [`robot::SensorSnapshot`], what the real robot has and nothing else (no `qpos`, no
//! `qvel`): time (s); the six cylinders' rod displacements (m) and forces (N), in
//! [`robot::jidx`] order (left hip, knee, ankle, then right); the two feet's contact normal
//! forces (N); the IMU's trunk quaternion (w, x, y, z), gyro (rad/s, IMU frame) and specific
//! force (m/s^2, +g upward at rest). Joint angles come from the displacements through the
//! cylinders' geometry ([`robot::RobotParams`], read from the model). A [`controller::Command`]
//! is six joint torques, N m, on the distal link about +y. [`controller::Controller::view`]
//! reports the controller's own estimates for the log ([`controller::ControllerView`]: the
//! pendulum point relative to the stance ankle in m, pitch in rad, velocities in m/s, the
//! support), and [`controller::Controller::take_step`] each support exchange.
//!
//! # Layout
//!
//! A workspace of three crates (docs/architecture.md). The controller's crate,
//! `fipm-control` (`control/`), holds [`config`] (parameters), [`precision`] (output
//! resolution), [`rng`] (seeded numbers) and [`state_bytes`] (a running part's state as exact
//! bytes), leaves; [`robot`] the robot's plain types; [`kinematics`] eq. 31-35; [`lipm`] the
//! linear pendulum and [`reduced`] the phase-plane model built on it; [`profile`] desired
//! velocities; [`controller`] the controllers and their interface (the paper's laws by name
//! in [`controller::laws`]). It depends on neither MuJoCo nor bindgen; this crate re-exports
//! its modules under these paths. This crate, bottom up: `hash` (content hashes), a leaf;
//! [`mujoco`] the safe FFI layer; [`robot_reader`] the robot read from its model; [`sim`] the
//! 1 kHz loop; [`trace`] and `outdir` output files and folders (with `outdir::partials`, what
//! a signal or a fatal error removes); [`experiment`] the run framework (scenarios and their
//! task, the run loop, metrics, disturbances, controllers and scenarios by name); [`study`]
//! many runs: grids, samples, envelopes, tuning, shards; [`commands`] the other commands'
//! work (Figure 7, the workspace, compare, render, bench, info); [`cli`] the whole command
//! line over them, with the controllers it is given. `python/` (`fipm-python`) is the
//! Python package's extension module over this crate.
#![warn(missing_docs)]

// The controller's crate, whole, under the paths it always had (`fipm::controller`,
// `fipm::config`, ...): a program that only controls depends on `fipm-control` alone.
pub use fipm_control::{
    config, controller, kinematics, lipm, precision, profile, reduced, rng, robot, state_bytes,
};

pub mod cli;
pub mod commands;
pub mod experiment;
pub(crate) mod hash;
pub(crate) mod interrupt;
pub mod mujoco;
pub(crate) mod outdir;
pub mod robot_reader;
pub mod sim;
pub mod study;
pub mod trace;

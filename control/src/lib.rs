//! fipm-control: the controllers of [fipm](../fipm/index.html) without the simulator. The
//! walking controller of Li et al. (2016) in its FIPM and IPM modes, the capture-point
//! baseline and the joint servos of `stand` ([`controller`]), with the paper's laws by name
//! ([`controller::laws`]), the support phases ([`controller::gait`]), the estimators
//! ([`controller::estimate`]), the kinematics of eq. 31-35 ([`kinematics`]), the linear
//! pendulum ([`lipm`]) and the reduced phase-plane model run by the same laws ([`reduced`]),
//! and every parameter they read ([`config`]).
//!
//! It depends on neither MuJoCo nor bindgen and has no build script: a program that only
//! controls (another simulator, the robot itself, Python) builds it alone, and
//! `cargo test -p fipm-control` runs its tests on a machine without MuJoCo's headers.
//! The co-simulation (crate `fipm`) reads a [`robot::RobotParams`] from its MuJoCo model
//! through [`robot::DescribesRobot`].
//!
//! # What a controller sees and returns (units)
//!
//! [`robot::SensorSnapshot`], what the real robot has and nothing else (no `qpos`, no
//! `qvel`): time (s); the six cylinders' rod displacements (m) and forces (N), in
//! [`robot::jidx`] order (left hip, knee, ankle, then right); the two feet's contact normal
//! forces (N); the IMU's trunk quaternion (w, x, y, z), gyro (rad/s, IMU frame) and specific
//! force (m/s^2, +g upward at rest). Joint angles come from the displacements through the
//! cylinders' geometry ([`robot::RobotParams`]). A [`controller::Command`] is six joint
//! torques, N m, on the distal link about +y. [`controller::Controller::view`] reports the
//! controller's own estimates for the log ([`controller::ControllerView`]: the pendulum point
//! relative to the stance ankle in m, pitch in rad, velocities in m/s, the support), and
//! [`controller::Controller::take_step`] each support exchange.
//!
//! # Layout
//!
//! Leaves: [`config`] (parameters), [`precision`] (output resolution), [`rng`] (seeded
//! numbers), [`state_bytes`] (a running part's state as exact bytes); then [`kinematics`],
//! [`robot`] (the robot's plain types), [`lipm`], [`profile`] (desired velocities),
//! [`controller`] and [`reduced`].
#![warn(missing_docs)]

pub mod config;
pub mod controller;
pub mod kinematics;
pub mod lipm;
// Private: its one public item, `Mode`, is the controllers' and is named `controller::Mode`.
mod mode;
pub mod precision;
pub mod profile;
pub mod reduced;
pub mod rng;
pub mod robot;
pub mod state_bytes;

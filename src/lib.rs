//! fipm: co-simulation of the planar hydraulic biped of Li et al. (2016), "A simple control
//! algorithm for controlling biped dynamic walking with stopping ability based on the footed
//! inverted pendulum model", in MuJoCo 2.2.2.
//!
//! Layout: [`mujoco`] is the safe FFI layer; [`robot`] reads the biped from its model;
//! [`kinematics`] is eq. 31-35; [`lipm`] the reduced pendulum; [`sim`] the 1 kHz loop;
//! [`controller`] the controllers; [`scenario`] runs them and writes [`trace`] files.
#![warn(missing_docs)]

pub mod bench;
pub mod config;
pub mod controller;
pub mod disturbance;
pub mod info;
pub mod kinematics;
pub mod lipm;
pub mod mujoco;
pub mod phase_compare;
pub mod phase_plane;
pub mod profile;
pub mod robot;
pub mod scenario;
pub mod sim;
pub mod sweep;
pub mod trace;

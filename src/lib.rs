//! fipm: co-simulation of the planar hydraulic biped of Li et al. (2016), "A simple control
//! algorithm for controlling biped dynamic walking with stopping ability based on the footed
//! inverted pendulum model", in MuJoCo 2.2.2.
//!
//! Layout, bottom up: [`config`] (parameters), [`precision`] (output resolution) and [`rng`]
//! (seeded numbers), leaves;
//! [`mujoco`] the safe FFI layer;
//! [`robot`] the biped read from its model; [`kinematics`] eq. 31-35; [`lipm`] the linear
//! pendulum and [`reduced`] the phase-plane model built on it; [`profile`] desired
//! velocities; [`controller`] the controllers and their interface; [`sim`] the 1 kHz loop;
//! [`trace`] output files; [`experiment`] scenarios, runs, metrics and the commands' work;
//! [`study`] many runs: grids, samples, envelopes, tuning, shards.
#![warn(missing_docs)]

pub mod config;
pub mod controller;
pub mod experiment;
pub mod hash;
pub mod interrupt;
pub mod kinematics;
pub mod lipm;
pub mod mujoco;
pub mod precision;
pub mod profile;
pub mod reduced;
pub mod rng;
pub mod robot;
pub mod sim;
pub mod study;
pub mod trace;

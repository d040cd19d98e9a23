//! Controllers. Each sees only a [`crate::robot::SensorSnapshot`] per tick.
//!
//! - [`stand`]: joint servos holding a nominal posture on both feet.
//! - [`fipm`]: the walking controller of the paper, FIPM or IPM mode; its laws in [`laws`].

pub mod estimate;
pub mod fipm;
pub mod laws;
pub mod stand;

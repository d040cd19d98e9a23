//! Controllers. Each sees only a [`crate::robot::SensorSnapshot`] per tick.
//!
//! - [`stand`]: joint servos holding a nominal posture on both feet.

pub mod estimate;
pub mod stand;

//! What watches a run: the per-tick record observers see, the observer interface, and the
//! observers that end in a summary's metrics. A leaf the runner, the metrics and the
//! experiments depend on.

use serde::Serialize;

use crate::controller::{ControllerView, StepEvent};
use crate::mujoco::Data;
use crate::robot::SensorSnapshot;
use crate::sim::GroundTruth;

/// Everything known about one control tick, for observers.
#[derive(Debug, Clone, Copy)]
pub struct Tick<'a> {
    /// What the controller was shown.
    pub sensors: &'a SensorSnapshot,
    /// The simulator's state at the tick's start (contact forces from its last substep).
    pub truth: &'a GroundTruth,
    /// What the controller believed and commanded.
    pub view: &'a ControllerView,
    /// MuJoCo's state after the tick, read-only: its `ctrl` holds the commands sent this
    /// tick (one per actuator, Pa), its `xfrc_applied` the disturbance's forces.
    pub data: &'a Data<'a>,
    /// Measured centre of pressure of the supporting foot, m ([`super::runner::stance_cop`]).
    pub stance_cop: f64,
    /// When the scenario's disturbance struck the robot, s, once it has
    /// ([`super::disturbance::Disturbance::struck_at`]).
    pub struck_at: Option<f64>,
}

/// Sees every tick of a run; never feeds the controller.
pub trait Observer {
    /// One tick.
    fn observe(&mut self, tick: &Tick);
    /// A support exchange (walking controllers only).
    fn step(&mut self, _event: &StepEvent, _truth: &GroundTruth) {}
}

/// An observer that ends in the metrics of `summary.json`.
pub trait Metrics: Observer {
    /// What it reports.
    type Output: Serialize;
    /// Final metrics.
    fn finish(self) -> Self::Output;
    /// Its tallies so far as bytes, for a run saved to a file ([`Metrics::load`]); `None`
    /// (the default): it cannot be saved, and a run with it saves no state.
    fn save(&self) -> Option<Vec<u8>> {
        None
    }
    /// Goes on from the tallies [`Metrics::save`] wrote, judged as this one was built to
    /// judge (its duration: a run that goes on from a saved state may run longer).
    fn load(&mut self, _bytes: &[u8]) -> anyhow::Result<()> {
        anyhow::bail!("these metrics cannot load a saved state (they save none)")
    }
}

/// Observes nothing: for runs with only their metrics.
pub struct NoProbe;
impl Observer for NoProbe {
    fn observe(&mut self, _tick: &Tick) {}
}

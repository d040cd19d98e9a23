//! Bare `mj_step` beside a run, in lock step: the reference `fipm bench` measures the
//! co-simulation against, for a scenario and for a whole study.
//!
//! The replay is a second simulation of the same model, placed in the same state, that
//! makes the run's `mj_step` calls on the run's inputs (its `ctrl` and the disturbance's
//! `xfrc_applied`) tick by tick. MuJoCo is deterministic, so it integrates the same
//! trajectory, and the physics it times is the run's physics; it checks that every 64
//! ticks. Only the `mj_step` calls are timed: copying the inputs and the check count against
//! the run. Timing the two in alternate rounds instead (a quarter of a second each) gave
//! ratios from 0.74 to 1.20 on a shared host whose speed drifts over seconds; in lock step
//! both see the same host within 50 us.

use std::time::{Duration, Instant};

use crate::config::Config;
use crate::mujoco::{MjError, Model};
use crate::sim::CoSim;

use super::observe::{Observer, Tick};
use super::scenario::{self, ScenarioKind};

/// Ticks between two checks that the replay is on the run's trajectory.
const CHECK_EVERY: usize = 64;

/// Replays every tick's inputs on a bare simulation, timing only its `mj_step` calls.
pub struct BareReplay<'m> {
    bare: CoSim<'m>,
    /// Time in the bare `mj_step` calls.
    spent: Duration,
    /// When the first and the last tick's replay ended, and `spent` then: the loop's part
    /// of the run, without the setting-up before it and the files' completion after it.
    first: Option<(Instant, Duration)>,
    last: Option<(Instant, Duration)>,
    /// Ticks replayed.
    ticks: usize,
    /// The first checked tick after which the replay's `qpos` was not the run's, bit for bit.
    left_at: Option<f64>,
    error: Option<MjError>,
}

/// What a replay measured.
#[derive(Debug, Clone, Copy)]
pub struct Replayed {
    /// Time in bare `mj_step`.
    pub spent: Duration,
    /// Physics steps replayed.
    pub steps: u64,
    /// Ticks between the end of the first replayed tick and the end of the last.
    pub loop_ticks: usize,
    /// Wall time between them.
    pub loop_wall: Duration,
    /// The replay's time between them.
    pub loop_spent: Duration,
    /// Simulated time, s, by which the replay's state was not the run's (checked every 64
    /// ticks; a scenario that moves the state itself, as the dumbbell's hold does); `None`:
    /// the same trajectory throughout.
    pub left_at: Option<f64>,
}

impl<'m> BareReplay<'m> {
    /// A replay of a `kind` run on `model` (simulating `physics` where a model error is
    /// configured), placed where the run starts, as the run places itself.
    pub fn placed(
        kind: ScenarioKind,
        model: &'m Model,
        physics: &'m Option<Model>,
        cfg: &Config,
    ) -> anyhow::Result<Self> {
        let mut bare = scenario::cosim(model, physics, cfg)?;
        scenario::place(kind, &mut bare, cfg)?;
        Ok(BareReplay {
            bare,
            spent: Duration::ZERO,
            first: None,
            last: None,
            ticks: 0,
            left_at: None,
            error: None,
        })
    }

    /// What it measured, or the bare simulation's error if it failed.
    pub fn finish(self) -> Result<Replayed, MjError> {
        if let Some(e) = self.error {
            return Err(e);
        }
        let (loop_wall, loop_spent) = match (self.first, self.last) {
            (Some((t_first, s_first)), Some((t_last, s_last))) => {
                (t_last - t_first, s_last - s_first)
            }
            _ => (Duration::ZERO, Duration::ZERO),
        };
        Ok(Replayed {
            spent: self.spent,
            steps: (self.ticks * self.bare.substeps()) as u64,
            loop_ticks: self.ticks.saturating_sub(1),
            loop_wall,
            loop_spent,
            left_at: self.left_at,
        })
    }
}

impl Observer for BareReplay<'_> {
    fn observe(&mut self, tick: &Tick) {
        if self.error.is_some() {
            return;
        }
        self.bare.copy_inputs(tick.data);
        let t0 = Instant::now();
        let r = self.bare.bare_tick();
        let t1 = Instant::now();
        self.spent += t1 - t0;
        self.ticks += 1;
        self.error = r.err();
        self.last = Some((t1, self.spent));
        self.first.get_or_insert((t1, self.spent));
        // Every CHECK_EVERY ticks, as the comparison counts against the run's time: a
        // trajectory once left stays left.
        if self.left_at.is_none()
            && self.ticks % CHECK_EVERY == 1
            && self
                .bare
                .data()
                .qpos()
                .iter()
                .zip(tick.data.qpos())
                .any(|(a, b)| a.to_bits() != b.to_bits())
        {
            self.left_at = Some(tick.truth.t);
        }
    }
}

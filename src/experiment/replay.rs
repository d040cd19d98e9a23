//! Bare `mj_step` beside a run, in lock step: the reference `fipm bench` measures the
//! co-simulation against, for a scenario and for a whole study.
//!
//! The replay is a second simulation of the same model, placed in the same state, that
//! makes the run's `mj_step` calls on the run's inputs (its `ctrl` and the disturbance's
//! `xfrc_applied`) tick by tick. MuJoCo is deterministic, so it integrates the same
//! trajectory, and the physics it times is the run's physics; it checks that every 64
//! ticks. Its `mj_step` calls are timed as the bare physics; copying the inputs and the
//! check are timed apart (`aside`), as the bench's own work: `fipm run` does neither, so
//! they are taken out of the run's time and counted in neither. Timing the two in alternate
//! rounds instead (a quarter of a second each) gave ratios from 0.74 to 1.20 on a shared
//! host whose speed drifts over seconds; in lock step both see the same host within 50 us.

use std::time::{Duration, Instant};

use crate::config::Config;
use crate::mujoco::{MjError, Model};
use crate::sim::CoSim;

use super::observe::{Observer, Tick};
use super::scenario::{self, Scenario};

/// Ticks between two checks that the replay is on the run's trajectory.
const CHECK_EVERY: usize = 64;

/// Replays every tick's inputs on a bare simulation, timing only its `mj_step` calls.
pub struct BareReplay<'m> {
    bare: CoSim<'m>,
    /// Time in the bare `mj_step` calls.
    spent: Duration,
    /// Time copying the run's inputs and checking the trajectory.
    aside: Duration,
    /// When the first and the last tick's replay ended, and `spent` and `aside` then: the
    /// loop's part of the run, without the setting-up before it and the files' completion
    /// after it.
    first: Option<(Instant, Duration, Duration)>,
    last: Option<(Instant, Duration, Duration)>,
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
    /// Time in the replay's own work beside it (copying the run's inputs, checking the
    /// trajectory): neither the run's nor the physics'.
    pub aside: Duration,
    /// Physics steps replayed.
    pub steps: u64,
    /// Ticks between the end of the first replayed tick and the end of the last.
    pub loop_ticks: usize,
    /// Wall time between them.
    pub loop_wall: Duration,
    /// The replay's `mj_step` time between them.
    pub loop_spent: Duration,
    /// Its own work's time between them.
    pub loop_aside: Duration,
    /// Simulated time, s, by which the replay's state was not the run's (checked every 64
    /// ticks; a scenario that moves the state itself, as the dumbbell's hold does); `None`:
    /// the same trajectory throughout.
    pub left_at: Option<f64>,
}

impl<'m> BareReplay<'m> {
    /// A replay of a `kind` run on `model` (simulating `physics` where a model error is
    /// configured), placed where the run starts, as the run places itself.
    pub fn placed(
        kind: &Scenario,
        model: &'m Model,
        physics: &'m Option<Model>,
        cfg: &Config,
    ) -> anyhow::Result<Self> {
        let mut bare = scenario::cosim(model, physics, cfg)?;
        kind.place(&mut bare, cfg)?;
        Ok(BareReplay {
            bare,
            spent: Duration::ZERO,
            aside: Duration::ZERO,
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
        let (loop_wall, loop_spent, loop_aside) = match (self.first, self.last) {
            (Some((t_first, s_first, a_first)), Some((t_last, s_last, a_last))) => {
                (t_last - t_first, s_last - s_first, a_last - a_first)
            }
            _ => (Duration::ZERO, Duration::ZERO, Duration::ZERO),
        };
        Ok(Replayed {
            spent: self.spent,
            aside: self.aside,
            steps: (self.ticks * self.bare.substeps()) as u64,
            loop_ticks: self.ticks.saturating_sub(1),
            loop_wall,
            loop_spent,
            loop_aside,
            left_at: self.left_at,
        })
    }
}

impl Observer for BareReplay<'_> {
    fn observe(&mut self, tick: &Tick) {
        if self.error.is_some() {
            return;
        }
        let t_in = Instant::now();
        self.bare.copy_inputs(tick.data);
        let t0 = Instant::now();
        let r = self.bare.bare_tick();
        let t1 = Instant::now();
        self.spent += t1 - t0;
        self.ticks += 1;
        self.error = r.err();
        // Every CHECK_EVERY ticks, to keep the bench's own work small: a trajectory once
        // left stays left.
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
        let t_out = Instant::now();
        self.aside += (t0 - t_in) + (t_out - t1);
        self.last = Some((t_out, self.spent, self.aside));
        self.first.get_or_insert((t_out, self.spent, self.aside));
    }
}

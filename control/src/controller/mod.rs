//! Controllers and the interface the loop (the co-simulation's `fipm::sim`) drives them through. Each sees
//! only a [`crate::robot::SensorSnapshot`] per tick.
//!
//! - [`stand`]: joint servos holding a nominal posture on both feet.
//! - [`fipm`]: the walking controller of the paper, FIPM or IPM mode; its laws in [`laws`],
//!   its support phases in [`gait`], its state estimation in [`estimate`].
//! - [`capture`]: the capture-point baseline, the same walker on the capture point's ankle
//!   and stepping laws.

pub mod capture;
pub mod estimate;
pub mod fipm;
pub mod gait;
pub mod laws;
pub mod stand;

use crate::precision::Format::{Fixed, Word};

use crate::robot::{NJ, SensorSnapshot, Side};

/// The walking modes' table lives in its own leaf module, which the configuration reads too;
/// it is the controllers' vocabulary, so it is named here.
pub use crate::mode::Mode;

/// Control period, s (the paper's 1000 Hz).
pub const CONTROL_PERIOD: f64 = 0.001;

/// Joint torques a controller asks for, N m, in [`crate::robot::jidx`] order. Sign: the
/// torque on the joint's distal link (the thigh at the hip, the shank at the knee, the foot
/// at the ankle) about the model's +y axis (models/README.md): x forward, z up, so a positive
/// torque turns the distal link's lower end backward and its top forward (a positive pitch
/// leans the trunk forward). The cylinders deliver it through their force loop.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Command {
    /// Desired joint torques, N m.
    pub torque: [f64; NJ],
}

/// Which feet the controller treats as supporting.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum Support {
    /// Both feet.
    Double,
    /// Single support on this leg.
    Single(Side),
}

impl Support {
    /// The trace's words for the supports (`stance`), in [`Support::label_index`] order.
    pub const LABELS: [&'static str; 3] = ["D", "L", "R"];

    /// Where this support's word is in [`Support::LABELS`].
    pub fn label_index(self) -> usize {
        match self {
            Support::Double => 0,
            Support::Single(Side::L) => 1,
            Support::Single(Side::R) => 2,
        }
    }
}

/// The controller's own view of the robot at a tick, logged beside the ground truth.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ControllerView {
    /// Estimated pendulum point x relative to the stance ankle, m (positive: ahead of it).
    /// The FIPM's pendulum point is `walk.pendulum_point`: the whole-robot COM by default,
    /// the trunk COM of eq. 31 under `--preset paper`; a controller of one's own says what
    /// it logs here.
    pub x_st: f64,
    /// Estimated COM height above the stance ankle, m.
    pub z_st: f64,
    /// Estimated pitch, rad.
    pub pitch: f64,
    /// Estimated forward velocity, m/s.
    pub vx: f64,
    /// Desired forward velocity, m/s.
    pub vx_des: f64,
    /// Support the controller assumes.
    pub support: Support,
    /// ZMP implied by the commanded stance ankle torque (eq. 9), relative to the ankle, m.
    pub zmp_cmd: f64,
    /// ZMP the ankle law asked for before eq. 16's clamp, m: equal to `zmp_cmd` unless the
    /// clamp acted (the FIPM's demand; the IPM's is its zero torque).
    pub zmp_demand: f64,
    /// Orbit energy about the stance ankle (eq. 28), J/kg.
    pub energy: f64,
    /// Commanded stance hip torque on the trunk (paper's t_h, eq. 15 and 17: J th_b'' = t_h),
    /// N m; positive pitches the trunk forward.
    pub t_hip: f64,
    /// Commanded stance ankle torque on the leg (paper's t_a, eq. 5: m x'' = m g x / z0 +
    /// (t_a - t_h) / z0), N m: positive accelerates the pendulum forward. It is minus the
    /// stance ankle's entry of [`Command::torque`], which acts on the foot.
    pub t_ankle: f64,
}

/// A swing-foot touchdown: one row of `steps.csv`.
#[derive(Debug, Clone, Copy, serde::Serialize)]
pub struct StepEvent {
    /// Time, s.
    #[serde(serialize_with = "crate::precision::decimals::<6, _>")]
    pub t: f64,
    /// The foot that touched down.
    pub foot: Side,
    /// Commanded placement x_sw (eq. 24), swing ankle relative to the COM, m.
    #[serde(serialize_with = "crate::precision::decimals::<5, _>")]
    pub x_sw_cmd: f64,
    /// Achieved placement (swing ankle relative to the COM at touchdown) minus the neutral
    /// point x_st: the two-foot position error of the paper's Figure 14d, m. Positive brakes.
    #[serde(serialize_with = "crate::precision::decimals::<5, _>")]
    pub foot_error: f64,
    /// New ankle minus old ankle, as the controller measures it, m.
    #[serde(serialize_with = "crate::precision::decimals::<5, _>")]
    pub step_length: f64,
    /// Controller's velocity estimate at touchdown, m/s.
    #[serde(serialize_with = "crate::precision::decimals::<4, _>")]
    pub vx_est: f64,
}

impl StepEvent {
    /// The columns of `steps.csv`, the fields' names in order (a test keeps them equal), so
    /// that a run with no touchdown writes the header too.
    pub const COLUMNS: [&'static str; 6] = [
        "t",
        "foot",
        "x_sw_cmd",
        "foot_error",
        "step_length",
        "vx_est",
    ];
}

/// A column a controller adds to `trace.csv` after the loop's own: its name (letters,
/// digits, `_`) and the resolution it is written at.
pub type Channel = (&'static str, crate::precision::Format);

impl ControllerView {
    /// The channels of a controller that reports itself as a pendulum
    /// ([`ControllerView::channel_values`]): the FIPM's estimates, support, ZMP command,
    /// energy and torques. Positions 0.1 mm, angles 1e-5 rad, velocities 0.1 mm/s, energy
    /// 1e-6 J/kg, torques 0.01 N m.
    pub const CHANNELS: [Channel; 10] = [
        ("vx_des", Fixed(4)),
        ("x_st", Fixed(4)),
        ("z_st", Fixed(4)),
        ("pitch_est", Fixed(5)),
        ("vx_est", Fixed(4)),
        ("stance", Word(&Support::LABELS)),
        ("zmp_cmd", Fixed(4)),
        ("energy", Fixed(6)),
        ("t_hip", Fixed(2)),
        ("t_ankle", Fixed(2)),
    ];

    /// This view's values of [`ControllerView::CHANNELS`], in order.
    pub fn channel_values(&self, out: &mut [f64]) {
        out.copy_from_slice(&[
            self.vx_des,
            self.x_st,
            self.z_st,
            self.pitch,
            self.vx,
            self.support.label_index() as f64,
            self.zmp_cmd,
            self.energy,
            self.t_hip,
            self.t_ankle,
        ]);
    }

    /// Nothing estimated or commanded yet.
    pub fn initial(support: Support) -> Self {
        ControllerView {
            x_st: 0.0,
            z_st: 0.0,
            pitch: 0.0,
            vx: 0.0,
            vx_des: 0.0,
            support,
            zmp_cmd: 0.0,
            zmp_demand: 0.0,
            energy: 0.0,
            t_hip: 0.0,
            t_ankle: 0.0,
        }
    }
}

/// A controller stepping at [`CONTROL_PERIOD`].
pub trait Controller {
    /// One control tick: sensors in, joint torques out.
    fn tick(&mut self, sensors: &SensorSnapshot) -> Command;
    /// What the controller currently believes, for the log.
    fn view(&self) -> ControllerView;
    /// The support exchange of the last tick, if there was one (taken once).
    fn take_step(&mut self) -> Option<StepEvent> {
        None
    }
    /// The columns it adds to `trace.csv` after the loop's own (time, ground truth, contact
    /// forces, joint angles, fall), in order: what it believes and commands. Default: none.
    fn channels(&self) -> &'static [Channel] {
        &[]
    }
    /// This tick's values of [`Controller::channels`], in order, into `out` (one per
    /// channel).
    fn channel_values(&self, _out: &mut [f64]) {}
    /// A copy of the controller as it is now, to resume a run from (a study's runs that
    /// share their beginning simulate it once and branch); `None`: it cannot be copied, and
    /// its runs do not branch. A copy must go on exactly as the original would.
    fn snapshot(&self) -> Option<Box<dyn Controller + Send>> {
        None
    }
    /// Its state as bytes, for a run in another process to go on from
    /// ([`Controller::load_state`]; `fipm run --save-state-at`): what changes as it runs,
    /// not what it was built from (the run that loads it builds it again from the same
    /// robot, configuration and profile). Called between ticks, after
    /// [`Controller::take_step`]. `None`: it cannot be saved, and a run of it saves no
    /// state (the default). [`crate::state_bytes::encode`] writes any serde value exactly.
    fn save_state(&self) -> Option<Vec<u8>> {
        None
    }
    /// Puts back a state [`Controller::save_state`] wrote, into a controller built as the
    /// saved one was: from then on it goes on exactly as the saved one went on.
    fn load_state(&mut self, _bytes: &[u8]) -> anyhow::Result<()> {
        anyhow::bail!("this controller cannot load a saved state (it saves none)")
    }
    /// Why it cannot go on, if it cannot: asked after every tick, and a `Some` ends the run
    /// with that error (the run's partial files removed, as for any failed run). A
    /// controller written in Python (`python/`) that raised says so here. Default: never.
    fn failure(&mut self) -> Option<anyhow::Error> {
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn steps_csv_columns_are_the_step_events_fields() {
        let ev = StepEvent {
            t: 1.0,
            foot: Side::L,
            x_sw_cmd: 0.1,
            foot_error: 0.0,
            step_length: 0.2,
            vx_est: 0.3,
        };
        let mut w = csv::Writer::from_writer(vec![]);
        w.serialize(ev).unwrap();
        let text = String::from_utf8(w.into_inner().unwrap()).unwrap();
        assert_eq!(text.lines().next().unwrap(), StepEvent::COLUMNS.join(","));
    }
}

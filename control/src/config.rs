//! Run configuration: defaults, overridden by a TOML file, overridden by `--set KEY=VALUE`.
//!
//! Every key has a default here and is checked by name: an unknown key, a value of the wrong
//! type, NaN, infinite or out of range is an error naming the key and the accepted range.

use std::collections::BTreeMap;
use std::path::Path;

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use crate::mode::Mode;

/// A configuration problem, naming the offending key.
#[derive(Debug, thiserror::Error)]
pub enum ConfigError {
    /// The TOML file could not be read.
    #[error("cannot read config file {path}")]
    Read {
        /// The file.
        path: String,
        /// Why.
        source: std::io::Error,
    },
    /// TOML syntax, unknown key or wrong type.
    #[error("{origin}: {message}")]
    Parse {
        /// The file, or `--set KEY=VALUE`.
        origin: String,
        /// The parser's message, naming the key.
        message: String,
    },
    /// A value outside its range.
    #[error("{key} = {value}: {requirement}")]
    Range {
        /// Dotted key, e.g. `sim.duration`.
        key: String,
        /// The value given.
        value: f64,
        /// What is accepted.
        requirement: String,
    },
}

/// Simulation settings.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct SimConfig {
    /// Simulated duration, s.
    #[schemars(extend("exclusiveMinimum" = 0.0), range(min = CONTROL_TICK, max = 3600.0))]
    pub duration: f64,
    /// Physics timestep, s; must divide the 1 ms control period.
    #[schemars(range(min = 1e-6, max = CONTROL_TICK))]
    pub timestep: f64,
    /// Fall when the trunk COM drops below this fraction of its nominal height.
    #[schemars(range(min = 0.1, max = 0.99))]
    pub fall_height_ratio: f64,
    /// Fall when |pitch| exceeds this, rad.
    #[schemars(range(min = 0.05, max = 1.57))]
    pub fall_pitch: f64,
}

impl Default for SimConfig {
    fn default() -> Self {
        SimConfig {
            duration: 10.0,
            timestep: 0.0005,
            fall_height_ratio: 0.7,
            fall_pitch: 0.8,
        }
    }
}

/// Gains of the `stand` controller: a PID servo per joint.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct StandConfig {
    /// Trunk COM height above the ankles to hold, m (the paper's z0).
    #[schemars(range(min = 0.3, max = 1.0))]
    pub z0: f64,
    /// Joint stiffness, N m/rad.
    #[schemars(extend("exclusiveMinimum" = 0.0))]
    pub kp: f64,
    /// Joint damping, N m s/rad.
    #[schemars(range(min = 0.0))]
    pub kd: f64,
    /// Joint integral gain, N m/(rad s).
    #[schemars(range(min = 0.0))]
    pub ki: f64,
    /// Cut-off of the filter on differentiated joint angles, Hz.
    #[schemars(range(min = 1.0, max = 500.0))]
    pub velocity_cutoff: f64,
}

impl Default for StandConfig {
    fn default() -> Self {
        StandConfig {
            z0: 0.70,
            kp: 3000.0,
            kd: 60.0,
            ki: 6000.0,
            velocity_cutoff: 60.0,
        }
    }
}

/// The walking controller (`walk`, `step`). Units in each field; values and reasons in
/// docs/configuration.md.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct WalkConfig {
    /// COM height above the stance ankle to hold (eq. 14), m.
    #[schemars(range(min = 0.3, max = 1.0))]
    pub z0: f64,
    /// Desired pitch, rad.
    #[schemars(range(min = -0.5, max = 0.5))]
    pub pitch_des: f64,
    /// Pitch servo natural frequency (eq. 20), rad/s.
    #[schemars(extend("exclusiveMinimum" = 0.0))]
    pub pitch_wn: f64,
    /// Pitch servo damping ratio (eq. 20).
    #[schemars(extend("exclusiveMinimum" = 0.0))]
    pub pitch_xi: f64,
    /// Response time dT of the ankle velocity law (eq. 21-22), s.
    #[schemars(extend("exclusiveMinimum" = 0.0))]
    pub ankle_dt: f64,
    /// Margin kept between the commanded ZMP and the heel or toe, m.
    #[schemars(range(min = 0.0, max = 0.05))]
    pub zmp_margin: f64,
    /// Foot placement gain on the velocity error (eq. 24), s.
    #[schemars(range(min = 0.0))]
    pub placement_kp: f64,
    /// Foot placement gain on the displacement error (eq. 24's integral term), 1.
    #[schemars(range(min = 0.0))]
    pub placement_ki: f64,
    /// Gain from the displacement error to the ankle law's velocity target, 1/s (0: eq. 22 as
    /// written, which lets a FIPM body rest wherever it was pushed).
    #[schemars(range(min = 0.0, max = 10.0))]
    pub position_gain: f64,
    /// Largest |x_sw| (the paper's swing range), m.
    #[schemars(range(min = 0.01, max = 0.4))]
    pub placement_limit: f64,
    /// Feed the profile's acceleration forward in the ankle law (eq. 21 exact; false: the
    /// paper's eq. 22, which lags every ramp).
    pub accel_feedforward: bool,
    /// Neutral point of eq. 24: "mirror" (the paper's x_st) or "orbit".
    pub placement_neutral: Neutral,
    /// The pendulum point: "robot_com" (the whole robot's COM from the joint angles and the
    /// link masses) or "trunk_com" (the paper's eq. 31: the trunk COM, legs massless).
    pub pendulum_point: PendulumPoint,
    /// Swing foot lift and descent (eq. 25): "clock" (up for half the step period, then
    /// down) or "phase" (the paper's: up while the body moves toward the support, down
    /// while it moves away).
    pub swing_timing: SwingTiming,
    /// The vertical force of the ZMP limit (eq. 16): "touch" (the stance foot's touch
    /// sensor: the load the foot really carries) or "model" (the paper's m (g + z'')).
    pub zmp_load: ZmpLoad,
    /// Step frequency (eq. 25), Hz.
    #[schemars(range(min = 0.5, max = 5.0))]
    pub step_frequency: f64,
    /// Swing foot lift height z_sw0 (eq. 25), m.
    #[schemars(range(min = 0.005, max = 0.15))]
    pub lift_height: f64,
    /// Fraction of the step period over which the swing foot travels to its placement.
    #[schemars(range(min = 0.2, max = 1.0))]
    pub swing_fraction: f64,
    /// Touch force that counts as touchdown, N.
    #[schemars(extend("exclusiveMinimum" = 0.0))]
    pub touchdown_force: f64,
    /// Natural frequency of the height servo (body mass on the stance knee), rad/s.
    #[schemars(range(min = 1.0, max = 200.0))]
    pub height_wn: f64,
    /// Damping ratio of the height servo.
    #[schemars(extend("exclusiveMinimum" = 0.0))]
    pub height_xi: f64,
    /// Swing hip and knee servo stiffness, N m/rad.
    #[schemars(extend("exclusiveMinimum" = 0.0))]
    pub swing_kp: f64,
    /// Swing hip and knee servo damping, N m s/rad.
    #[schemars(range(min = 0.0))]
    pub swing_kd: f64,
    /// Foot levelling stiffness on the foot's world angle, N m/rad (0: the paper's eq. 36, no
    /// swing ankle torque). It is zero for a foot flat on the ground, so in stance it only
    /// acts when the foot rolls onto its heel or toe.
    #[schemars(range(min = 0.0))]
    pub foot_level_kp: f64,
    /// Foot levelling damping on the foot's world angular rate, N m s/rad.
    #[schemars(range(min = 0.0))]
    pub foot_level_kd: f64,
    /// Cut-off of the filtered derivative of the kinematic COM position, Hz.
    #[schemars(range(min = 0.5, max = 200.0))]
    pub velocity_cutoff: f64,
    /// Below this the velocity estimate follows the kinematics, above it the
    /// integrated accelerometer, Hz.
    #[schemars(range(min = 0.1, max = 100.0))]
    pub velocity_crossover: f64,
    /// Cut-off of the joint-rate filters, Hz.
    #[schemars(range(min = 1.0, max = 500.0))]
    pub joint_velocity_cutoff: f64,
    /// Cut-off of the accelerometer filter used by eq. 16, Hz.
    #[schemars(range(min = 0.5, max = 200.0))]
    pub accel_cutoff: f64,
    /// Under eq. 25's phase timing, the swing foot first rises to z_sw0 at the start of each
    /// support, then follows eq. 25 (held at z_sw0 while the body approaches the support,
    /// down while it moves away), and a touchdown counts only once the foot has risen and
    /// its touch sensor has read it unloaded (a reading: `lift_each_support`). false: eq. 25
    /// from the first tick, a touchdown any time after 0.6 of the step period.
    pub lift_each_support: bool,
    /// Under eq. 25's phase timing, a body that at its present speed would not reach its
    /// support within one step period (1 / `step_frequency`) counts as at rest, not as
    /// approaching, so the swing foot comes down (a reading: `rest_descent`). false: eq. 25's
    /// sign of x v alone, which holds the foot up for as long as the body creeps toward
    /// its support.
    pub rest_descent: bool,
    /// The swing foot's horizontal path to its placement: "clock" (a smooth step over
    /// `swing_fraction` of the period) or "lift" (in proportion to how far it has risen:
    /// over the target once it reaches z_sw0).
    pub swing_path: SwingPath,
    /// The swing ankle holds the foot level on its world angle (`foot_level_kp`, `kd`;
    /// a reading of eq. 36's t_asw = 0); false: no swing ankle torque at all.
    pub swing_foot_level: bool,
    /// The stance ankle adds the same levelling term (a departure: not in eq. 22).
    pub stance_foot_level: bool,
    /// The stance hip supplies eq. 17's t_h net of the swing hip's reaction on the trunk (a
    /// reading: t_h is the torque on the body); false: the stance hip applies t_h alone.
    pub hip_reaction: bool,
    /// Eq. 17 plus a feedforward of the leg force's moment about the trunk COM (a
    /// departure: the paper's hip is at the COM).
    pub pitch_leg_moment: bool,
    /// Eq. 24 on the state predicted at touchdown, the pendulum run on the commanded ZMP for
    /// the rest of the clock's period (a departure); false: on the state now, as written.
    pub placement_predict: bool,
    /// Eq. 22's gain k = m z / dT on the measured pendulum height z_st (a departure); false:
    /// the paper's k = m z0 / dT.
    pub ankle_gain_measured: bool,
    /// In flight (both feet's touch sensors under 1 N: an impact or a bounce lifted them),
    /// the velocity estimate holds its value, as no ground force changes the whole robot's
    /// horizontal COM velocity (the trunk's, under `pendulum_point = "trunk_com"`, only
    /// nearly: the legs swing), and the dead reckoning carries the stance ankle along with the body,
    /// re-anchoring it where a foot comes down (a departure); false: the stance-leg
    /// kinematics (eq. 31) throughout, which take a foot in the air for one on the ground.
    /// Under `noise.touch` of a few N a foot in the air often reads over 1 N, and those
    /// ticks fall back to the kinematics.
    pub ballistic_flight: bool,
    /// The ankles are limp: the simulated robot's ankle cylinders have no leakage and the
    /// ankle joints no damping (what `model.ankle_passive_scale = 0` does), so a stance foot
    /// carries no ankle moment the controller did not command. The IPM's own value (true,
    /// its `[walk.ipm]` table): with no commanded stance torque its foot is then a point, as
    /// the paper's IPM is; the FIPM's false.
    pub limp_ankles: bool,
}

impl WalkConfig {
    /// The horizon eq. 25 looks ahead for the body's arrival at its support, s: one step
    /// period under the `rest_descent` reading, else for ever (`phase_swing_height` in the
    /// controller's gait).
    pub fn rest_horizon(&self) -> f64 {
        if self.rest_descent {
            1.0 / self.step_frequency
        } else {
            f64::INFINITY
        }
    }
}

impl Default for WalkConfig {
    fn default() -> Self {
        WalkConfig {
            z0: 0.70,
            pitch_des: 0.0,
            pitch_wn: 15.0,
            pitch_xi: 0.9,
            ankle_dt: 0.2,
            zmp_margin: 0.015,
            placement_kp: 0.1,
            placement_ki: 0.15,
            // Scanned at 1.5, 1.8, 2.0 and 2.5 over every default target on MuJoCo's soft
            // default ground (before the ground that holds a foot, models/README.md
            // "Ground"): 1.8 the best of them.
            position_gain: 1.8,
            placement_limit: 0.2,
            placement_neutral: Neutral::Orbit,
            pendulum_point: PendulumPoint::RobotCom,
            swing_timing: SwingTiming::Clock,
            zmp_load: ZmpLoad::Touch,
            accel_feedforward: false,
            step_frequency: 2.5,
            lift_height: 0.04,
            swing_fraction: 0.8,
            touchdown_force: 100.0,
            // Scanned on the ground that holds a foot (models/README.md, "Ground") at 70,
            // 80, 90, 100 and 110: above 70 the fast profile's height error falls, but
            // stepping in place drifts and the dumbbell's return wanders (issue 43's note).
            height_wn: 70.0,
            height_xi: 1.2,
            swing_kp: 800.0,
            swing_kd: 60.0,
            foot_level_kp: 200.0,
            foot_level_kd: 3.0,
            velocity_cutoff: 30.0,
            velocity_crossover: 3.0,
            joint_velocity_cutoff: 60.0,
            accel_cutoff: 20.0,
            lift_each_support: true,
            rest_descent: true,
            swing_path: SwingPath::Clock,
            swing_foot_level: true,
            stance_foot_level: true,
            hip_reaction: true,
            pitch_leg_moment: true,
            placement_predict: true,
            ankle_gain_measured: true,
            ballistic_flight: true,
            limp_ankles: false,
        }
    }
}

/// The capture-point baseline's own laws (`--mode capture-point`,
/// `control/src/controller/capture.rs`): the stance ankle puts the CoP at p = (1 + k) (xi - xi_nom)
/// within the sole, the swing foot lands on the capture point predicted at touchdown less
/// the LIPM's step offset. Everything else (pitch, height, swing leg, timing, estimators,
/// `walk.zmp_margin`, `walk.placement_limit`) is `[walk]`'s, as for the FIPM.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct CaptureConfig {
    /// Ankle gain k on the capture point's error xi - xi_nom (the CoP command is
    /// (1 + k) times it, so the error decays at k sqrt(g / z)), 1.
    #[schemars(range(min = 0.0, max = 20.0))]
    pub cop_gain: f64,
    /// Gain from the displacement error x - x_d to the velocity the gait is made for
    /// (v_d less it), 1/s: what brings a pushed body back.
    #[schemars(range(min = 0.0, max = 10.0))]
    pub position_gain: f64,
    /// Share of the LIPM's step offset b = v T / (e^(w T) - 1) the foot lands behind the
    /// capture point, 1 (0: on the capture point, which stops the body at each step).
    #[schemars(range(min = 0.0, max = 3.0))]
    pub offset_scale: f64,
}

impl Default for CaptureConfig {
    fn default() -> Self {
        CaptureConfig {
            cop_gain: 1.0,
            position_gain: 1.0,
            offset_scale: 1.0,
        }
    }
}

/// How the swing foot moves forward to its placement.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq, Eq, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum SwingPath {
    /// A smooth step in time over `walk.swing_fraction` of the step period.
    Clock,
    /// In proportion to the foot's rise: over its target once it has reached z_sw0.
    Lift,
}

/// The neutral point of eq. 24: where the swing foot goes when the velocity is right.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq, Eq, JsonSchema)]
#[serde(rename_all = "lowercase")]
pub enum Neutral {
    /// The paper's: x_sw = x_st at touchdown (mirror the stance), which keeps the orbit
    /// energy, including a wrong one.
    Mirror,
    /// The placement that lands on the orbit of the desired velocity, E = v_d |v_d| / 2
    /// (eq. 28): the mirror point in steady walking, the capture point at v_d = 0.
    Orbit,
}

/// The pendulum point of the walking controller's laws.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq, Eq, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum PendulumPoint {
    /// The whole robot's COM (the legs carry a quarter of the mass).
    RobotCom,
    /// The trunk COM of eq. 31, as the paper's massless-leg model has it.
    TrunkCom,
}

/// When the swing foot rises and falls.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq, Eq, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum SwingTiming {
    /// Up for half a step period, then down until touchdown.
    Clock,
    /// Eq. 25: up while the body moves toward the stance ankle, down while it moves away.
    Phase,
}

/// The vertical force the ZMP limit divides by.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq, Eq, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum ZmpLoad {
    /// Eq. 16's m (g + z''), from the accelerometer.
    Model,
    /// The stance foot's touch sensor.
    Touch,
}

/// A named setting: a set of keys with the values that restore the paper.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq, Eq, JsonSchema, Default)]
#[serde(rename_all = "lowercase")]
pub enum Preset {
    /// Our defaults, every departure from the paper on.
    #[default]
    Default,
    /// Every departure off: the paper's laws as published ([`DEPARTURES`]).
    Paper,
}

impl std::str::FromStr for Preset {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "default" => Ok(Preset::Default),
            "paper" => Ok(Preset::Paper),
            _ => Err(format!("unknown preset {s:?}, expected default or paper")),
        }
    }
}

/// One departure of our controller from the paper, and the settings that undo it.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct Departure {
    /// Short name, used in tables and file names.
    pub name: &'static str,
    /// What it is and why.
    pub what: &'static str,
    /// The keys and the values (TOML) that switch it off.
    pub paper: &'static [(&'static str, &'static str)],
}

/// Every departure from the paper the walking controller makes: a law the paper states,
/// replaced by another. The `paper` preset switches all of them off.
pub const DEPARTURES: &[Departure] = &[
    Departure {
        name: "robot_com",
        what: "pendulum point = whole-robot COM, not the trunk COM of eq. 31 (the legs carry 25 % of the mass)",
        paper: &[("walk.pendulum_point", "\"trunk_com\"")],
    },
    Departure {
        name: "orbit_neutral",
        what: "eq. 24's neutral point lands on the orbit of v_d, not the mirror point x_st",
        paper: &[("walk.placement_neutral", "\"mirror\"")],
    },
    Departure {
        name: "position_feedback",
        what: "displacement error fed into eq. 22's velocity target",
        paper: &[("walk.position_gain", "0.0")],
    },
    Departure {
        name: "foot_levelling",
        what: "a levelling torque on the stance ankle too (eq. 22 alone sets it)",
        paper: &[("walk.stance_foot_level", "false")],
    },
    Departure {
        name: "touch_load",
        what: "eq. 16's vertical force is what the stance foot's touch sensor measures, not m (g + z'')",
        paper: &[("walk.zmp_load", "\"model\"")],
    },
    Departure {
        name: "clock_swing",
        what: "swing foot up for half a period then down, not eq. 25's phase-triggered lift and descent",
        paper: &[("walk.swing_timing", "\"phase\"")],
    },
    Departure {
        name: "leg_moment",
        what: "eq. 17 plus a feedforward of the leg force's moment about the trunk COM",
        paper: &[("walk.pitch_leg_moment", "false")],
    },
    Departure {
        name: "touchdown_prediction",
        what: "eq. 24 on the state the pendulum predicts at the clock's touchdown, not on the state now",
        paper: &[("walk.placement_predict", "false")],
    },
    Departure {
        name: "measured_height_gain",
        what: "eq. 22's k = m z_st / dT on the measured height, not m z0 / dT",
        paper: &[("walk.ankle_gain_measured", "false")],
    },
    Departure {
        name: "ballistic_flight",
        what: "in flight (no foot loaded) the velocity estimate holds and the position moves at it, not eq. 31's kinematics from a stance foot in the air",
        paper: &[("walk.ballistic_flight", "false")],
    },
];

/// One reading: where the paper is silent and any implementation must choose, the choice,
/// the paper's words it rests on, and the settings of the reading and of its alternative.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct Reading {
    /// Short name, used in tables and file names.
    pub name: &'static str,
    /// What the reading is.
    pub what: &'static str,
    /// The paper's words it rests on.
    pub rests_on: &'static str,
    /// The keys and values (TOML) of the reading; the `paper` preset sets them.
    pub paper: &'static [(&'static str, &'static str)],
    /// The keys and values of the alternative (the reading switched off).
    pub off: &'static [(&'static str, &'static str)],
}

/// Every reading of the paper the walking controller makes; the `paper` preset switches all
/// of them on.
pub const READINGS: &[Reading] = &[
    Reading {
        name: "lift_each_support",
        what: "under eq. 25 the swing foot first rises to z_sw0 at the start of each support (the first support's at the first tick: how a gait starts from rest), then is held while the body approaches the support and lowered while it moves away; a touchdown counts only after the foot rose and left the ground",
        rests_on: "\"One single step is composed of the swing foot's lifting up and touchdown\" (eq. 26 assumes a full rise each step); eq. 25 does not say what starts a rise when the body is at rest over its support",
        paper: &[("walk.lift_each_support", "true")],
        off: &[("walk.lift_each_support", "false")],
    },
    Reading {
        name: "rest_descent",
        what: "under eq. 25 a body that at its present speed would not reach its support within one step period counts as at rest, not approaching: the swing foot comes down (the step ends) instead of being held up while the body creeps toward its support",
        rests_on: "eq. 25 in words (the foot rises while the body moves toward the support and descends while it moves away) and eq. 26 (\"one single step is composed of the swing foot's lifting up and touchdown\", f_step = z'_sw / (2 z_sw0)); the paper does not say what the foot does with the body at rest over its support, where the sign of x v no longer times a step, and its robot stepped in place through the whole dumbbell test (Figure 14 (a))",
        paper: &[("walk.rest_descent", "true")],
        off: &[("walk.rest_descent", "false")],
    },
    Reading {
        name: "lift_path",
        what: "the swing foot moves forward in proportion to its rise, over its placement once at z_sw0",
        rests_on: "eq. 34-35 give the swing leg from x_sw and z_sw; the paper gives no horizontal path, and under eq. 25 the rise is the swing's only clock",
        paper: &[("walk.swing_path", "\"lift\"")],
        off: &[("walk.swing_path", "\"clock\"")],
    },
    Reading {
        name: "swing_attitude",
        what: "the swing ankle holds the foot level on its world angle (a PD of 200 N m/rad, 3 N m s/rad: the foot's own weight and inertia, not the pendulum's)",
        rests_on: "eq. 36, t_asw = 0, read as no swing ankle torque on the pendulum (\"the torque of the swing ankle is set to zero\"); the paper does not say how its swing foot stays flat, and a hydraulic ankle at zero command is not a free hinge",
        paper: &[("walk.swing_foot_level", "true")],
        off: &[("walk.swing_foot_level", "false")],
    },
    Reading {
        name: "trunk_torque",
        what: "the stance hip supplies eq. 17's t_h net of the swing hip's reaction, so the trunk feels t_h",
        rests_on: "eq. 15 and 17: J th_b'' = t_h is the torque on the body; the paper's massless swing leg needs no hip torque, ours does",
        paper: &[("walk.hip_reaction", "true")],
        off: &[("walk.hip_reaction", "false")],
    },
];

/// Whether every key of `pairs` has its value in the serialized configuration `have`.
fn keys_match(have: &toml::Table, pairs: &[(&str, &str)]) -> bool {
    pairs.iter().all(|(key, value)| {
        let (s, k) = key.split_once('.').expect("dotted");
        let want = parse_value(value).expect("a TOML value");
        let got = &have[s][k];
        match (
            got.as_float(),
            want.as_float().or(want.as_integer().map(|i| i as f64)),
        ) {
            (Some(a), Some(b)) => a == b,
            _ => *got == want,
        }
    })
}

impl Preset {
    /// Its name in files and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Preset::Default => "default",
            Preset::Paper => "paper",
        }
    }

    /// The `--set` pairs of this preset: for `paper`, every departure off, every reading on,
    /// and the gains fitted under them ([`PAPER_GAINS`]).
    pub fn sets(self) -> Vec<String> {
        match self {
            Preset::Default => Vec::new(),
            Preset::Paper => DEPARTURES
                .iter()
                .flat_map(|d| d.paper.iter())
                .chain(READINGS.iter().flat_map(|r| r.paper.iter()))
                .chain(PAPER_GAINS.iter())
                .map(|(k, v)| format!("{k}={v}"))
                .collect(),
        }
    }
}

/// The values the paper does not give, as `--preset paper` sets them: the gains, the
/// robot's sole (heel and toe about the ankle, `[robot]`) and the dumbbell's restitution
/// (within its reading's range, models/README.md), fitted to every target of Figures
/// 7, 12, 14 and 15 at once under the paper's laws at the preset's ZMP margin
/// (`walk.zmp_margin` 0.015) by `studies/fit-paper-all.toml` from three starts
/// (`scripts/fit_all.sh`, which writes the lowest-cost winner to `studies/fitted-paper.toml`;
/// a test holds these to that file). The default preset keeps fipm's own. They are the
/// FIPM's: a mode's own `[walk.MODE]` values (the IPM's) stay over them.
pub const PAPER_GAINS: &[(&str, &str)] = &[
    ("walk.placement_kp", "0.006468"),
    ("walk.placement_ki", "0.02762"),
    ("walk.ankle_dt", "0.1"),
    ("walk.lift_height", "0.03233"),
    ("walk.height_wn", "65.1"),
    ("robot.heel_scale", "0.9484"),
    ("robot.toe_scale", "0.8104"),
    ("dumbbell.restitution", "0.218"),
];

/// Whether the `KEY=VALUE` set is one of [`PAPER_GAINS`].
fn is_fitted(set: &str) -> bool {
    set.split_once('=')
        .is_some_and(|(k, _)| PAPER_GAINS.iter().any(|(g, _)| *g == k.trim()))
}

/// Whether each departure of [`DEPARTURES`] is on in `cfg` (some key differs from the
/// paper's value), by name, in order.
pub fn departures_on(cfg: &Config) -> Vec<(&'static str, bool)> {
    let have = toml::Table::try_from(cfg).expect("config serializes");
    DEPARTURES
        .iter()
        .map(|d| (d.name, !keys_match(&have, d.paper)))
        .collect()
}

/// Whether each reading of [`READINGS`] is on in `cfg` (every key at the reading's value),
/// by name, in order.
pub fn readings_on(cfg: &Config) -> Vec<(&'static str, bool)> {
    let have = toml::Table::try_from(cfg).expect("config serializes");
    READINGS
        .iter()
        .map(|r| (r.name, keys_match(&have, r.paper)))
        .collect()
}

/// The values our defaults give the keys of `pairs`, as `--set` pairs (a departure switched
/// on from the paper preset).
pub fn default_values(pairs: &[(&str, &str)]) -> Vec<(String, String)> {
    let have = toml::Table::try_from(Config::default()).expect("config serializes");
    pairs
        .iter()
        .map(|(key, _)| {
            let (s, k) = key.split_once('.').expect("dotted");
            (key.to_string(), have[s][k].to_string())
        })
        .collect()
}

/// Benchmark settings.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct BenchConfig {
    /// Simulated seconds per timed round, s (10: the default `fipm run step`'s).
    #[schemars(extend("exclusiveMinimum" = 0.0))]
    pub round_seconds: f64,
    /// Rounds, each a run with bare `mj_step` replaying it in lock step.
    #[schemars(range(min = 1, max = 1000))]
    pub rounds: u32,
}

impl Default for BenchConfig {
    fn default() -> Self {
        BenchConfig {
            round_seconds: 10.0,
            rounds: 5,
        }
    }
}

/// The Figure 7 experiment on the reduced model (`[phase]` in the configuration): its pushes
/// and its integration; the laws it runs are `[walk]`'s.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct PhaseConfig {
    /// Integration step, s.
    #[schemars(range(min = 1e-5, max = 0.01))]
    pub dt: f64,
    /// Simulated time after each push, s.
    #[schemars(range(min = 0.01, max = 600.0))]
    pub duration: f64,
    /// A and F push a body moving at this speed towards its support on the E = 0 orbit, m/s
    /// (0.2 m/s makes the paper's energies: E = v dv + dv^2 / 2); O pushes a body at rest over
    /// its support (the paper's critical point). At most a profile's 0.6 m/s: `--mujoco`
    /// walks the whole robot at it.
    #[schemars(range(min = 0.0, max = 0.6))]
    pub trigger_speed: f64,
    /// Velocity change of disturbance A, m/s.
    #[schemars(range(min = -1.0, max = 1.0))]
    pub a_dv: f64,
    /// Velocity change of disturbance F, m/s.
    #[schemars(range(min = -1.0, max = 1.0))]
    pub f_dv: f64,
    /// Velocity change of disturbance O, m/s.
    #[schemars(range(min = -1.0, max = 1.0))]
    pub o_dv: f64,
}

impl Default for PhaseConfig {
    fn default() -> Self {
        PhaseConfig {
            dt: 1e-3,
            duration: 4.0,
            trigger_speed: 0.2,
            a_dv: 0.29,
            f_dv: 0.12,
            o_dv: 0.08,
        }
    }
}

/// `[dumbbell]`: the pendulum that hits the trunk.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct DumbbellConfig {
    /// Dumbbell mass, kg.
    #[schemars(range(min = 0.1, max = 50.0))]
    pub mass: f64,
    /// Rope length, m.
    #[schemars(range(min = 0.2, max = 1.5))]
    pub rope: f64,
    /// Pull-up angle from the vertical, away from the robot, deg.
    #[schemars(range(min = 0.0, max = 80.0))]
    pub angle_deg: f64,
    /// Release time, s.
    #[schemars(range(min = 0.0, max = 3600.0))]
    pub release_time: f64,
    /// The experimenter catches the dumbbell this long after its first contact and pulls it
    /// back up out of the robot's way, so that one impact is measured rather than a series of
    /// ever weaker ones as the robot walks back into the hanging mass, s (0: never).
    #[schemars(range(min = 0.0, max = 3600.0))]
    pub catch_after: f64,
    /// Coefficient of restitution of the dumbbell's contact with the robot: the speed at
    /// which the two part over the speed at which they met, along the contact normal. The
    /// paper does not give it; a reading, with its range and reason in models/README.md
    /// ("Dumbbell"). Set through the contact's spring-damper (src/experiment/impact.rs);
    /// `summary.json`'s `restitution_measured` is what MuJoCo gave.
    #[schemars(range(min = 0.05, max = 0.95))]
    pub restitution: f64,
    /// The contact spring's undamped half-period, s: the impact's length (a damped contact lets
    /// go somewhat sooner). At least 10 physics steps (`sim.timestep`), so that the step
    /// resolves it.
    #[schemars(range(min = 0.001, max = 0.1))]
    pub contact_time: f64,
}

impl Default for DumbbellConfig {
    fn default() -> Self {
        DumbbellConfig {
            mass: 10.0,
            rope: 0.85,
            angle_deg: 30.0,
            release_time: 1.5,
            catch_after: 0.8,
            restitution: 0.3,
            contact_time: 0.01,
        }
    }
}

/// `[push]` and `[kick]`: a horizontal force pulse on a body.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct PulseConfig {
    /// Force along x, N (negative: backward).
    #[schemars(range(min = -2000.0, max = 2000.0))]
    pub force: f64,
    /// Duration, s.
    #[schemars(range(min = 0.001, max = 10.0))]
    pub duration: f64,
    /// Start, s.
    #[schemars(range(min = 0.0, max = 3600.0))]
    pub time: f64,
    /// Body it acts on (its COM): `body`, `calf_L`, ...
    pub body: String,
}

impl PulseConfig {
    /// The hand push of Figure 15(a): 150 N for 0.1 s on the trunk.
    pub fn push() -> Self {
        PulseConfig {
            force: 150.0,
            duration: 0.1,
            time: 2.0,
            body: "body".into(),
        }
    }
    /// The foot kick of Figure 15(b): 100 N for 0.1 s on the left calf.
    pub fn kick() -> Self {
        PulseConfig {
            force: 100.0,
            duration: 0.1,
            time: 2.0,
            body: "calf_L".into(),
        }
    }
}

impl Default for PulseConfig {
    fn default() -> Self {
        PulseConfig::push()
    }
}

/// `[ground]`: the contact properties of the floor (and stones), for snow.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct GroundConfig {
    /// Sliding friction of the ground.
    #[schemars(range(min = 0.01, max = 3.0))]
    pub friction: f64,
    /// Time constant of the ground's normal stiffness, s: the stiffness MuJoCo's standard
    /// `solref` (timeconst, dampratio) would give; larger is softer. The ground keeps the
    /// model's damping, which holds a loaded foot (models/README.md, "Ground").
    #[schemars(range(min = 0.002, max = 0.5))]
    pub timeconst: f64,
    /// Damping ratio of the same standard `solref`, which sets the stiffness with `timeconst`.
    #[schemars(range(min = 0.1, max = 10.0))]
    pub dampratio: f64,
}

impl GroundConfig {
    /// Snow: a soft (the stiffness of a 0.05 s contact instead of the floor's 0.02 s) and
    /// slippery (friction 0.3 instead of 1.0) ground.
    pub fn snow() -> Self {
        GroundConfig {
            friction: 0.3,
            timeconst: 0.05,
            dampratio: 1.0,
        }
    }
}

impl Default for GroundConfig {
    /// The floor of `models/robot.xml` (its `ground` class).
    fn default() -> Self {
        GroundConfig {
            friction: 1.0,
            timeconst: 0.02,
            dampratio: 1.0,
        }
    }
}

/// `[stones]`: fixed stones on the floor.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct StonesConfig {
    /// Seed of the stone layout.
    pub seed: u64,
    /// Highest stone, m.
    #[schemars(range(min = 0.0, max = 0.05))]
    pub max_height: f64,
    /// Stones per metre of floor.
    #[schemars(range(min = 0.0, max = 50.0))]
    pub density: f64,
    /// Stretch of floor covered, from x = -from to x = to, m.
    #[schemars(range(min = 0.0, max = 50.0))]
    pub from: f64,
    /// See `from`.
    #[schemars(range(min = 0.0, max = 50.0))]
    pub to: f64,
}

impl Default for StonesConfig {
    fn default() -> Self {
        StonesConfig {
            seed: 1,
            max_height: 0.02,
            density: 12.0,
            from: 1.0,
            to: 8.0,
        }
    }
}

/// `[model]`: the simulated robot differs from the one the controller believes in (model
/// error). The controller keeps reading the nominal model; only the physics changes, through
/// `mj_setConst` after the edit. 1 (and the floor's friction as in the file) is no error.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct ModelErrorConfig {
    /// Trunk mass and inertia, times the nominal, 1.
    #[schemars(range(min = 0.1, max = 10.0))]
    pub trunk_mass_scale: f64,
    /// Thigh, calf and foot masses and inertias, times the nominal, 1.
    #[schemars(range(min = 0.1, max = 10.0))]
    pub leg_mass_scale: f64,
    /// Servo-valve time constant of every cylinder, times the nominal, 1.
    #[schemars(range(min = 0.1, max = 10.0))]
    pub valve_timeconst_scale: f64,
    /// Cylinder leakage (the velocity term of the cylinder's bias force), times the nominal, 1.
    #[schemars(range(min = 0.1, max = 10.0))]
    pub leakage_scale: f64,
    /// Sliding friction of the floor (and stones), times the scenario's, 1.
    #[schemars(range(min = 0.1, max = 10.0))]
    pub friction_scale: f64,
    /// Length of each foot's sole (heel and toe about the ankle), times the nominal, 1.
    #[schemars(range(min = 0.5, max = 2.0))]
    pub foot_length_scale: f64,
    /// The ankles' passive damping (their cylinders' leakage and the joints' damping), times
    /// the nominal, 1 (0: limp, as `walk.limp_ankles` makes the IPM's by default).
    #[schemars(range(min = 0.0, max = 10.0))]
    pub ankle_passive_scale: f64,
}

impl Default for ModelErrorConfig {
    fn default() -> Self {
        ModelErrorConfig {
            trunk_mass_scale: 1.0,
            leg_mass_scale: 1.0,
            valve_timeconst_scale: 1.0,
            leakage_scale: 1.0,
            friction_scale: 1.0,
            foot_length_scale: 1.0,
            ankle_passive_scale: 1.0,
        }
    }
}

impl ModelErrorConfig {
    /// Whether the simulated robot is the nominal one.
    pub fn is_nominal(&self) -> bool {
        *self == ModelErrorConfig::default()
    }
}

/// `[robot]`: the robot itself, where the paper is silent and a figure may ask it to differ
/// from the model file: unlike `[model]` (model error), MuJoCo and the controller both see
/// it, the controller reading it from the edited model (its heel and toe sites) as it reads
/// the file's. The paper gives no foot; models/README.md gives the file's (0.1 m either side
/// of the ankle) and why. 1 and 1 are the file's robot.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct RobotConfig {
    /// The heel's distance behind the ankle, times the model file's, 1: the sole, its
    /// collision box, its touch sensor's zone and the `heel_*` site move together.
    #[schemars(range(min = 0.25, max = 2.0))]
    pub heel_scale: f64,
    /// The toe's distance ahead of the ankle, times the model file's, 1 (as `heel_scale`).
    #[schemars(range(min = 0.25, max = 2.0))]
    pub toe_scale: f64,
}

impl Default for RobotConfig {
    fn default() -> Self {
        RobotConfig {
            heel_scale: 1.0,
            toe_scale: 1.0,
        }
    }
}

impl RobotConfig {
    /// Whether this is the model file's robot (no edit).
    pub fn is_nominal(&self) -> bool {
        *self == RobotConfig::default()
    }
}

/// `[valve]`: the cylinders' force loop, closed at the 1 kHz tick on the rod force sensors
/// (0 and 0: pressure feedforward only, torque / (arm x area)).
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct ValveConfig {
    /// Proportional gain on the force error (wanted minus measured, as a joint torque), 1.
    #[schemars(range(min = 0.0, max = 20.0))]
    pub force_kp: f64,
    /// Integral gain on the force error, 1/s.
    #[schemars(range(min = 0.0, max = 2000.0))]
    pub force_ki: f64,
}

impl Default for ValveConfig {
    fn default() -> Self {
        ValveConfig {
            force_kp: 2.0,
            // 100 on MuJoCo's soft default ground; on the ground that holds a foot (harder
            // landings) the loop delivered the ankle torque with 11.7 % rms error at 100 and
            // 8.8 % at 200 (tests/walk.rs's dumbbell run).
            force_ki: 200.0,
        }
    }
}

/// `[noise]`: zero-mean Gaussian noise on what the controller reads (never on the physics or
/// the log's ground truth), independent per reading and per tick, seeded per run.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct NoiseConfig {
    /// Seed of this run's noise.
    pub seed: u64,
    /// IMU attitude (a rotation about the pitch axis), standard deviation, rad.
    #[schemars(range(min = 0.0, max = 0.2))]
    pub imu_angle: f64,
    /// Gyro, standard deviation per axis, rad/s.
    #[schemars(range(min = 0.0, max = 5.0))]
    pub gyro: f64,
    /// Accelerometer, standard deviation per axis, m/s^2.
    #[schemars(range(min = 0.0, max = 20.0))]
    pub accel: f64,
    /// Cylinder displacement sensors, standard deviation, m.
    #[schemars(range(min = 0.0, max = 0.01))]
    pub displacement: f64,
    /// Cylinder force sensors, standard deviation, N.
    #[schemars(range(min = 0.0, max = 2000.0))]
    pub force: f64,
    /// Foot touch sensors, standard deviation, N.
    #[schemars(range(min = 0.0, max = 500.0))]
    pub touch: f64,
}

impl Default for NoiseConfig {
    fn default() -> Self {
        NoiseConfig {
            seed: 0,
            imu_angle: 0.0,
            gyro: 0.0,
            accel: 0.0,
            displacement: 0.0,
            force: 0.0,
            touch: 0.0,
        }
    }
}

impl NoiseConfig {
    /// Whether every reading is exact.
    pub fn is_silent(&self) -> bool {
        [
            self.imu_angle,
            self.gyro,
            self.accel,
            self.displacement,
            self.force,
            self.touch,
        ]
        .iter()
        .all(|&s| s == 0.0)
    }
}

/// The whole configuration.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct Config {
    /// The preset the configuration started from: "default", or "paper" (every departure
    /// from the paper off, before the file's other keys and --set).
    pub preset: Preset,
    /// Simulation.
    pub sim: SimConfig,
    /// `stand` controller.
    pub stand: StandConfig,
    /// Walking controller.
    pub walk: WalkConfig,
    /// The capture-point baseline (`--mode capture-point`): its ankle and stepping laws.
    pub capture: CaptureConfig,
    /// `fipm bench`.
    pub bench: BenchConfig,
    /// `fipm phase-plane`: the reduced model.
    pub phase: PhaseConfig,
    /// `dumbbell` scenario.
    pub dumbbell: DumbbellConfig,
    /// `push` scenario.
    pub push: PulseConfig,
    /// `kick` scenario.
    #[serde(default = "PulseConfig::kick")]
    pub kick: PulseConfig,
    /// `snow` scenario: the ground.
    #[serde(default = "GroundConfig::snow")]
    pub snow: GroundConfig,
    /// `stones` scenario.
    pub stones: StonesConfig,
    /// The cylinders' force loop.
    pub valve: ValveConfig,
    /// Model error: the simulated robot against the believed one.
    pub model: ModelErrorConfig,
    /// The robot itself where the paper is silent, as both MuJoCo and the controller see it.
    pub robot: RobotConfig,
    /// Sensor noise.
    pub noise: NoiseConfig,
    /// Each walking mode's own `[walk]` values, over the shared ones: `[walk.ipm]` and
    /// `[walk.fipm]` in a file, `--set walk.ipm.KEY=VALUE` on the command line. A run uses
    /// [`Config::for_mode`], which folds its mode's table into `walk`; its `config.toml`
    /// records the values it used. Empty in a configuration made for one mode.
    #[serde(skip)]
    #[schemars(skip)]
    pub walk_modes: BTreeMap<String, toml::Table>,
}

/// Each mode's own `[walk.MODE]` defaults, from the modes' table ([`Mode::own_walk`]); a
/// mode without any has no table.
fn default_walk_modes() -> BTreeMap<String, toml::Table> {
    Mode::ALL
        .into_iter()
        .map(|m| (m.label().to_string(), m.own_walk()))
        .filter(|(_, own)| !own.is_empty())
        .collect()
}

/// A later layer's shared `[walk]` value of `field` is every mode's: it replaces what an
/// earlier layer (the defaults, the preset) gave a mode of its own.
/// [`forget_in_modes`] for a `KEY=VALUE` set: `walk.FIELD=V` forgets FIELD, and a whole
/// section, `walk={FIELD = V, ...}`, forgets each of its fields (it is as shared as they are).
fn forget_set_in_modes(modes: &mut BTreeMap<String, toml::Table>, set: &str) {
    let Some((key, value)) = set.split_once('=') else {
        return;
    };
    if key.trim() == "walk" {
        if let Ok(toml::Value::Table(fields)) = parse_value(value.trim()) {
            for field in fields.keys() {
                forget_in_modes(modes, &format!("walk.{field}"));
            }
        }
    } else {
        forget_in_modes(modes, key);
    }
}

fn forget_in_modes(modes: &mut BTreeMap<String, toml::Table>, key: &str) {
    if let Some(field) = key.trim().strip_prefix("walk.") {
        for t in modes.values_mut() {
            t.remove(field);
        }
    }
}

/// Checks `over` (one mode's table, from `origin`) against the `[walk]` section of `table`
/// (unknown keys, types) and adds it to `modes[mode]`, later keys winning.
fn add_mode_table(
    table: &toml::Table,
    modes: &mut BTreeMap<String, toml::Table>,
    mode: &str,
    over: toml::Table,
    origin: &str,
) -> Result<(), ConfigError> {
    let mut walk = table["walk"].as_table().expect("a walk section").clone();
    merge(&mut walk, over.clone(), &format!("walk.{mode}"), origin)?;
    let entry = modes.entry(mode.to_string()).or_default();
    for k in over.keys() {
        // As merge typed it (an integer where a float is meant).
        entry.insert(k.clone(), walk[k.as_str()].clone());
    }
    Ok(())
}

impl Default for Config {
    fn default() -> Self {
        Config {
            preset: Preset::Default,
            sim: SimConfig::default(),
            stand: StandConfig::default(),
            walk: WalkConfig::default(),
            capture: CaptureConfig::default(),
            bench: BenchConfig::default(),
            phase: PhaseConfig::default(),
            dumbbell: DumbbellConfig::default(),
            push: PulseConfig::push(),
            kick: PulseConfig::kick(),
            snow: GroundConfig::snow(),
            stones: StonesConfig::default(),
            valve: ValveConfig::default(),
            model: ModelErrorConfig::default(),
            robot: RobotConfig::default(),
            noise: NoiseConfig::default(),
            walk_modes: default_walk_modes(),
        }
    }
}

/// `requirement` is printed only for the error: every run's configuration passes through
/// here once a key, and formatting the bounds of each key that holds cost more than the
/// rest of the validation.
fn check(
    key: &str,
    value: f64,
    ok: bool,
    requirement: impl std::fmt::Display,
) -> Result<(), ConfigError> {
    if value.is_finite() && ok {
        Ok(())
    } else {
        Err(ConfigError::Range {
            key: key.into(),
            value,
            requirement: requirement.to_string(),
        })
    }
}

/// The most steps an episode of `fipm phase-plane` may take (phase.duration / phase.dt): six
/// episodes of rows in phase.csv, about 60 MB at this bound.
pub const MAX_PHASE_STEPS: f64 = 200_000.0;

/// The control tick, s: `controller::CONTROL_PERIOD` (a test keeps them equal; this module
/// depends on nothing else in the crate).
const CONTROL_TICK: f64 = 1e-3;

fn positive(key: &str, v: f64) -> Result<(), ConfigError> {
    check(key, v, v > 0.0, "must be a finite number > 0")
}

fn non_negative(key: &str, v: f64) -> Result<(), ConfigError> {
    check(key, v, v >= 0.0, "must be a finite number >= 0")
}

fn within(key: &str, v: f64, lo: f64, hi: f64) -> Result<(), ConfigError> {
    check(
        key,
        v,
        (lo..=hi).contains(&v),
        format_args!("must be within [{lo}, {hi}]"),
    )
}

impl Config {
    /// Defaults, then `file`, then each `KEY=VALUE` in order; then validation.
    pub fn load(file: Option<&Path>, sets: &[String]) -> Result<Self, ConfigError> {
        Self::load_over(&[], file, sets)
    }

    /// As [`Config::load`], with `defaults` (`KEY=VALUE`, a scenario's own defaults such as
    /// its duration) applied over the built-in defaults, before the preset, the file and the
    /// sets: a file's `[sim] duration` wins over a scenario's default as `--set` does.
    pub fn load_over(
        defaults: &[String],
        file: Option<&Path>,
        sets: &[String],
    ) -> Result<Self, ConfigError> {
        let overlay = match file {
            Some(path) => Some((read_table(path)?, path.display().to_string())),
            None => None,
        };
        Self::load_layers(defaults, overlay, sets)
    }

    /// As [`Config::load`], from the text of a configuration file (`origin` names it in
    /// errors): a saved run's configuration, then `sets` over it.
    pub fn load_text(text: &str, origin: &str, sets: &[String]) -> Result<Self, ConfigError> {
        let table = parse_table(text, origin)?;
        Self::load_layers(&[], Some((table, origin.to_string())), sets)
    }

    /// The dotted keys whose values differ between two configurations (the per-mode
    /// tables left out: compare configurations a mode ran, [`Config::for_mode`]).
    pub fn differing_keys(&self, other: &Config) -> Vec<String> {
        let a = toml::Table::try_from(self).expect("a configuration serializes");
        let b = toml::Table::try_from(other).expect("a configuration serializes");
        let mut keys = Vec::new();
        for k in Config::keys() {
            if value_in(&a, &k.key) != value_in(&b, &k.key) {
                keys.push(k.key.clone());
            }
        }
        keys
    }

    fn load_layers(
        defaults: &[String],
        mut overlay: Option<(toml::Table, String)>,
        sets: &[String],
    ) -> Result<Self, ConfigError> {
        let mut table = toml::Table::try_from(Config::default()).expect("defaults serialize");
        let mut modes = default_walk_modes();
        for set in defaults {
            apply_set(&mut table, set, &format!("the scenario's default {set}"))?;
            forget_set_in_modes(&mut modes, set);
        }
        // The preset comes first, whether a --set or the file names it, so that the file's
        // and the command line's own keys override it.
        let named = sets
            .iter()
            .rev()
            .find_map(|s| s.trim().strip_prefix("preset="))
            .map(|v| (v.trim().trim_matches('"').to_string(), "--set preset"))
            .or_else(|| {
                overlay.as_ref().and_then(|(t, _)| {
                    t.get("preset")
                        .and_then(|v| v.as_str())
                        .map(|v| (v.to_string(), "the configuration file's preset"))
                })
            });
        if let Some((name, origin)) = named {
            let preset: Preset = name.parse().map_err(|message| ConfigError::Parse {
                origin: origin.into(),
                message,
            })?;
            for set in preset.sets() {
                apply_set(&mut table, &set, &format!("preset {name}"))?;
                // The fitted values are the FIPM's (Figures 12-15 are its hardware runs): a
                // mode's own table (the IPM's) keeps its values over them, as over fipm's
                // defaults, so each mode walks at its own gains under either preset.
                if !is_fitted(&set) {
                    forget_set_in_modes(&mut modes, &set);
                }
            }
            table.insert("preset".into(), toml::Value::String(name));
        }
        if let Some((overlay, origin)) = overlay.take() {
            let (overlay, own) = split_mode_tables(overlay, &origin)?;
            if let Some(toml::Value::Table(w)) = overlay.get("walk") {
                for k in w.keys() {
                    forget_in_modes(&mut modes, &format!("walk.{k}"));
                }
            }
            merge(&mut table, overlay, "", &origin)?;
            typed(table.clone(), &origin)?;
            for (mode, t) in own {
                add_mode_table(&table, &mut modes, &mode, t, &origin)?;
            }
        }
        for set in sets {
            let origin = format!("--set {set}");
            if let Some((mode, field, value)) = mode_set(set, &origin)? {
                let mut t = toml::Table::new();
                t.insert(field, value);
                add_mode_table(&table, &mut modes, &mode, t, &origin)?;
                continue;
            }
            apply_set(&mut table, set, &origin)?;
            forget_set_in_modes(&mut modes, set);
        }
        modes.retain(|_, t| !t.is_empty());
        let mut cfg = typed(table, "configuration")?;
        cfg.validate()?;
        cfg.walk_modes = modes;
        for mode in cfg.walk_modes.keys() {
            cfg.for_mode(mode)?;
        }
        Ok(cfg)
    }

    /// This configuration as `mode` runs it: `[walk]` with the mode's own values
    /// ([`Config::walk_modes`]) folded in, and no per-mode tables left. A mode without a
    /// table of its own (a controller of one's own) runs the shared `[walk]`.
    pub fn for_mode(&self, mode: &str) -> Result<Config, ConfigError> {
        let Some(own) = self.walk_modes.get(mode) else {
            return Ok(Config {
                walk_modes: BTreeMap::new(),
                ..self.clone()
            });
        };
        let mut table = toml::Table::try_from(self).expect("a configuration serializes");
        let walk = table
            .get_mut("walk")
            .and_then(toml::Value::as_table_mut)
            .expect("a walk section");
        for (k, v) in own {
            walk.insert(k.clone(), v.clone());
        }
        let origin = format!("[walk.{mode}]");
        let mut cfg = typed(table, &origin)?;
        // Typing fills the skipped field from the defaults.
        cfg.walk_modes = BTreeMap::new();
        cfg.validate().map_err(|e| match e {
            ConfigError::Range {
                key,
                value,
                requirement,
            } => {
                let field = key.strip_prefix("walk.").unwrap_or(&key);
                let key = if own.contains_key(field) {
                    format!("walk.{mode}.{field}")
                } else {
                    key
                };
                ConfigError::Range {
                    key,
                    value,
                    requirement,
                }
            }
            e => e,
        })?;
        Ok(cfg)
    }

    /// The keys a TOML configuration file sets, as `--set` pairs (dotted key, TOML value),
    /// checked: a study names its runs by these, whatever file they came from.
    pub fn file_sets(path: &Path) -> Result<Vec<(String, String)>, ConfigError> {
        Config::load(Some(path), &[])?;
        let table = read_table(path)?;
        fn walk(t: &toml::Table, prefix: &str, out: &mut Vec<(String, String)>) {
            for (k, v) in t {
                let key = if prefix.is_empty() {
                    k.clone()
                } else {
                    format!("{prefix}.{k}")
                };
                match v {
                    toml::Value::Table(sub) => walk(sub, &key, out),
                    v => out.push((key, v.to_string())),
                }
            }
        }
        let mut out = Vec::new();
        walk(&table, "", &mut out);
        // The per-mode tables last: as sets, a shared walk key after them would replace them
        // (a later layer's shared value is every mode's), where in the file they win.
        let own = |k: &str| {
            let p: Vec<&str> = k.split('.').collect();
            p.len() == 3 && p[0] == "walk" && Mode::named(p[1]).is_some()
        };
        out.sort_by_key(|(k, _)| own(k));
        Ok(out)
    }

    /// The value of the numeric key `section.field` (none if there is no such key, or it is
    /// not a number).
    pub fn number(&self, key: &str) -> Option<f64> {
        let table = toml::Table::try_from(self).expect("a configuration serializes");
        key.contains('.')
            .then(|| value_in(&table, key).and_then(as_number))
            .flatten()
    }

    /// Every key with its default and meaning, in file order. Built once from the schema
    /// (about a millisecond), since every run's `config.toml` lists them.
    pub fn keys() -> &'static [KeyDoc] {
        static KEYS: std::sync::OnceLock<Vec<KeyDoc>> = std::sync::OnceLock::new();
        KEYS.get_or_init(Self::build_keys)
    }

    fn build_keys() -> Vec<KeyDoc> {
        let defaults = toml::Table::try_from(Config::default()).expect("defaults serialize");
        let schema = serde_json::to_value(schemars::schema_for!(Config)).expect("schema");
        let defs = &schema["$defs"];
        let mut keys = Vec::new();
        let sections = schema["properties"].as_object().expect("sections");
        for (section, sub) in sections {
            let def = sub["$ref"]
                .as_str()
                .and_then(|r| r.strip_prefix("#/$defs/"))
                .expect("sections and top-level keys are named types");
            let Some(values) = defaults[section].as_table() else {
                // A top-level key (the preset), not a section.
                keys.push(KeyDoc {
                    key: section.clone(),
                    section_doc: String::new(),
                    default: defaults[section].clone(),
                    doc: doc_line(&sub["description"]),
                    minimum: None,
                    maximum: None,
                    exclusive_minimum: None,
                });
                continue;
            };
            for (key, field) in defs[def]["properties"].as_object().expect("fields") {
                keys.push(KeyDoc {
                    key: format!("{section}.{key}"),
                    section_doc: doc_line(&sub["description"]),
                    default: values[key].clone(),
                    doc: doc_line(&field["description"]),
                    minimum: field["minimum"].as_f64(),
                    maximum: field["maximum"].as_f64(),
                    exclusive_minimum: field["exclusiveMinimum"].as_f64(),
                });
            }
        }
        keys
    }

    /// `fipm config`'s listing: every key with its value (these, not the defaults), its
    /// meaning and its range, a line each, then each mode's own `[walk.MODE]` values.
    pub fn listing(&self) -> String {
        let values = toml::Table::try_from(self).expect("config serializes");
        let mut text = String::new();
        for k in Config::keys() {
            let value = value_in(&values, &k.key).expect("every key has a value");
            let range = k.range().map_or(String::new(), |r| format!(" Range {r}."));
            text.push_str(&format!(
                "{:32} {:>12}  {}{range}\n",
                k.key,
                value.to_string(),
                k.doc
            ));
        }
        for (mode, own) in &self.walk_modes {
            for (key, value) in own {
                text.push_str(&format!(
                    "{:32} {:>12}  The {mode} mode's own walk.{key}, over [walk]'s ([walk.{mode}] in a file).\n",
                    format!("walk.{mode}.{key}"),
                    value.to_string(),
                ));
            }
        }
        text
    }

    /// A complete configuration file of these values, each key under its meaning, which
    /// `--config` loads back to the same configuration.
    pub fn to_toml(&self) -> String {
        let values = toml::Table::try_from(self).expect("config serializes");
        let mut text = String::new();
        let mut section = String::new();
        for k in Config::keys() {
            let Some((s, key)) = k.key.split_once('.') else {
                text.push_str(&format!("# {}\n{} = {}\n\n", k.doc, k.key, values[&k.key]));
                continue;
            };
            if s != section {
                if !section.is_empty() {
                    text.push('\n');
                }
                text.push_str(&format!("# {}\n[{s}]\n", k.section_doc));
                section = s.to_string();
            }
            text.push_str(&format!("# {}\n{key} = {}\n", k.doc, values[s][key]));
        }
        for (mode, own) in &self.walk_modes {
            text.push_str(&format!(
                "\n# The {mode} mode's own values, over [walk]'s\n[walk.{mode}]\n{}",
                toml::to_string(own).expect("a table serializes")
            ));
        }
        text
    }

    /// Range checks, by key: each numeric key against the range its field declares
    /// (`#[schemars(range(..))]`, and `extend("exclusiveMinimum" = 0.0)` for a key that must be
    /// positive), in file order; then the one check across keys.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let table = toml::Table::try_from(self).expect("a configuration serializes");
        for k in Config::keys() {
            let Some(v) = value_in(&table, &k.key).and_then(as_number) else {
                continue;
            };
            if k.exclusive_minimum == Some(0.0) {
                positive(&k.key, v)?;
            }
            match (k.minimum, k.maximum) {
                (Some(lo), Some(hi)) => within(&k.key, v, lo, hi)?,
                (Some(0.0), None) => non_negative(&k.key, v)?,
                (Some(lo), None) => check(&k.key, v, v >= lo, format_args!("must be >= {lo}"))?,
                (None, Some(hi)) => check(&k.key, v, v <= hi, format_args!("must be <= {hi}"))?,
                (None, None) => {}
            }
        }
        let substeps = CONTROL_TICK / self.sim.timestep;
        check(
            "sim.timestep",
            self.sim.timestep,
            (substeps - substeps.round()).abs() < 1e-9,
            "must divide the 1 ms control tick (e.g. 0.001, 0.0005, 0.00025)",
        )?;
        // Each of the reduced model's six episodes is a row a step in phase.csv: bounded, so
        // that the ranges' corners cannot ask for gigabytes.
        let phase_steps = self.phase.duration / self.phase.dt;
        check(
            "phase.duration",
            self.phase.duration,
            phase_steps <= MAX_PHASE_STEPS,
            format_args!(
                "with phase.dt = {} makes {phase_steps:.0} steps an episode, more than {MAX_PHASE_STEPS}; shorten it or raise phase.dt",
                self.phase.dt
            ),
        )
    }
}

/// The value of `key` (`section.field`, or a top-level key such as `preset`) in a
/// configuration's table.
pub fn value_in<'a>(table: &'a toml::Table, key: &str) -> Option<&'a toml::Value> {
    match key.split_once('.') {
        Some((s, f)) => table.get(s)?.get(f),
        None => table.get(key),
    }
}

/// A table value as a number (none for a string, a boolean, ...).
fn as_number(v: &toml::Value) -> Option<f64> {
    match v {
        toml::Value::Float(x) => Some(*x),
        toml::Value::Integer(i) => Some(*i as f64),
        _ => None,
    }
}

/// Parses a `--set` value as TOML; a bare word that is not TOML is taken as a string.
fn parse_value(text: &str) -> Result<toml::Value, String> {
    let doc: Result<toml::Table, _> = format!("v = {text}").parse();
    match doc {
        Ok(mut t) => Ok(t.remove("v").expect("parsed key")),
        Err(_)
            if !text.is_empty()
                && text
                    .chars()
                    .all(|c| c.is_ascii_alphanumeric() || "_-".contains(c)) =>
        {
            Ok(toml::Value::String(text.to_string()))
        }
        Err(e) => Err(format!("cannot parse value {text:?}: {}", e.message())),
    }
}

/// Overlays `over` on `base`, refusing keys `base` does not have and type changes, so that
/// the error names the full dotted key.
/// The known name closest to `name` by edit distance, if it is within a third of its length
/// (a typo, not another word).
fn nearest<'a>(name: &str, known: &'a [String]) -> Option<&'a str> {
    let distance = |a: &str, b: &str| {
        let b: Vec<char> = b.chars().collect();
        let mut row: Vec<usize> = (0..=b.len()).collect();
        for (i, ca) in a.chars().enumerate() {
            let mut prev = row[0];
            row[0] = i + 1;
            for j in 0..b.len() {
                let cur = row[j + 1];
                row[j + 1] = (prev + usize::from(ca != b[j]))
                    .min(row[j] + 1)
                    .min(cur + 1);
                prev = cur;
            }
        }
        row[b.len()]
    };
    known
        .iter()
        .map(|k| (distance(name, k), k))
        .min()
        .filter(|(d, _)| *d > 0 && *d <= name.len().max(3) / 3)
        .map(|(_, k)| k.as_str())
}

/// `text` as an error shows it: at most 100 characters, the rest counted, so that a runaway
/// input (a 100 kB key) gives a readable error, not a copy of itself.
fn clipped(text: &str) -> String {
    const MAX: usize = 100;
    match text.char_indices().nth(MAX) {
        None => text.to_string(),
        Some((i, _)) => format!("{}... ({} bytes in all)", &text[..i], text.len()),
    }
}

fn merge(
    base: &mut toml::Table,
    over: toml::Table,
    prefix: &str,
    origin: &str,
) -> Result<(), ConfigError> {
    for (k, v) in over {
        let key = if prefix.is_empty() {
            k.clone()
        } else {
            format!("{prefix}.{k}")
        };
        let known: Vec<String> = base.keys().cloned().collect();
        let Some(slot) = base.get_mut(&k) else {
            let hint = nearest(&k, &known)
                .map(|n| {
                    let full = if prefix.is_empty() {
                        n.to_string()
                    } else {
                        format!("{prefix}.{n}")
                    };
                    format!("did you mean `{full}`? ")
                })
                .unwrap_or_default();
            return Err(ConfigError::Parse {
                origin: clipped(origin),
                message: format!(
                    "unknown key `{}` ({hint}known here: {})",
                    clipped(&key),
                    known.join(", ")
                ),
            });
        };
        match (slot, v) {
            (toml::Value::Table(b), toml::Value::Table(o)) => merge(b, o, &key, origin)?,
            (slot @ toml::Value::Float(_), toml::Value::Integer(i)) => {
                *slot = toml::Value::Float(i as f64)
            }
            // `noise.seed=7.0`: the whole number the user meant; a fraction names the key.
            (slot @ toml::Value::Integer(_), toml::Value::Float(x)) => {
                if x.fract() != 0.0 || !x.is_finite() || x.abs() >= 9.007_199_254_740_992e15 {
                    return Err(ConfigError::Parse {
                        origin: origin.into(),
                        message: format!(
                            "`{key}` must be a whole number (an integer), got `{x}`; give e.g. `{}`",
                            if x.is_finite() { x.trunc() } else { 0.0 }
                        ),
                    });
                }
                *slot = toml::Value::Integer(x as i64)
            }
            (slot, v) if std::mem::discriminant(slot) == std::mem::discriminant(&v) => *slot = v,
            (slot, v) => {
                return Err(ConfigError::Parse {
                    origin: origin.into(),
                    message: format!(
                        "`{key}` must be a {}, got {} `{v}`",
                        slot.type_str(),
                        v.type_str()
                    ),
                });
            }
        }
    }
    Ok(())
}

/// Takes the per-mode tables (`[walk.ipm]`, `[walk.fipm]`) out of a file's table.
fn split_mode_tables(
    mut overlay: toml::Table,
    origin: &str,
) -> Result<(toml::Table, Vec<(String, toml::Table)>), ConfigError> {
    let mut own = Vec::new();
    if let Some(toml::Value::Table(walk)) = overlay.get_mut("walk") {
        for mode in Mode::ALL.map(Mode::label) {
            match walk.remove(mode) {
                None => {}
                Some(toml::Value::Table(t)) => own.push((mode.to_string(), t)),
                Some(v) => {
                    return Err(ConfigError::Parse {
                        origin: origin.into(),
                        message: format!(
                            "`walk.{mode}` must be a table of the {mode} mode's own [walk] values, got {} `{v}`",
                            v.type_str()
                        ),
                    });
                }
            }
        }
    }
    Ok((overlay, own))
}

/// A `--set walk.MODE.KEY=VALUE`: the mode, the key and the value; none for another set.
fn mode_set(set: &str, origin: &str) -> Result<Option<(String, String, toml::Value)>, ConfigError> {
    let Some((key, value)) = set.split_once('=') else {
        return Ok(None);
    };
    let parts: Vec<&str> = key.trim().split('.').collect();
    match parts[..] {
        ["walk", mode, field] if Mode::named(mode).is_some() => {
            let value = parse_value(value.trim()).map_err(|message| ConfigError::Parse {
                origin: origin.into(),
                message,
            })?;
            Ok(Some((mode.to_string(), field.to_string(), value)))
        }
        _ => Ok(None),
    }
}

/// The most a configuration or study file may hold: far above any real one, far below what
/// a wrong path (a log, a device) could make the process read.
pub const MAX_TEXT_FILE_BYTES: u64 = 16 << 20;

/// The text of `path`, which must be a regular file of at most [`MAX_TEXT_FILE_BYTES`]: a
/// FIFO would block, a device such as /dev/zero never end.
pub fn read_text_file(path: &Path) -> std::io::Result<String> {
    let bytes = read_regular_file(path, MAX_TEXT_FILE_BYTES, "a TOML file")?;
    String::from_utf8(bytes).map_err(|e| std::io::Error::new(std::io::ErrorKind::InvalidData, e))
}

/// The bytes of `path` (`kind`, e.g. "a TOML file", names what to give instead), which must
/// be a regular file of at most `max` bytes. Checked on the file opened, before reading it:
/// opened without blocking (a FIFO would block for ever), then its own metadata (a device
/// such as /dev/zero never ends, a folder has no bytes); at most `max` bytes are read even
/// if it grows meanwhile.
pub fn read_regular_file(path: &Path, max: u64, kind: &str) -> std::io::Result<Vec<u8>> {
    use std::io::Read;
    use std::os::unix::fs::OpenOptionsExt;
    let file = std::fs::OpenOptions::new()
        .read(true)
        .custom_flags(libc::O_NONBLOCK)
        .open(path)?;
    let meta = file.metadata()?;
    if !meta.is_file() {
        return Err(std::io::Error::other(format!(
            "not a regular file (a FIFO, a device or a folder); give {kind}"
        )));
    }
    if meta.len() > max {
        return Err(std::io::Error::other(format!(
            "{} bytes, more than the {max} {kind} of fipm's may hold",
            meta.len()
        )));
    }
    let mut bytes = Vec::with_capacity(meta.len() as usize);
    file.take(max + 1).read_to_end(&mut bytes)?;
    if bytes.len() as u64 > max {
        return Err(std::io::Error::other(format!(
            "grew past the {max} bytes {kind} of fipm's may hold while it was read"
        )));
    }
    Ok(bytes)
}

/// A TOML file as a table, a syntax error with its line and column.
fn read_table(path: &Path) -> Result<toml::Table, ConfigError> {
    let text = read_text_file(path).map_err(|source| ConfigError::Read {
        path: path.display().to_string(),
        source,
    })?;
    parse_table(&text, &path.display().to_string())
}

/// A configuration file's text as a table (`origin` names it in errors, with the line and
/// column).
fn parse_table(text: &str, origin: &str) -> Result<toml::Table, ConfigError> {
    let origin = origin.to_string();
    text.parse()
        .map_err(|e: toml::de::Error| ConfigError::Parse {
            origin: match e.span() {
                Some(span) => {
                    let before = &text[..span.start.min(text.len())];
                    let line = before.matches('\n').count() + 1;
                    let column = before.len() - before.rfind('\n').map_or(0, |i| i + 1) + 1;
                    format!("{origin}, line {line}, column {column}")
                }
                None => origin,
            },
            message: e.message().to_string(),
        })
}

/// Applies one `KEY=VALUE` to the table, checked against it.
fn apply_set(table: &mut toml::Table, set: &str, origin: &str) -> Result<(), ConfigError> {
    let (key, value) = set.split_once('=').ok_or_else(|| ConfigError::Parse {
        origin: origin.into(),
        message: "expected KEY=VALUE, e.g. sim.duration=5".into(),
    })?;
    let value: toml::Value = parse_value(value.trim()).map_err(|message| ConfigError::Parse {
        origin: origin.into(),
        message,
    })?;
    let mut overlay = toml::Table::new();
    let parts: Vec<&str> = key.trim().split('.').collect();
    let mut cur = &mut overlay;
    for p in &parts[..parts.len() - 1] {
        cur = cur
            .entry(p.to_string())
            .or_insert_with(|| toml::Value::Table(toml::Table::new()))
            .as_table_mut()
            .expect("fresh table");
    }
    cur.insert(parts[parts.len() - 1].to_string(), value);
    merge(table, overlay, "", origin)?;
    // Each step is typed so that an error names the step that made it. The table typed
    // before this one and only the set's section changed, so that section alone gives the
    // same error (sections are independent and default when absent) at a tenth of the
    // whole table's cost: a study loads two configurations a run.
    let section = parts[0];
    let mut changed = toml::Table::new();
    if let Some(v) = table.get(section) {
        changed.insert(section.to_string(), v.clone());
    }
    typed(changed, origin)?;
    Ok(())
}

/// One configuration key, as `fipm config` lists it. The meaning (with its unit) is the
/// doc comment of its field above: the one place a key is described.
#[derive(Debug, Clone)]
pub struct KeyDoc {
    /// Dotted key, e.g. `walk.ankle_dt`.
    pub key: String,
    /// Meaning of its section.
    pub section_doc: String,
    /// Default value.
    pub default: toml::Value,
    /// Meaning and unit.
    pub doc: String,
    /// The value's range, from the `#[schemars(...)]` beside its field: inclusive bounds,
    /// and an exclusive lower one (0 for a key that must be positive).
    pub minimum: Option<f64>,
    /// Inclusive upper bound.
    pub maximum: Option<f64>,
    /// Exclusive lower bound.
    pub exclusive_minimum: Option<f64>,
}

impl KeyDoc {
    /// The range as `fipm config` prints it (`[0.3, 1]`, `> 0`, `>= 0`), if it has one.
    pub fn range(&self) -> Option<String> {
        match (self.minimum, self.maximum, self.exclusive_minimum) {
            (Some(lo), Some(hi), _) => Some(format!("[{lo}, {hi}]")),
            (_, _, Some(lo)) => Some(format!("> {lo}")),
            (Some(lo), None, None) => Some(format!(">= {lo}")),
            (None, Some(hi), None) => Some(format!("<= {hi}")),
            (None, None, None) => None,
        }
    }
}

fn doc_line(v: &serde_json::Value) -> String {
    v.as_str()
        .unwrap_or("")
        .split_whitespace()
        .collect::<Vec<_>>()
        .join(" ")
}

/// The table as a [`Config`], or the first key whose value has the wrong type or variant.
fn typed(table: toml::Table, origin: &str) -> Result<Config, ConfigError> {
    serde_path_to_error::deserialize(toml::Value::Table(table)).map_err(|e| ConfigError::Parse {
        origin: origin.into(),
        message: format!("{}: {}", e.path(), e.inner().message()),
    })
}

#[cfg(test)]
mod tests {
    #[test]
    fn an_unknown_key_names_the_nearest_known_one() {
        let e = super::Config::load(None, &["walk.ankle_dtt=0.2".into()]).unwrap_err();
        assert!(
            e.to_string().contains("did you mean `walk.ankle_dt`?"),
            "{e}"
        );
        let e = super::Config::load(None, &["walk.zzzzzzzz=1".into()]).unwrap_err();
        assert!(!e.to_string().contains("did you mean"), "{e}");
    }

    #[test]
    fn the_control_tick_is_the_controllers() {
        assert_eq!(super::CONTROL_TICK, crate::controller::CONTROL_PERIOD);
    }

    use super::*;

    fn sets(s: &[&str]) -> Vec<String> {
        s.iter().map(|s| s.to_string()).collect()
    }

    #[test]
    fn set_overrides_default() {
        let c = Config::load(None, &sets(&["sim.duration=2", "stand.kp=1500.5"])).unwrap();
        assert_eq!(c.sim.duration, 2.0);
        assert_eq!(c.stand.kp, 1500.5);
    }

    #[test]
    fn unknown_key_is_named() {
        let e = Config::load(None, &sets(&["sim.durration=2"]))
            .unwrap_err()
            .to_string();
        assert!(e.contains("sim.durration"), "{e}");
    }

    #[test]
    fn a_bad_variant_names_its_key_and_the_choices() {
        let e = Config::load(None, &sets(&["walk.placement_neutral=foo"]))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("walk.placement_neutral: unknown variant `foo`")
                && e.contains("mirror")
                && e.contains("orbit"),
            "{e}"
        );
    }

    #[test]
    fn a_toml_syntax_error_gives_its_line() {
        let path = std::env::temp_dir().join(format!("fipm-syntax-{}.toml", std::process::id()));
        std::fs::write(&path, "[walk]\nankle_dt = 0.3\nplacement_kp = = 1\n").unwrap();
        let e = Config::load(Some(&path), &[]).unwrap_err().to_string();
        std::fs::remove_file(&path).unwrap();
        assert!(e.contains(", line 3, column "), "{e}");
    }

    #[test]
    fn the_printed_file_loads_back_to_the_same_configuration() {
        let cfg = Config::load(None, &sets(&["walk.ankle_dt=0.25", "push.body=calf_R"])).unwrap();
        let path = std::env::temp_dir().join(format!("fipm-roundtrip-{}.toml", std::process::id()));
        std::fs::write(&path, cfg.to_toml()).unwrap();
        let back = Config::load(Some(&path), &[]).unwrap();
        std::fs::remove_file(&path).unwrap();
        assert_eq!(back, cfg);
        // Every key carries a meaning from its doc comment.
        for k in Config::keys() {
            assert!(
                k.doc.split_whitespace().count() >= 2,
                "{}: {:?}",
                k.key,
                k.doc
            );
        }
    }

    #[test]
    fn nan_negative_and_wrong_type_are_rejected_by_name() {
        for (set, key) in [
            ("sim.duration=nan", "sim.duration"),
            ("stand.kp=-3", "stand.kp"),
            ("sim.timestep=0.002", "sim.timestep"),
            ("stand.kd=\"soft\"", "stand.kd"),
            ("stand.kd=soft", "stand.kd"),
        ] {
            let e = Config::load(None, &sets(&[set])).unwrap_err().to_string();
            assert!(e.contains(key), "{set}: {e}");
        }
    }
}

//! The scenarios `fipm run` knows, by name: a leaf of the experiment layer (the runner, the
//! scenarios and the studies all name them).

use std::path::Path;

use anyhow::{Result, bail};
use serde::{Deserialize, Serialize};

use crate::profile::Profile;

/// Scenarios `fipm run` knows.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ScenarioKind {
    /// Stand on both feet with joint servos.
    Stand,
    /// Walk after a desired-velocity profile (Figure 12).
    Walk,
    /// Step in place, v_d = 0.
    Step,
    /// Stepping in place, hit by the dumbbell (Figures 13-14; model models/dumbbell.xml).
    Dumbbell,
    /// A force pulse on the trunk (Figure 15a).
    Push,
    /// A force pulse on a calf (Figure 15b).
    Kick,
    /// Soft, slippery ground (Figure 15c).
    Snow,
    /// Rough ground of fixed stones (Figure 15d).
    Stones,
}

impl ScenarioKind {
    /// Every scenario, in the order of the help text.
    pub const ALL: [ScenarioKind; 8] = [
        ScenarioKind::Stand,
        ScenarioKind::Walk,
        ScenarioKind::Step,
        ScenarioKind::Dumbbell,
        ScenarioKind::Push,
        ScenarioKind::Kick,
        ScenarioKind::Snow,
        ScenarioKind::Stones,
    ];

    /// Lower-case name, as on the command line.
    pub fn name(self) -> &'static str {
        match self {
            ScenarioKind::Stand => "stand",
            ScenarioKind::Walk => "walk",
            ScenarioKind::Step => "step",
            ScenarioKind::Dumbbell => "dumbbell",
            ScenarioKind::Push => "push",
            ScenarioKind::Kick => "kick",
            ScenarioKind::Snow => "snow",
            ScenarioKind::Stones => "stones",
        }
    }

    /// Whether the walking controller runs it.
    pub fn walks(self) -> bool {
        !matches!(self, ScenarioKind::Stand)
    }

    /// The model file it runs on unless `--model` says otherwise, found by
    /// [`super::models::find`].
    pub fn model_file(self) -> &'static str {
        match self {
            ScenarioKind::Dumbbell => "dumbbell.xml",
            _ => super::models::BIPED,
        }
    }

    /// The desired-velocity profile: the file given, else the paper's session for `walk`
    /// and standing still for the others. `stand` takes none.
    pub fn profile(self, file: Option<&Path>) -> Result<Profile> {
        match (self, file) {
            (ScenarioKind::Stand, Some(_)) => {
                bail!("--profile applies to the walking scenarios, not `stand`")
            }
            (_, Some(p)) => Profile::from_csv(p),
            (ScenarioKind::Walk, None) => Ok(Profile::paper_session()),
            (_, None) => Ok(Profile::zero()),
        }
    }

    /// The duration it runs for unless told: a walk to its profile's end plus 4 s to come to
    /// rest, 20 s on snow and stones, else `sim.duration`.
    pub fn default_duration(self, profile: &Profile) -> Option<f64> {
        match self {
            ScenarioKind::Walk => Some(profile.last_change().max(0.0) + 4.0),
            ScenarioKind::Snow | ScenarioKind::Stones => Some(20.0),
            _ => None,
        }
    }
}

impl std::fmt::Display for ScenarioKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for ScenarioKind {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        ScenarioKind::ALL
            .into_iter()
            .find(|k| k.name() == s)
            .ok_or_else(|| {
                let names: Vec<_> = ScenarioKind::ALL.iter().map(|k| k.name()).collect();
                format!(
                    "unknown scenario {s:?}, expected one of {}",
                    names.join(", ")
                )
            })
    }
}

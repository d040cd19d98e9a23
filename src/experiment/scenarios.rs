//! The built-in scenarios, one [`Scenario`] value each. A new one is a value here and its
//! name in [`Scenario::ALL`], plus its settings' section in `control/src/config.rs` if it has any
//! (docs/architecture.md, "Extending it").

use std::path::Path;

use anyhow::{Result, bail};

use crate::config::Config;
use crate::mujoco::Model;
use crate::profile::Profile;
use crate::robot::RobotParams;
use crate::sim::CoSim;

use super::disturbance::{self, Disturbance, Dumbbell, Pulse};
use super::scenario::{
    BranchPoint, Scenario, Task, config_duration, load_model, no_scene_key, standing_still,
    undisturbed,
};

/// The scenarios a program added ([`Scenario::register`]), after the built-in ones.
static OWN: std::sync::Mutex<Vec<&'static Scenario>> = std::sync::Mutex::new(Vec::new());

impl Scenario {
    /// Stand on both feet with joint servos.
    pub const STAND: &'static Scenario = &Scenario {
        name: "stand",
        about: "stand on both feet (the joint servos)",
        task: Task::Stand,
        section: Some("stand"),
        ..*Scenario::STEP
    };

    /// Walk after a desired-velocity profile (Figure 12).
    pub const WALK: &'static Scenario = &Scenario {
        name: "walk",
        about: "walk the paper's session of Figure 12, or --profile's, until 4 s after its last point (the paper's: 40 s in all)",
        profile: Profile::paper_session,
        duration: walk_duration,
        ..*Scenario::STEP
    };

    /// Step in place, v_d = 0, on the flat floor, undisturbed: every other scenario is this
    /// one with what it changes (`..*Scenario::STEP`).
    pub const STEP: &'static Scenario = &Scenario {
        name: "step",
        about: "step in place (v_d = 0)",
        model_file: super::models::BIPED,
        task: Task::Walk,
        section: None,
        disturbed: false,
        profile: standing_still,
        duration: config_duration,
        scene: load_model,
        scene_key: no_scene_key,
        edit: None,
        disturbance: undisturbed,
        branch: None,
    };

    /// Stepping in place, hit by the dumbbell (Figures 13-14; models/dumbbell.xml).
    pub const DUMBBELL: &'static Scenario = &Scenario {
        name: "dumbbell",
        about: "step in place, struck by a swinging dumbbell (Figures 13-14)",
        model_file: "dumbbell.xml",
        section: Some("dumbbell"),
        disturbed: true,
        edit: Some(dumbbell_edit),
        disturbance: dumbbell,
        ..*Scenario::STEP
    };

    /// A force pulse on the trunk (Figure 15a).
    pub const PUSH: &'static Scenario = &Scenario {
        name: "push",
        about: "step in place, pushed on the trunk (Figure 15a)",
        section: Some("push"),
        disturbed: true,
        disturbance: push,
        branch: Some(BranchPoint {
            onset: push_onset,
            late: &["push.force", "push.duration", "push.body"],
        }),
        ..*Scenario::STEP
    };

    /// A force pulse on a calf (Figure 15b).
    pub const KICK: &'static Scenario = &Scenario {
        name: "kick",
        about: "step in place, kicked on a calf (Figure 15b)",
        section: Some("kick"),
        disturbed: true,
        disturbance: kick,
        branch: Some(BranchPoint {
            onset: kick_onset,
            late: &["kick.force", "kick.duration", "kick.body"],
        }),
        ..*Scenario::STEP
    };

    /// Soft, slippery ground (Figure 15c).
    pub const SNOW: &'static Scenario = &Scenario {
        name: "snow",
        about: "step in place on soft, slippery ground for 20 s (Figure 15c)",
        section: Some("snow"),
        duration: twenty_seconds,
        edit: Some(snow_edit),
        ..*Scenario::STEP
    };

    /// Rough ground of fixed stones (Figure 15d).
    pub const STONES: &'static Scenario = &Scenario {
        name: "stones",
        about: "step in place on fixed stones for 20 s (Figure 15d)",
        section: Some("stones"),
        duration: twenty_seconds,
        scene: stones_scene,
        scene_key: stones_key,
        ..*Scenario::STEP
    };

    /// Figure 7's pushes A, F and O on the reduced model of the robot (no MuJoCo stepping),
    /// one mode: what `fipm phase-plane` draws, as a run a study can score.
    pub const REDUCED: &'static Scenario = &Scenario {
        name: "reduced",
        about: "push the reduced model of Figures 6-7 with A, F and O (no MuJoCo); writes phase.csv",
        task: Task::Reduced,
        section: Some("phase"),
        ..*Scenario::STEP
    };

    /// Every built-in scenario, in the order of the help text.
    pub const ALL: [&'static Scenario; 9] = [
        Scenario::STAND,
        Scenario::WALK,
        Scenario::STEP,
        Scenario::DUMBBELL,
        Scenario::PUSH,
        Scenario::KICK,
        Scenario::SNOW,
        Scenario::STONES,
        Scenario::REDUCED,
    ];

    /// The scenario called `name`: a built-in one, or one a program added
    /// ([`Scenario::register`]); else an error listing them.
    pub fn named(name: &str) -> Result<&'static Scenario> {
        match Scenario::every().into_iter().find(|s| s.name == name) {
            Some(s) => Ok(s),
            None => bail!(
                "unknown scenario {name:?}, expected one of {}",
                Scenario::names().join(", ")
            ),
        }
    }

    /// The scenarios' names, in order: the built-in ones, then those a program added.
    pub fn names() -> Vec<&'static str> {
        Scenario::every().iter().map(|s| s.name).collect()
    }

    /// The built-in scenarios, then those a program added, in order.
    pub fn every() -> Vec<&'static Scenario> {
        let own = OWN.lock().unwrap_or_else(|e| e.into_inner());
        Scenario::ALL
            .iter()
            .copied()
            .chain(own.iter().copied())
            .collect()
    }

    /// Adds a program's own scenario to those a name finds ([`Scenario::named`]): a study
    /// file's `scenario` and an `[optimize]` objective's terms, `fipm run NAME` in a binary
    /// calling `fipm::cli::main`, and the Python bindings then name it as a built-in one
    /// (the scenarios' registry, as `Registry` is the controllers'). Its name must be
    /// plain (letters, digits, `_`, `-`) and not taken; adding the same scenario again does
    /// nothing. Process-wide, like the model files' fallback folder: a scenario is a
    /// `static`, and a study file names it wherever it is read.
    pub fn register(scenario: &'static Scenario) -> Result<()> {
        let name = scenario.name;
        let plain = !name.is_empty()
            && name
                .bytes()
                .all(|b| b.is_ascii_alphanumeric() || b == b'_' || b == b'-');
        if !plain {
            bail!("scenario name {name:?}: use letters, digits, '_' and '-' only");
        }
        scenario.check_settings()?;
        let mut own = OWN.lock().unwrap_or_else(|e| e.into_inner());
        let every = Scenario::ALL.iter().copied().chain(own.iter().copied());
        match every.into_iter().find(|s| s.name == name) {
            Some(s) if std::ptr::eq(s, scenario) => Ok(()),
            Some(_) => bail!("scenario name {name:?} is taken; pick another"),
            None => {
                own.push(scenario);
                Ok(())
            }
        }
    }

    /// The built-in scenarios a line each, for `fipm run --help`.
    pub fn help() -> String {
        let mut s = String::from("Scenarios:\n");
        for sc in Scenario::every() {
            let settings = sc
                .section
                .map_or(String::new(), |k| format!("; settings [{k}]"));
            s.push_str(&format!("  {:<9} {}{settings}\n", sc.name, sc.about));
        }
        s
    }
}

/// A walk: to its profile's last change plus 4 s to come to rest.
fn walk_duration(profile: &Profile) -> Option<f64> {
    Some(profile.last_change().max(0.0) + 4.0)
}

/// 20 s: the paper's snow and stones clips show some 20 s of stepping.
fn twenty_seconds(_: &Profile) -> Option<f64> {
    Some(20.0)
}

/// The push acts from `push.time` on, and nothing of it exists before.
fn push_onset(cfg: &Config) -> f64 {
    cfg.push.time
}

/// The kick acts from `kick.time` on, and nothing of it exists before.
fn kick_onset(cfg: &Config) -> f64 {
    cfg.kick.time
}

fn dumbbell_edit(model: &mut Model, cfg: &Config) -> Result<()> {
    Dumbbell::configure(model, &cfg.dumbbell)
}

fn snow_edit(model: &mut Model, cfg: &Config) -> Result<()> {
    disturbance::set_ground(model, &cfg.snow)
}

fn dumbbell(sim: &CoSim, cfg: &Config, out: Option<&Path>) -> Result<Box<dyn Disturbance>> {
    Ok(Box::new(Dumbbell::new(sim, &cfg.dumbbell, out)?))
}

fn push(sim: &CoSim, cfg: &Config, _: Option<&Path>) -> Result<Box<dyn Disturbance>> {
    Ok(Box::new(Pulse::new(sim, &cfg.push)?))
}

fn kick(sim: &CoSim, cfg: &Config, _: Option<&Path>) -> Result<Box<dyn Disturbance>> {
    Ok(Box::new(Pulse::new(sim, &cfg.kick)?))
}

/// The stones' scene: the model file with the configured stones laid on its floor, clear of
/// the feet as the model's foot is long. Written to a temporary file, compiled, removed;
/// the model keeps the robot file's path.
fn stones_scene(path: &Path, cfg: &Config) -> Result<Model> {
    let dir = std::env::temp_dir();
    let robot = RobotParams::from_model(&load_model(path, cfg)?)?;
    // The feet as `[robot]` makes them ([`super::feet`], applied after this scene compiles).
    let foot = (
        robot.heel * cfg.robot.heel_scale,
        robot.toe * cfg.robot.toe_scale,
    );
    let scene = disturbance::stones_scene(path, foot, &cfg.stones, &dir)?;
    let model = load_model(&scene, cfg);
    let _ = std::fs::remove_file(&scene);
    model.map(|mut m| {
        m.set_path(path);
        m
    })
}

fn stones_key(cfg: &Config) -> Result<String> {
    // The stones are laid clear of the feet, so the feet are part of the scene.
    Ok(serde_json::to_string(&(&cfg.stones, &cfg.robot))?)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A built-in scenario's section and late keys are names of `Config`'s (a section
    /// renamed in config.rs, or a typo here, fails this test instead of leaving a key that
    /// nothing reads).
    #[test]
    fn every_built_in_scenarios_settings_are_the_configurations() {
        for s in Scenario::ALL {
            s.check_settings().unwrap();
        }
        let wrong = Scenario {
            name: "wrong",
            section: Some("shove"),
            ..*Scenario::STEP
        };
        let e = wrong.check_settings().unwrap_err().to_string();
        assert!(e.contains("[shove]") && e.contains("push"), "{e}");
        let late = Scenario {
            name: "late",
            branch: Some(BranchPoint {
                onset: push_onset,
                late: &["push.forse"],
            }),
            ..*Scenario::PUSH
        };
        let e = late.check_settings().unwrap_err().to_string();
        assert!(e.contains("\"push.forse\""), "{e}");
    }
}

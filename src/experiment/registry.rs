//! Controllers by name: what `fipm run --mode`, a study's `modes` and the bench name. The
//! built-in `fipm`, `ipm`, `capture-point` and `joint-servo`, and any that a program of one's own adds before
//! it runs a study (`examples/ankle_stand.rs`).

use std::sync::Arc;

use anyhow::{Result, bail};

use crate::config::Config;
use crate::controller::capture::CapturePoint;
use crate::controller::fipm::Fipm;
use crate::controller::stand::Stand;
use crate::controller::{Controller, Mode};
use crate::profile::Profile;
use crate::robot::RobotParams;

/// A controller made for one run by its builder.
pub struct Built {
    /// The controller.
    pub controller: Box<dyn Controller>,
    /// The ZMP range it commands within, m from the ankle (heel, toe), against which the
    /// metrics count the CoP on the foot's edges; none: the foot's own edges.
    pub zmp_limits: Option<(f64, f64)>,
}

/// Makes the controller of a run from the robot as the controller may know it (read from
/// the model, [`RobotParams`]), the configuration and the desired-velocity profile.
pub type Builder<'a> = dyn FnMut(&RobotParams, &Config, &Profile) -> Result<Built> + 'a;

/// The joint servos that hold the `stand` pose ([`Stand`]): the standing scenario's own.
pub const JOINT_SERVO: &str = "joint-servo";

/// The capture-point baseline ([`CapturePoint`]): the walking controller's walker on the
/// capture point's laws.
pub const CAPTURE_POINT: &str = "capture-point";

/// The capture-point baseline, with the CoP range its ankle commands within.
pub fn capture_point(robot: &RobotParams, cfg: &Config, profile: &Profile) -> Result<Built> {
    let ctl = CapturePoint::new(
        robot.clone(),
        cfg.walk.clone(),
        &cfg.capture,
        profile.clone(),
    );
    let limits = ctl.zmp_limits();
    Ok(Built {
        controller: Box::new(ctl),
        zmp_limits: Some(limits),
    })
}

/// The walking controller in `mode`, with the ZMP range its laws command within.
pub fn built_in(mode: Mode, robot: &RobotParams, cfg: &Config, profile: &Profile) -> Built {
    let ctl = Fipm::new(robot.clone(), cfg.walk.clone(), mode, profile.clone());
    let limits = ctl.zmp_limits();
    Built {
        controller: Box::new(ctl) as Box<dyn Controller>,
        zmp_limits: Some(limits),
    }
}

/// The joint servos of `stand`, holding the configured standing pose.
pub fn joint_servo(robot: &RobotParams, cfg: &Config, _: &Profile) -> Result<Built> {
    Ok(Built {
        controller: Box::new(Stand::new(robot.clone(), cfg.stand.clone())?),
        zmp_limits: None,
    })
}

/// Makes one run's controller from the robot as read from the model, the run's
/// configuration and its desired-velocity profile. Shared by the threads of a study.
pub type MakeController = dyn Fn(&RobotParams, &Config, &Profile) -> Result<Built> + Send + Sync;

/// Controllers by name, in the order they were added.
#[derive(Clone)]
pub struct Registry {
    entries: Vec<(String, Arc<MakeController>)>,
}

impl Registry {
    /// The paper's two modes, `fipm` and `ipm` ([`Mode`]), the capture-point baseline,
    /// `capture-point`, and the standing scenario's joint servos, `joint-servo`.
    pub fn builtin() -> Self {
        let mut r = Registry {
            entries: Vec::new(),
        };
        for mode in [Mode::Fipm, Mode::Ipm] {
            r.entries.push((
                mode.label().to_string(),
                Arc::new(move |robot, cfg, profile| Ok(built_in(mode, robot, cfg, profile))),
            ));
        }
        r.entries
            .push((CAPTURE_POINT.to_string(), Arc::new(capture_point)));
        r.entries
            .push((JOINT_SERVO.to_string(), Arc::new(joint_servo)));
        r
    }

    /// Adds the controller `make` builds, as `name` (letters, digits, `_` and `-`, as a
    /// study's `modes` and `configs.NAME` write it); a name already taken is an error.
    pub fn with(
        mut self,
        name: &str,
        make: impl Fn(&RobotParams, &Config, &Profile) -> Result<Built> + Send + Sync + 'static,
    ) -> Result<Self> {
        let plain = !name.is_empty()
            && name
                .bytes()
                .all(|b| b.is_ascii_alphanumeric() || b == b'_' || b == b'-');
        if !plain {
            bail!("controller name {name:?}: use letters, digits, '_' and '-' only");
        }
        if self.get(name).is_some() {
            bail!("controller name {name:?} is taken; pick another");
        }
        self.entries.push((name.to_string(), Arc::new(make)));
        Ok(self)
    }

    /// The controller called `name`.
    pub fn get(&self, name: &str) -> Option<&MakeController> {
        self.entries
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, m)| m.as_ref())
    }

    /// The names, in order.
    pub fn names(&self) -> Vec<&str> {
        self.entries.iter().map(|(n, _)| n.as_str()).collect()
    }

    /// `name`'s controller, or an error listing the names there are.
    pub fn find(&self, name: &str) -> Result<&MakeController> {
        match self.get(name) {
            Some(m) => Ok(m),
            None => bail!(
                "unknown controller {name:?}: the controllers are {} (a program of one's own adds more, examples/ankle_stand.rs)",
                self.names().join(", ")
            ),
        }
    }
}

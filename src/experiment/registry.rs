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

/// One controller of a [`Registry`]: its name, its builder and the configuration it reads.
#[derive(Clone)]
struct Entry {
    name: String,
    make: Arc<MakeController>,
    reads: Vec<String>,
}

/// Controllers by name, in the order they were added.
#[derive(Clone)]
pub struct Registry {
    entries: Vec<Entry>,
}

/// The configuration the walking controller reads ([`Fipm::new`] is given `[walk]` alone,
/// its per-mode tables `[walk.fipm]`, `[walk.ipm]` included).
pub const FIPM_READS: [&str; 1] = ["walk."];

/// The configuration the joint servos read ([`Stand::new`] is given `[stand]` alone).
pub const JOINT_SERVO_READS: [&str; 1] = ["stand."];

/// The configuration the capture-point walker reads: the walking controller's `[walk]`
/// (its sensors, gait and servos) and its own `[capture]`.
pub const CAPTURE_POINT_READS: [&str; 2] = ["walk.", "capture."];

impl Default for Registry {
    /// [`Registry::builtin`].
    fn default() -> Self {
        Registry::builtin()
    }
}

impl Registry {
    /// The paper's two modes, `fipm` and `ipm` ([`Mode`]), the capture-point baseline,
    /// `capture-point`, and the standing scenario's joint servos, `joint-servo`.
    pub fn builtin() -> Self {
        let mut r = Registry {
            entries: Vec::new(),
        };
        let reads = |keys: &[&str]| keys.iter().map(|k| k.to_string()).collect();
        for mode in Mode::ALL {
            r.entries.push(Entry {
                name: mode.label().to_string(),
                make: Arc::new(move |robot, cfg, profile| Ok(built_in(mode, robot, cfg, profile))),
                reads: reads(&FIPM_READS),
            });
        }
        r.entries.push(Entry {
            name: CAPTURE_POINT.to_string(),
            make: Arc::new(capture_point),
            reads: reads(&CAPTURE_POINT_READS),
        });
        r.entries.push(Entry {
            name: JOINT_SERVO.to_string(),
            make: Arc::new(joint_servo),
            reads: reads(&JOINT_SERVO_READS),
        });
        r
    }

    /// Adds the controller `make` builds, as `name` (letters, digits, `_` and `-`, as a
    /// study's `modes` and `configs.NAME` write it); a name already taken is an error. It
    /// declares no configuration it reads ([`Registry::with_reads`] does): `fipm compare`
    /// labels its runs by none of the controllers' keys.
    pub fn with(
        self,
        name: &str,
        make: impl Fn(&RobotParams, &Config, &Profile) -> Result<Built> + Send + Sync + 'static,
    ) -> Result<Self> {
        self.with_reads(name, &[], make)
    }

    /// [`Registry::with`], for a controller that reads the configuration keys `reads` names:
    /// each a whole key (`walk.z0`) or a section's prefix ending in `.` (`walk.`). `fipm
    /// compare` labels a run of it with the differing keys it reads, and not with the keys
    /// only other controllers read ([`Registry::reads`]).
    pub fn with_reads(
        mut self,
        name: &str,
        reads: &[&str],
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
        self.entries.push(Entry {
            name: name.to_string(),
            make: Arc::new(make),
            reads: reads.iter().map(|k| k.to_string()).collect(),
        });
        Ok(self)
    }

    /// The controller called `name`.
    pub fn get(&self, name: &str) -> Option<&MakeController> {
        self.entry(name).map(|e| e.make.as_ref())
    }

    fn entry(&self, name: &str) -> Option<&Entry> {
        self.entries.iter().find(|e| e.name == name)
    }

    /// The names, in order.
    pub fn names(&self) -> Vec<&str> {
        self.entries.iter().map(|e| e.name.as_str()).collect()
    }

    /// The configuration `name` declares it reads: whole keys, and section prefixes ending
    /// in `.` (the built-in walking controller's `walk.`, the joint servos' `stand.`); none
    /// for a name not in the registry.
    pub fn reads(&self, name: &str) -> &[String] {
        self.entry(name).map_or(&[], |e| e.reads.as_slice())
    }

    /// Whether `key` is one a controller reads, by `reads`' keys and prefixes.
    pub fn key_in(reads: &[String], key: &str) -> bool {
        reads
            .iter()
            .any(|r| key == r || (r.ends_with('.') && key.starts_with(r.as_str())))
    }

    /// Whether some controller of the registry reads `key`: a controller's key, which
    /// labels in `fipm compare` only the runs whose controller reads it. The others (the
    /// simulation's, the scenario's, the disturbances', the valves') every run reads.
    pub fn is_controllers_key(&self, key: &str) -> bool {
        self.entries.iter().any(|e| Self::key_in(&e.reads, key))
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

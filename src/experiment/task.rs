//! What the robot is asked to do in a scenario ([`Task`]), and every decision that depends on
//! it, in this one file: its pose and the keys that set it, its default controller and study
//! modes, whether it takes a duration, moves MuJoCo's bodies, writes `steps.csv` or can be
//! tuned, which metrics its runs have, and the metrics observer a run on the robot carries
//! (`TaskMetrics`), of a type the run loop is compiled for once per task. The reduced model
//! is visibly its own: `Task::on_robot` is `None` for it, and [`super::scenario::run`] hands it
//! to [`super::phase`] before anything of the robot's loop is set up.

use anyhow::{Result, bail};

use crate::config::Config;
use crate::controller::Mode;
use crate::profile::Profile;
use crate::robot::RobotParams;
use crate::sim::CoSim;

use super::disturbance::Disturbance;
use super::metrics::{Kind, StandMetrics, StandObserver, WalkMetrics, WalkObserver};
use super::observe::Metrics;
use super::runner::{Branched, Paused, RunSpec, Summary, resume};

/// What the robot is asked to do in a scenario: it fixes the pose a run starts from, the
/// controller `fipm run` uses unless `--mode` names another, and the metrics.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Task {
    /// Stand still on both feet: placed at `stand.z0`; the joint servos of `stand` by
    /// default; the stand metrics (COM drift, pitch); no `steps.csv`.
    Stand,
    /// Walk or step: placed at `walk.z0` and `walk.pitch_des`; the FIPM by default; the
    /// walking metrics (tracking, height, pitch, ZMP, recovery); `steps.csv`.
    Walk,
    /// Figure 7's pushes on the reduced model of the robot (no MuJoCo stepping): the FIPM's
    /// or the IPM's laws; the pushes' metrics ([`super::metrics::ReducedMetrics`]);
    /// `phase.csv` instead of the per-tick files.
    Reduced,
}

/// A [`Task`] the robot runs in MuJoCo: every one but the reduced model's.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Duty {
    /// [`Task::Stand`].
    Stand,
    /// [`Task::Walk`].
    Walk,
}

impl Task {
    /// The controller a run of this task uses unless one is named (a registry name).
    pub fn default_controller(self) -> &'static str {
        match self {
            Task::Stand => super::registry::JOINT_SERVO,
            Task::Walk | Task::Reduced => "fipm",
        }
    }

    /// The modes a study of this task runs unless its file names them: the default
    /// controller for standing, the paper's two modes otherwise.
    pub fn default_modes(self) -> Vec<String> {
        match self {
            Task::Stand => vec![self.default_controller().to_string()],
            Task::Walk | Task::Reduced => Mode::BOTH.map(|m| m.label().to_string()).to_vec(),
        }
    }

    /// Its name in a state file: `stand`, `walk` or `reduced`.
    pub fn name(self) -> &'static str {
        match self {
            Task::Stand => "stand",
            Task::Walk => "walk",
            Task::Reduced => "reduced",
        }
    }

    /// The task the robot runs in MuJoCo; none for the reduced model, which runs apart.
    pub(crate) fn on_robot(self) -> Option<Duty> {
        match self {
            Task::Stand => Some(Duty::Stand),
            Task::Walk => Some(Duty::Walk),
            Task::Reduced => None,
        }
    }

    /// Whether its runs move MuJoCo's bodies (something to render or to replay on bare
    /// `mj_step`): all but the reduced model's, which writes `phase.csv`.
    pub fn moves_bodies(self) -> bool {
        self.on_robot().is_some()
    }

    /// Whether the walking controller steps in it, so that its runs have `steps.csv`, the
    /// walking metrics and a desired-velocity profile.
    pub fn steps(self) -> bool {
        self == Task::Walk
    }

    /// Whether the walking controller's gains can be tuned on it (an `[optimize]`
    /// objective's scenario).
    pub fn tunable(self) -> bool {
        self != Task::Stand
    }

    /// The kinds of metric its runs report; `disturbed`: something strikes the robot.
    pub fn metric_kinds(self, disturbed: bool) -> &'static [Kind] {
        match self {
            Task::Reduced => &[Kind::Reduced],
            Task::Stand => &[Kind::Stand, Kind::Slip],
            Task::Walk if disturbed => &[Kind::Walk, Kind::Slip, Kind::Recovery],
            Task::Walk => &[Kind::Walk, Kind::Slip],
        }
    }

    /// Whether a run of it may be given a duration (`given`: `--duration`, a study's
    /// `duration`, `RunOptions::duration`): not the reduced model, which runs three
    /// episodes of `phase.duration` each; `fix` says how to set that where the duration was
    /// given.
    pub fn check_duration(self, scenario: &str, given: &str, fix: &str) -> Result<()> {
        if self == Task::Reduced {
            bail!(
                "{given} with {scenario}: the reduced model runs three episodes of phase.duration each, not sim.duration; {fix}"
            );
        }
        Ok(())
    }

    /// Puts the robot in the pose the task starts from.
    pub fn place(self, sim: &mut CoSim, cfg: &Config) -> Result<()> {
        match self {
            Task::Stand => sim.place_standing(0.0, cfg.stand.z0, 0.0, 0.0)?,
            Task::Walk | Task::Reduced => {
                sim.place_standing(0.0, cfg.walk.z0, cfg.walk.pitch_des, 0.0)?
            }
        };
        Ok(())
    }

    /// The configuration keys the task places the robot by ([`Task::place`]).
    pub fn pose_keys(self) -> &'static [&'static str] {
        match self {
            Task::Stand => &["stand.z0"],
            Task::Walk | Task::Reduced => &["walk.z0", "walk.pitch_des"],
        }
    }

    /// The nominal trunk COM height of the task, m.
    pub(crate) fn z_nominal(self, robot: &RobotParams, cfg: &Config) -> f64 {
        robot.com_height(match self {
            Task::Stand => cfg.stand.z0,
            Task::Walk | Task::Reduced => cfg.walk.z0,
        })
    }
}

/// The metrics of a run: those of its scenario's task (`summary.json`'s `metrics`).
#[derive(Debug, serde::Serialize)]
#[serde(untagged)]
pub enum RunMetrics {
    /// A standing task's.
    Stand(StandMetrics),
    /// A walking task's.
    Walk(WalkMetrics),
    /// The reduced model's pushes'.
    Reduced(super::metrics::ReducedMetrics),
}

impl Summary<RunMetrics> {
    /// The summary of a walking run, with its metrics typed; an error for a standing one.
    pub fn into_walk(self) -> Result<Summary<WalkMetrics>> {
        let scenario = self.scenario;
        self.try_map_metrics(|m| match m {
            RunMetrics::Walk(w) => Ok(w),
            RunMetrics::Stand(_) => bail!("{scenario} is a standing scenario: no walking metrics"),
            RunMetrics::Reduced(_) => {
                bail!("{scenario} runs the reduced model: no walking metrics")
            }
        })
    }
}

/// The metrics observer of a run on the robot, of its task's type ([`TaskMetrics::new`]
/// decides it); a run function handed to [`TaskMetrics::apply`] is compiled once for each,
/// so that the loop has no per-tick dispatch on them.
pub(crate) enum TaskMetrics {
    /// A standing run's.
    Stand(StandObserver),
    /// A walking run's (boxed: about seven times a standing one's).
    Walk(Box<WalkObserver>),
}

/// The observer of one task's metrics: what its summary's metrics and its saved beginning
/// become ([`RunMetrics`], [`PausedRun`]).
pub(crate) trait TaskObserver: Metrics + Clone + Send + 'static {
    /// The summary's metrics of this task.
    fn run_metrics(m: Self::Output) -> RunMetrics;
    /// A beginning paused with these metrics, for the branch cache.
    fn paused(p: Paused<Self>) -> PausedRun;
}

impl TaskObserver for StandObserver {
    fn run_metrics(m: StandMetrics) -> RunMetrics {
        RunMetrics::Stand(m)
    }
    fn paused(p: Paused<Self>) -> PausedRun {
        PausedRun::Stand(Box::new(p))
    }
}

impl TaskObserver for WalkObserver {
    fn run_metrics(m: WalkMetrics) -> RunMetrics {
        RunMetrics::Walk(m)
    }
    fn paused(p: Paused<Self>) -> PausedRun {
        PausedRun::Walk(Box::new(p))
    }
}

/// What a run does with its metrics observer, whatever the task's type of it.
pub(crate) trait WithMetrics {
    /// What it gives.
    type Out;
    /// Goes on with `metrics`.
    fn with<M: TaskObserver>(self, metrics: M) -> Result<Self::Out>;
}

impl TaskMetrics {
    /// The observer of a run of `duty`: against the nominal height `z_target`; a walking
    /// one against the configured pitch and the ZMP range the controller commands within
    /// (none: the foot's own edges).
    pub(crate) fn new(
        duty: Duty,
        z_target: f64,
        robot: &RobotParams,
        zmp_limits: Option<(f64, f64)>,
        profile: &Profile,
        cfg: &Config,
    ) -> Self {
        match duty {
            Duty::Stand => TaskMetrics::Stand(StandObserver::new(z_target)),
            Duty::Walk => {
                let foot = (robot.heel, robot.toe);
                TaskMetrics::Walk(Box::new(WalkObserver::new(
                    z_target,
                    cfg.walk.pitch_des,
                    zmp_limits.unwrap_or(foot),
                    foot,
                    profile,
                    cfg.sim.duration,
                )))
            }
        }
    }

    /// Runs `run` with the observer, of its own type.
    pub(crate) fn apply<W: WithMetrics>(self, run: W) -> Result<W::Out> {
        match self {
            TaskMetrics::Stand(m) => run.with(m),
            TaskMetrics::Walk(m) => run.with(*m),
        }
    }
}

/// A run paused at its branch point, kept for the runs that share its beginning
/// ([`super::scenario::Branches`]), with its task's metrics.
pub(crate) enum PausedRun {
    /// A standing run's (both boxed: a saved state is hundreds of bytes).
    Stand(Box<Paused<StandObserver>>),
    /// A walking run's.
    Walk(Box<Paused<WalkObserver>>),
}

impl PausedRun {
    /// A branch of this beginning on `sim`, restored to it; the pause is left as it was.
    pub(crate) fn branch(&self, sim: &mut CoSim) -> Result<BranchedRun> {
        Ok(match self {
            PausedRun::Stand(p) => BranchedRun::Stand(Box::new(p.branch(sim)?)),
            PausedRun::Walk(p) => BranchedRun::Walk(Box::new(p.branch(sim)?)),
        })
    }
}

/// A branch of a [`PausedRun`], ready to go on.
pub(crate) enum BranchedRun {
    /// A standing run's (both boxed, as in [`PausedRun`]).
    Stand(Box<Branched<StandObserver>>),
    /// A walking run's.
    Walk(Box<Branched<WalkObserver>>),
}

impl BranchedRun {
    /// Goes on to the run's end on `sim` with `disturbance` (made for this branch, once the
    /// state is restored).
    pub(crate) fn go_on(
        self,
        disturbance: Box<dyn Disturbance>,
        spec: &RunSpec,
        sim: &mut CoSim,
        cfg: &Config,
    ) -> Result<Summary<RunMetrics>> {
        fn go<M: TaskObserver>(
            b: Branched<M>,
            disturbance: Box<dyn Disturbance>,
            spec: &RunSpec,
            sim: &mut CoSim,
            cfg: &Config,
        ) -> Result<Summary<RunMetrics>> {
            Ok(resume(b, spec, sim, disturbance, cfg)?.map_metrics(M::run_metrics))
        }
        match self {
            BranchedRun::Stand(b) => go(*b, disturbance, spec, sim, cfg),
            BranchedRun::Walk(b) => go(*b, disturbance, spec, sim, cfg),
        }
    }
}

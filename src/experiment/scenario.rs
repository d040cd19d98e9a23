//! A scenario as one value ([`Scenario`]: its model, settings, scene edits, disturbance,
//! default profile and duration, and what the robot is asked to do, which fixes its pose and
//! its metrics), and the one call that runs any scenario with any controller ([`run`]).
//! The built-in scenarios are in `super::scenarios`.

use std::path::Path;

use anyhow::{Context, Result, bail};

use crate::config::Config;
use crate::controller::CONTROL_PERIOD;
use crate::mujoco::Model;
use crate::profile::Profile;
use crate::robot::RobotParams;
use crate::sim::CoSim;
use crate::trace::prepare_out_dir;

use super::disturbance::{Disturbance, Undisturbed};
use super::observe::{NoProbe, Observer};
use super::perturb;
use super::registry::Registry;
pub use super::registry::{Builder, Built};
use super::runner::{Actors, LoopState, Origin, RunSpec, Summary, Waypoints, pause, run_loop};
use super::saved::{self, SavedRun, check_from, save_ticks, tick_time};
use super::task::{Duty, PausedRun, TaskMetrics, TaskObserver, WithMetrics};
pub use super::task::{RunMetrics, Task};

/// The disturbance of one run, made once the robot is placed (`out`: the run folder, for a
/// disturbance that writes its own file).
pub type MakeDisturbance = fn(&CoSim, &Config, Option<&Path>) -> Result<Box<dyn Disturbance>>;

/// One scenario, everything about it in one value. The built-in ones are
/// [`Scenario::ALL`] (`src/experiment/scenarios.rs`); a program may write its own (a `static`
/// of this type) and run it with [`run`] (`tests/scenario_of_ones_own.rs` does).
pub struct Scenario {
    /// Its name: on the command line, in a study file, in `summary.json`.
    pub name: &'static str,
    /// One line of `fipm run --help`.
    pub about: &'static str,
    /// The model file it runs on unless `--model` names another, found by
    /// [`super::models::find`].
    pub model_file: &'static str,
    /// What the robot does (pose, default controller, metrics).
    pub task: Task,
    /// The configuration section holding its own settings, if it has one (`[push]`).
    pub section: Option<&'static str>,
    /// Whether something strikes the robot, so that the recovery metrics exist.
    pub disturbed: bool,
    /// The desired-velocity profile unless a file is given.
    pub profile: fn() -> Profile,
    /// The duration it runs for unless told, s, from its profile; none: `sim.duration`.
    pub duration: fn(&Profile) -> Option<f64>,
    /// Compiles its scene from the model file (`load_model` for most; the stones lay
    /// theirs). It may read the configuration only where [`Scenario::scene_key`] says.
    pub scene: fn(&Path, &Config) -> Result<Model>,
    /// What of the configuration `scene` reads besides `sim.timestep`, as text (empty: nothing): a
    /// batch compiles one scene per distinct key and duplicates it for every run, because
    /// MuJoCo 2.2.2's `mj_loadXML` leaks about 26 KB per call (heaptrack).
    pub scene_key: fn(&Config) -> Result<String>,
    /// Edits the compiled scene from the configuration (through `Model::edit`, which runs
    /// `mj_setConst`): the snow's ground, the dumbbell's size; none: it edits nothing.
    pub edit: Option<fn(&mut Model, &Config) -> Result<()>>,
    /// Makes its disturbance.
    pub disturbance: MakeDisturbance,
    /// Where its runs may branch: none, or the time its disturbance starts to act and the
    /// keys it reads only from then on ([`BranchPoint`]).
    pub branch: Option<BranchPoint>,
}

/// Where the runs of a scenario that differ only in some keys can share their beginning: its
/// disturbance neither acts nor keeps anything before `onset`, and the `late` keys act only
/// through it. A study's runs that differ only in those keys then simulate the common part
/// once and go on from a saved state ([`Branches`]).
#[derive(Debug, Clone, Copy)]
pub struct BranchPoint {
    /// The time the disturbance starts to act, s, from the configuration.
    pub onset: fn(&Config) -> f64,
    /// The keys that act only from `onset` on (`push.force`, ...).
    pub late: &'static [&'static str],
}

impl BranchPoint {
    /// The tick a branch goes on from: two ticks before the onset's (the loop's clock is a
    /// sum of ticks, so the tick at the onset time may come one early).
    pub fn tick(&self, cfg: &Config) -> u64 {
        let onset = (self.onset)(cfg);
        ((onset / CONTROL_PERIOD).floor() as u64).saturating_sub(2)
    }
}

/// The shared beginnings of a batch's runs, by a key the batch gives (its runs' identity
/// without the late keys): the first run of a key simulates to the branch point and saves
/// the state there, every run of the key (the first too) goes on from it. Counts what it
/// saved.
#[derive(Default)]
pub struct Branches {
    /// The saved beginnings by key, and the keys oldest first: at most [`Branches::KEEP`]
    /// are kept (a key dropped and met again is simulated again, to the same state).
    saved: std::sync::Mutex<(
        std::collections::HashMap<String, SharedPause>,
        std::collections::VecDeque<String>,
    )>,
    /// Runs that went on from a state another run saved.
    pub reused: std::sync::atomic::AtomicU64,
    /// Physics steps those runs did not simulate.
    pub steps_saved: std::sync::atomic::AtomicU64,
}

/// One saved beginning: empty until its first run has simulated it.
type SharedPause = std::sync::Arc<std::sync::Mutex<Option<PausedRun>>>;

impl Branches {
    /// Beginnings kept at once: a study's runs of one key come together (a search cell's
    /// bisection, a grid's forces), a few keys at a time per thread; a study of keys met
    /// once each (random samples of an early key) would otherwise keep a state per run.
    pub const KEEP: usize = 64;

    fn slot(&self, key: &str) -> SharedPause {
        let mut guard = self.saved.lock().expect("branches lock");
        let (map, order) = &mut *guard;
        if let Some(s) = map.get(key) {
            return s.clone();
        }
        let s = SharedPause::default();
        map.insert(key.to_string(), s.clone());
        order.push_back(key.to_string());
        while order.len() > Self::KEEP {
            // A run still going on from a dropped beginning keeps its own handle to it.
            if let Some(old) = order.pop_front() {
                map.remove(&old);
            }
        }
        s
    }
}

/// A run that may branch: where its shared beginning is kept, under which key.
pub struct Branch<'a> {
    /// The batch's saved beginnings.
    pub cache: &'a Branches,
    /// This run's identity without the scenario's late keys (and with everything else:
    /// scenario, controller, profile, model, every other key).
    pub key: String,
}

impl std::fmt::Debug for Scenario {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name)
    }
}

impl std::fmt::Display for Scenario {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name)
    }
}

/// Scenarios are the same when they have the same name (names are unique among the
/// built-in ones, which is what studies and run folders name).
impl PartialEq for Scenario {
    fn eq(&self, other: &Self) -> bool {
        self.name == other.name
    }
}

impl Eq for Scenario {}

impl std::hash::Hash for Scenario {
    fn hash<H: std::hash::Hasher>(&self, state: &mut H) {
        self.name.hash(state)
    }
}

impl serde::Serialize for Scenario {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.name)
    }
}

impl<'de> serde::Deserialize<'de> for &'static Scenario {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let name = String::deserialize(d)?;
        Scenario::named(&name).map_err(serde::de::Error::custom)
    }
}

/// A built-in scenario by name ([`Scenario::named`]); the error lists them.
impl std::str::FromStr for &'static Scenario {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        Scenario::named(s).map_err(|e| e.to_string())
    }
}

impl Scenario {
    /// Its settings' names held to the configuration: its `section` must be a section of
    /// [`Config`] and every `late` key of its branch point one of its keys. They are names,
    /// not types, because the sections are `Config`'s fields in `fipm-control`, which cannot
    /// see the scenarios (docs/architecture.md, "Extending it"); so a wrong name is refused
    /// here, by [`Scenario::register`] and by a test over the built-in ones, with the name
    /// in the error, rather than found later as a key that nothing reads.
    pub(crate) fn check_settings(&self) -> Result<()> {
        let keys = Config::keys();
        let section_of = |key: &str| key.split_once('.').map(|(s, _)| s.to_string());
        let known = |section: &str| {
            keys.iter()
                .any(|k| section_of(&k.key).as_deref() == Some(section))
        };
        if let Some(section) = self.section.filter(|s| !known(s)) {
            let mut sections: Vec<String> =
                keys.iter().filter_map(|k| section_of(&k.key)).collect();
            sections.dedup();
            bail!(
                "scenario {:?}: its section [{section}] is not a section of the configuration (they are: {})",
                self.name,
                sections.join(", ")
            );
        }
        for late in self.branch.iter().flat_map(|b| b.late) {
            if !keys.iter().any(|k| k.key == *late) {
                bail!(
                    "scenario {:?}: its branch point's late key {late:?} is not a key of the configuration (`fipm config` lists them)",
                    self.name
                );
            }
        }
        Ok(())
    }

    /// Whether the walking controller's task: [`Task::steps`].
    pub fn walks(&self) -> bool {
        self.task.steps()
    }

    /// The desired-velocity profile: the file given, else the scenario's own. A standing
    /// scenario takes none.
    pub fn profile_from(&self, file: Option<&Path>) -> Result<Profile> {
        match file {
            Some(_) if !self.walks() => {
                bail!(
                    "--profile applies to the walking scenarios, not `{}`",
                    self.name
                )
            }
            Some(p) => Profile::from_csv(p),
            None => Ok((self.profile)()),
        }
    }

    /// The duration it runs for unless told, s; none: `sim.duration`.
    pub fn default_duration(&self, profile: &Profile) -> Option<f64> {
        (self.duration)(profile)
    }

    /// Loads the model it runs on from `path`: its scene compiled, then edited as the
    /// configuration says.
    pub fn prepare_model(&self, path: &Path, cfg: &Config) -> Result<Model> {
        let mut model = (self.scene)(path, cfg)?;
        self.configure(&mut model, cfg)?;
        Ok(model)
    }

    /// Sets what the configuration says on a compiled scene: the timestep, the robot's feet
    /// (`[robot]`), and the scenario's own edits.
    pub fn configure(&self, model: &mut Model, cfg: &Config) -> Result<()> {
        model.set_timestep(cfg.sim.timestep);
        super::feet::apply(model, &cfg.robot)?;
        match self.edit {
            Some(edit) => edit(model, cfg),
            None => Ok(()),
        }
    }

    /// The model a run under `cfg` simulates, from a compiled `scene`: `None` when
    /// [`Scenario::configure`] would change nothing in it (its timestep already the
    /// configured one, no edits), so the run can simulate the shared scene itself (a
    /// simulation only reads its model); else a configured copy. Copying the model was a
    /// third of a short run's set-up.
    pub fn configured(&self, scene: &Model, cfg: &Config) -> Result<Option<Model>> {
        if scene.timestep().to_bits() == cfg.sim.timestep.to_bits()
            && self.edit.is_none()
            && cfg.robot.is_nominal()
        {
            return Ok(None);
        }
        let mut model = scene.duplicate();
        self.configure(&mut model, cfg)?;
        Ok(Some(model))
    }

    /// Puts the robot in the pose its task starts from ([`Task::place`]).
    pub fn place(&self, sim: &mut CoSim, cfg: &Config) -> Result<()> {
        self.task.place(sim, cfg)
    }

    /// The configuration keys its task places the robot by ([`Scenario::place`]): read in
    /// every run of it, whatever the controller (`fipm compare` labels every run with them).
    pub fn pose_keys(&self) -> &'static [&'static str] {
        self.task.pose_keys()
    }
}

/// An undisturbed scenario's [`Scenario::disturbance`].
pub fn undisturbed(_: &CoSim, _: &Config, _: Option<&Path>) -> Result<Box<dyn Disturbance>> {
    Ok(Box::new(Undisturbed))
}

/// No profile of its own: standing still.
pub fn standing_still() -> Profile {
    Profile::zero()
}

/// No duration of its own: `sim.duration`.
pub fn config_duration(_: &Profile) -> Option<f64> {
    None
}

/// A scene that reads nothing of the configuration.
pub fn no_scene_key(_: &Config) -> Result<String> {
    Ok(String::new())
}

/// Loads the model with the configured timestep.
pub fn load_model(path: &Path, cfg: &Config) -> Result<Model> {
    let mut model = Model::from_xml(path)?;
    for w in model.warnings() {
        eprintln!("fipm: MuJoCo warning while loading {}: {w}", path.display());
    }
    model.set_timestep(cfg.sim.timestep);
    Ok(model)
}

/// The simulation of `model` under the configured model error and sensor noise: the
/// controller believes `model`, the physics runs `physics` when there is model error
/// (`physics` from [`perturb::physics_model`]).
pub fn cosim<'m>(model: &'m Model, physics: &'m Option<Model>, cfg: &Config) -> Result<CoSim<'m>> {
    let believed = RobotParams::from_model(model)?;
    let mut sim = CoSim::believing(physics.as_ref().unwrap_or(model), believed)?;
    sim.set_noise(&cfg.noise);
    sim.set_force_loop(cfg.valve.force_kp, cfg.valve.force_ki);
    Ok(sim)
}

/// Where a run's model comes from.
#[derive(Default, Clone, Copy)]
pub enum ModelSource<'a> {
    /// The scenario's own file, found as `fipm run` finds it (`$FIPM_MODELS`, `./models`,
    /// beside the executable).
    #[default]
    Own,
    /// This model file, loaded and edited as the scenario says.
    File(&'a Path),
    /// This model, already compiled and configured for the scenario
    /// ([`Scenario::prepare_model`]; a batch shares one).
    Loaded(&'a Model),
}

/// What a run needs besides its scenario, controller and configuration. Every field has a
/// default (`RunOptions::default()`): no files, no probe, the scenario's own profile,
/// model and duration.
#[derive(Default)]
pub struct RunOptions<'a> {
    /// Write the run folder here, as `fipm run --out` does (trace.csv, steps.csv,
    /// summary.json, ...), under `fipm run`'s folder rules (its manifest, a foreign folder
    /// refused); none: only the returned summary.
    pub out: Option<&'a Path>,
    /// Set when `out` lies in a folder the caller already holds under those rules (a
    /// study's traces, the bench's scratch folder): the run then only clears its own files.
    pub out_held: bool,
    /// The desired-velocity profile v_d(t); none: the scenario's own.
    pub profile: Option<Profile>,
    /// Sees every tick and every touchdown ([`Observer`]); none: nothing does.
    pub probe: Option<&'a mut dyn Observer>,
    /// The model.
    pub model: ModelSource<'a>,
    /// The simulated duration, s, over `sim.duration`; none: the configuration's.
    pub duration: Option<f64>,
    /// Share the run's beginning with the batch's other runs of the same key: taken when the
    /// scenario has a branch point, the run writes no files and has no probe, and simulates
    /// its model unperturbed; the summary is the same either way.
    pub branch: Option<Branch<'a>>,
    /// Save the run's state before the ticks at these times, s, each to its own file in
    /// `out` (`super::saved`; `fipm run --save-state-at`): only before a disturbance
    /// acts, and with a controller that can save its state.
    pub save_at: &'a [f64],
    /// Go on from this saved state instead of tick 0 (`fipm run --from`): under its
    /// configuration (`cfg` must be it but for the keys `saved::check_from` allows), its
    /// profile and its controller; `profile` must be none. The files in `out` begin at its
    /// tick; the summary is the one the run from tick 0 would give, and says where it went
    /// on from.
    pub from: Option<&'a SavedRun>,
}

/// Runs one controller in one scenario, in one call: the scenario's model (found, and
/// edited as the scenario says: the dumbbell, the snow, the stones), its placement,
/// disturbance and metrics, and the controller `make` builds from the robot as read from the
/// model, the configuration and the profile. `name` is the summary's mode. `cfg` is checked
/// first ([`Config::validate`]): build it as `Config::default()` and set its typed fields,
/// or load a file. The mode's own values (`cfg.walk_modes[name]`, which `Config::default()`
/// fills for the IPM) are folded in over `cfg.walk`: to change one of those keys for that
/// mode, change it in its table (or clear the table). `fipm run`, the studies, the bench and
/// Figure 7's overlay all run through here; this is how a controller of one's own is run
/// (`examples/`).
pub fn run(
    scenario: &Scenario,
    name: &str,
    mut make: impl FnMut(&RobotParams, &Config, &Profile) -> Result<Built>,
    cfg: &Config,
    opts: RunOptions,
) -> Result<Summary<RunMetrics>> {
    let RunOptions {
        out,
        out_held,
        profile,
        probe,
        model,
        duration,
        branch,
        save_at,
        from,
    } = opts;
    let mut cfg = cfg.for_mode(name)?;
    if let Some(d) = duration {
        cfg.sim.duration = d;
    }
    cfg.validate()?;
    if from.is_some() && profile.is_some() {
        bail!("a run that goes on from a saved state runs after its profile: give no --profile");
    }
    let loaded;
    let model = match model {
        ModelSource::Loaded(m) => m,
        ModelSource::Own | ModelSource::File(_) => {
            let file = match model {
                ModelSource::File(p) => Some(p),
                _ => None,
            };
            let path = super::models::resolve(file, scenario.model_file)?;
            loaded = scenario.prepare_model(&path, &cfg)?;
            &loaded
        }
    };
    // The one place a run's task is decided: the reduced model runs apart, on its own.
    let Some(duty) = scenario.task.on_robot() else {
        if duration.is_some() {
            scenario
                .task
                .check_duration(scenario.name, "a duration", "set phase.duration")?;
        }
        if probe.is_some() || !save_at.is_empty() || from.is_some() {
            bail!(
                "{} runs the reduced model: it has no ticks to observe, save or go on from (drop --save-state-at and --from)",
                scenario.name
            );
        }
        let go = || {
            let s = super::phase::run(scenario.name, name, &cfg, model, out)?
                .map_metrics(RunMetrics::Reduced);
            if let Some(dir) = out {
                super::runner::write_summary(dir, &s)?;
            }
            Ok(s)
        };
        return match out {
            Some(out) if !out_held => crate::outdir::in_out_dir(out, go),
            _ => go(),
        };
    };
    let profile = match (profile, from) {
        (Some(p), _) => p,
        (None, Some(f)) => f.profile()?,
        (None, None) => (scenario.profile)(),
    };
    let setting = Setting {
        scenario,
        duty,
        name,
        cfg: &cfg,
        model,
        profile: &profile,
    };
    let saves = if save_at.is_empty() && from.is_none() {
        Saves::default()
    } else {
        saves(&setting, &mut make, out, save_at, from)?
    };
    // A branch only where nothing but the summary comes out of the run, and where the run
    // simulates the loaded model itself (a branch saves its state on that model: neither
    // `[model]` errors nor the IPM's limp ankles, `walk.limp_ankles`).
    let simulates_loaded = perturb::simulates_loaded(&cfg);
    let branch =
        branch.filter(|_| out.is_none() && probe.is_none() && simulates_loaded && saves.is_plain());
    if let (Some(b), Some(point)) = (branch, scenario.branch) {
        return run_branched(&setting, &mut make, &b, point);
    }
    let mut no_probe = NoProbe;
    let probe: &mut dyn Observer = match probe {
        Some(p) => p,
        None => &mut no_probe,
    };
    let mut go = || run_in(&setting, &mut make, out, probe, &saves);
    match out {
        Some(out) if !out_held => crate::outdir::in_out_dir(out, go),
        _ => go(),
    }
}

/// [`run`] with a built-in controller by its registry name (`fipm`, `ipm`, `joint-servo`),
/// or the scenario's own (`None`: [`Task::default_controller`]).
pub fn run_named(
    scenario: &Scenario,
    controller: Option<&str>,
    cfg: &Config,
    opts: RunOptions,
) -> Result<Summary<RunMetrics>> {
    let name = controller.unwrap_or(scenario.task.default_controller());
    let controllers = Registry::builtin();
    let make = controllers.find(name)?;
    run(scenario, name, |r, c, p| make(r, c, p), cfg, opts)
}

/// What every part of a run after [`run`]'s checks shares: the scenario and its task on the
/// robot, the controller's name, and the configuration, model and profile settled.
struct Setting<'a> {
    scenario: &'a Scenario,
    duty: Duty,
    name: &'a str,
    cfg: &'a Config,
    model: &'a Model,
    profile: &'a Profile,
}

impl Setting<'_> {
    /// The run's spec, on a placed co-simulation.
    fn spec(&self, sim: &CoSim) -> RunSpec {
        RunSpec {
            scenario: self.scenario.name,
            mode: self.name.into(),
            z_nominal: self.scenario.task.z_nominal(sim.params(), self.cfg),
            steps: self.scenario.walks(),
        }
    }

    /// The metrics observer of its task, on a placed co-simulation (`zmp_limits`: the range
    /// the controller commands the ZMP within).
    fn metrics(&self, sim: &CoSim, zmp_limits: Option<(f64, f64)>) -> TaskMetrics {
        let params = sim.params();
        let z_nominal = self.scenario.task.z_nominal(params, self.cfg);
        TaskMetrics::new(
            self.duty,
            z_nominal,
            params,
            zmp_limits,
            self.profile,
            self.cfg,
        )
    }
}

/// Pauses the run at the branch point, for the cache.
struct Pause<'r, 's> {
    spec: &'r RunSpec,
    sim: &'r mut CoSim<'s>,
    controller: &'r mut dyn crate::controller::Controller,
    disturbance: Box<dyn super::disturbance::Disturbance>,
    cfg: &'r Config,
    at: u64,
}
impl WithMetrics for Pause<'_, '_> {
    type Out = PausedRun;
    fn with<M: TaskObserver>(self, metrics: M) -> Result<PausedRun> {
        let Pause {
            spec,
            sim,
            controller,
            disturbance,
            cfg,
            at,
        } = self;
        let paused = pause(spec, sim, controller, metrics, disturbance, cfg, at)?;
        Ok(M::paused(
            paused.context("a controller that copied a moment ago")?,
        ))
    }
}

/// [`run`] from a saved beginning ([`Branches`]): the first run of `branch.key` simulates up
/// to the branch point and saves it, then this run, like every other of the key, goes on
/// from there with its own disturbance.
fn run_branched(
    setting: &Setting,
    make: &mut Builder,
    branch: &Branch,
    point: BranchPoint,
) -> Result<Summary<RunMetrics>> {
    let &Setting {
        scenario,
        cfg,
        model,
        profile,
        ..
    } = setting;
    // Not past the run's end: a push after it never acts, and the run is all beginning.
    let at = point.tick(cfg).min(super::runner::planned_ticks(cfg));
    let mut sim = cosim(model, &None, cfg)?;
    scenario.place(&mut sim, cfg)?;
    let params = sim.params().clone();
    // A state restores only on the model it was saved on: a per-run copy shares with nobody.
    let slot = branch
        .cache
        .slot(&format!("{} on model {}", branch.key, model.serial()));
    let mut saved = slot.lock().expect("branch lock");
    let reused = saved.is_some();
    let spec = setting.spec(&sim);
    if !reused {
        let built = make(&params, cfg, profile)?;
        if built.controller.snapshot().is_none() {
            // A controller that cannot be copied runs from tick 0, as built.
            drop(saved);
            let mut once = Some(built);
            let mut make_once = |r: &RobotParams, c: &Config, p: &Profile| match once.take() {
                Some(b) => Ok(b),
                None => make(r, c, p),
            };
            return run_in(
                setting,
                &mut make_once,
                None,
                &mut NoProbe,
                &Saves::default(),
            );
        }
        let Built {
            mut controller,
            zmp_limits,
        } = built;
        let metrics = setting.metrics(&sim, zmp_limits);
        let disturbance = (scenario.disturbance)(&sim, cfg, None)?;
        *saved = Some(metrics.apply(Pause {
            spec: &spec,
            sim: &mut sim,
            controller: controller.as_mut(),
            disturbance,
            cfg,
            at,
        })?);
    }
    let b = saved
        .as_ref()
        .expect("saved before going on")
        .branch(&mut sim)?;
    // The state is copied out: the key's other runs go on beside this one.
    drop(saved);
    let disturbance = (scenario.disturbance)(&sim, cfg, None)?;
    let summary = b.go_on(disturbance, &spec, &mut sim, cfg)?;
    if reused {
        use std::sync::atomic::Ordering::Relaxed;
        let ticks = at.min(summary.ticks);
        branch.cache.reused.fetch_add(1, Relaxed);
        branch
            .cache
            .steps_saved
            .fetch_add(ticks * summary.substeps as u64, Relaxed);
    }
    Ok(summary)
}

/// What a run saves of itself and where it goes on from, checked before anything is
/// written or run: the times (within the run, before its disturbance may act, none before
/// the state it goes on from), the state (this build's, the controller, the task, the keys
/// that may change, the model by its digest), a controller that can save its state, and a
/// folder to save in.
fn saves<'a>(
    setting: &Setting,
    make: &mut Builder,
    out: Option<&Path>,
    save_at: &[f64],
    from: Option<&'a SavedRun>,
) -> Result<Saves<'a>> {
    let &Setting {
        scenario,
        name,
        cfg,
        model,
        profile,
        ..
    } = setting;
    let quiet = quiet_until(scenario, model, cfg)?;
    let from = match from {
        Some(f) => {
            let of = (scenario.name, scenario.task.name(), scenario.section);
            let origin = check_from(f, of, name, cfg, quiet)?;
            // The state goes into the model the run simulates: the perturbed one if any.
            let physics = perturb::physics_model(model, &perturb::simulated_error(cfg))?;
            let digest = physics.as_ref().unwrap_or(model).digest();
            if digest != f.header.model_digest {
                bail!(
                    "--from {}: the state is of another model (digest {}; {} here is {digest}): go on from it on the model it was saved on ({}, in {})",
                    origin.file.display(),
                    f.header.model_digest,
                    scenario.name,
                    f.header.model.display(),
                    f.header.scenario
                );
            }
            Some((f, origin))
        }
        None => None,
    };
    let ticks = save_ticks(
        save_at,
        scenario.name,
        cfg,
        quiet,
        from.as_ref().map(|f| f.1.tick),
    )?;
    if !ticks.is_empty() {
        if out.is_none() {
            bail!("a run that saves its state needs a folder to save it in (--out)");
        }
        let robot = RobotParams::from_model(model)?;
        if make(&robot, cfg, profile)?
            .controller
            .save_state()
            .is_none()
        {
            bail!(
                "controller {name} cannot save its state: drop --save-state-at, or give it Controller::save_state and load_state (docs/controller.md)"
            );
        }
    }
    Ok(Saves { ticks, from })
}

/// What a run saves of itself, and where it goes on from.
#[derive(Default)]
struct Saves<'a> {
    /// Ticks to save the state before, ascending.
    ticks: Vec<u64>,
    /// The saved state it goes on from, and what the summary says of it.
    from: Option<(&'a SavedRun, Origin)>,
}

impl Saves<'_> {
    /// Neither saves nor goes on from a state.
    fn is_plain(&self) -> bool {
        self.ticks.is_empty() && self.from.is_none()
    }
}

/// [`run`] once the configuration, model, profile and probe are settled.
fn run_in(
    setting: &Setting,
    make: &mut Builder,
    out: Option<&Path>,
    probe: &mut dyn Observer,
    saves: &Saves,
) -> Result<Summary<RunMetrics>> {
    let &Setting {
        scenario,
        name,
        cfg,
        model,
        profile,
        ..
    } = setting;
    if let Some(out) = out {
        prepare_out_dir(out)?;
    }
    let physics = perturb::physics_model(model, &perturb::simulated_error(cfg))?;
    let mut sim = cosim(model, &physics, cfg)?;
    scenario.place(&mut sim, cfg)?;
    let params = sim.params().clone();
    let Built {
        mut controller,
        zmp_limits,
    } = make(&params, cfg, profile)?;
    if let Some(dir) = out {
        // Listed before the run: a file of a user's by one of these names is refused now,
        // not when the run reaches its time.
        for &tick in &saves.ticks {
            crate::outdir::register(&dir.join(saved::file_name(tick)))?;
        }
    }
    let spec = setting.spec(&sim);
    let metrics = setting.metrics(&sim, zmp_limits);
    let run = Run {
        scenario,
        name,
        cfg,
        profile,
        out,
        saves,
        spec,
        sim: &mut sim,
        controller: controller.as_mut(),
        probe,
    };
    // One loop, compiled once for each task's metrics (no per-tick dispatch on them).
    let summary = metrics.apply(run)?;
    if let Some(dir) = out {
        super::runner::write_summary(dir, &summary)?;
    }
    Ok(summary)
}

/// One run of [`run_in`], set up to go.
struct Run<'r, 's> {
    scenario: &'r Scenario,
    name: &'r str,
    cfg: &'r Config,
    profile: &'r Profile,
    out: Option<&'r Path>,
    saves: &'r Saves<'r>,
    spec: RunSpec,
    sim: &'r mut CoSim<'s>,
    controller: &'r mut dyn crate::controller::Controller,
    probe: &'r mut dyn Observer,
}

impl WithMetrics for Run<'_, '_> {
    type Out = Summary<RunMetrics>;
    fn with<M: TaskObserver>(self, metrics: M) -> Result<Summary<RunMetrics>> {
        Ok(self.go(metrics)?.map_metrics(M::run_metrics))
    }
}

impl Run<'_, '_> {
    /// Runs the loop with `metrics`: from tick 0 or the saved state, saving the states
    /// asked for; the disturbance is made once the robot is where the run begins.
    fn go<M: super::observe::Metrics>(self, mut metrics: M) -> Result<Summary<M::Output>> {
        let Run {
            scenario,
            name,
            cfg,
            profile,
            out,
            saves,
            spec,
            sim,
            controller,
            probe,
        } = self;
        let restored = match &saves.from {
            Some((f, _)) => Some(
                f.payload
                    .state
                    .restore(sim, &mut *controller, &mut metrics)
                    .with_context(|| {
                        format!(
                            "--from {}",
                            f.source.as_ref().map_or(Path::new(""), |s| &s.0).display()
                        )
                    })?,
            ),
            None => None,
        };
        let disturbance = (scenario.disturbance)(sim, cfg, out)?;
        let model = sim.data().model();
        let mut written = Vec::new();
        let mut save = |state: LoopState| -> Result<()> {
            let dir = out.expect("checked: a run that saves has a folder");
            let file = SavedRun::new(
                scenario.name,
                scenario.task.name(),
                name,
                cfg,
                profile,
                model,
                state,
            )?;
            written.push(file.write(dir)?);
            Ok(())
        };
        let waypoints = Waypoints {
            from: restored,
            save_at: &saves.ticks,
            save: Some(&mut save),
        };
        let actors = Actors {
            controller,
            metrics,
            probe,
            disturbance,
        };
        let mut summary = run_loop(spec, sim, actors, cfg, out, waypoints)?;
        for &tick in &saves.ticks {
            if !written.iter().any(|w| w.tick == tick) {
                // A fall is a result: the run's files are written, the state after it is not.
                eprintln!(
                    "fipm: no state saved at {} s: the robot fell at {} s, before it",
                    tick_time(tick),
                    summary.fall_time.unwrap_or(f64::NAN)
                );
            }
        }
        summary.from = saves.from.as_ref().map(|(_, o)| o.clone());
        summary.states = written;
        Ok(summary)
    }
}

/// Until when, s, the disturbance of a run of `scenario` under `cfg` on `model` neither acts
/// nor keeps anything ([`Disturbance::quiet_until`]): made once, as the run would make it, on
/// a throwaway co-simulation.
fn quiet_until(scenario: &Scenario, model: &Model, cfg: &Config) -> Result<f64> {
    let mut sim = cosim(model, &None, cfg)?;
    scenario.place(&mut sim, cfg)?;
    Ok((scenario.disturbance)(&sim, cfg, None)?.quiet_until())
}

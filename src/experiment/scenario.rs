//! The scenarios of `fipm run`: which model, which controller, which disturbance, which
//! metrics; then [`super::runner::run_loop`].

use std::path::Path;

use anyhow::{Result, bail};

use crate::config::Config;
use crate::controller::fipm::Fipm;
use crate::controller::stand::Stand;
use crate::controller::{Controller, Mode};
use crate::mujoco::Model;
use crate::profile::Profile;
use crate::robot::RobotParams;
use crate::sim::CoSim;
use crate::trace::prepare_out_dir;

use super::disturbance::{Disturbance, Dumbbell, Pulse, Undisturbed};
use super::metrics::{StandMetrics, StandObserver, WalkMetrics, WalkObserver};
use super::observe::{NoProbe, Observer};
use super::perturb;
use super::runner::{Actors, RunSpec, Summary, run_loop};

pub use super::kind::ScenarioKind;

/// Loads the model with the configured timestep.
pub fn load_model(path: &Path, cfg: &Config) -> Result<Model> {
    let mut model = Model::from_xml(path)?;
    for w in model.warnings() {
        eprintln!("fipm: MuJoCo warning while loading {}: {w}", path.display());
    }
    model.set_timestep(cfg.sim.timestep);
    Ok(model)
}

/// Loads the model a scenario runs on: the dumbbell sized as configured, the snow's ground,
/// the stones laid on the floor of `path`.
pub fn prepare_model(kind: ScenarioKind, path: &Path, cfg: &Config) -> Result<Model> {
    let mut model = load_scene(kind, path, cfg)?;
    configure(kind, &mut model, cfg)?;
    Ok(model)
}

/// The compiled scene of `kind` before [`configure`]: the model file, or for `stones` a
/// scene of that file and the configured stones. It depends on the configuration only
/// through `cfg.stones` (and `cfg.sim.timestep`, which [`configure`] sets again), so a batch
/// can compile it once and [`Model::duplicate`] it for every run: MuJoCo 2.2.2's
/// `mj_loadXML` leaks about 26 KB per call (heaptrack), which a study's thousands of loads
/// would pile up.
pub fn load_scene(kind: ScenarioKind, path: &Path, cfg: &Config) -> Result<Model> {
    match kind {
        ScenarioKind::Stones => {
            let dir = std::env::temp_dir();
            let robot = RobotParams::from_model(&load_model(path, cfg)?)?;
            let scene =
                super::disturbance::stones_scene(path, (robot.heel, robot.toe), &cfg.stones, &dir)?;
            let model = load_model(&scene, cfg);
            let _ = std::fs::remove_file(&scene);
            model.map(|mut m| {
                m.set_path(path);
                m
            })
        }
        _ => load_model(path, cfg),
    }
}

/// Sets what the configuration says on a compiled scene: timestep, the snow's ground, the
/// dumbbell's size. What it sets, [`configured`] must know it leaves alone.
pub fn configure(kind: ScenarioKind, model: &mut Model, cfg: &Config) -> Result<()> {
    model.set_timestep(cfg.sim.timestep);
    match kind {
        ScenarioKind::Snow => super::disturbance::set_ground(model, &cfg.snow),
        ScenarioKind::Dumbbell => Dumbbell::configure(model, &cfg.dumbbell),
        _ => Ok(()),
    }
}

/// The `scene` a `kind` run under `cfg` simulates: `None` when [`configure`] would change
/// nothing in it (its timestep already the configured one, no ground or dumbbell to set),
/// so the run can simulate the shared scene itself (a simulation only reads its model);
/// else a configured copy. Copying the model was a third of a short run's set-up.
pub fn configured(kind: ScenarioKind, scene: &Model, cfg: &Config) -> Result<Option<Model>> {
    let as_compiled = scene.timestep().to_bits() == cfg.sim.timestep.to_bits()
        && !matches!(kind, ScenarioKind::Snow | ScenarioKind::Dumbbell);
    if as_compiled {
        return Ok(None);
    }
    let mut model = scene.duplicate();
    configure(kind, &mut model, cfg)?;
    Ok(Some(model))
}

/// Puts the robot in the pose a `kind` run starts from: standing at `stand.z0`, or at
/// `walk.z0` and `walk.pitch_des` for the walking scenarios.
pub fn place(kind: ScenarioKind, sim: &mut CoSim, cfg: &Config) -> Result<()> {
    match kind {
        ScenarioKind::Stand => sim.place_standing(0.0, cfg.stand.z0, 0.0, 0.0)?,
        _ => sim.place_standing(0.0, cfg.walk.z0, cfg.walk.pitch_des, 0.0)?,
    };
    Ok(())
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

/// `fipm run stand`.
pub fn run_stand(model: &Model, cfg: &Config, out: &Path) -> Result<Summary<StandMetrics>> {
    run_stand_to(model, cfg, Some(out))
}

/// [`run_stand`], writing into `out` only if given.
pub fn run_stand_to(
    model: &Model,
    cfg: &Config,
    out: Option<&Path>,
) -> Result<Summary<StandMetrics>> {
    run_stand_probed(model, cfg, out, &mut NoProbe)
}

/// [`run_stand_to`], with `probe` seeing every tick beside the metrics.
pub fn run_stand_probed(
    model: &Model,
    cfg: &Config,
    out: Option<&Path>,
    probe: &mut dyn Observer,
) -> Result<Summary<StandMetrics>> {
    if let Some(out) = out {
        prepare_out_dir(out)?;
    }
    let physics = perturb::physics_model(model, &cfg.model)?;
    let mut sim = cosim(model, &physics, cfg)?;
    place(ScenarioKind::Stand, &mut sim, cfg)?;
    let params = sim.params().clone();
    let z_target = params.com_height(cfg.stand.z0);
    let mut ctl = Stand::new(params, cfg.stand.clone())?;
    let spec = RunSpec {
        scenario: ScenarioKind::Stand,
        mode: "joint-servo".into(),
        z_nominal: z_target,
        steps: false,
    };
    let actors = Actors {
        controller: &mut ctl,
        metrics: StandObserver::new(z_target),
        probe,
        disturbance: Box::new(Undisturbed),
    };
    run_loop(spec, &mut sim, actors, cfg, out)
}

/// The walking scenarios: the walking controller after `profile`, with the scenario's
/// disturbance.
pub fn run_walk(
    model: &Model,
    cfg: &Config,
    scenario: ScenarioKind,
    mode: Mode,
    profile: Profile,
    out: &Path,
) -> Result<Summary<WalkMetrics>> {
    run_walk_probed(model, cfg, scenario, mode, profile, Some(out), &mut NoProbe)
}

/// [`run_walk`], with `probe` seeing every tick beside the metrics, writing into `out` only
/// if given.
pub fn run_walk_probed(
    model: &Model,
    cfg: &Config,
    scenario: ScenarioKind,
    mode: Mode,
    profile: Profile,
    out: Option<&Path>,
    probe: &mut dyn Observer,
) -> Result<Summary<WalkMetrics>> {
    let mut build = |robot: &RobotParams, cfg: &Config, profile: &Profile| {
        Ok(built_in(mode, robot, cfg, profile))
    };
    run_with(
        model,
        cfg,
        scenario,
        mode.label(),
        &mut build,
        profile,
        out,
        probe,
    )
}

/// The FIPM controller in `mode`, with the ZMP range its laws command within.
pub fn built_in(mode: Mode, robot: &RobotParams, cfg: &Config, profile: &Profile) -> Built {
    let ctl = Fipm::new(robot.clone(), cfg.walk.clone(), mode, profile.clone());
    let limits = ctl.zmp_limits();
    Built {
        controller: Box::new(ctl) as Box<dyn Controller>,
        zmp_limits: Some(limits),
    }
}

/// What a run needs besides its scenario, controller and configuration. Every field has a
/// default (`RunOptions::default()`): no files, no probe, the scenario's own profile and
/// model.
#[derive(Default)]
pub struct RunOptions<'a> {
    /// Write the run folder here, as `fipm run --out` does (trace.csv, steps.csv,
    /// summary.json, ...); none: only the returned summary.
    pub out: Option<&'a Path>,
    /// The desired-velocity profile v_d(t); none: the scenario's own (the paper's session
    /// for `walk`, standing still otherwise).
    pub profile: Option<Profile>,
    /// Sees every tick and every touchdown ([`Observer`]); none: nothing does.
    pub probe: Option<&'a mut dyn Observer>,
    /// The model file; none: the scenario's own, found as `fipm run` finds it (`--model`,
    /// `$FIPM_MODELS`, `./models`, beside the executable).
    pub model: Option<&'a Path>,
}

/// Runs one controller in one walking scenario, in one call: the scenario's model (found, and
/// edited as the scenario says: the dumbbell, the snow, the stones), its placement,
/// disturbance and metrics, and the controller `make` builds from the robot as read from the
/// model, the configuration and the profile. `name` is the summary's mode. `cfg` is checked
/// first ([`Config::validate`]): build it as `Config::default()` and set its typed fields,
/// or load a file. For the built-in `fipm` and `ipm`, the mode's own values
/// (`cfg.walk_modes[name]`, which `Config::default()` fills for the IPM) are folded in over
/// `cfg.walk`: to change one of those keys for that mode, change it in its table (or clear
/// the table). The same path `fipm run` and the studies take.
pub fn run(
    scenario: ScenarioKind,
    name: &str,
    mut make: impl FnMut(&RobotParams, &Config, &Profile) -> Result<Built>,
    cfg: &Config,
    opts: RunOptions,
) -> Result<Summary<WalkMetrics>> {
    cfg.validate()?;
    let path = super::models::resolve(opts.model, scenario.model_file())?;
    let model = prepare_model(scenario, &path, cfg)?;
    let profile = match opts.profile {
        Some(p) => p,
        None => scenario.profile(None)?,
    };
    let mut no_probe = NoProbe;
    let probe: &mut dyn Observer = match opts.probe {
        Some(p) => p,
        None => &mut no_probe,
    };
    let mut go = || {
        run_with(
            &model,
            cfg,
            scenario,
            name,
            &mut |robot, cfg, profile| make(robot, cfg, profile),
            profile.clone(),
            opts.out,
            probe,
        )
    };
    match opts.out {
        // The folder rules of `fipm run`: its manifest, a foreign folder refused.
        Some(out) => crate::outdir::in_out_dir(out, go),
        None => go(),
    }
}

/// A controller made for one run by [`run_with`]'s builder.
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

/// Runs any controller in a walking scenario (`walk`, `step`, `dumbbell`, `push`, `kick`,
/// `snow`, `stones`): the scenario's model edits, placement, disturbance and metrics, the
/// controller `build` makes, `name` written as the summary's mode. With `out`, the run
/// folder's files as `fipm run` writes them. This is how a controller of one's own is run
/// (`examples/`); the built-in modes run through it too.
#[allow(clippy::too_many_arguments)]
pub fn run_with(
    model: &Model,
    cfg: &Config,
    scenario: ScenarioKind,
    name: &str,
    build: &mut Builder,
    profile: Profile,
    out: Option<&Path>,
    probe: &mut dyn Observer,
) -> Result<Summary<WalkMetrics>> {
    if !scenario.walks() {
        bail!("run_with runs the walking scenarios; {scenario} has its own controller");
    }
    // The mode's own [walk.MODE] values folded in: what the run uses, and what its
    // config.toml records.
    let cfg = &cfg.for_mode(name)?;
    if let Some(out) = out {
        prepare_out_dir(out)?;
    }
    let physics = perturb::physics_model(model, &cfg.model)?;
    let mut sim = cosim(model, &physics, cfg)?;
    place(scenario, &mut sim, cfg)?;
    let params = sim.params().clone();
    let z_target = params.com_height(cfg.walk.z0);
    let foot = (params.heel, params.toe);
    let Built {
        mut controller,
        zmp_limits,
    } = build(&params, cfg, &profile)?;
    let obs = WalkObserver::new(
        z_target,
        cfg.walk.pitch_des,
        zmp_limits.unwrap_or(foot),
        foot,
        &profile,
        cfg.sim.duration,
    );
    let disturbance: Box<dyn Disturbance> = match scenario {
        ScenarioKind::Dumbbell => Box::new(Dumbbell::new(&sim, &cfg.dumbbell, out)?),
        ScenarioKind::Push => Box::new(Pulse::new(&sim, &cfg.push)?),
        ScenarioKind::Kick => Box::new(Pulse::new(&sim, &cfg.kick)?),
        _ => Box::new(Undisturbed),
    };
    let spec = RunSpec {
        scenario,
        mode: name.into(),
        z_nominal: z_target,
        steps: true,
    };
    let actors = Actors {
        controller: controller.as_mut(),
        metrics: obs,
        probe,
        disturbance,
    };
    run_loop(spec, &mut sim, actors, cfg, out)
}

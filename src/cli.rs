//! The `fipm` command line, whole: its commands' arguments and one small function per
//! command over [`crate::experiment`], [`crate::study`] and [`crate::commands`], every one
//! with the controllers of the [`Registry`] it is given. The `fipm` executable is
//! `cli::main(Registry::builtin())`; a program of one's own passes its controllers too,
//! and `study run`, `study merge`, `sweep`, `compare`, `bench`, `render` and the Slurm
//! script (`scripts/slurm/submit.sh --fipm BINARY`) take them as they take the built-in
//! ones (`examples/my_fipm.rs`, docs/controller.md).

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::{Context, Result};
use clap::{CommandFactory, FromArgMatches, Parser, Subcommand};

use crate::commands::{
    compare, cosim_speed, figure7, figure7_mujoco, info, render, run, workspace,
};
use crate::config::Config;
use crate::experiment::models;
use crate::experiment::registry::Registry;
use crate::experiment::scenario::Scenario;
use crate::robot::RobotParams;
use crate::study::sweep;
use crate::trace;

/// Co-simulation of the FIPM hydraulic biped in MuJoCo 2.2.2.
///
/// Models are found at run time: --model, else $FIPM_MODELS, ./models, or models/ beside
/// the executable or one of its parent folders. Every parameter, with its default, unit and
/// meaning: `fipm config`.
#[derive(Parser)]
#[command(version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(clap::Args)]
struct Common {
    /// MJCF model of the biped (default: biped.xml, dumbbell.xml for `dumbbell`, found as
    /// `fipm --help` says).
    #[arg(long)]
    model: Option<PathBuf>,
    /// TOML file of parameters (`fipm config` lists every key; `fipm config --toml` prints a
    /// complete file to start from).
    #[arg(long)]
    config: Option<PathBuf>,
    /// Override one parameter, e.g. --set sim.duration=5 (repeatable, applied after --config).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    sets: Vec<String>,
    /// Start from a preset: default, or paper (every departure from the paper off, every
    /// reading of it on; docs/paper.md), before --config and --set.
    #[arg(long)]
    preset: Option<crate::config::Preset>,
}

impl Common {
    /// The --set list with the preset first.
    fn all_sets(&self) -> Vec<String> {
        self.preset
            .map(|p| format!("preset={}", p.name()))
            .into_iter()
            .chain(self.sets.iter().cloned())
            .collect()
    }
}

#[derive(Subcommand)]
enum Command {
    /// MuJoCo version, model counts, the robot as the controller reads it and the sensor
    /// layout (each sensor's type, slice of sensordata and unit).
    Info(InfoArgs),
    /// Figure 11 from the model: the swing foot placement range the joint limits allow
    /// against the trunk pitch and the pendulum height; writes DIR/figure11.csv.
    Workspace(WorkspaceArgs),
    /// Run a scenario (the list below) with a controller; writes DIR/trace.csv and
    /// DIR/summary.json.
    Run(RunArgs),
    /// The reduced model of Figures 6-7 (IPM vs FIPM in the phase plane); writes
    /// DIR/phase.csv and DIR/summary.json.
    PhasePlane(PhasePlaneArgs),
    /// One parameter over a list of values, in both modes, runs in parallel; writes
    /// DIR/sweep.csv and a folder per run.
    Sweep(SweepArgs),
    /// Studies: grids, seeded samples, push-recovery envelopes and gain tuning, resumable and
    /// shardable (docs/studies.md).
    Study {
        #[command(subcommand)]
        command: StudyCommand,
    },
    /// What each departure from the paper buys: walk, step, dumbbell and push in both modes,
    /// from our defaults with each departure off alone, and from the paper preset with each
    /// departure on alone and each reading off alone; writes DIR/ablation.csv and .md.
    Ablation(AblationArgs),
    /// Every configuration key with its default, unit and meaning.
    Config(ConfigArgs),
    /// Run folders side by side: DIR/metrics.md and metrics.csv (a column per run), runs.csv,
    /// and overlay.csv, which scripts/plot_compare.py DIR draws; each run labelled by its mode
    /// and the configuration keys that differ between the runs.
    Compare(CompareArgs),
    /// Replay a run folder through MuJoCo's renderer (offscreen, headless EGL) into an MP4
    /// video, or into PNG stills with --stills.
    Render(RenderArgs),
    /// Co-simulation against bare mj_step on the same model: steps/s and their ratio, for
    /// stand, step and walk (FIPM), or the one --scenario names; or, with --study, a study's
    /// steps/s on one thread against bare mj_step and its speed-up on two.
    Bench(BenchArgs),
}

#[derive(clap::Args)]
struct InfoArgs {
    /// MJCF model of the biped (default: biped.xml on the model search path).
    #[arg(long)]
    model: Option<PathBuf>,
    /// Print JSON instead of text.
    #[arg(long)]
    json: bool,
}

#[derive(clap::Args)]
struct WorkspaceArgs {
    /// Output folder.
    #[arg(long)]
    out: PathBuf,
    #[command(flatten)]
    common: Common,
}

#[derive(clap::Args)]
struct RunArgs {
    /// Scenario: stand, walk, step, dumbbell, push, kick, snow, stones or reduced (the list
    /// below).
    #[arg(value_parser = parse_scenario)]
    scenario: &'static Scenario,
    /// Output folder (created if missing).
    #[arg(long)]
    out: PathBuf,
    /// Simulated duration, s (same as --set sim.duration=S; default: the profile's length
    /// plus 4 s for walk, 20 s on snow and stones, 10 s otherwise; with --from, the saved
    /// run's, counted from its start).
    #[arg(long, allow_negative_numbers = true)]
    duration: Option<f64>,
    /// The controller, by its name in the registry of controllers (the one studies name
    /// theirs by): fipm, ipm, capture-point or joint-servo, and those a program of one's own adds
    /// (default: joint-servo for stand, fipm for the others; with --from, the saved
    /// run's).
    #[arg(long)]
    mode: Option<String>,
    /// Desired-velocity profile for the walking scenarios: CSV with columns t,v_d (s, m/s).
    #[arg(long)]
    profile: Option<PathBuf>,
    /// Save the run's state before the tick at T seconds, to DIR/state-<ms>ms.fipm, for
    /// a later run to go on from with --from (repeatable, or comma-separated; only
    /// before a disturbance acts).
    #[arg(
        long,
        value_name = "T",
        value_delimiter = ',',
        allow_negative_numbers = true
    )]
    save_state_at: Vec<f64>,
    /// Go on from a state an earlier run saved (--save-state-at), under its
    /// configuration, profile and controller, in this scenario (of the same task): the
    /// trace from that tick on and the summary are those the run from the start gives.
    /// --set may change the duration and this scenario's disturbance (push.*, kick.*);
    /// --config, --preset and --profile are the saved run's.
    #[arg(long, value_name = "FILE")]
    from: Option<PathBuf>,
    #[command(flatten)]
    common: Common,
}

#[derive(clap::Args)]
struct PhasePlaneArgs {
    /// Output folder (created if missing).
    #[arg(long)]
    out: PathBuf,
    /// Also push the whole robot in MuJoCo with the same velocity changes while it steps
    /// in place, and compare (DIR/mujoco.csv, DIR/mujoco-summary.json).
    #[arg(long)]
    mujoco: bool,
    #[command(flatten)]
    common: Common,
}

#[derive(clap::Args)]
struct SweepArgs {
    /// Scenario (a walking one).
    #[arg(value_parser = parse_scenario)]
    scenario: &'static Scenario,
    /// Output folder (created if missing).
    #[arg(long)]
    out: PathBuf,
    /// Parameter to sweep, e.g. walk.placement_kp.
    #[arg(long)]
    param: String,
    /// Comma-separated values, e.g. 0.05,0.1,0.2.
    #[arg(long, value_delimiter = ',', required = true)]
    values: Vec<String>,
    /// Controllers to run, by their registry names, comma-separated (default both
    /// modes: ipm,fipm).
    #[arg(long, value_delimiter = ',', default_values = ["ipm", "fipm"])]
    modes: Vec<String>,
    /// Desired-velocity profile (CSV t,v_d); default: the scenario's.
    #[arg(long)]
    profile: Option<PathBuf>,
    /// Simulated duration of every run, s (same as --set sim.duration=S; default: the
    /// scenario's, as `fipm run`).
    #[arg(long, allow_negative_numbers = true)]
    duration: Option<f64>,
    /// Threads (default: all cores; results do not depend on it).
    #[arg(long)]
    threads: Option<usize>,
    #[command(flatten)]
    common: Common,
}

#[derive(clap::Args)]
struct AblationArgs {
    /// Output folder.
    #[arg(long)]
    out: PathBuf,
    /// Threads (default: all cores; results do not depend on it).
    #[arg(long)]
    threads: Option<usize>,
}

#[derive(clap::Args)]
struct ConfigArgs {
    /// Print a complete TOML file of the defaults (or of --config and --set), which
    /// --config loads back to the same run.
    #[arg(long)]
    toml: bool,
    /// TOML file to start from.
    #[arg(long)]
    config: Option<PathBuf>,
    /// Override one parameter (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    sets: Vec<String>,
}

#[derive(clap::Args)]
struct CompareArgs {
    /// Folders `fipm run --out` wrote (two or more).
    #[arg(required = true, num_args = 2..)]
    runs: Vec<PathBuf>,
    /// Output folder.
    #[arg(long)]
    out: PathBuf,
}

#[derive(clap::Args)]
struct RenderArgs {
    /// A folder `fipm run --out` wrote (it holds qpos.csv, trace.csv, config.toml).
    run: PathBuf,
    /// The video file (.mp4), or with --stills the folder for the PNGs.
    #[arg(long)]
    out: PathBuf,
    /// Still frames instead of a video: FROM:TO:N, N frames evenly from FROM to TO s.
    #[arg(long, value_name = "FROM:TO:N")]
    stills: Option<String>,
    /// Video frames per second (the video plays in real time).
    #[arg(long, default_value_t = 30)]
    fps: u32,
    /// Frame width, pixels (at most the model's offwidth).
    #[arg(long, default_value_t = 640)]
    width: i32,
    /// Frame height, pixels (at most the model's offheight).
    #[arg(long, default_value_t = 480)]
    height: i32,
    /// The model the run used, if not the scenario's default.
    #[arg(long)]
    model: Option<PathBuf>,
    /// Replace the --out file if it exists (without it an existing file is refused:
    /// fipm cannot tell a video it wrote from a user's file of that name).
    #[arg(long, conflicts_with = "stills")]
    force: bool,
}

#[derive(clap::Args)]
struct BenchArgs {
    /// Time only this scenario: stand, step or walk.
    #[arg(long, conflicts_with = "study", value_parser = parse_scenario)]
    scenario: Option<&'static Scenario>,
    /// Time this study file instead (one thread beside bare replays, then one thread and
    /// two alternating, 3 rounds; the same results.csv from each).
    #[arg(long)]
    study: Option<PathBuf>,
    /// With --study: keep the two-thread pass's folder here (new or empty), its
    /// study.json with the throughput.
    #[arg(long, requires = "study")]
    out: Option<PathBuf>,
    #[command(flatten)]
    common: Common,
    /// Print JSON instead of text.
    #[arg(long)]
    json: bool,
}

#[derive(Subcommand)]
enum StudyCommand {
    /// Run (or resume) a study file into DIR: DIR/results.csv, DIR/study.json, DIR/runs/.
    Run {
        /// The study file (TOML).
        file: PathBuf,
        /// Output folder: new, empty, or this study's (then it resumes).
        #[arg(long)]
        out: PathBuf,
        /// Threads (default: all cores; results do not depend on it).
        #[arg(long)]
        threads: Option<usize>,
        /// Run only shard K of N (1-based), for a job array; merge the shards after.
        #[arg(long, value_name = "K/N")]
        shard: Option<crate::study::Shard>,
        /// Also write each run's per-tick files under DIR/traces/.
        #[arg(long)]
        traces: bool,
        /// The model, if not the scenario's default.
        #[arg(long)]
        model: Option<PathBuf>,
        /// Simulate every run from its start: runs that differ only in a push's or kick's
        /// force, duration or body no longer share the stepping before it (the same
        /// results.csv, more physics steps).
        #[arg(long)]
        no_branch: bool,
        /// Start the study over in --out: remove the records and results a study wrote
        /// there (another build's, another study file's) instead of resuming from them.
        #[arg(long)]
        restart: bool,
    },
    /// Say what DIR holds against the study file, without writing: `new`, `resumes`,
    /// `complete`, `other-build` or `other-study` (a run there must start over with
    /// --restart), or `foreign` (files that are not a study's); one line, that word first.
    Status {
        /// The study file (TOML).
        file: PathBuf,
        /// The folder `study run --out` would write.
        #[arg(long)]
        out: PathBuf,
        /// The shard `study run --shard` would run.
        #[arg(long, value_name = "K/N")]
        shard: Option<crate::study::Shard>,
        /// The model, if not the scenario's default.
        #[arg(long)]
        model: Option<PathBuf>,
    },
    /// Merge finished shard folders of one study into DIR (the same results.csv as one run).
    Merge {
        /// The shard folders.
        #[arg(required = true)]
        shards: Vec<PathBuf>,
        /// Output folder.
        #[arg(long)]
        out: PathBuf,
    },
}

/// Runs the command line of this process's arguments with the controllers of `registry`
/// (the names `run --mode`, a study's `modes`, `sweep --modes` and `bench` give), and
/// returns its exit code: `fn main() -> ExitCode { fipm::cli::main(registry) }`. Errors are
/// printed on stderr, as `fipm: error: ...`.
pub fn main(registry: Registry) -> ExitCode {
    // The scenarios' list in `fipm run --help` comes from their descriptors.
    let command = Cli::command().mut_subcommand("run", |c| c.after_help(Scenario::help()));
    let cli = match Cli::from_arg_matches(&command.get_matches()) {
        Ok(cli) => cli,
        Err(e) => e.exit(),
    };
    if let Err(e) = crate::interrupt::install() {
        eprintln!("fipm: error: {e:#}");
        return ExitCode::FAILURE;
    }
    let stdout = std::io::stdout();
    let mut out = stdout.lock();
    match dispatch(cli, &registry, &mut out).and_then(|()| Ok(out.flush()?)) {
        Ok(()) => ExitCode::SUCCESS,
        // A closed pipe (`fipm info --json | head -1`) is the reader's choice, not an error.
        Err(e) if is_broken_pipe(&e) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("fipm: error: {e:#}");
            ExitCode::FAILURE
        }
    }
}

fn is_broken_pipe(e: &anyhow::Error) -> bool {
    e.chain().any(|c| {
        c.downcast_ref::<std::io::Error>()
            .is_some_and(|io| io.kind() == std::io::ErrorKind::BrokenPipe)
    })
}

/// One arm per command, each the command's own function: what it parses is its `*Args`,
/// what it does is in the module it calls, and its report is formatted there too.
fn dispatch(cli: Cli, registry: &Registry, out: &mut dyn Write) -> Result<()> {
    match cli.command {
        Command::Info(a) => a.exec(out),
        Command::Workspace(a) => a.exec(out),
        Command::Run(a) => a.exec(registry),
        Command::PhasePlane(a) => a.exec(out),
        Command::Sweep(a) => a.exec(registry, out),
        Command::Study { command } => command.exec(registry, out),
        Command::Ablation(a) => a.exec(),
        Command::Config(a) => a.exec(out),
        Command::Compare(a) => a.exec(registry, out),
        Command::Render(a) => a.exec(),
        Command::Bench(a) => a.exec(registry, out),
    }
}

impl InfoArgs {
    /// `fipm info`.
    fn exec(self, out: &mut dyn Write) -> Result<()> {
        let path = models::resolve(self.model.as_deref(), models::BIPED)?;
        info::print(&path, self.json, out)
    }
}

impl WorkspaceArgs {
    /// `fipm workspace`: Figure 11 from the model's joint limits, and its line.
    fn exec(self, out: &mut dyn Write) -> Result<()> {
        let (dir, common) = (&self.out, &self.common);
        let cfg = load_config(common, &[])?;
        let path = models::resolve(common.model.as_deref(), models::BIPED)?;
        // The robot as the configuration makes it (its `[robot]` sole), as a run sees it.
        let robot = RobotParams::from_model(&Scenario::STEP.prepare_model(&path, &cfg)?)?;
        let z0 = cfg.walk.z0;
        let range = trace::in_out_dir(dir, || workspace::run(&robot, z0, dir))?;
        workspace::report(range, z0, out)?;
        eprintln!("fipm: wrote {}", dir.join("figure11.csv").display());
        Ok(())
    }
}

impl AblationArgs {
    /// `fipm ablation`: its runs in parallel, and its line.
    fn exec(self) -> Result<()> {
        let dir = &self.out;
        let pool = crate::study::workers(self.threads)?;
        let n = trace::in_out_dir(dir, || pool.install(|| crate::study::ablation::run(dir)))?;
        eprintln!(
            "fipm: wrote {}: {n} runs, table in {}",
            dir.display(),
            dir.join("ablation.md").display()
        );
        Ok(())
    }
}

impl CompareArgs {
    /// `fipm compare`: the run folders read and compared into `--out`, its table on `out`.
    fn exec(self, registry: &Registry, out: &mut dyn Write) -> Result<()> {
        let (runs, dir) = (&self.runs, &self.out);
        let inputs: Vec<&Path> = runs.iter().map(PathBuf::as_path).collect();
        crate::outdir::refuse_out_over_inputs(dir, &inputs)?;
        let read = compare::read(runs, registry)?;
        trace::in_out_dir(dir, || compare::write(&read, dir))?;
        compare::report(dir, out)
    }
}

/// Defaults, then `defaults` (the scenario's own, e.g. its duration), then `--config`, then
/// the `--set` list: what a user writes, in a file or on the command line, always wins.
fn load_config(common: &Common, defaults: &[String]) -> Result<Config> {
    Ok(Config::load_over(
        defaults,
        common.config.as_deref(),
        &common.all_sets(),
    )?)
}

fn duration_set(d: Option<f64>) -> Vec<String> {
    d.map(|d| format!("sim.duration={d}")).into_iter().collect()
}

impl RunArgs {
    /// `fipm run`: the library's [`run::run`] (which the Python package calls too), with the
    /// registry's controllers, and its line on stderr.
    fn exec(self, registry: &Registry) -> Result<()> {
        let (kind, dir, common) = (self.scenario, &self.out, &self.common);
        let args = run::RunArgs {
            out: dir,
            duration: self.duration,
            mode: self.mode.as_deref(),
            profile: self.profile.as_deref(),
            save_at: &self.save_state_at,
            from: self.from.as_deref(),
            model: common.model.as_deref(),
            config: common.config.as_deref(),
            preset: common.preset,
            sets: &common.sets,
        };
        // Named as studies name theirs: one registry of controllers.
        let (mode, s) = run::run(kind, &args, registry)?;
        eprintln!("{}", run::report_line(kind, &mode, dir, &s));
        Ok(())
    }
}

/// A scenario of `fipm run` by name.
fn parse_scenario(s: &str) -> Result<&'static Scenario, String> {
    Scenario::named(s).map_err(|e| e.to_string())
}

impl PhasePlaneArgs {
    /// `fipm phase-plane`: the reduced model's pushes (and with `--mujoco` the whole
    /// robot's), their report and their line.
    fn exec(self, out: &mut dyn Write) -> Result<()> {
        let (dir, mujoco, common) = (&self.out, self.mujoco, &self.common);
        let cfg = load_config(common, &[])?;
        let path = models::resolve(common.model.as_deref(), models::BIPED)?;
        // The robot as the configuration makes it (its `[robot]` sole): the reduced model's
        // foot and the whole robot's, as the `reduced` and `step` scenarios' runs see them.
        let model = Scenario::STEP.prepare_model(&path, &cfg)?;
        let robot = RobotParams::from_model(&model)?;
        let (s, comparisons) = trace::in_out_dir(dir, || {
            let s = figure7::run(&cfg, &robot, dir)?;
            let c = if mujoco {
                figure7_mujoco::run(&model, &cfg, &robot, dir)?
            } else {
                Vec::new()
            };
            Ok((s, c))
        })?;
        s.report(out)?;
        figure7_mujoco::report(&comparisons, out)?;
        let robot_line = mujoco.then(|| figure7_mujoco::line(&comparisons));
        eprintln!("{}", s.line(dir, robot_line.as_deref()));
        Ok(())
    }
}

impl SweepArgs {
    /// `fipm sweep`: the runs in parallel, their report and their lines.
    fn exec(self, registry: &Registry, out: &mut dyn Write) -> Result<()> {
        let (dir, common) = (&self.out, &self.common);
        // Checked now, before any folder is made.
        self.scenario.profile_from(self.profile.as_deref())?;
        for m in &self.modes {
            registry.find(m).with_context(|| format!("--modes {m}"))?;
        }
        let path = models::resolve(common.model.as_deref(), self.scenario.model_file)?;
        let pool = crate::study::workers(self.threads)?;
        let spec = sweep::SweepSpec {
            kind: self.scenario,
            model: &path,
            config: common.config.as_deref(),
            sets: &[common.all_sets(), duration_set(self.duration)].concat(),
            key: &self.param,
            values: &self.values,
            modes: &self.modes,
            profile: self.profile.as_deref(),
            controllers: registry,
        };
        let result = trace::in_out_dir(dir, || pool.install(|| sweep::run(&spec, dir)))?;
        result.report(out)?;
        for line in result.lines(&self.param, self.values.len(), dir) {
            eprintln!("{line}");
        }
        Ok(())
    }
}

impl BenchArgs {
    /// `fipm bench`: the scenarios' co-simulation speed, or with `--study` a study's
    /// throughput.
    fn exec(self, registry: &Registry, out: &mut dyn Write) -> Result<()> {
        match &self.study {
            Some(file) => self.study_bench(file, registry, out),
            None => self.scenario_bench(registry, out),
        }
    }

    fn scenario_bench(&self, registry: &Registry, out: &mut dyn Write) -> Result<()> {
        let cfg = load_config(&self.common, &[])?;
        let path = models::resolve(self.common.model.as_deref(), models::BIPED)?;
        // stand, step and walk share the biped's scene: as configured (its `[robot]` sole).
        let model = Scenario::STEP.prepare_model(&path, &cfg)?;
        let scratch = cosim_speed::Scratch::new()?;
        let kinds = self
            .scenario
            .map_or(cosim_speed::SCENARIOS.to_vec(), |k| vec![k]);
        let results: Result<Vec<_>> = kinds
            .into_iter()
            .map(|k| cosim_speed::run(k, &model, &cfg, &scratch.0, registry))
            .collect();
        drop(scratch);
        let results = results?;
        if self.json {
            writeln!(out, "{}", serde_json::to_string_pretty(&results)?)?;
            return Ok(());
        }
        cosim_speed::report(&results, out)
    }

    fn study_bench(&self, file: &Path, registry: &Registry, out: &mut dyn Write) -> Result<()> {
        let common = &self.common;
        if common.config.is_some() || !common.sets.is_empty() || common.preset.is_some() {
            anyhow::bail!(
                "fipm bench --study: a study's settings are in its file; --config, --set and --preset apply to the scenario bench"
            );
        }
        let study = crate::study::Study::load_with(file, registry)?;
        let scratch = cosim_speed::Scratch::new()?;
        let keep = self.out.as_deref();
        let two = keep.map_or(scratch.0.join("two"), Path::to_path_buf);
        let model = common.model.as_deref();
        let r = crate::study::throughput::run_with(&study, model, &scratch.0, &two, registry);
        drop(scratch);
        let (_, t) = r?;
        if self.json {
            writeln!(out, "{}", serde_json::to_string_pretty(&t)?)?;
            return Ok(());
        }
        crate::study::throughput::report(&t, file, keep, out)
    }
}

impl ConfigArgs {
    /// `fipm config`: every key with its value and meaning, or a complete file.
    fn exec(self, out: &mut dyn Write) -> Result<()> {
        let cfg = Config::load(self.config.as_deref(), &self.sets)?;
        if self.toml {
            write!(out, "{}", cfg.to_toml())?;
        } else {
            write!(out, "{}", cfg.listing())?;
        }
        Ok(())
    }
}

/// Most stills one `fipm render --stills` makes: each is a PNG file and an ffmpeg process.
const MAX_STILLS: usize = 1000;

fn parse_stills(text: &str) -> Result<Vec<f64>> {
    let bad = || {
        anyhow::anyhow!(
            "--stills {text}: expected FROM:TO:N, e.g. 1.5:3.5:8 (N >= 1 frames, FROM <= TO, in s)"
        )
    };
    let parts: Vec<&str> = text.split(':').collect();
    let [from, to, n] = parts[..] else {
        return Err(bad());
    };
    let (from, to): (f64, f64) = (
        from.parse().map_err(|_| bad())?,
        to.parse().map_err(|_| bad())?,
    );
    let n: usize = n.parse().map_err(|_| bad())?;
    if n == 0 || !from.is_finite() || !to.is_finite() || from > to {
        return Err(bad());
    }
    if n > MAX_STILLS {
        anyhow::bail!(
            "--stills {text}: {n} frames, more than the {MAX_STILLS} stills fipm makes at once; give N of at most {MAX_STILLS} (or render a video)"
        );
    }
    Ok((0..n)
        .map(|k| {
            if n == 1 {
                from
            } else {
                from + (to - from) * k as f64 / (n - 1) as f64
            }
        })
        .collect())
}

impl RenderArgs {
    /// `fipm render`: a run folder's frames into a video, or into stills.
    fn exec(self) -> Result<()> {
        let (run, out) = (&self.run, &self.out);
        let spec = render::RenderSpec {
            fps: self.fps,
            width: self.width,
            height: self.height,
        };
        if spec.fps == 0 || spec.fps > 240 {
            anyhow::bail!("--fps {}: must be within 1 to 240", spec.fps);
        }
        for (name, v) in [("--width", spec.width), ("--height", spec.height)] {
            if v < 16 {
                anyhow::bail!("{name} {v}: give at least 16 pixels");
            }
        }
        crate::outdir::refuse_out_over_inputs(out, &[run])?;
        let times = self.stills.as_deref().map(parse_stills).transpose()?;
        if times.is_none() {
            // Before the run is read: a taken name is refused at once.
            crate::outdir::refuse_existing_file(out, self.force)?;
        }
        let replay = render::Replay::load(run, self.model.as_deref())?;
        let line = match times {
            Some(times) => {
                let files = trace::in_out_dir(out, || {
                    trace::prepare_out_dir(out)?;
                    render::stills(&replay, out, &times, &spec)
                })?;
                render::stills_line(&files, run, out)
            }
            None => render::video(&replay, out, &spec, self.force)?.line(run, spec.fps),
        };
        eprintln!("{line}");
        Ok(())
    }
}

impl StudyCommand {
    /// `fipm study run`, `status` and `merge`, and their lines.
    fn exec(self, registry: &Registry, out: &mut dyn Write) -> Result<()> {
        use crate::study::{Shard, Study, driver};
        let (done, dir) = match self {
            StudyCommand::Run {
                file,
                out,
                threads,
                shard,
                traces,
                model,
                no_branch,
                restart,
            } => {
                let study = Study::load_with(&file, registry)?;
                if restart {
                    let gone = driver::restart(&out)?;
                    if gone > 0 {
                        eprintln!(
                            "study: --restart: removed the {gone} file(s) and folder(s) the earlier study wrote in {}",
                            out.display()
                        );
                    }
                }
                let pool = crate::study::workers(threads)?;
                let options = driver::RunOptions {
                    shard: shard.unwrap_or(Shard::ALL),
                    traces,
                    model: model.as_deref(),
                    controllers: registry,
                    branch: !no_branch,
                };
                let done = pool.install(|| driver::run(&study, &out, &options))?;
                (done, out)
            }
            StudyCommand::Status {
                file,
                out: dir,
                shard,
                model,
            } => {
                let study = Study::load_with(&file, registry)?;
                let options = driver::RunOptions {
                    shard: shard.unwrap_or(Shard::ALL),
                    model: model.as_deref(),
                    ..driver::RunOptions::new(registry)
                };
                writeln!(out, "{}", driver::status(&study, &dir, &options)?)?;
                return Ok(());
            }
            StudyCommand::Merge { shards, out } => {
                let inputs: Vec<&Path> = shards.iter().map(PathBuf::as_path).collect();
                crate::outdir::refuse_out_over_inputs(&out, &inputs)?;
                (driver::merge(&shards, &out)?, out)
            }
        };
        eprintln!("{}", done.line(&dir));
        Ok(())
    }
}

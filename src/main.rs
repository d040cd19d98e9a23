//! The `fipm` command line.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{Context, Result};
use clap::{Parser, Subcommand};

use fipm::config::Config;
use fipm::controller::fipm::Mode;
use fipm::profile::Profile;
use fipm::scenario::{self, ScenarioKind};

/// Co-simulation of the FIPM hydraulic biped in MuJoCo 2.2.2.
#[derive(Parser)]
#[command(version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

const DEFAULT_MODEL: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/models/biped.xml");

#[derive(clap::Args)]
struct Common {
    /// MJCF model of the biped (default: models/biped.xml; models/dumbbell.xml for `dumbbell`).
    #[arg(long)]
    model: Option<PathBuf>,
    /// TOML file of parameters (see README.md, "Parameters").
    #[arg(long)]
    config: Option<PathBuf>,
    /// Override one parameter, e.g. --set sim.duration=5 (repeatable, applied after --config).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    sets: Vec<String>,
}

#[derive(Subcommand)]
enum Command {
    /// MuJoCo version, model counts and the robot as the controller reads it.
    Info {
        /// MJCF model of the biped.
        #[arg(long, default_value = DEFAULT_MODEL)]
        model: PathBuf,
        /// Print JSON instead of text.
        #[arg(long)]
        json: bool,
    },
    /// Run a scenario; writes DIR/trace.csv and DIR/summary.json.
    Run {
        /// Scenario.
        scenario: ScenarioKind,
        /// Output folder (created if missing).
        #[arg(long)]
        out: PathBuf,
        /// Simulated duration, s (same as --set sim.duration=S; default: the profile's length
        /// plus 4 s for walk, 10 s otherwise).
        #[arg(long)]
        duration: Option<f64>,
        /// Controller mode for walking scenarios.
        #[arg(long, value_enum, default_value_t = Mode::Fipm)]
        mode: Mode,
        /// Desired-velocity profile for `walk`: CSV with columns t,v_d (s, m/s).
        #[arg(long)]
        profile: Option<PathBuf>,
        #[command(flatten)]
        common: Common,
    },
    /// The reduced model of Figures 6-7 (IPM vs FIPM in the phase plane); writes
    /// DIR/phase.csv and DIR/summary.json.
    PhasePlane {
        /// Output folder (created if missing).
        #[arg(long)]
        out: PathBuf,
        /// Also push the whole robot in MuJoCo with the same velocity changes while it steps
        /// in place, and compare (DIR/mujoco.csv, DIR/mujoco-summary.json).
        #[arg(long)]
        mujoco: bool,
        #[command(flatten)]
        common: Common,
    },
    /// One parameter over a list of values, in both modes, runs in parallel; writes
    /// DIR/sweep.csv and a folder per run.
    Sweep {
        /// Scenario (a walking one).
        scenario: ScenarioKind,
        /// Output folder (created if missing).
        #[arg(long)]
        out: PathBuf,
        /// Parameter to sweep, e.g. walk.placement_kp.
        #[arg(long)]
        param: String,
        /// Comma-separated values, e.g. 0.05,0.1,0.2.
        #[arg(long, value_delimiter = ',', required = true)]
        values: Vec<String>,
        /// Modes to run (default both).
        #[arg(long, value_enum, value_delimiter = ',', default_values_t = [Mode::Ipm, Mode::Fipm])]
        modes: Vec<Mode>,
        /// Desired-velocity profile (CSV t,v_d); default: the scenario's.
        #[arg(long)]
        profile: Option<PathBuf>,
        /// Threads (default: all cores; results do not depend on it).
        #[arg(long)]
        threads: Option<usize>,
        #[command(flatten)]
        common: Common,
    },
    /// Co-simulation against bare mj_step on the same model: steps/s and their ratio.
    Bench {
        #[command(flatten)]
        common: Common,
        /// Print JSON instead of text.
        #[arg(long)]
        json: bool,
    },
}

/// `--duration` is shorthand applied before the `--set` list, so an explicit `--set` wins.
fn load_config(common: &Common, shorthand: Option<String>) -> Result<Config> {
    let sets: Vec<String> = shorthand
        .into_iter()
        .chain(common.sets.iter().cloned())
        .collect();
    Ok(Config::load(common.config.as_deref(), &sets)?)
}

/// The duration a scenario runs for unless told: a walk to its profile's end plus 4 s to
/// come to rest, 20 s on snow and stones (the test length), else `sim.duration`.
fn default_duration(scenario: ScenarioKind, profile: &Profile) -> Option<f64> {
    match scenario {
        ScenarioKind::Walk => Some(profile.last_change().max(0.0) + 4.0),
        ScenarioKind::Snow | ScenarioKind::Stones => Some(20.0),
        _ => None,
    }
}

fn main() -> ExitCode {
    match run(Cli::parse()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("fipm: error: {e:#}");
            ExitCode::FAILURE
        }
    }
}

fn run(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Info { model, json } => fipm::info::print(&model, json),
        Command::Run {
            scenario,
            out,
            duration,
            mode,
            profile,
            common,
        } => {
            let profile = match (scenario, profile) {
                (ScenarioKind::Stand, Some(_)) => {
                    anyhow::bail!("--profile applies to the walking scenarios, not `stand`")
                }
                (_, Some(p)) => Profile::from_csv(&p)?,
                (ScenarioKind::Walk, None) => Profile::paper_session(),
                (_, None) => Profile::zero(),
            };
            let duration = duration.or(default_duration(scenario, &profile));
            let cfg = load_config(&common, duration.map(|d| format!("sim.duration={d}")))?;
            let path = common
                .model
                .clone()
                .unwrap_or_else(|| scenario.default_model().into());
            let model = scenario::prepare_model(scenario, &path, &cfg)?;
            let existed = out.exists();
            let result = match scenario {
                ScenarioKind::Stand => {
                    scenario::run_stand(&model, &cfg, &out).map(|o| (o.fell, o.fall_time))
                }
                _ => scenario::run_walk(&model, &cfg, scenario, mode, profile, &out)
                    .map(|o| (o.fell, o.fall_time)),
            };
            match result {
                Ok((fell, fall_time)) => report(fell, fall_time, &out),
                Err(e) => {
                    // A folder we created for a run that failed holds nothing: remove it.
                    if !existed {
                        let _ = std::fs::remove_dir(&out);
                    }
                    Err(e)
                }
            }
        }
        Command::PhasePlane {
            out,
            mujoco,
            common,
        } => {
            let cfg = load_config(&common, None)?;
            let path = common.model.clone().unwrap_or_else(|| DEFAULT_MODEL.into());
            let model = scenario::load_model(&path, &cfg)?;
            let robot = fipm::robot::RobotParams::from_model(&model)?;
            let s = fipm::phase_plane::run(&cfg, &robot, &out)?;
            for (name, reports) in [("IPM", &s.ipm), ("FIPM", &s.fipm)] {
                for r in reports {
                    println!(
                        "{name:4} {}: t {:.3} s, E after {:.4}, after ZMP {:.4}, before touchdown {}, steps {}, excursion {:.3} m, settled {}",
                        r.name,
                        r.t,
                        r.energy_after,
                        r.energy_after_zmp,
                        r.energy_before_touchdown
                            .map_or("-".into(), |e| format!("{e:.4}")),
                        r.steps,
                        r.excursion,
                        r.settled
                    );
                }
            }
            if mujoco {
                for c in fipm::phase_compare::run(&model, &cfg, &robot, &out)? {
                    println!(
                        "MuJoCo {} {:4}: E after {:.4}, excursion robot {:.3} m / reduced {:.3} m, steps {} / {}, fell {}",
                        c.push,
                        c.model,
                        c.energy_after,
                        c.excursion[0],
                        c.excursion[1],
                        c.steps[0],
                        c.steps[1],
                        c.fell
                    );
                }
            }
            Ok(())
        }
        Command::Sweep {
            scenario,
            out,
            param,
            values,
            modes,
            profile,
            threads,
            common,
        } => {
            let profile = match (profile, scenario) {
                (Some(p), _) => Profile::from_csv(&p)?,
                (None, ScenarioKind::Walk) => Profile::paper_session(),
                (None, _) => Profile::zero(),
            };
            let path = common
                .model
                .clone()
                .unwrap_or_else(|| scenario.default_model().into());
            let existed = out.exists();
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads.unwrap_or(0))
                .build()
                .context("cannot start the worker threads")?;
            // The scenario's default duration, then the user's --set list.
            let sets: Vec<String> = default_duration(scenario, &profile)
                .map(|d| format!("sim.duration={d}"))
                .into_iter()
                .chain(common.sets.iter().cloned())
                .collect();
            let spec = fipm::sweep::SweepSpec {
                kind: scenario,
                model: &path,
                config: common.config.as_deref(),
                sets: &sets,
                key: &param,
                values: &values,
                modes: &modes,
                profile: &profile,
            };
            let result = pool.install(|| fipm::sweep::run(&spec, &out));
            match result {
                Ok(rows) => {
                    for r in rows {
                        println!(
                            "{:4} {}={}: fell {}, height p99 {:.4} m, velocity rms {:.3} m/s, displacement {:.3} m, excursion {:.3} m",
                            r.mode,
                            r.key,
                            r.value,
                            r.fell,
                            r.height_error_p99,
                            r.velocity_error_rms,
                            r.displacement_error_max,
                            r.excursion
                        );
                    }
                    Ok(())
                }
                Err(e) => {
                    if !existed {
                        let _ = std::fs::remove_dir_all(&out);
                    }
                    Err(e)
                }
            }
        }
        Command::Bench { common, json } => {
            let cfg = load_config(&common, None)?;
            let path = common.model.clone().unwrap_or_else(|| DEFAULT_MODEL.into());
            let model = scenario::load_model(&path, &cfg)?;
            let scratch = tempdir()?;
            let r = fipm::bench::run(&model, &cfg, &scratch);
            let _ = std::fs::remove_dir_all(&scratch);
            let r = r?;
            if json {
                println!("{}", serde_json::to_string_pretty(&r)?);
            } else {
                println!(
                    "co-simulation: {:.0} steps/s\nbare mj_step:  {:.0} steps/s\nratio:         {:.3}\n({} physics steps per 1 ms tick, best of {} alternated rounds, trace written at 1 kHz)",
                    r.cosim_steps_per_s, r.bare_steps_per_s, r.ratio, r.substeps, r.rounds
                );
            }
            Ok(())
        }
    }
}

fn report(fell: bool, fall_time: Option<f64>, out: &std::path::Path) -> Result<()> {
    match (fell, fall_time) {
        (true, Some(t)) => eprintln!(
            "fipm: the robot fell at t = {t:.3} s (see {}/summary.json)",
            out.display()
        ),
        _ => eprintln!("fipm: done, outputs in {}", out.display()),
    }
    Ok(())
}

fn tempdir() -> Result<PathBuf> {
    let dir = std::env::temp_dir().join(format!("fipm-bench-{}", std::process::id()));
    std::fs::create_dir_all(&dir).with_context(|| format!("cannot create {}", dir.display()))?;
    Ok(dir)
}

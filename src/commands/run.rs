//! `fipm run`: one scenario with one controller into a run folder, from the command line's
//! inputs (the scenario, the folder, the duration, the mode, a profile file, the states to
//! save or go on from, a model file, a configuration file, the preset and the `--set` list).
//! The command line and the Python package (`python/`) both call [`run`], so the same inputs
//! give the same bytes from either.

use std::path::Path;

use anyhow::{Result, bail};

use crate::config::{Config, Preset};
use crate::experiment::metrics::PushMetrics;
use crate::experiment::registry::Registry;
use crate::experiment::runner::Summary;
use crate::experiment::scenario::{self, RunMetrics, Scenario};

/// What `fipm run` is given. Every path is as given (relative to the working folder).
#[derive(Debug, Clone, Copy)]
pub struct RunArgs<'a> {
    /// The output folder (`--out`), created if missing, under `fipm run`'s folder rules.
    pub out: &'a Path,
    /// `--duration`, s: over the configuration's `sim.duration`, under the `--set` list.
    pub duration: Option<f64>,
    /// `--mode`: the controller's name in `controllers`; none: the saved run's, else the
    /// scenario's own ([`crate::experiment::task::Task::default_controller`]).
    pub mode: Option<&'a str>,
    /// `--profile`: a desired-velocity CSV (t, v_d); none: the scenario's own.
    pub profile: Option<&'a Path>,
    /// `--save-state-at`, s.
    pub save_at: &'a [f64],
    /// `--from`: a state an earlier run saved.
    pub from: Option<&'a Path>,
    /// `--model`: the model file; none: the scenario's own, found on the search path.
    pub model: Option<&'a Path>,
    /// `--config`: a configuration file.
    pub config: Option<&'a Path>,
    /// `--preset`, before the file and the sets.
    pub preset: Option<Preset>,
    /// `--set KEY=VALUE`, in order.
    pub sets: &'a [String],
}

fn duration_set(d: Option<f64>) -> Vec<String> {
    d.map(|d| format!("sim.duration={d}")).into_iter().collect()
}

/// Runs `kind` as `fipm run` does, its controller found by name in `controllers` (the
/// command line's: those [`crate::cli::main`] is given); returns the controller's name and
/// the summary written to `args.out`.
pub fn run(
    kind: &'static Scenario,
    args: &RunArgs,
    controllers: &Registry,
) -> Result<(String, Summary<RunMetrics>)> {
    if args.duration.is_some() {
        kind.task
            .check_duration(kind.name, "--duration", "give --set phase.duration=S")?;
    }
    // An input is never an output: `--out w --from w/state-2000ms.fipm` would clear the
    // state (and the run's other files) as the folder's old outputs before reading it.
    let inputs: Vec<&Path> = [args.from, args.config, args.profile, args.model]
        .into_iter()
        .flatten()
        .collect();
    crate::outdir::refuse_out_over_inputs(args.out, &inputs)?;
    let saved = match args.from {
        Some(file) => {
            for (given, what) in [
                (args.config.is_some(), "--config"),
                (args.preset.is_some(), "--preset"),
                (args.profile.is_some(), "--profile"),
            ] {
                if given {
                    bail!(
                        "{what} with --from {}: a run that goes on from a saved state runs under the saved run's configuration and profile (--set may change its duration and disturbance)",
                        file.display()
                    );
                }
            }
            Some(crate::experiment::saved::SavedRun::read(file)?)
        }
        None => None,
    };
    let mode = args
        .mode
        .or(saved.as_ref().map(|s| s.header.controller.as_str()))
        .unwrap_or(kind.task.default_controller())
        .to_string();
    let make = controllers.find(&mode)?;
    let all_sets: Vec<String> = args
        .preset
        .map(|p| format!("preset={}", p.name()))
        .into_iter()
        .chain(args.sets.iter().cloned())
        .collect();
    let (cfg, profile) = match &saved {
        Some(s) => (
            s.config_with(&[duration_set(args.duration), args.sets.to_vec()].concat())?,
            None,
        ),
        None => {
            let profile = kind.profile_from(args.profile)?;
            // The scenario's default duration under the file; --duration, the user's, over it.
            let cfg = Config::load_over(
                &duration_set(kind.default_duration(&profile)),
                args.config,
                &[duration_set(args.duration), all_sets].concat(),
            )?;
            (cfg, Some(profile))
        }
    };
    let model = match args.model {
        Some(p) => scenario::ModelSource::File(p),
        None => scenario::ModelSource::Own,
    };
    let opts = scenario::RunOptions {
        out: Some(args.out),
        profile,
        model,
        save_at: args.save_at,
        from: saved.as_ref(),
        ..Default::default()
    };
    let s = scenario::run(kind, &mode, |r, c, p| make(r, c, p), &cfg, opts)?;
    Ok((mode, s))
}

/// The line `fipm run` ends with on stderr: where it wrote, and whether `kind` run by `mode`
/// fell, with its main metrics.
pub fn report_line(kind: &Scenario, mode: &str, dir: &Path, s: &Summary<RunMetrics>) -> String {
    let line = match (&s.metrics, s.disturbance.recovery()) {
        (RunMetrics::Stand(m), _) => format!(
            "COM height drift {:.4} m, pitch max {:.4} rad",
            m.com_height_drift, m.pitch_max_abs
        ),
        (RunMetrics::Walk(_), Some(r)) => format!(
            "excursion {:.3} m, back within 5 cm after {}",
            r.excursion,
            r.back_within_5cm_after
                .map_or("never".into(), |t| format!("{t:.2} s"))
        ),
        (RunMetrics::Reduced(m), _) => {
            let e = |p: &PushMetrics| {
                p.energy_before_touchdown
                    .map_or("no touchdown".into(), |e| format!("{e:+.4} J/kg"))
            };
            let rest =
                |p: &PushMetrics| p.rest_after.map_or("never".into(), |t| format!("{t:.2} s"));
            let [a, f, o] = &m.pushes;
            format!(
                "energy before the first touchdown after A {}, F {}; at rest after A {}, F {}, O {}",
                e(a),
                e(f),
                rest(a),
                rest(f),
                rest(o)
            )
        }
        (RunMetrics::Walk(m), None) => format!(
            "velocity error rms {}, displacement error max {:.3} m",
            m.velocity_error_rms
                .map_or("-".to_string(), |v| format!("{v:.3} m/s")),
            m.displacement_error_max
        ),
    };
    let who = format!("{kind} ({mode})");
    match s.fell {
        true => format!(
            "fipm: wrote {}: {who} fell at t = {:.3} s ({})",
            dir.display(),
            s.fall_time.unwrap_or(f64::NAN),
            s.fall_reason.clone().unwrap_or_default()
        ),
        false => format!("fipm: wrote {}: {who} did not fall; {line}", dir.display()),
    }
}

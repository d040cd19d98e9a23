//! The one path of the reduced model: Figure 7's pushes A, F and O on it
//! ([`crate::reduced::pushes`]) in one mode ([`simulate_mode`]), with the robot's geometry and masses
//! read from the model and the walking controller's laws under the same keys, written to
//! `phase.csv` ([`write_rows`]). The `reduced` scenario's run ([`run`], so that a study can
//! score Figure 7 beside the whole robot's figures) and `fipm phase-plane`
//! ([`crate::commands::figure7`], both modes in one file) go through it. No MuJoCo stepping:
//! nothing falls, and no physics steps are counted.

use std::path::Path;

use anyhow::{Result, bail};

use crate::config::Config;
use crate::controller::Mode;
use crate::mujoco::Model;
use crate::reduced::pushes::{self, PhaseInputs};
use crate::reduced::session::SessionReport;
use crate::reduced::{PhaseRow, ReducedLaws};
use crate::robot::RobotParams;
use crate::trace::{CsvFile, write_text};

use super::disturbance::DisturbanceReport;
use super::folder::RunFolder;
use super::metrics::ReducedMetrics;
use super::runner::{FinalState, Provenance, Summary, Switch};

/// The file of the reduced model's rows, as `fipm phase-plane` writes it (one mode here).
pub const PHASE_CSV: &str = "phase.csv";

/// One mode's pushes on the reduced model of `robot` under `cfg`, whose `walk` keys are the
/// mode's own ([`Config::for_mode`]): the laws they ran, the rows, and what each push did.
pub fn simulate_mode(
    mode: Mode,
    cfg: &Config,
    robot: &RobotParams,
) -> (ReducedLaws, Vec<PhaseRow>, Vec<pushes::DisturbanceReport>) {
    let laws = ReducedLaws::new(&cfg.walk, robot);
    let (rows, reports) = pushes::simulate(mode, &cfg.phase, &laws);
    (laws, rows, reports)
}

/// Figure 12's walking session (the paper's profile, 4 s past its end as `fipm run walk`
/// runs it) on the reduced model of `laws`, at Figure 7's time step.
pub fn session(mode: Mode, cfg: &Config, laws: &ReducedLaws) -> SessionReport {
    let profile = crate::profile::Profile::paper_session();
    let duration = profile.last_change() + 4.0;
    crate::reduced::session::walk(mode, laws, &profile, cfg.phase.dt, duration)
}

/// Writes the reduced model's `rows` into `phase.csv` ([`PHASE_CSV`]).
pub fn write_rows(csv: &mut CsvFile, rows: &[PhaseRow]) -> Result<()> {
    for r in rows {
        csv.row(r)?;
    }
    Ok(())
}

/// Runs the reduced model of `model`'s robot in the mode the controller `name` is (`fipm` or
/// `ipm`) under `cfg` (the mode's own values folded in) through the three pushes; writes
/// `phase.csv`, `config.toml` into `out` if given (the caller writes `summary.json`).
pub fn run(
    scenario: &'static str,
    name: &str,
    cfg: &Config,
    model: &Model,
    out: Option<&Path>,
) -> Result<Summary<ReducedMetrics>> {
    let Ok(mode) = name.parse::<Mode>() else {
        bail!(
            "the reduced model runs the walking controller's laws, as fipm or ipm; not {name} (--mode fipm or --mode ipm; in a study, modes = [\"ipm\", \"fipm\"])"
        )
    };
    if !cfg.model.is_nominal() {
        bail!(
            "the reduced model steps no MuJoCo model, so [model] errors do not reach it: leave the model.* keys at 1 for {scenario}"
        );
    }
    let robot = RobotParams::from_model(model)?;
    let (laws, rows, reports) = simulate_mode(mode, cfg, &robot);
    if let Some(dir) = out {
        crate::trace::prepare_out_dir(dir)?;
        let mut csv = CsvFile::create(dir, PHASE_CSV)?;
        write_rows(&mut csv, &rows)?;
        csv.commit()?;
        write_text(dir, RunFolder::CONFIG, &cfg.to_toml())?;
    }
    let last = rows.last().expect("an episode has rows");
    let switches = |list: Vec<(&'static str, bool)>| {
        list.into_iter()
            .map(|(name, on)| Switch { name, on })
            .collect()
    };
    Ok(Summary {
        scenario,
        mode: name.into(),
        preset: cfg.preset,
        departures: switches(crate::config::departures_on(cfg)),
        readings: switches(crate::config::readings_on(cfg)),
        duration: pushes::PUSHES.len() as f64 * cfg.phase.duration,
        fell: false,
        fall_time: None,
        fall_reason: None,
        // The end of the last episode (O): the COM against its first support ankle.
        final_state: FinalState {
            t: last.t,
            x: last.x_world,
            z: laws.z0,
            pitch: 0.0,
            vx: last.xdot,
        },
        ticks: rows.len() as u64,
        substeps: 0,
        metrics: ReducedMetrics::of(&reports, session(mode, cfg, &laws)),
        slip: None,
        disturbance: DisturbanceReport::Pushes(PhaseInputs::of(&cfg.phase, laws.omega())),
        provenance: Provenance::of(model)?,
        from: None,
        states: Vec::new(),
    })
}

//! The Figure 7 experiment on the reduced model ([`crate::reduced`]): the pushes A, F and O in
//! both modes, what each did, and the files of `fipm phase-plane`. Each mode runs the reduced
//! model's one path, `crate::experiment::phase::simulate_mode`, as the `reduced` scenario does.

use std::io::Write;
use std::path::Path;

use anyhow::Result;
use serde::Serialize;

use crate::config::Config;
use crate::controller::Mode;
use crate::experiment::phase;
use crate::reduced::ReducedLaws;
pub use crate::reduced::pushes::{Cycle, DisturbanceReport, PUSHES, PhaseInputs, simulate};
use crate::robot::RobotParams;
use crate::trace::{CsvFile, prepare_out_dir, write_json};

/// `summary.json` of `fipm phase-plane`.
#[derive(Debug, Serialize)]
pub struct PhaseSummary {
    /// ZMP limits the FIPM used, m from the ankle.
    pub zmp_limits: [f64; 2],
    /// Where the limits come from.
    pub zmp_limits_source: String,
    /// Pendulum height, m (`walk.z0`).
    pub z0: f64,
    /// The configuration's preset and each departure of [`crate::config::DEPARTURES`] on or
    /// off: the reduced model runs the walking controller's laws with its keys.
    pub preset: String,
    /// See `preset`.
    pub departures: Vec<(&'static str, bool)>,
    /// Each reading of [`crate::config::READINGS`] on or off.
    pub readings: Vec<(&'static str, bool)>,
    /// What the setup fixes (inputs, not results).
    pub inputs: PhaseInputs,
    /// Per model, per disturbance.
    pub ipm: Vec<DisturbanceReport>,
    /// See `ipm`.
    pub fipm: Vec<DisturbanceReport>,
}

impl PhaseSummary {
    /// `fipm phase-plane`'s report on the reduced model: the inputs the setup fixes, then
    /// each push's results.
    pub fn report(&self, out: &mut dyn Write) -> Result<()> {
        let s = self;
        let i = &s.inputs;
        writeln!(
            out,
            "inputs: start (x, xdot) A/F/O {:?}, dv {:?} m/s, sized for E = {:.4}/{:.4}/{:.4} J/kg; laws: preset {}, {}",
            i.start,
            i.dv,
            i.sized_for[0],
            i.sized_for[1],
            i.sized_for[2],
            s.preset,
            s.departures
                .iter()
                .chain(&s.readings)
                .map(|(d, on)| format!("{d} {}", if *on { "on" } else { "off" }))
                .collect::<Vec<_>>()
                .join(", ")
        )?;
        let opt = |e: Option<f64>, unit: &str| e.map_or("-".into(), |e| format!("{e:.4}{unit}"));
        for (name, reports) in [("IPM", &s.ipm), ("FIPM", &s.fipm)] {
            for r in reports {
                writeln!(
                    out,
                    "{name:4} {}: E after {:.4}, after ZMP {:.4}, before the first touchdown {} (at {}), steps {}, excursion {:.3} m, rest after {}, end {:+.3} m",
                    r.name,
                    r.energy_after,
                    r.energy_after_zmp,
                    opt(r.energy_before_touchdown, ""),
                    opt(r.first_touchdown, " s"),
                    r.steps,
                    r.excursion,
                    opt(r.rest_after, " s"),
                    r.final_offset,
                )?;
                if let Some(c) = &r.cycle {
                    writeln!(
                        out,
                        "       cycle over {} whole steps: x peak-to-peak {:.3} m, E peak-to-peak {:.4} J/kg, period {:.3} s",
                        c.steps, c.x_peak_to_peak, c.energy_peak_to_peak, c.period
                    )?;
                }
            }
        }
        Ok(())
    }

    /// `fipm phase-plane`'s line once it wrote `dir`: which pushes each model settled after,
    /// and `robot`, the whole robot's part ([`super::figure7_mujoco::line`]) if it ran.
    pub(crate) fn line(&self, dir: &Path, robot: Option<&str>) -> String {
        let settled = |reports: &[DisturbanceReport]| {
            let names: Vec<_> = reports
                .iter()
                .filter(|r| r.settled)
                .map(|r| r.name)
                .collect();
            if names.is_empty() {
                "none".to_string()
            } else {
                names.join(", ")
            }
        };
        format!(
            "fipm: wrote {}: reduced model settled after FIPM {} / IPM {}{}",
            dir.display(),
            settled(&self.fipm),
            settled(&self.ipm),
            robot.map_or(String::new(), |r| format!("; {r}"))
        )
    }
}

/// Runs both models and writes `phase.csv` and `summary.json` into `out`.
pub fn run(cfg: &Config, robot: &RobotParams, out: &Path) -> Result<PhaseSummary> {
    prepare_out_dir(out)?;
    // Each mode at its own values ([walk.MODE]); the ZMP limits reported are the FIPM's (the
    // IPM's foot is a point).
    let fipm_cfg = cfg.for_mode(Mode::Fipm.label())?;
    let laws_ = ReducedLaws::new(&fipm_cfg.walk, robot);
    let mut csv = CsvFile::create(out, phase::PHASE_CSV)?;
    let mut by_mode = Vec::new();
    for mode in Mode::BOTH {
        let (_, rows, reports) = phase::simulate_mode(mode, &cfg.for_mode(mode.label())?, robot);
        phase::write_rows(&mut csv, &rows)?;
        by_mode.push(reports);
    }
    let fipm = by_mode.pop().expect("two modes");
    let ipm = by_mode.pop().expect("two modes");
    let summary = PhaseSummary {
        zmp_limits: [laws_.heel, laws_.toe],
        zmp_limits_source: format!(
            "model foot heel {:+.3} m / toe {:+.3} m less walk.zmp_margin {:.3} m",
            robot.heel, robot.toe, fipm_cfg.walk.zmp_margin
        ),
        z0: laws_.z0,
        preset: cfg.preset.name().to_string(),
        departures: crate::config::departures_on(cfg),
        readings: crate::config::readings_on(cfg),
        inputs: PhaseInputs::of(&cfg.phase, laws_.omega()),
        ipm,
        fipm,
    };
    csv.commit()?;
    write_json(out, "summary.json", &summary)?;
    Ok(summary)
}

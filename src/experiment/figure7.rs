//! The Figure 7 experiment on the reduced model ([`crate::reduced`]): the pushes A, F and O,
//! what each did, and the files of `fipm phase-plane`.

use std::path::Path;

use anyhow::{Result, bail};
use serde::Serialize;

use crate::config::{Config, PhaseConfig};
use crate::controller::Mode;
use crate::lipm::{omega, orbit_energy};
use crate::reduced::{PhaseRow, Reduced, SharedLaws};
use crate::robot::RobotParams;
use crate::trace::{CsvFile, prepare_out_dir, write_json};

/// What happened around one disturbance.
#[derive(Debug, Clone, Serialize)]
pub struct DisturbanceReport {
    /// A, F or O.
    pub name: &'static str,
    /// When it fired, s.
    pub t: f64,
    /// Velocity change, m/s.
    pub dv: f64,
    /// Orbit energy about the ankle just after it, J/kg.
    pub energy_after: f64,
    /// Orbit energy about the pivot just after the ZMP responded (one step later), J/kg.
    pub energy_after_zmp: f64,
    /// Energy about the pivot just before the next touchdown (null if none came), J/kg.
    pub energy_before_touchdown: Option<f64>,
    /// Touchdowns before the next disturbance or the end.
    pub steps: u32,
    /// Largest |x_world - x_world at the disturbance| until the next one, m.
    pub excursion: f64,
    /// |xdot| < 0.01 m/s within 2 s and until the next disturbance.
    pub settled: bool,
    /// Time after the disturbance from which |xdot| < 0.01 m/s until the next one, s.
    pub rest_after: Option<f64>,
    /// Time after the disturbance from which |E| < 0.003 J/kg until the next one, s.
    pub energy_zero_after: Option<f64>,
    /// Largest |E about the pivot| over the last second before the next disturbance, J/kg.
    pub energy_residual: f64,
    /// A stepping cycle that does not stop, measured over the whole steps (touchdown to
    /// touchdown) in the second half of the window, or null with fewer than two: its
    /// amplitude does not grow with the run's length as the excursion does.
    pub cycle: Option<Cycle>,
}

/// Amplitudes of a periodic stepping motion over whole steps.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct Cycle {
    /// Whole steps measured.
    pub steps: u32,
    /// Peak-to-peak COM position in the world, m.
    pub x_peak_to_peak: f64,
    /// Peak-to-peak orbit energy about the pivot, J/kg.
    pub energy_peak_to_peak: f64,
    /// Mean step period, s.
    pub period: f64,
}

/// What the setup fixes, apart from the results: the pushes' sizes are chosen so that their
/// energies come out as the paper's (E = v dv + dv^2 / 2 at the trigger speed).
#[derive(Debug, Clone, Serialize)]
pub struct PhaseInputs {
    /// Speed of the approaching body at which A and F fire, m/s.
    pub trigger_speed: f64,
    /// Velocity changes of A, F, O, m/s.
    pub dv: [f64; 3],
    /// The energies they are sized for, J/kg: E = v dv + dv^2 / 2 at the trigger speed for A
    /// and F, and from rest for O (the paper's 0.1, 0.03, 0.003 with the defaults).
    pub sized_for: [f64; 3],
}

/// Runs one model through the Figure 7 sequence; returns its rows and reports.
pub fn simulate(
    mode: Mode,
    cfg: &PhaseConfig,
    laws_: &SharedLaws,
) -> (Vec<PhaseRow>, Vec<DisturbanceReport>) {
    let w = omega(laws_.g, cfg.z0);
    let label = mode.label();
    let mut r = Reduced::new(cfg.start_x, -w * cfg.start_x, -cfg.start_x);
    let mut rows = Vec::new();
    let mut reports: Vec<DisturbanceReport> = Vec::new();
    let mut pending = [
        ("A", cfg.a_dv, cfg.a_time),
        ("F", cfg.f_dv, cfg.f_time),
        ("O", cfg.o_dv, cfg.o_time),
    ]
    .into_iter();
    let mut next = pending.next();
    let mut since_last = 0.0;
    let mut rest_since: Option<f64> = None;
    let steps = (cfg.duration / cfg.dt).round() as u64;
    let mut pushed_at = 0.0;
    for i in 0..=steps {
        let t = i as f64 * cfg.dt;
        let mut event = "";
        if let Some((name, dv, at)) = next {
            let approaching = r.v > 0.0 && r.x < 0.0;
            let fire = if at >= 0.0 {
                t >= at
            } else if name == "O" {
                // At rest over the support point, or (a point foot never is) after 3 s.
                (rest_since.is_some_and(|s| t - s > 0.5) && r.x.abs() < 0.005) || since_last > 3.0
            } else {
                approaching && r.v <= cfg.trigger_speed && (since_last > 0.5 || reports.is_empty())
            };
            if fire {
                r.v += dv;
                event = name;
                reports.push(DisturbanceReport {
                    name,
                    t,
                    dv,
                    energy_after: orbit_energy(r.v, r.x, laws_.g, cfg.z0),
                    energy_after_zmp: f64::NAN,
                    energy_before_touchdown: None,
                    steps: 0,
                    excursion: 0.0,
                    settled: false,
                    rest_after: None,
                    energy_zero_after: None,
                    energy_residual: 0.0,
                    cycle: None,
                });
                since_last = 0.0;
                rest_since = None;
                pushed_at = r.ankle + r.x;
                next = pending.next();
            }
        }
        let (p, touchdown) = r.control(mode, cfg, laws_);
        if let Some(before) = touchdown {
            event = "TD";
            if let Some(rep) = reports.last_mut() {
                rep.energy_before_touchdown.get_or_insert(before);
                rep.steps += 1;
            }
        }
        let row = r.row(label, t, p, event, cfg, laws_);
        if let Some(rep) = reports.last_mut() {
            if rep.energy_after_zmp.is_nan() && event != rep.name {
                rep.energy_after_zmp = row.energy;
            }
            rep.excursion = rep.excursion.max((row.x_world - pushed_at).abs());
        }
        rows.push(row);
        if r.v.abs() < 0.01 {
            rest_since.get_or_insert(t);
        } else {
            rest_since = None;
        }
        since_last += cfg.dt;
        r.integrate(p, cfg, laws_);
    }
    // Settling and residual energy per disturbance window.
    let n = reports.len();
    for k in 0..n {
        let t0 = reports[k].t;
        let t1 = if k + 1 < n {
            reports[k + 1].t
        } else {
            cfg.duration + cfg.dt
        };
        let window: Vec<&PhaseRow> = rows.iter().filter(|r| r.t >= t0 && r.t < t1).collect();
        // The last sample that breaks a condition; the condition holds after it.
        let holds_after = |ok: &dyn Fn(&PhaseRow) -> bool| -> Option<f64> {
            match window.iter().rposition(|r| !ok(r)) {
                None => Some(0.0),
                Some(i) if i + 1 < window.len() => Some(window[i + 1].t - t0),
                Some(_) => None,
            }
        };
        reports[k].cycle = cycle(&window[window.len() / 2..]);
        let rest = holds_after(&|r| r.xdot.abs() < 0.01);
        reports[k].rest_after = rest;
        reports[k].settled = rest.is_some_and(|t| t <= 2.0);
        reports[k].energy_zero_after = holds_after(&|r| r.energy.abs() < 0.003);
        reports[k].energy_residual = window
            .iter()
            .filter(|r| r.t >= t1 - 1.0)
            .map(|r| r.energy.abs())
            .fold(0.0, f64::max);
    }
    (rows, reports)
}

/// The whole steps of `rows` (from its first touchdown to its last), if there are two.
fn cycle(rows: &[&PhaseRow]) -> Option<Cycle> {
    let tds: Vec<usize> = (0..rows.len()).filter(|&i| rows[i].event == "TD").collect();
    if tds.len() < 3 {
        return None;
    }
    let whole = &rows[tds[0]..=*tds.last().expect("three")];
    let range = |f: &dyn Fn(&PhaseRow) -> f64| {
        let (lo, hi) = whole
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), r| {
                (lo.min(f(r)), hi.max(f(r)))
            });
        hi - lo
    };
    let steps = (tds.len() - 1) as u32;
    Some(Cycle {
        steps,
        x_peak_to_peak: range(&|r| r.x_world),
        energy_peak_to_peak: range(&|r| r.energy),
        period: (rows[*tds.last().expect("three")].t - rows[tds[0]].t) / steps as f64,
    })
}

/// `summary.json` of `fipm phase-plane`.
#[derive(Debug, Serialize)]
pub struct PhaseSummary {
    /// ZMP limits the FIPM used, m from the ankle, and why.
    pub zmp_limits: [f64; 2],
    /// Where the limits come from.
    pub zmp_limits_source: String,
    /// Pendulum height, m.
    pub z0: f64,
    /// What the setup fixes (inputs, not results).
    pub inputs: PhaseInputs,
    /// Per model, per disturbance.
    pub ipm: Vec<DisturbanceReport>,
    /// See `ipm`.
    pub fipm: Vec<DisturbanceReport>,
}

/// Runs both models and writes `phase.csv` and `summary.json` into `out`.
pub fn run(cfg: &Config, robot: &RobotParams, out: &Path) -> Result<PhaseSummary> {
    let limit = (cfg.phase.z0 / robot.g).sqrt();
    if cfg.phase.ankle_dt >= limit {
        bail!(
            "phase.ankle_dt = {}: must be below sqrt(z0 / g) = {limit:.3} s, or the reduced FIPM cannot stop on the E = 0 orbit",
            cfg.phase.ankle_dt
        );
    }
    prepare_out_dir(out)?;
    let shared = SharedLaws::from_walk(&cfg.walk, robot);
    let mut csv = CsvFile::create(out, "phase.csv")?;
    let mut by_mode = Vec::new();
    for mode in Mode::BOTH {
        let (rows, reports) = simulate(mode, &cfg.phase, &shared);
        for r in &rows {
            csv.row(r)?;
        }
        by_mode.push(reports);
    }
    let fipm = by_mode.pop().expect("two modes");
    let ipm = by_mode.pop().expect("two modes");
    let summary = PhaseSummary {
        zmp_limits: [shared.heel, shared.toe],
        zmp_limits_source: format!(
            "model foot heel {:+.3} m / toe {:+.3} m less walk.zmp_margin {:.3} m",
            robot.heel, robot.toe, cfg.walk.zmp_margin
        ),
        z0: cfg.phase.z0,
        inputs: {
            let ph = &cfg.phase;
            let planned = |v: f64, dv: f64| v * dv + 0.5 * dv * dv;
            PhaseInputs {
                trigger_speed: ph.trigger_speed,
                dv: [ph.a_dv, ph.f_dv, ph.o_dv],
                sized_for: [
                    planned(ph.trigger_speed, ph.a_dv),
                    planned(ph.trigger_speed, ph.f_dv),
                    planned(0.0, ph.o_dv),
                ],
            }
        },
        ipm,
        fipm,
    };
    csv.commit()?;
    write_json(out, "summary.json", &summary)?;
    Ok(summary)
}

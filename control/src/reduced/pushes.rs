//! The pushes of the paper's Figure 7 on the reduced model ([`super`]): A and F from the
//! E = 0 orbit moving toward the support, O from rest, each sized to its energy, and what
//! each did (its energy before the first touchdown, whether and when the body rests, the
//! stepping cycle that does not stop). `fipm phase-plane` runs both modes through them, and
//! the `reduced` scenario one mode, for a study.

use serde::Serialize;

use crate::config::PhaseConfig;
use crate::controller::Mode;
use crate::lipm::orbit_energy;

use super::{PhaseRow, Reduced, ReducedLaws};

/// What happened after one disturbance.
#[derive(Debug, Clone, Serialize)]
pub struct DisturbanceReport {
    /// A, F or O.
    pub name: &'static str,
    /// Orbit energy about the ankle just after it, J/kg.
    pub energy_after: f64,
    /// Orbit energy about the pivot just after the ZMP responded (one tick later), J/kg.
    pub energy_after_zmp: f64,
    /// Energy about the pivot just before the first touchdown (null if none came), J/kg.
    pub energy_before_touchdown: Option<f64>,
    /// When the first touchdown came, s after the push (null if none).
    pub first_touchdown: Option<f64>,
    /// Largest |energy about the pivot| just before any touchdown of the episode (null if
    /// none came), J/kg: the IPM's cycle keeps it near its push's (Figure 7 (a)).
    pub energy_at_touchdowns_max_abs: Option<f64>,
    /// Touchdowns in the episode.
    pub steps: u32,
    /// Largest |x_world - x_world at the push|, m.
    pub excursion: f64,
    /// |xdot| < 0.01 m/s within 2 s and to the end.
    pub settled: bool,
    /// Time after the push from which |xdot| < 0.01 m/s to the end, s.
    pub rest_after: Option<f64>,
    /// Time after the push from which |E| < 0.003 J/kg to the end, s.
    pub energy_zero_after: Option<f64>,
    /// Largest |E about the pivot| over the last second, J/kg.
    pub energy_residual: f64,
    /// COM at the end against the first support ankle, where it should stop, m.
    pub final_offset: f64,
    /// A stepping cycle that does not stop, measured over the whole steps (touchdown to
    /// touchdown) in the episode's second half, or null with fewer than two: its amplitude
    /// does not grow with the run's length as the excursion does.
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

/// What the setup fixes, apart from the results: where each push starts and its size, chosen
/// so that the energies come out as the paper's.
#[derive(Debug, Clone, Serialize)]
pub struct PhaseInputs {
    /// State before A and F: on the E = 0 orbit moving towards the support at the trigger
    /// speed; before O: at rest over the support (x m, xdot m/s).
    pub start: [[f64; 2]; 3],
    /// Velocity changes of A, F, O, m/s.
    pub dv: [f64; 3],
    /// The energies they are sized for, J/kg: E = v dv + dv^2 / 2 at the start speed (the
    /// paper's 0.1, 0.03, 0.003 with the defaults).
    pub sized_for: [f64; 3],
}

impl PhaseInputs {
    /// The starts and sizes of `cfg`'s pushes, pendulum frequency `w` (1/s).
    pub fn of(cfg: &PhaseConfig, w: f64) -> Self {
        let v = cfg.trigger_speed;
        let approaching = [-v / w, v];
        let dv = [cfg.a_dv, cfg.f_dv, cfg.o_dv];
        let start = [approaching, approaching, [0.0, 0.0]];
        PhaseInputs {
            start,
            dv,
            sized_for: std::array::from_fn(|k| start[k][1] * dv[k] + 0.5 * dv[k] * dv[k]),
        }
    }
}

/// The push names in order.
pub const PUSHES: [&str; 3] = ["A", "F", "O"];

/// Runs one model through the three Figure 7 episodes, each push from its start state
/// ([`PhaseInputs`]); returns the rows and the reports.
pub fn simulate(
    mode: Mode,
    cfg: &PhaseConfig,
    laws_: &ReducedLaws,
) -> (Vec<PhaseRow>, Vec<DisturbanceReport>) {
    let inputs = PhaseInputs::of(cfg, laws_.omega());
    let mut rows = Vec::new();
    let mut reports = Vec::new();
    for (k, name) in PUSHES.into_iter().enumerate() {
        let [x, v] = inputs.start[k];
        let (episode_rows, report) = push_episode(mode, name, (x, v, inputs.dv[k]), cfg, laws_);
        rows.extend(episode_rows);
        reports.push(report);
    }
    (rows, reports)
}

/// One push: the state before it (a row at t = 0), the push, then `cfg.duration` s.
fn push_episode(
    mode: Mode,
    name: &'static str,
    (x, v, dv): (f64, f64, f64),
    cfg: &PhaseConfig,
    laws_: &ReducedLaws,
) -> (Vec<PhaseRow>, DisturbanceReport) {
    let label = (mode.label(), name);
    let mut r = Reduced::new(x, v, laws_);
    let mut rows = vec![r.row(label, 0.0, r.stance_zmp(mode, laws_), "", laws_)];
    r.v += dv;
    let pushed_at = r.ankle + r.x;
    let mut rep = DisturbanceReport {
        name,
        energy_after: orbit_energy(r.v, r.x, laws_.g, laws_.z0),
        energy_after_zmp: f64::NAN,
        energy_before_touchdown: None,
        first_touchdown: None,
        energy_at_touchdowns_max_abs: None,
        steps: 0,
        excursion: 0.0,
        settled: false,
        rest_after: None,
        energy_zero_after: None,
        energy_residual: 0.0,
        final_offset: 0.0,
        cycle: None,
    };
    let n = (cfg.duration / cfg.dt).round() as u64;
    for i in 0..=n {
        let t = i as f64 * cfg.dt;
        let mut event = if i == 0 { name } else { "" };
        let (p, touchdown) = r.control(mode, cfg.dt, laws_);
        if let Some(before) = touchdown {
            event = "TD";
            rep.energy_before_touchdown.get_or_insert(before);
            rep.first_touchdown.get_or_insert(t);
            let e = rep.energy_at_touchdowns_max_abs.unwrap_or(0.0);
            rep.energy_at_touchdowns_max_abs = Some(e.max(before.abs()));
            rep.steps += 1;
        }
        let row = r.row(label, t, p, event, laws_);
        if i == 1 {
            rep.energy_after_zmp = row.energy;
        }
        rep.excursion = rep.excursion.max((row.x_world - pushed_at).abs());
        rows.push(row);
        r.integrate(p, cfg.dt, laws_);
    }
    let after = &rows[1..];
    // The last sample that breaks a condition; the condition holds after it.
    let holds_after = |ok: &dyn Fn(&PhaseRow) -> bool| -> Option<f64> {
        match after.iter().rposition(|r| !ok(r)) {
            None => Some(0.0),
            Some(i) if i + 1 < after.len() => Some(after[i + 1].t),
            Some(_) => None,
        }
    };
    let end = cfg.duration;
    rep.rest_after = holds_after(&|r| r.xdot.abs() < 0.01);
    rep.settled = rep.rest_after.is_some_and(|t| t <= 2.0);
    rep.energy_zero_after = holds_after(&|r| r.energy.abs() < 0.003);
    rep.energy_residual = after
        .iter()
        .filter(|r| r.t >= end - 1.0)
        .map(|r| r.energy.abs())
        .fold(0.0, f64::max);
    rep.final_offset = after.last().map_or(f64::NAN, |r| r.x_world);
    let late: Vec<&PhaseRow> = after.iter().filter(|r| r.t >= 0.5 * end).collect();
    rep.cycle = cycle(&late);
    (rows, rep)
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

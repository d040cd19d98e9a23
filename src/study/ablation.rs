//! `fipm ablation`: what each departure from the paper buys, measured both ways. The walk,
//! stepping in place, the dumbbell and the 150 N push, in both modes; from our defaults
//! (every departure on), each departure switched back to the paper alone ([`DEPARTURES`]),
//! the force loop off, and the IPM with its ankles' passive damping removed; from the paper
//! preset (every departure off, every reading on), each departure switched on alone and each
//! reading ([`READINGS`]) switched off alone.
//!
//! The runs go through the study executor (recorded under `DIR/runs/`, in parallel, the same
//! bytes whatever the threads); the table is `DIR/ablation.csv` and `DIR/ablation.md`.

use std::fmt::Write as _;
use std::path::Path;

use anyhow::Result;

use crate::config::{DEPARTURES, READINGS, default_values};
use crate::controller::Mode;
use crate::experiment::scenario::Scenario;
use crate::precision::round_significant;
use crate::trace::{CsvFile, write_text};

use super::exec::{Executor, Outcome, RunKey, Traces};

/// Where a variant starts from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Base {
    /// Our defaults.
    Ours,
    /// The paper preset.
    Paper,
}

impl Base {
    /// Its name in the table.
    pub fn name(self) -> &'static str {
        match self {
            Base::Ours => "ours",
            Base::Paper => "paper",
        }
    }
}

/// One configuration of the controller.
#[derive(Debug, Clone)]
pub struct Variant {
    /// The table it belongs to.
    pub base: Base,
    /// Short name.
    pub name: String,
    /// What differs from our defaults.
    pub what: String,
    /// The modes it applies to.
    pub modes: Vec<Mode>,
    /// Its `--set` pairs.
    pub sets: Vec<(String, String)>,
}

/// Every variant of the table, in its order.
pub fn variants() -> Vec<Variant> {
    let both = Mode::BOTH.to_vec();
    let pairs = |p: &[(&str, &str)]| -> Vec<(String, String)> {
        p.iter()
            .map(|(k, val)| (k.to_string(), val.to_string()))
            .collect()
    };
    let paper = || vec![("preset".to_string(), "\"paper\"".to_string())];
    let mut v = vec![Variant {
        base: Base::Ours,
        name: "ours".into(),
        what: "every departure on (the defaults)".into(),
        modes: both.clone(),
        sets: Vec::new(),
    }];
    for d in DEPARTURES {
        v.push(Variant {
            base: Base::Ours,
            name: format!("without {}", d.name),
            what: format!("paper's law instead of: {}", d.what),
            modes: both.clone(),
            sets: pairs(d.paper),
        });
    }
    v.push(Variant {
        base: Base::Ours,
        name: "ours, no force loop".into(),
        what: "the cylinders on pressure feedforward alone, torque / (arm x area) (valve.force_kp = valve.force_ki = 0)".into(),
        modes: Mode::BOTH.to_vec(),
        sets: vec![
            ("valve.force_kp".into(), "0.0".into()),
            ("valve.force_ki".into(), "0.0".into()),
        ],
    });
    v.push(Variant {
        base: Base::Ours,
        name: "ours, IPM on its passive ankle".into(),
        what: "the IPM's ankles keep the cylinders' leakage and the joints' damping (walk.limp_ankles = false): not a point foot, a foot with a damped pivot"
            .into(),
        modes: vec![Mode::Ipm],
        sets: vec![("walk.limp_ankles".into(), "false".into())],
    });
    v.push(Variant {
        base: Base::Paper,
        name: "paper".into(),
        what: "the paper preset: every departure off, every reading on".into(),
        modes: both.clone(),
        sets: paper(),
    });
    for d in DEPARTURES {
        let mut sets = paper();
        sets.extend(default_values(d.paper));
        v.push(Variant {
            base: Base::Paper,
            name: format!("paper + {}", d.name),
            what: format!("our law on alone: {}", d.what),
            modes: both.clone(),
            sets,
        });
    }
    for r in READINGS {
        let mut sets = paper();
        sets.extend(pairs(r.off));
        v.push(Variant {
            base: Base::Paper,
            name: format!("paper - {}", r.name),
            what: format!("reading off alone: {}", r.what),
            modes: both.clone(),
            sets,
        });
    }
    v
}

/// A scenario of the table: its label, the scenario and its extra `--set` pairs.
type Row = (&'static str, &'static Scenario, Vec<(String, String)>);

/// The scenarios of the table.
fn scenarios() -> Vec<Row> {
    vec![
        ("walk", Scenario::WALK, Vec::new()),
        (
            "step",
            Scenario::STEP,
            vec![("sim.duration".into(), "20".into())],
        ),
        ("dumbbell", Scenario::DUMBBELL, Vec::new()),
        (
            "push 150 N",
            Scenario::PUSH,
            vec![("sim.duration".into(), "8".into())],
        ),
    ]
}

const METRICS: &[(&str, &str)] = &[
    ("height_error_p99", "height p99 (m)"),
    ("pitch_error_max_abs", "pitch max (rad)"),
    ("velocity_error_rms", "vel. err rms (m/s)"),
    ("displacement_error_max", "displ. err max (m)"),
    ("cop_on_edge", "CoP on the edge"),
    ("foot_error_max_abs", "two-foot err max (m)"),
    ("excursion", "excursion (m)"),
    ("back_within_5cm_after", "back within 5 cm (s)"),
];

/// One run of the table: which variant, scenario and mode.
struct Planned {
    base: Base,
    variant: String,
    label: &'static str,
    mode: Mode,
    key: RunKey,
}

/// Every variant on every scenario, in each of its modes.
fn plan() -> Vec<Planned> {
    let mut rows = Vec::new();
    for v in variants() {
        for (label, kind, extra) in scenarios() {
            for &mode in &v.modes {
                let mut sets = extra.clone();
                sets.extend(v.sets.iter().cloned());
                rows.push(Planned {
                    base: v.base,
                    variant: v.name.clone(),
                    label,
                    mode,
                    key: RunKey {
                        scenario: kind,
                        mode: mode.label().to_string(),
                        profile: None,
                        sets,
                    },
                });
            }
        }
    }
    rows
}

/// Runs the table into `dir`.
pub fn run(dir: &Path) -> Result<usize> {
    crate::trace::prepare_out_dir(dir)?;
    let ex = Executor::new(dir, Traces::None, None, false)?;
    let rows = plan();
    ex.expect(rows.len());
    let keys: Vec<RunKey> = rows.iter().map(|r| r.key.clone()).collect();
    let outcomes = ex.run_all(&keys);
    ex.finish();
    let outcomes = outcomes?;
    write_csv(dir, &rows, &outcomes)?;
    write_text(dir, "ablation.md", &markdown(&rows, &outcomes)?)?;
    // Records are the executor's bookkeeping; the table is the output.
    let _ = std::fs::remove_dir_all(dir.join("runs"));
    Ok(rows.len())
}

/// `ablation.csv`: a row per run, the metrics at 6 significant digits.
fn write_csv(dir: &Path, rows: &[Planned], outcomes: &[Outcome]) -> Result<()> {
    let mut csv = CsvFile::create(dir, "ablation.csv")?;
    let mut header = vec!["base", "variant", "scenario", "mode", "fell", "fall_time"];
    header.extend(METRICS.iter().map(|m| m.0));
    csv.record(&header)?;
    for (r, o) in rows.iter().zip(outcomes) {
        let mut rec = vec![
            r.base.name().to_string(),
            r.variant.clone(),
            r.label.to_string(),
            r.mode.label().to_string(),
            (o.fell as u8).to_string(),
            o.fall_time.map_or(String::new(), |t| format!("{t}")),
        ];
        rec.extend(METRICS.iter().map(|m| {
            o.metric(m.0)
                .map_or(String::new(), |v| format!("{}", round_significant(v, 6)))
        }));
        csv.record(&rec)?;
    }
    csv.commit().map(drop)
}

/// `ablation.md`: a table per base, the metrics at 3 significant digits, then the variants.
fn markdown(rows: &[Planned], outcomes: &[Outcome]) -> Result<String> {
    let mut md = String::new();
    let table_head = format!(
        "| variant | scenario | mode | fell (t) | {} |\n|---|---|---|---|{}\n",
        METRICS.iter().map(|m| m.1).collect::<Vec<_>>().join(" | "),
        "---|".repeat(METRICS.len())
    );
    let mut table = None;
    let cell = |o: &Outcome, k: &str| {
        o.metric(k)
            .map_or("-".to_string(), |v| format!("{}", round_significant(v, 3)))
    };
    for (r, o) in rows.iter().zip(outcomes) {
        if table != Some(r.base) {
            table = Some(r.base);
            let title = match r.base {
                Base::Ours => "From our defaults: each departure switched back to the paper alone",
                Base::Paper => {
                    "From the paper preset: each departure switched on alone, each reading off alone"
                }
            };
            write!(md, "\n## {title}\n\n{table_head}")?;
        }
        let fell = match (o.fell, o.fall_time, &o.error) {
            (_, _, Some(_)) => "error".to_string(),
            (true, Some(t), _) => format!("**yes ({t:.2} s)**"),
            _ => "no".to_string(),
        };
        writeln!(
            md,
            "| {} | {} | {} | {fell} | {} |",
            r.variant,
            r.label,
            r.mode,
            METRICS
                .iter()
                .map(|m| cell(o, m.0))
                .collect::<Vec<_>>()
                .join(" | ")
        )?;
    }
    writeln!(md)?;
    writeln!(md, "Variants:")?;
    writeln!(md)?;
    for v in variants() {
        let sets: Vec<String> = v
            .sets
            .iter()
            .map(|(k, val)| format!("`{k} = {val}`"))
            .collect();
        writeln!(
            md,
            "- {}: {}{}",
            v.name,
            v.what,
            if sets.is_empty() {
                String::new()
            } else {
                format!(" ({})", sets.join(", "))
            }
        )?;
    }
    Ok(md)
}

//! The runs of a grid or random study, and the cells of a search, in a fixed order: modes,
//! then grid combinations (keys in name order, values as given), then samples.

use crate::precision::round_significant;
use crate::rng::{SplitMix, derive};

use super::exec::RunKey;
use super::spec::{Distribution, Random, Study};

/// One point of the plan: a mode and the varied keys' values.
#[derive(Debug, Clone, PartialEq)]
pub struct Point {
    /// ipm or fipm.
    pub mode: String,
    /// Varied key -> value as written to `--set`, in column order.
    pub axes: Vec<(String, String)>,
    /// Sample index of a random study.
    pub sample: Option<u32>,
}

impl Point {
    /// The run of this point, with `extra` sets after the axes (a search's probe value).
    pub fn key(&self, study: &Study, extra: &[(String, String)]) -> RunKey {
        let mut sets = study.mode_sets(&self.mode).to_vec();
        sets.extend(study.fixed_sets());
        sets.extend(self.axes.iter().cloned());
        sets.extend(extra.iter().cloned());
        RunKey {
            scenario: study.scenario,
            mode: self.mode.clone(),
            profile: study.profile.clone(),
            sets,
        }
    }
}

/// Every combination of the grid (one empty combination without a grid).
pub fn grid(study: &Study) -> Vec<Vec<(String, String)>> {
    study.grid_combos()
}

/// The points of a grid or random study; for a search, its cells.
pub fn points(study: &Study) -> Vec<Point> {
    let mut out = Vec::new();
    for mode in &study.modes {
        for combo in grid(study) {
            match study.random() {
                None => out.push(Point {
                    mode: mode.clone(),
                    axes: combo.clone(),
                    sample: None,
                }),
                Some(r) => {
                    for k in 0..r.samples {
                        let mut axes = combo.clone();
                        axes.extend(sample(study, r, k));
                        out.push(Point {
                            mode: mode.clone(),
                            axes,
                            sample: Some(k),
                        });
                    }
                }
            }
        }
    }
    out
}

/// Sample `k`'s values: the same in every mode and grid combination, so that modes are
/// compared on the same perturbations. Values to 6 significant digits. When a noise axis is
/// sampled and no noise seed is fixed, each sample gets its own.
pub fn sample(study: &Study, r: &Random, k: u32) -> Vec<(String, String)> {
    let mut rng = SplitMix::new(derive(r.seed, k as u64));
    let mut v: Vec<(String, String)> = r
        .axes
        .iter()
        .map(|(key, d)| {
            let x = match *d {
                Distribution::Uniform { min, max } => min + (max - min) * rng.uniform(),
                Distribution::Normal { mean, sd } => mean + sd * rng.normal(),
            };
            (key.clone(), format!("{:?}", round_significant(x, 6)))
        })
        .collect();
    let noisy = r.axes.keys().any(|k| k.starts_with("noise."));
    let seeded = study.set.contains_key("noise.seed")
        || study.grid.contains_key("noise.seed")
        || r.axes.contains_key("noise.seed");
    if noisy && !seeded {
        // TOML integers are signed 64-bit.
        let seed = derive(r.seed ^ 0x006e_6f69_7365, k as u64) >> 1;
        v.push(("noise.seed".into(), seed.to_string()));
    }
    v
}

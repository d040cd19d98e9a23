//! Gains tuned per mode: the cross-entropy method, seeded.
//!
//! Each generation samples [`POPULATION`] candidates (or `[optimize] population`) from a
//! normal distribution per key, clipped to the key's bounds and rounded to 4 significant
//! digits (the first candidate of the first generation is the configuration's own value, so
//! the defaults are scored too), evaluates them in parallel, and moves the distribution to
//! the mean and spread of the [`ELITE`] best (3 in 8 of a wider generation). Sampling is
//! sequential from the seed and ties break by candidate order, so the same seed gives the
//! same candidates and the same winner whatever the threads. A dependency-free method: 2-4
//! gains, a few dozen noisy-free but non-smooth evaluations (falls are cliffs), where CEM is
//! robust and a gradient method is not. With `restart_after` a stalled descent gives way to
//! a fresh one from a uniform draw within the bounds with twice the generation (IPOP), for
//! objectives of many terms whose minima are apart (the joint fit of
//! studies/fit-paper-all.toml); the draws stay sequential, so this repeats as well.

use anyhow::{Result, bail};
use rayon::prelude::*;

use crate::config::Config;
use crate::precision::round_significant;
use crate::rng::{SplitMix, derive};

use super::exec::{Executor, Outcome, RunKey};
use super::spec::{Optimize, Study, Term};

/// Candidates per generation.
pub const POPULATION: usize = 8;
/// Candidates that steer the next generation.
pub const ELITE: usize = 3;
/// Cost of a fall (or a MuJoCo error) in any scenario of the objective.
pub const FALL_COST: f64 = 1000.0;
/// Cost of an objective metric that does not apply in a run (e.g. never back within 5 cm).
pub const MISSING_COST: f64 = 100.0;

/// One evaluated candidate.
#[derive(Debug, Clone)]
pub struct Candidate {
    /// ipm or fipm.
    pub mode: String,
    /// Generation, from 0.
    pub generation: usize,
    /// Descent, from 0: 1 and on are restarts (`[optimize] restart_after`).
    pub descent: usize,
    /// Index within the mode's evaluations.
    pub index: usize,
    /// Key -> value.
    pub values: Vec<(String, f64)>,
    /// The objective.
    pub cost: f64,
    /// Each term's metric value (None: fell or not applicable).
    pub terms: Vec<Option<f64>>,
    /// Any scenario fell.
    pub fell: bool,
}

/// Tunes every mode of `study`; candidates in evaluation order, modes in the study's order.
// One piece (about 90 lines): the cross-entropy loop reads top to bottom as the method is
// stated (sample, evaluate, keep the elite, refit), and its state is local to it.
pub fn run(ex: &Executor, study: &Study, o: &Optimize) -> Result<Vec<Candidate>> {
    let terms = o.objective.terms(study.scenario)?;
    ex.expect(o.budget as usize * terms.len() * study.modes.len());
    // The search starts from the shared [walk] values (the FIPM's), not a mode's own
    // [walk.MODE] ones: the IPM's shipped values are this tuning's result, and starting from
    // them would make the tuning its own input. "At the defaults" in the tuned file's header
    // means these.
    let defaults = toml::Table::try_from(Config::load(
        None,
        &study
            .fixed_sets()
            .iter()
            .map(|(k, v)| format!("{k}={v}"))
            .collect::<Vec<_>>(),
    )?)?;
    let mut out = Vec::new();
    for (m, mode) in study.modes.iter().enumerate() {
        let keys: Vec<(String, f64, f64, f64)> = o
            .keys
            .iter()
            .map(|(k, &[lo, hi])| {
                let (s, f) = k.split_once('.').expect("checked: a config key");
                let v = defaults[s][f]
                    .as_float()
                    .or_else(|| defaults[s][f].as_integer().map(|i| i as f64));
                match v {
                    Some(v) => Ok((k.clone(), lo, hi, v.clamp(lo, hi))),
                    None => bail!("[optimize] keys {k:?}: not a number"),
                }
            })
            .collect::<Result<_>>()?;
        let mut mean: Vec<f64> = keys.iter().map(|k| k.3).collect();
        let mut sd: Vec<f64> = keys.iter().map(|k| (k.2 - k.1) / 4.0).collect();
        let mut rng = SplitMix::new(derive(o.seed, m as u64));
        let budget = o.budget as usize;
        let mut generation = 0;
        let mut evaluated = 0;
        let mut descent = Descent::first(o.population.map_or(POPULATION, |p| p as usize));
        while evaluated < budget {
            let n = descent.population.min(budget - evaluated);
            let cands: Vec<Vec<f64>> = (0..n)
                .map(|i| {
                    keys.iter()
                        .enumerate()
                        .map(|(j, &(_, lo, hi, _))| {
                            let x = if generation == 0 && i == 0 {
                                mean[j]
                            } else {
                                mean[j] + sd[j] * rng.normal()
                            };
                            round_significant(x.clamp(lo, hi), 4)
                        })
                        .collect()
                })
                .collect();
            let scored: Vec<(f64, Vec<Option<f64>>, bool)> = cands
                .par_iter()
                .map(|c| evaluate(ex, study, o, mode, &keys, c, &terms))
                .collect::<Result<_>>()?;
            let mut order: Vec<usize> = (0..n).collect();
            order.sort_by(|&a, &b| scored[a].0.total_cmp(&scored[b].0).then(a.cmp(&b)));
            let elite: Vec<&Vec<f64>> = order
                .iter()
                .take(descent.elite().min(n))
                .map(|&i| &cands[i])
                .collect();
            for j in 0..keys.len() {
                let (lo, hi) = (keys[j].1, keys[j].2);
                let mu = elite.iter().map(|c| c[j]).sum::<f64>() / elite.len() as f64;
                let var =
                    elite.iter().map(|c| (c[j] - mu).powi(2)).sum::<f64>() / elite.len() as f64;
                mean[j] = mu;
                // Smoothed, and never below 1 % of the range, so the search keeps looking.
                sd[j] = (0.7 * var.sqrt() + 0.3 * sd[j]).max(0.01 * (hi - lo));
            }
            let this_descent = descent.index;
            if descent.stalled(scored[order[0]].0, o.restart_after) {
                // IPOP: a fresh descent from anywhere in the bounds, twice as wide a
                // generation, so that a start stuck in its first basin can leave it.
                descent = descent.restart();
                for (j, &(_, lo, hi, _)) in keys.iter().enumerate() {
                    mean[j] = lo + (hi - lo) * rng.uniform();
                    sd[j] = (hi - lo) / 4.0;
                }
            }
            for (i, (c, (cost, t, fell))) in cands.into_iter().zip(scored).enumerate() {
                out.push(Candidate {
                    mode: mode.clone(),
                    generation,
                    descent: this_descent,
                    index: evaluated + i,
                    values: keys.iter().map(|k| k.0.clone()).zip(c).collect(),
                    cost,
                    terms: t,
                    fell,
                });
            }
            evaluated += n;
            generation += 1;
        }
    }
    Ok(out)
}

/// One descent of the cross-entropy method: which it is, its generation's size and its best
/// so far.
struct Descent {
    /// Which descent of the search, from 0 (1 and on are restarts).
    index: usize,
    /// Candidates per generation.
    population: usize,
    /// The lowest cost this descent has found.
    best: f64,
    /// Generations since it last improved.
    stale: u32,
}

impl Descent {
    /// The search's first descent, `population` candidates a generation.
    fn first(population: usize) -> Self {
        Self {
            index: 0,
            population,
            best: f64::INFINITY,
            stale: 0,
        }
    }

    /// The next descent (IPOP): twice as wide a generation, nothing found yet.
    fn restart(&self) -> Self {
        Self {
            index: self.index + 1,
            ..Self::first(2 * self.population)
        }
    }

    /// [`ELITE`] of [`POPULATION`], in proportion.
    fn elite(&self) -> usize {
        (self.population * ELITE).div_ceil(POPULATION)
    }

    /// Records a generation's lowest cost; true once `after` generations in a row have not
    /// improved on the best by more than 0.1 % of it (never with `after` None).
    fn stalled(&mut self, lowest: f64, after: Option<u32>) -> bool {
        let gain = self.best - lowest;
        if gain > 0.0 && (self.best.is_infinite() || gain > 1e-3 * self.best.abs()) {
            self.best = lowest;
            self.stale = 0;
        } else {
            self.stale += 1;
        }
        after.is_some_and(|a| self.stale >= a)
    }
}

fn evaluate(
    ex: &Executor,
    study: &Study,
    o: &Optimize,
    mode: &str,
    keys: &[(String, f64, f64, f64)],
    values: &[f64],
    terms: &[Term],
) -> Result<(f64, Vec<Option<f64>>, bool)> {
    let mut cost = 0.0;
    let mut out = Vec::new();
    let mut any_fell = false;
    for term in terms {
        let (scenario, metric) = (&term.scenario, &term.metric);
        let mut sets = study.fixed_sets();
        sets.extend(
            keys.iter()
                .zip(values)
                .map(|(k, v)| (k.0.clone(), format!("{v:?}"))),
        );
        if let Some(d) = o.duration_of(scenario) {
            sets.push(("sim.duration".into(), format!("{d:?}")));
        }
        let key = RunKey {
            scenario,
            mode: mode.to_string(),
            profile: o.profile_of(scenario).cloned().or_else(|| {
                (*scenario == study.scenario)
                    .then(|| study.profile.clone())
                    .flatten()
            }),
            sets,
        };
        let o: Outcome = ex.run(&key)?;
        if o.fell || o.error.is_some() {
            any_fell = true;
            cost += FALL_COST;
            out.push(None);
            continue;
        }
        match o.metric(metric) {
            Some(v) => {
                cost += term.cost(v);
                out.push(Some(v));
            }
            None => {
                // A term of weight 0 only runs its scenario: a missing metric costs nothing.
                if term.weight > 0.0 {
                    cost += MISSING_COST;
                }
                out.push(None);
            }
        }
    }
    Ok((cost, out, any_fell))
}

/// The best candidate of `mode` (lowest cost, first on ties).
pub fn best<'a>(cands: &'a [Candidate], mode: &str) -> Option<&'a Candidate> {
    cands
        .iter()
        .filter(|c| c.mode == mode)
        .min_by(|a, b| a.cost.total_cmp(&b.cost).then(a.index.cmp(&b.index)))
}

//! The envelope: per cell (a mode and a grid combination), the largest value of one key that
//! does not fall, by bisection; `bracket` is the smallest value seen to fall, so the answer
//! lies between. Bisection assumes falling is monotone in the key, and it is not (a push
//! may topple the robot at 500 N and not at 600 N), so with `scan` the cell is then scanned
//! up from `lo` in steps of `scan`: the robust limit is the last value before the first fall
//! on that grid, every value at or below it survived. With `survival`, each cell also gets a
//! survival curve: the fraction of jittered runs (a few ms of push timing, say) that survive
//! at each level, and the value where it crosses 50 %.

use anyhow::Result;
use rayon::prelude::*;

use crate::config::Config;
use crate::precision::round_significant;
use crate::rng::{SplitMix, derive};

use super::exec::{Executor, Outcome};
use super::plan::Point;
use super::spec::{Search, Study, Survival};

/// One cell's answer.
#[derive(Debug, Clone)]
pub struct Cell {
    /// The cell.
    pub point: Point,
    /// Largest value that did not fall (none if even `lo` falls).
    pub limit: Option<f64>,
    /// Smallest value found to fall (none if `hi` does not).
    pub bracket: Option<f64>,
    /// Largest scanned value with no fall at or below it (the scan's resolution below the
    /// first fall); none without a scan or if `lo` falls.
    pub robust: Option<f64>,
    /// The first scanned value that fell (none without a scan, or if none below the
    /// bisected limit did).
    pub first_fall: Option<f64>,
    /// The survival curve, levels in increasing order (empty without `survival`).
    pub survival: Vec<Level>,
    /// Runs it took.
    pub runs: u32,
}

/// One level of a survival curve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Level {
    /// The searched key's value.
    pub value: f64,
    /// Runs at this level.
    pub samples: u32,
    /// Of which survived.
    pub survived: u32,
}

impl Level {
    /// Wilson's 95 % score interval of the survival rate.
    pub fn interval(&self) -> (f64, f64) {
        wilson(self.survived, self.samples)
    }

    /// Survival rate.
    pub fn rate(&self) -> f64 {
        self.survived as f64 / self.samples as f64
    }
}

/// Wilson's 95 % score interval for `k` successes in `n` trials.
pub fn wilson(k: u32, n: u32) -> (f64, f64) {
    let (k, n, z) = (k as f64, n as f64, 1.959_963_984_540_054);
    let p = k / n;
    let centre = (p + z * z / (2.0 * n)) / (1.0 + z * z / n);
    let half = z * (p * (1.0 - p) / n + z * z / (4.0 * n * n)).sqrt() / (1.0 + z * z / n);
    // At 0 and n the ends are exactly 0 and 1 (the closed form leaves rounding there).
    let lo = if k == 0.0 { 0.0 } else { centre - half };
    let hi = if k == n { 1.0 } else { centre + half };
    (lo, hi)
}

/// Where a survival curve (levels in increasing order) first falls to one half: the value
/// at 50 % on the line between the last level above one half and the next, and its
/// interval, from the nearest level below it whose rate is above one half at 95 % (Wilson)
/// to the nearest level above it whose rate is below one half at 95 %. None where the curve
/// never crosses one half, or starts at or below it.
pub fn half_value(levels: &[Level]) -> Option<(f64, Option<f64>, Option<f64>)> {
    let i = levels.iter().position(|l| l.rate() <= 0.5)?;
    if i == 0 {
        return None;
    }
    let (a, b) = (levels[i - 1], levels[i]);
    let v = a.value + (a.rate() - 0.5) / (a.rate() - b.rate()) * (b.value - a.value);
    let lo = levels[..i]
        .iter()
        .rev()
        .find(|l| l.interval().0 > 0.5)
        .map(|l| l.value);
    let hi = levels[i..]
        .iter()
        .find(|l| l.interval().1 < 0.5)
        .map(|l| l.value);
    Some((v, lo, hi))
}

fn falls(o: &Outcome) -> bool {
    o.fell || o.error.is_some()
}

/// Bisects every cell, cells in parallel.
pub fn run(ex: &Executor, study: &Study, s: &Search, cells: &[Point]) -> Result<Vec<Cell>> {
    // Two ends and log2((hi - lo) / tol) halvings per cell.
    let per_cell = 2
        + ((s.hi - s.lo) / s.tol).log2().ceil() as usize
        + s.scan
            .map_or(0, |step| ((s.hi - s.lo) / step / 2.0) as usize)
        // About eight levels a curve.
        + s.survival.as_ref().map_or(0, |sv| 8 * sv.samples as usize);
    ex.expect(per_cell * cells.len());
    cells.par_iter().map(|p| cell(ex, study, s, p)).collect()
}

fn cell(ex: &Executor, study: &Study, s: &Search, point: &Point) -> Result<Cell> {
    let mut runs = 0;
    let mut probe = |v: f64| -> Result<bool> {
        runs += 1;
        let set = [(s.key.clone(), format!("{:?}", s.sign * v))];
        Ok(falls(&ex.run(&point.key(study, &set))?))
    };
    let answer = |limit, bracket, (robust, first_fall), runs| Cell {
        point: point.clone(),
        limit,
        bracket,
        robust,
        first_fall,
        survival: Vec::new(),
        runs,
    };
    let with_curve = |mut c: Cell| -> Result<Cell> {
        if let Some(sv) = &s.survival {
            let start = c.robust.or(c.limit).unwrap_or(s.lo);
            c.survival = curve(ex, study, point, s, sv, start)?;
            c.runs += c.survival.iter().map(|l| l.samples).sum::<u32>();
        }
        Ok(c)
    };
    if probe(s.lo)? {
        return with_curve(answer(None, Some(s.lo), (None, None), runs));
    }
    let top_survives = !probe(s.hi)?;
    let (mut ok, mut bad) = if top_survives {
        (s.hi, s.hi)
    } else {
        (s.lo, s.hi)
    };
    while bad - ok > s.tol {
        let mid = 0.5 * (ok + bad);
        // Two adjacent doubles: no value lies between, whatever the tolerance asked.
        if mid <= ok || mid >= bad {
            break;
        }
        if probe(mid)? {
            bad = mid;
        } else {
            ok = mid;
        }
    }
    // The scan: lo + k step, k = 1, 2, ... up to the bisected limit; the first fall ends it.
    let mut scanned = (None, None);
    if let Some(step) = s.scan {
        let mut last_ok = s.lo;
        let mut k = 1.0;
        loop {
            let v = s.lo + k * step;
            if v >= ok {
                // Every scanned value below the bisected limit survived, and so did it.
                scanned = (Some(ok), None);
                break;
            }
            if probe(v)? {
                scanned = (Some(last_ok), Some(v));
                break;
            }
            last_ok = v;
            k += 1.0;
        }
    }
    let bracket = (!top_survives).then_some(bad);
    with_curve(answer(Some(ok), bracket, scanned, runs))
}

/// Sample `j`'s offsets of the jittered keys, in key order: the same in every cell, level
/// and mode.
fn offsets(sv: &Survival, j: u32) -> Vec<(String, f64)> {
    let mut rng = SplitMix::new(derive(sv.seed, j as u64));
    sv.jitter
        .iter()
        .map(|(k, &w)| (k.clone(), w * (2.0 * rng.uniform() - 1.0)))
        .collect()
}

/// The survival curve of one cell on the levels `lo + k step`: from the level at or below
/// `start` down until two levels in a row where every run survives (or `lo`), then up until
/// two levels in a row where every run falls (or `hi`).
fn curve(
    ex: &Executor,
    study: &Study,
    point: &Point,
    s: &Search,
    sv: &Survival,
    start: f64,
) -> Result<Vec<Level>> {
    // The cell's own values of the jittered keys, which the offsets move.
    let sets: Vec<String> = point
        .key(study, &[])
        .sets
        .iter()
        .map(|(k, v)| format!("{k}={v}"))
        .collect();
    // The values the cell's mode runs with ([walk.MODE] folded in): a jittered walk key
    // moves about the mode's own value.
    let cfg = Config::load(None, &sets)?.for_mode(&point.mode)?;
    let jittered: Vec<Vec<(String, String)>> = (0..sv.samples)
        .map(|j| {
            offsets(sv, j)
                .into_iter()
                .map(|(k, dx)| {
                    let base = cfg.number(&k).expect("checked when the study loaded");
                    let v = round_significant(base + dx, 6);
                    (k, format!("{v:?}"))
                })
                .collect()
        })
        .collect();
    let level = |k: i64| -> Result<Level> {
        let value = s.lo + k as f64 * sv.step;
        let fell: Vec<bool> = jittered
            .par_iter()
            .map(|jit| {
                let mut set = vec![(s.key.clone(), format!("{:?}", s.sign * value))];
                set.extend(jit.iter().cloned());
                Ok(falls(&ex.run(&point.key(study, &set))?))
            })
            .collect::<Result<_>>()?;
        Ok(Level {
            value,
            samples: sv.samples,
            survived: fell.iter().filter(|&&f| !f).count() as u32,
        })
    };
    let top = ((s.hi - s.lo) / sv.step + 1e-9).floor() as i64;
    let k0 = (((start - s.lo) / sv.step + 1e-9).floor() as i64).clamp(0, top);
    let mut levels = Vec::new();
    let (mut k, mut clean) = (k0, 0);
    loop {
        let l = level(k)?;
        clean = if l.survived == l.samples {
            clean + 1
        } else {
            0
        };
        levels.push(l);
        if clean == 2 || k == 0 {
            break;
        }
        k -= 1;
    }
    levels.reverse();
    let (mut k, mut dead) = (k0 + 1, 0);
    while k <= top && dead < 2 {
        let l = level(k)?;
        dead = if l.survived == 0 { dead + 1 } else { 0 };
        levels.push(l);
        k += 1;
    }
    Ok(levels)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn levels(rates: &[(f64, u32)]) -> Vec<Level> {
        rates
            .iter()
            .map(|&(value, survived)| Level {
                value,
                samples: 8,
                survived,
            })
            .collect()
    }

    #[test]
    fn wilson_matches_the_closed_form_at_known_points() {
        // 8 of 8: the lower end is n / (n + z^2) = 8 / 11.8415.
        let (lo, hi) = wilson(8, 8);
        assert!(
            (lo - 8.0 / (8.0 + 1.959_964_f64.powi(2))).abs() < 1e-6,
            "{lo}"
        );
        assert_eq!(hi, 1.0);
        // Symmetric about one half at 4 of 8: 0.5 -+ z sqrt(1/32 + z^2/256) / (1 + z^2/8),
        // 0.21522 and 0.78478 (worked by hand in the closed form).
        let (lo, hi) = wilson(4, 8);
        assert!((lo + hi - 1.0).abs() < 1e-12, "{lo} {hi}");
        assert!((lo - 0.215_216).abs() < 1e-5, "{lo}");
    }

    #[test]
    fn the_half_value_interpolates_the_first_crossing_and_skips_a_later_recovery() {
        // 8/8, 8/8, 6/8, 2/8, 5/8 (a recovery above), 0/8.
        let l = levels(&[
            (100.0, 8),
            (150.0, 8),
            (200.0, 6),
            (250.0, 2),
            (300.0, 5),
            (350.0, 0),
        ]);
        let (v, lo, hi) = half_value(&l).unwrap();
        // From 0.75 at 200 to 0.25 at 250: one half at 225.
        assert!((v - 225.0).abs() < 1e-9, "{v}");
        // 6/8 is not above one half at 95 % (Wilson 0.41..0.93); 8/8 at 150 is.
        assert_eq!(lo, Some(150.0));
        // 2/8 is not below one half at 95 % (0.07..0.59); 0/8 at 350 is.
        assert_eq!(hi, Some(350.0));
    }

    #[test]
    fn no_half_value_without_a_crossing() {
        assert_eq!(half_value(&levels(&[(0.0, 8), (10.0, 7)])), None);
        assert_eq!(half_value(&levels(&[(0.0, 4), (10.0, 0)])), None);
    }
}

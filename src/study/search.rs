//! The envelope: per cell (a mode and a grid combination), the largest value of one key that
//! does not fall, by bisection; `bracket` is the smallest value seen to fall, so the answer
//! lies between. Bisection assumes falling is monotone in the key, and it is not (a push
//! may topple the robot at 500 N and not at 600 N), so with `scan` the cell is then scanned
//! up from `lo` in steps of `scan`: the robust limit is the last value before the first fall
//! on that grid, every value at or below it survived.

use anyhow::Result;
use rayon::prelude::*;

use super::exec::{Executor, Outcome};
use super::plan::Point;
use super::spec::Study;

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
    /// Runs it took.
    pub runs: u32,
}

fn falls(o: &Outcome) -> bool {
    o.fell || o.error.is_some()
}

/// Bisects every cell, cells in parallel.
pub fn run(ex: &Executor, study: &Study, cells: &[Point]) -> Result<Vec<Cell>> {
    let s = study.search.as_ref().expect("a search study");
    // Two ends and log2((hi - lo) / tol) halvings per cell.
    let per_cell = 2
        + ((s.hi - s.lo) / s.tol).log2().ceil() as usize
        + s.scan
            .map_or(0, |step| ((s.hi - s.lo) / step / 2.0) as usize);
    ex.expect(per_cell * cells.len());
    cells.par_iter().map(|p| cell(ex, study, p)).collect()
}

fn cell(ex: &Executor, study: &Study, point: &Point) -> Result<Cell> {
    let s = study.search.as_ref().expect("a search study");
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
        runs,
    };
    if probe(s.lo)? {
        return Ok(answer(None, Some(s.lo), (None, None), runs));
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
    Ok(answer(Some(ok), bracket, scanned, runs))
}

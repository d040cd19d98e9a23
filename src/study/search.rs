//! The envelope: per cell (a mode and a grid combination), the largest value of one key that
//! does not fall, by bisection. It assumes falling is monotone in the key (a harder push
//! never helps); `bracket` is the smallest value seen to fall, so the answer lies between.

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
    let per_cell = 2 + ((s.hi - s.lo) / s.tol).log2().ceil() as usize;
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
    let answer = |limit, bracket, runs| Cell {
        point: point.clone(),
        limit,
        bracket,
        runs,
    };
    if probe(s.lo)? {
        return Ok(answer(None, Some(s.lo), runs));
    }
    if !probe(s.hi)? {
        return Ok(answer(Some(s.hi), None, runs));
    }
    let (mut ok, mut bad) = (s.lo, s.hi);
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
    Ok(answer(Some(ok), Some(bad), runs))
}

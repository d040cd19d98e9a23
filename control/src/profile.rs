//! Desired-velocity profiles: the remote controller of the paper's Figure 12.

use std::path::Path;

use anyhow::{Context, Result, bail};

/// A piecewise-linear desired velocity v_d(t), m/s, held constant past its ends.
#[derive(Debug, Clone, PartialEq)]
pub struct Profile {
    points: Vec<(f64, f64)>,
}

/// Fastest desired speed a profile may ask for, m/s.
pub const MAX_SPEED: f64 = 0.6;

impl Profile {
    /// From `(t, v_d)` points; `t` strictly increasing, everything finite, |v_d| <= [`MAX_SPEED`].
    pub fn new(points: Vec<(f64, f64)>) -> Result<Self> {
        if points.is_empty() {
            bail!("a velocity profile needs at least one (t, v_d) point");
        }
        for (i, &(t, v)) in points.iter().enumerate() {
            if !t.is_finite() || !v.is_finite() {
                bail!("profile point {} (t = {t}, v_d = {v}) is not finite", i + 1);
            }
            if v.abs() > MAX_SPEED {
                bail!(
                    "profile point {} asks for v_d = {v} m/s; the swing-foot range allows at most ±{MAX_SPEED} m/s",
                    i + 1
                );
            }
            if i > 0 && t <= points[i - 1].0 {
                bail!(
                    "profile point {} has t = {t} s, not after the previous {} s",
                    i + 1,
                    points[i - 1].0
                );
            }
        }
        Ok(Profile { points })
    }

    /// The default session, shaped like the paper's: from standing speed up, change speed,
    /// stop, walk backward, stop. Changes at most 0.15 m/s^2.
    pub fn paper_session() -> Self {
        Profile::new(vec![
            (0.0, 0.0),
            (2.0, 0.0),
            (4.0, 0.3),
            (10.0, 0.3),
            (12.0, 0.45),
            (17.0, 0.45),
            (20.0, 0.0),
            (23.0, 0.0),
            (25.0, -0.2),
            (30.0, -0.2),
            (32.0, 0.0),
            (36.0, 0.0),
        ])
        .expect("built-in profile is valid")
    }

    /// Standing still: stepping in place.
    pub fn zero() -> Self {
        Profile::new(vec![(0.0, 0.0)]).expect("valid")
    }

    /// Reads a CSV with header `t,v_d` (s, m/s).
    pub fn from_csv(path: &Path) -> Result<Self> {
        let ctx = || format!("velocity profile {}", path.display());
        // A FIFO would block and a device (/dev/zero) never end: read regular files only.
        let meta = std::fs::metadata(path).with_context(ctx)?;
        if !meta.is_file() {
            bail!("{}: not a regular file; give a CSV file of t,v_d", ctx());
        }
        let mut rd = csv::Reader::from_path(path).with_context(ctx)?;
        let headers = rd.headers().with_context(ctx)?.clone();
        let col = |name: &str| {
            headers
                .iter()
                .position(|h| h.trim() == name)
                .with_context(|| format!("{}: no `{name}` column (header must be `t,v_d`)", ctx()))
        };
        let (ct, cv) = (col("t")?, col("v_d")?);
        let mut points = Vec::new();
        for (i, rec) in rd.records().enumerate() {
            let rec = rec.with_context(ctx)?;
            let field = |c: usize, name: &str| -> Result<f64> {
                let s = rec.get(c).unwrap_or("").trim();
                s.parse::<f64>().with_context(|| {
                    format!("{}: line {}: {name} = {s:?} is not a number", ctx(), i + 2)
                })
            };
            points.push((field(ct, "t")?, field(cv, "v_d")?));
        }
        Profile::new(points).with_context(ctx)
    }

    /// v_d(t), m/s.
    pub fn at(&self, t: f64) -> f64 {
        let p = &self.points;
        // The times strictly increase (checked in `new`): the first point after t by
        // bisection, O(log n) a tick however long the profile.
        match p.partition_point(|&(pt, _)| pt <= t) {
            0 => p[0].1,
            i if i == p.len() => p[p.len() - 1].1,
            i => {
                let ((t0, v0), (t1, v1)) = (p[i - 1], p[i]);
                v0 + (v1 - v0) * (t - t0) / (t1 - t0)
            }
        }
    }

    /// Last time at which v_d changes, s.
    pub fn last_change(&self) -> f64 {
        self.points[self.points.len() - 1].0
    }

    /// The points.
    pub fn points(&self) -> &[(f64, f64)] {
        &self.points
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn interpolates_and_holds() {
        let p = Profile::new(vec![(1.0, 0.0), (3.0, 0.4)]).unwrap();
        assert_eq!(p.at(0.0), 0.0);
        assert!((p.at(2.0) - 0.2).abs() < 1e-12);
        assert_eq!(p.at(9.0), 0.4);
    }

    #[test]
    fn rejects_bad_points() {
        assert!(Profile::new(vec![(0.0, 0.1), (0.0, 0.2)]).is_err());
        assert!(Profile::new(vec![(0.0, f64::NAN)]).is_err());
        assert!(Profile::new(vec![(0.0, 2.0)]).is_err());
    }
}

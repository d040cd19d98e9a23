//! `fipm workspace`: Figure 11 computed from the model, the range of swing foot placements
//! x_sw the joint limits allow against (a) the trunk pitch at the pendulum height z0 and
//! (b) the pendulum height at zero pitch (`DIR/figure11.csv`).

use std::path::Path;

use anyhow::Result;

use crate::kinematics::swing_range;
use crate::robot::{Joint, RobotParams, Side, jidx};
use crate::trace::{CsvFile, prepare_out_dir};

/// Resolution of the placement scan, m.
const RESOLUTION: f64 = 1e-3;

/// The range at the nominal posture: pitch 0, height `z0`, m (lowest, highest x_sw).
pub type Range = Option<(f64, f64)>;

/// The paper's Figure 11 at zero pitch, m (lowest, highest x_sw): what the robot's own
/// workspace measured while walking ("The biped robot", -200 to +200 mm).
pub const PAPER_RANGE: (f64, f64) = (-0.200, 0.200);

/// `fipm workspace`'s line: the range at pitch 0 and `z0`, beside the paper's.
pub fn report(range: Range, z0: f64, out: &mut dyn std::io::Write) -> Result<()> {
    let (plo, phi) = PAPER_RANGE;
    match range {
        Some((lo, hi)) => writeln!(
            out,
            "x_sw range at pitch 0, z0 = {z0:.3} m: {lo:+.3} to {hi:+.3} m (the paper's Figure 11: {plo:+.3} to {phi:+.3} m)"
        )?,
        None => writeln!(out, "no feasible x_sw at pitch 0, z0 = {z0:.3} m")?,
    }
    Ok(())
}

/// Writes `figure11.csv` into `out` for the robot `p` (left leg's limits; the legs are
/// checked equal at load) and returns the range at pitch 0 and height `z0` (m).
pub fn run(p: &RobotParams, z0: f64, out: &Path) -> Result<Range> {
    prepare_out_dir(out)?;
    let limits = Joint::ALL.map(|j| p.joint_range[jidx(Side::L, j)]);
    let mut csv = CsvFile::create(out, "figure11.csv")?;
    csv.record(["sweep", "pitch", "z", "x_sw_min", "x_sw_max"])?;
    let mut row = |sweep: &str, pitch: f64, z: f64| -> Result<()> {
        let r = swing_range(&p.leg, &limits, pitch, z, RESOLUTION);
        let f = |v: Option<f64>| v.map_or(String::new(), |v| format!("{v:.3}"));
        csv.record([
            sweep.to_string(),
            format!("{pitch:.3}"),
            format!("{z:.3}"),
            f(r.map(|r| r.0)),
            f(r.map(|r| r.1)),
        ])
    };
    for i in -40..=40 {
        row("pitch", i as f64 * 0.01, z0)?;
    }
    for i in 0..=60 {
        row("height", 0.0, 0.50 + i as f64 * 0.005)?;
    }
    csv.commit()?;
    Ok(swing_range(&p.leg, &limits, 0.0, z0, RESOLUTION))
}

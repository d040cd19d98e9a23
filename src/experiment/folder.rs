//! A run folder: what `fipm run --out` writes, by name. Every reader and writer of one takes
//! its file names from here.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result};

/// A run folder at `dir`.
#[derive(Debug, Clone, Copy)]
pub struct RunFolder<'a> {
    dir: &'a Path,
}

impl<'a> RunFolder<'a> {
    /// One row a control tick: ground truth and the controller's view ("trace.csv" in the
    /// docs/outputs.md).
    pub const TRACE: &'static str = "trace.csv";
    /// MuJoCo's generalised coordinates at the start of every tick, for replays.
    pub const QPOS: &'static str = "qpos.csv";
    /// One row a touchdown (walking scenarios).
    pub const STEPS: &'static str = "steps.csv";
    /// The configuration as resolved: `--config` loads it back to the same run, and `fipm
    /// render` rebuilds the run's scene from it.
    pub const CONFIG: &'static str = "config.toml";
    /// Metrics, fall, disturbance, provenance; written last, so its presence means the
    /// files beside it are complete.
    pub const SUMMARY: &'static str = "summary.json";
    /// The dumbbell's state and force (the `dumbbell` scenario).
    pub const DUMBBELL: &'static str = "dumbbell.csv";

    /// The folder at `dir`.
    pub fn new(dir: &'a Path) -> Self {
        RunFolder { dir }
    }

    /// The path of its file `name` (one of the constants).
    pub fn file(&self, name: &str) -> PathBuf {
        self.dir.join(name)
    }

    /// Its summary, or an error saying the folder is not a finished run.
    pub fn summary(&self) -> Result<serde_json::Value> {
        let path = self.file(Self::SUMMARY);
        let text = std::fs::read_to_string(&path).with_context(|| {
            format!(
                "{} is not a finished run folder (no {}); give a folder `fipm run --out` wrote",
                self.dir.display(),
                Self::SUMMARY
            )
        })?;
        serde_json::from_str(&text).with_context(|| format!("cannot parse {}", path.display()))
    }
}

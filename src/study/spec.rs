//! The study file, as documented in docs/studies.md, and its checks.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use serde::{Deserialize, Serialize};

use crate::config::Config;
use crate::experiment::registry::Registry;
use crate::experiment::scenario::Scenario;

/// A study: what runs, with which settings, by which method. Read from a study file
/// ([`Study::load`]) or a study folder's spec; its scenario and its method are typed values
/// decided as it is read.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(try_from = "StudyFile", into = "StudyFile")]
pub struct Study {
    /// Any scenario of `fipm run` (an unknown name is refused as the file is read, with the
    /// names there are).
    pub scenario: &'static Scenario,
    /// Controller modes, each run separately (from the file; if it gives none, both walking
    /// modes, or for a standing scenario its own joint servos).
    pub modes: Vec<String>,
    /// Simulated duration of every run, s (default: each scenario's own).
    pub duration: Option<f64>,
    /// `default`, or `paper`: every departure from the paper off.
    pub preset: String,
    /// Desired-velocity profile (CSV t,v_d), relative to the working folder.
    pub profile: Option<PathBuf>,
    /// Per mode, a configuration file (as `--config`, relative to the working folder)
    /// applied before `[set]`: each mode at its own gains, e.g.
    /// `configs = { ipm = "studies/tuned-ipm.toml", fipm = "studies/tuned-fipm.toml" }`.
    pub configs: BTreeMap<String, PathBuf>,
    /// Fixed overrides, as `--set`.
    pub set: BTreeMap<String, toml::Value>,
    /// Every combination of these values.
    pub grid: BTreeMap<String, Vec<toml::Value>>,
    /// How the runs are chosen: the grid alone, `[random]`, `[search]` or `[optimize]`.
    pub method: Method,
    /// The `configs` files as `--set` pairs per mode, read when the study is loaded.
    mode_sets: BTreeMap<String, Vec<(String, String)>>,
}

/// How a study chooses its runs: the table of its file that says so.
#[derive(Debug, Clone, PartialEq)]
pub enum Method {
    /// Every grid combination (one run if there is no grid).
    Grid,
    /// Seeded samples (per grid combination), `[random]`.
    Random(Random),
    /// The largest value of one key that does not fall, per grid combination, `[search]`.
    Search(Search),
    /// Gains tuned per mode against an objective, `[optimize]`.
    Optimize(Optimize),
}

impl TryFrom<StudyFile> for Study {
    type Error = String;
    fn try_from(f: StudyFile) -> Result<Self, String> {
        let method = match (f.random, f.search, f.optimize) {
            (None, None, None) => Method::Grid,
            (Some(r), None, None) => Method::Random(r),
            (None, Some(s), None) => Method::Search(s),
            (None, None, Some(o)) => Method::Optimize(o),
            _ => return Err("use one of [random], [search] and [optimize] per study".into()),
        };
        Ok(Study {
            scenario: f.scenario,
            modes: f.modes.unwrap_or_else(|| f.scenario.task.default_modes()),
            duration: f.duration,
            preset: f.preset,
            profile: f.profile,
            configs: f.configs,
            set: f.set,
            grid: f.grid,
            method,
            mode_sets: BTreeMap::new(),
        })
    }
}

impl From<Study> for StudyFile {
    fn from(s: Study) -> Self {
        let (mut random, mut search, mut optimize) = (None, None, None);
        match s.method {
            Method::Grid => {}
            Method::Random(r) => random = Some(r),
            Method::Search(x) => search = Some(x),
            Method::Optimize(o) => optimize = Some(o),
        }
        StudyFile {
            scenario: s.scenario,
            modes: Some(s.modes),
            duration: s.duration,
            preset: s.preset,
            profile: s.profile,
            configs: s.configs,
            set: s.set,
            grid: s.grid,
            random,
            search,
            optimize,
        }
    }
}

/// A study file as written: every table by its key, at most one method among them
/// ([`Study`] is what it means).
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
struct StudyFile {
    /// Any scenario of `fipm run`, typed as the file is read (an unknown name is refused
    /// there, with the names there are).
    scenario: &'static Scenario,
    /// Controller modes, each run separately (default: both walking modes, or for a
    /// standing scenario its own joint servos).
    #[serde(default)]
    modes: Option<Vec<String>>,
    /// Simulated duration of every run, s (default: each scenario's own).
    #[serde(default)]
    duration: Option<f64>,
    /// `default`, or `paper`: every departure from the paper off.
    #[serde(default = "default_preset")]
    preset: String,
    /// Desired-velocity profile (CSV t,v_d), relative to the working folder.
    #[serde(default)]
    profile: Option<PathBuf>,
    /// Per mode, a configuration file (as `--config`, relative to the working folder)
    /// applied before `[set]`: each mode at its own gains, e.g.
    /// `configs = { ipm = "studies/tuned-ipm.toml", fipm = "studies/tuned-fipm.toml" }`.
    #[serde(default)]
    configs: BTreeMap<String, PathBuf>,
    /// Fixed overrides, as `--set`.
    #[serde(default)]
    set: BTreeMap<String, toml::Value>,
    /// Every combination of these values.
    #[serde(default)]
    grid: BTreeMap<String, Vec<toml::Value>>,
    /// Seeded samples.
    #[serde(default)]
    random: Option<Random>,
    /// The largest value of one key that does not fall, per combination of the grid.
    #[serde(default)]
    search: Option<Search>,
    /// Gains tuned per mode against an objective.
    #[serde(default)]
    optimize: Option<Optimize>,
}

/// Most `[random]` samples per mode: a plan of this size fits in memory many times over.
pub const MAX_SAMPLES: u32 = 1_000_000;

fn default_preset() -> String {
    "default".into()
}

/// `[random]`.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct Random {
    /// Samples per mode (and per grid combination).
    pub samples: u32,
    /// Seed of the samples; run k's noise seed derives from it.
    pub seed: u64,
    /// Key -> distribution.
    #[serde(flatten)]
    pub axes: BTreeMap<String, Distribution>,
}

/// A sampled axis: uniform in [min, max], or normal.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq)]
#[serde(untagged)]
pub enum Distribution {
    /// Uniform.
    Uniform {
        /// Lowest.
        min: f64,
        /// Highest.
        max: f64,
    },
    /// Normal.
    Normal {
        /// Mean.
        mean: f64,
        /// Standard deviation.
        sd: f64,
    },
}

/// `[search]`.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Search {
    /// The key searched.
    pub key: String,
    /// Lowest value.
    pub lo: f64,
    /// Highest value.
    pub hi: f64,
    /// Bisection ends when the bracket is this narrow.
    pub tol: f64,
    /// The value applied is `sign` x the searched one: -1 searches a negative direction (a
    /// backward push) by its magnitude.
    #[serde(default = "plus_one")]
    pub sign: f64,
    /// Step of the scan up from `lo` after the bisection: the robust limit is the largest
    /// value with no fall at or below it on this grid (falls need not be monotone in the
    /// key, so the bisected limit is one sample of a ragged edge). None: no scan.
    #[serde(default)]
    pub scan: Option<f64>,
    /// The survival curve around the edge, under seeded jitter. None: no curve.
    #[serde(default)]
    pub survival: Option<Survival>,
}

/// `[search.survival]`: the fraction of `samples` jittered runs that survive at each level
/// `lo + k step`, from two levels where every run survives below the robust limit up to two
/// levels where every run falls, and the 50 % value with its interval.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Survival {
    /// Spacing of the levels, in the searched key's unit.
    pub step: f64,
    /// Runs per level. Sample j has the same jitter at every level, in every cell and in
    /// every mode, so the curves are paired.
    pub samples: u32,
    /// Seed of the jitter.
    pub seed: u64,
    /// Key -> half-width w: each run adds a uniform offset in [-w, w] to that key's value
    /// (e.g. `"push.time" = 0.005`, the push up to 5 ms early or late).
    pub jitter: BTreeMap<String, f64>,
}

/// Most `[search.survival]` samples a level.
pub const MAX_SURVIVAL_SAMPLES: u32 = 1000;

/// The most levels a `[search] scan` may plan in one cell: (hi - lo) / scan.
pub const MAX_SCAN_LEVELS: f64 = 10_000.0;

/// The most runs a survival curve may plan in one cell: (hi - lo) / step x samples.
pub const MAX_SURVIVAL_RUNS: f64 = 100_000.0;

fn plus_one() -> f64 {
    1.0
}

/// The most candidates an optimisation evaluates per mode: each is a run of every term's
/// scenario, so more would plan days (as `[random] samples` is capped by [`MAX_SAMPLES`]).
pub const MAX_BUDGET: u32 = 100_000;

/// The most generations `[optimize] restart_after` may wait: more is one descent.
pub const MAX_RESTART_AFTER: u32 = 1000;

/// The narrowest generation `[optimize] population` may ask for: its elite (3 in 8, rounded
/// up) is then 2, the fewest that have a spread; of 2 or 3 candidates the elite would be 1,
/// and the search's spread would only shrink.
pub const MIN_POPULATION: u32 = 4;
/// The widest generation `[optimize] population` may ask for: wider is a random search.
pub const MAX_POPULATION: u32 = 1024;

/// `[optimize]`.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Optimize {
    /// Key -> [lo, hi].
    pub keys: BTreeMap<String, [f64; 2]>,
    /// A metric of the study's scenario, or `scenario.metric` -> weight over several.
    pub objective: Objective,
    /// Candidates evaluated per mode.
    pub budget: u32,
    /// Seed of the search.
    pub seed: u64,
    /// Simulated duration of an objective scenario's runs, by scenario name, s, over the
    /// study's own (`duration`, or the scenario's default): Figure 14 (a)'s return is read
    /// from 8 s after the impact to the end of a 20 s run, where the other scenarios keep
    /// their length.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub durations: BTreeMap<String, f64>,
    /// Desired-velocity profile of an objective scenario's runs, by scenario name (CSV
    /// t,v_d, relative to the working folder), over the scenario's own: Figure 15's grounds
    /// walked as the replication walks them, where the scenario steps in place. The study's
    /// `profile` is its own scenario's.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub profiles: BTreeMap<String, PathBuf>,
    /// Generations without a gain (the current descent's best improving by more than 0.1 %)
    /// after which the search restarts from a point drawn uniformly within the keys' bounds
    /// with twice the population (IPOP); None: one descent, as in the tuning studies. The
    /// budget is shared by the descents; the winner is the best of all of them.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub restart_after: Option<u32>,
    /// Candidates per generation of the first descent, its elite 3 in 8 of them (rounded
    /// up); None: [`super::optimize::POPULATION`], as in the tuning studies. A wider
    /// generation estimates the spread from more candidates, so a descent over many keys
    /// narrows on what the cost says rather than on which few candidates came first.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub population: Option<u32>,
}

impl Optimize {
    /// The `sim.duration` a term's scenario runs for in this optimisation, if it sets one.
    pub fn duration_of(&self, scenario: &Scenario) -> Option<f64> {
        self.durations.get(scenario.name).copied()
    }

    /// The profile a term's scenario runs in this optimisation, if it sets one.
    pub fn profile_of(&self, scenario: &Scenario) -> Option<&PathBuf> {
        self.profiles.get(scenario.name)
    }
}

/// What an optimisation minimises.
#[derive(Debug, Clone, Serialize, PartialEq)]
#[serde(untagged)]
pub enum Objective {
    /// One metric of the study's scenario.
    Metric(String),
    /// `scenario.metric` -> its weight, or its target band.
    Weighted(BTreeMap<String, TermSpec>),
}

/// A metric's name, or a table of terms, each read strictly: an error names its key.
impl<'de> Deserialize<'de> for Objective {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct Obj;
        impl<'de> serde::de::Visitor<'de> for Obj {
            type Value = Objective;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a metric's name, or a table of SCENARIO.METRIC = weight or band")
            }
            fn visit_str<E: serde::de::Error>(self, v: &str) -> Result<Objective, E> {
                Ok(Objective::Metric(v.to_string()))
            }
            fn visit_map<A: serde::de::MapAccess<'de>>(
                self,
                mut m: A,
            ) -> Result<Objective, A::Error> {
                use serde::de::Error;
                let mut terms = BTreeMap::new();
                while let Some(key) = m.next_key::<String>()? {
                    let spec: TermSpec = m
                        .next_value()
                        .map_err(|e| A::Error::custom(format!("{key:?}: {e}")))?;
                    terms.insert(key, spec);
                }
                Ok(Objective::Weighted(terms))
            }
        }
        d.deserialize_any(Obj)
    }
}

/// One term of a weighted objective, as a study file writes it: a number (its weight) or a
/// table of `weight` and `min` and/or `max` (a band). Read strictly: another key in the table
/// is an error naming it, so a misspelt end cannot drop a target.
#[derive(Debug, Clone, Copy, Serialize, PartialEq)]
#[serde(untagged)]
pub enum TermSpec {
    /// The metric times this weight (`"walk.velocity_error_rms" = 1.0`).
    Weight(f64),
    /// A target band: the metric's distance outside `[min, max]` (either end may be left
    /// out) times `weight`; 0 within it (`"walk.displacement_error_max" = { max = 0.1,
    /// weight = 10.0 }`). A weight of 0 only runs the scenario, so that a fall costs.
    Band {
        /// Per unit of the metric outside the band.
        weight: f64,
        /// Lowest value within the band.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        min: Option<f64>,
        /// Highest value within the band.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        max: Option<f64>,
    },
}

impl<'de> Deserialize<'de> for TermSpec {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct Spec;
        const FIELDS: &[&str] = &["weight", "min", "max"];
        impl<'de> serde::de::Visitor<'de> for Spec {
            type Value = TermSpec;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a weight, or a band { min = A, max = B, weight = W }")
            }
            fn visit_f64<E: serde::de::Error>(self, v: f64) -> Result<TermSpec, E> {
                Ok(TermSpec::Weight(v))
            }
            fn visit_i64<E: serde::de::Error>(self, v: i64) -> Result<TermSpec, E> {
                Ok(TermSpec::Weight(v as f64))
            }
            fn visit_u64<E: serde::de::Error>(self, v: u64) -> Result<TermSpec, E> {
                Ok(TermSpec::Weight(v as f64))
            }
            fn visit_map<A: serde::de::MapAccess<'de>>(
                self,
                mut m: A,
            ) -> Result<TermSpec, A::Error> {
                use serde::de::Error;
                let (mut weight, mut min, mut max) = (None, None, None);
                while let Some(key) = m.next_key::<String>()? {
                    let slot = match key.as_str() {
                        "weight" => &mut weight,
                        "min" => &mut min,
                        "max" => &mut max,
                        other => return Err(A::Error::unknown_field(other, FIELDS)),
                    };
                    if slot.replace(m.next_value::<f64>()?).is_some() {
                        return Err(A::Error::custom(format!("`{key}` given twice")));
                    }
                }
                let weight = weight.ok_or_else(|| {
                    A::Error::custom("a band needs its weight: { max = B, weight = W }")
                })?;
                Ok(TermSpec::Band { weight, min, max })
            }
        }
        d.deserialize_any(Spec)
    }
}

/// One term of an objective: a metric of a scenario and what it costs.
#[derive(Debug, Clone)]
pub struct Term {
    /// The scenario run for it.
    pub scenario: &'static Scenario,
    /// The metric, by its name in the summary.
    pub metric: String,
    /// Its weight, and its band if it has one (none: the metric itself is weighed).
    pub weight: f64,
    /// See `weight`.
    pub band: Option<(Option<f64>, Option<f64>)>,
}

impl Term {
    /// What the metric's value `v` costs.
    pub fn cost(&self, v: f64) -> f64 {
        match self.band {
            None => self.weight * v,
            Some((lo, hi)) => {
                let below = lo.map_or(0.0, |lo| (lo - v).max(0.0));
                let above = hi.map_or(0.0, |hi| (v - hi).max(0.0));
                if self.weight == 0.0 {
                    0.0
                } else {
                    self.weight * (below + above)
                }
            }
        }
    }

    /// The term in words: `2 x walk.velocity_error_rms`, `10 x outside(walk.x, <= 0.1)`.
    pub fn describe(&self) -> String {
        let name = format!("{}.{}", self.scenario.name, self.metric);
        match self.band {
            None => format!("{} x {name}", self.weight),
            Some((lo, hi)) => {
                let band = match (lo, hi) {
                    (Some(lo), Some(hi)) => format!("in [{lo}, {hi}]"),
                    (Some(lo), None) => format!(">= {lo}"),
                    (None, Some(hi)) => format!("<= {hi}"),
                    (None, None) => "run".into(),
                };
                format!("{} x outside({name}, {band})", self.weight)
            }
        }
    }
}

impl Objective {
    /// Its terms, checked: a known scenario, a finite weight (positive, or 0 in a band that
    /// only runs the scenario), a band's ends in order.
    pub fn terms(&self, scenario: &'static Scenario) -> Result<Vec<Term>> {
        match self {
            Objective::Metric(m) => Ok(vec![Term {
                scenario,
                metric: m.clone(),
                weight: 1.0,
                band: None,
            }]),
            Objective::Weighted(w) => w
                .iter()
                .map(|(k, spec)| {
                    let (s, m) = k.split_once('.').with_context(|| {
                        format!("optimize.objective key {k:?}: write SCENARIO.METRIC, e.g. walk.velocity_error_rms")
                    })?;
                    let s: &'static Scenario = s
                        .parse()
                        .map_err(|e: String| anyhow::anyhow!("optimize.objective {k:?}: {e}"))?;
                    let (weight, band) = match *spec {
                        TermSpec::Weight(w) => (w, None),
                        TermSpec::Band { weight, min, max } => (weight, Some((min, max))),
                    };
                    let zero_ok = band.is_some() && weight == 0.0;
                    if !(weight.is_finite() && (weight > 0.0 || zero_ok)) {
                        bail!(
                            "optimize.objective {k:?} weight {weight}: give a positive finite weight (the optimiser minimises the weighted sum, so a negative weight would maximise that error)"
                        );
                    }
                    if let Some((lo, hi)) = band {
                        match (weight == 0.0, lo.is_some() || hi.is_some()) {
                            (false, false) => bail!(
                                "optimize.objective {k:?}: a band with a weight needs its min or max (or give the weight alone, {k:?} = {weight}, to weigh the metric itself)"
                            ),
                            (true, true) => bail!(
                                "optimize.objective {k:?}: a band of weight 0 costs nothing outside it; give it a weight, or leave min and max out to only run {s}"
                            ),
                            _ => {}
                        }
                        let finite = |x: Option<f64>| x.is_none_or(f64::is_finite);
                        if !(finite(lo) && finite(hi)) || lo.zip(hi).is_some_and(|(lo, hi)| lo > hi) {
                            bail!(
                                "optimize.objective {k:?}: a band's min and max must be finite numbers, min <= max"
                            );
                        }
                    }
                    Ok(Term {
                        scenario: s,
                        metric: m.to_string(),
                        weight,
                        band,
                    })
                })
                .collect(),
        }
    }
}

/// One shard of a study: runs (or cells) `i` with `i % count == index - 1`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    /// 1-based.
    pub index: u32,
    /// Number of shards.
    pub count: u32,
}

impl Shard {
    /// The whole study.
    pub const ALL: Shard = Shard { index: 1, count: 1 };

    /// Whether item `i` is this shard's.
    pub fn owns(&self, i: usize) -> bool {
        i % self.count as usize == (self.index - 1) as usize
    }
}

impl std::str::FromStr for Shard {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        let bad = || format!("--shard {s}: expected K/N with 1 <= K <= N, e.g. 2/8");
        let (k, n) = s.split_once('/').ok_or_else(bad)?;
        let (index, count): (u32, u32) = (
            k.trim().parse().map_err(|_| bad())?,
            n.trim().parse().map_err(|_| bad())?,
        );
        if index == 0 || count == 0 || index > count {
            return Err(bad());
        }
        Ok(Shard { index, count })
    }
}

impl Study {
    /// Reads and checks `path`: every key by name, every axis on a known configuration key,
    /// every value loadable, every mode a built-in controller, before anything runs.
    pub fn load(path: &Path) -> Result<Self> {
        Self::load_with(path, &Registry::builtin())
    }

    /// [`Study::load`], with the modes named in `controllers` (the built-in ones and a
    /// program's own).
    pub fn load_with(path: &Path, controllers: &Registry) -> Result<Self> {
        let text = crate::config::read_text_file(path)
            .with_context(|| format!("cannot read study file {}", path.display()))?;
        let value: toml::Table = text
            .parse()
            .map_err(|e: toml::de::Error| anyhow::anyhow!("{}: {}", path.display(), e))?;
        let study: Study = serde_path_to_error::deserialize(toml::Value::Table(value))
            .map_err(|e| {
                let key = e.path().to_string();
                anyhow::anyhow!(
                    "{}: {}{} (study keys: scenario, modes, duration, preset, profile, configs, [set], [grid], [random], [search], [optimize]; see docs/studies.md)",
                    path.display(),
                    if key == "." { String::new() } else { format!("{key}: ") },
                    e.inner().message()
                )
            })?;
        let mut study = study;
        study
            .read_configs()
            .with_context(|| path.display().to_string())?;
        study
            .check(controllers)
            .with_context(|| path.display().to_string())?;
        Ok(study)
    }

    /// Reads the `configs` files into `--set` pairs (after a study is deserialized from a
    /// folder's spec, before its runs are named).
    pub fn read_configs(&mut self) -> Result<()> {
        self.mode_sets.clear();
        for (mode, path) in &self.configs {
            if !self.modes.contains(mode) {
                bail!(
                    "configs names {mode:?}, which is not in modes {:?}",
                    self.modes
                );
            }
            // The loader `--config` uses: a run's own config.toml, `fipm config --toml`'s
            // output and [walk.MODE] tables load here as they load there.
            let sets = Config::file_sets(path).with_context(|| format!("configs.{mode}"))?;
            self.mode_sets.insert(mode.clone(), sets);
        }
        Ok(())
    }

    /// The `--set` pairs of `mode`'s configuration file (none without one).
    pub fn mode_sets(&self, mode: &str) -> &[(String, String)] {
        self.mode_sets.get(mode).map_or(&[], Vec::as_slice)
    }

    /// The `[random]` table, if that is the method.
    pub fn random(&self) -> Option<&Random> {
        match &self.method {
            Method::Random(r) => Some(r),
            _ => None,
        }
    }

    /// The fixed `--set` list: the preset, `set`, then the duration.
    pub fn fixed_sets(&self) -> Vec<(String, String)> {
        let mut v: Vec<(String, String)> = Vec::new();
        if self.preset != "default" {
            v.push(("preset".into(), format!("{:?}", self.preset)));
        }
        v.extend(self.set.iter().map(|(k, v)| (k.clone(), v.to_string())));
        if let Some(d) = self.duration {
            v.push(("sim.duration".into(), format!("{d}")));
        }
        v
    }

    fn check(&self, controllers: &Registry) -> Result<()> {
        let kind = self.check_header(controllers)?;
        let fixed = self.check_configs()?;
        self.check_grid(&fixed)?;
        match &self.method {
            Method::Grid => {}
            Method::Random(r) => check_random(r, &fixed)?,
            Method::Search(s) => {
                self.check_search(s, &fixed)?;
                if let Some(sv) = &s.survival {
                    self.check_jitter_per_cell(sv)?;
                }
            }
            Method::Optimize(o) => check_optimize(o, kind, &fixed)?,
        }
        if let Some(p) = &self.profile {
            crate::profile::Profile::from_csv(p).context("profile")?;
        }
        Ok(())
    }

    /// The scenario, the modes (each a controller `controllers` names), the preset, the
    /// duration, and one method at most; the scenario.
    fn check_header(&self, controllers: &Registry) -> Result<&'static Scenario> {
        let kind = self.scenario;
        if self.modes.is_empty() {
            bail!("modes is empty: give [\"ipm\"], [\"fipm\"] or both");
        }
        for (i, m) in self.modes.iter().enumerate() {
            if self.modes[..i].contains(m) {
                bail!("modes lists {m:?} twice: give each mode once");
            }
            controllers.find(m).context("modes")?;
        }
        self.preset
            .parse::<crate::config::Preset>()
            .map_err(|e| anyhow::anyhow!("preset: {e}"))?;
        if let Some(d) = self.duration
            && !(d.is_finite() && d > 0.0)
        {
            bail!("duration = {d}: give a positive number of seconds");
        }
        if self.duration.is_some() {
            self.scenario.task.check_duration(
                self.scenario.name,
                "duration",
                "put \"phase.duration\" in [set]",
            )?;
        }
        let optimize = matches!(self.method, Method::Optimize(_));
        if optimize && !self.configs.is_empty() {
            bail!("[optimize] tunes from the defaults: drop configs (or put the gains in [set])");
        }
        if optimize && !self.grid.is_empty() {
            bail!("[optimize] tunes its own keys: drop the [grid]");
        }
        Ok(kind)
    }

    /// Every fixed key and every mode's configuration file loads; the fixed settings.
    fn check_configs(&self) -> Result<Fixed> {
        // Every key must be a configuration key with a loadable value; the config's own
        // checks name the key.
        let fixed: Vec<String> = self
            .fixed_sets()
            .iter()
            .map(|(k, v)| format!("{k}={v}"))
            .collect();
        let cfg = Config::load(None, &fixed).context("[set]")?;
        for mode in &self.modes {
            let mut with = self
                .mode_sets(mode)
                .iter()
                .map(|(k, v)| format!("{k}={v}"))
                .collect::<Vec<_>>();
            with.extend(fixed.iter().cloned());
            Config::load(None, &with).with_context(|| format!("configs.{mode}"))?;
        }
        Ok(Fixed { sets: fixed, cfg })
    }

    fn check_grid(&self, fixed: &Fixed) -> Result<()> {
        for (k, values) in &self.grid {
            if values.is_empty() {
                bail!("[grid] {k:?} has no values: give at least one");
            }
            for (i, v) in values.iter().enumerate() {
                if values[..i].contains(v) {
                    bail!("[grid] {k:?} lists {v} twice: give each value once");
                }
            }
            for v in values {
                fixed.loads(k, v.to_string(), format!("[grid] {k:?}"))?;
            }
        }
        Ok(())
    }

    fn check_search(&self, s: &Search, fixed: &Fixed) -> Result<()> {
        if !(s.lo.is_finite() && s.hi.is_finite() && s.lo < s.hi) {
            bail!("[search] lo = {} must be below hi = {}", s.lo, s.hi);
        }
        if !(s.tol > 0.0 && s.tol < s.hi - s.lo) {
            bail!(
                "[search] tol = {}: must be > 0 and below hi - lo = {}",
                s.tol,
                s.hi - s.lo
            );
        }
        if let Some(step) = s.scan
            && !(step.is_finite() && step > 0.0 && step <= s.hi - s.lo)
        {
            bail!(
                "[search] scan = {step:?}: give a step > 0 and at most hi - lo = {}",
                s.hi - s.lo
            );
        }
        if let Some(step) = s.scan
            && (s.hi - s.lo) / step > MAX_SCAN_LEVELS
        {
            bail!(
                "[search] scan = {step:?}: plans {:.3e} levels a cell, more than {MAX_SCAN_LEVELS}; give a step of at least {:?}",
                (s.hi - s.lo) / step,
                (s.hi - s.lo) / MAX_SCAN_LEVELS
            );
        }
        if let Some(sv) = &s.survival {
            check_survival(sv, s, fixed)?;
        }
        if s.sign != 1.0 && s.sign != -1.0 {
            bail!("[search] sign = {}: give 1 or -1", s.sign);
        }
        if self.grid.contains_key(&s.key) || self.set.contains_key(&s.key) {
            bail!("[search] key {:?} is also fixed by [set] or [grid]", s.key);
        }
        for v in [s.lo * s.sign, s.hi * s.sign] {
            fixed.loads(
                &s.key,
                format!("{v:?}"),
                format!("[search] key {:?}", s.key),
            )?;
        }
        Ok(())
    }

    /// Every combination of the grid's values, keys in the grid's order (one empty
    /// combination without a grid): the axes of the plan's points (`super::plan::grid`).
    pub fn grid_combos(&self) -> Vec<Vec<(String, String)>> {
        let mut combos = vec![Vec::new()];
        for (k, values) in &self.grid {
            combos = combos
                .into_iter()
                .flat_map(|c| {
                    values.iter().map(move |v| {
                        let mut c = c.clone();
                        c.push((k.clone(), v.to_string()));
                        c
                    })
                })
                .collect();
        }
        combos
    }

    /// Every cell's jittered keys load at the cell's own value plus and minus the
    /// half-width: a grid value or a mode's file may move a key's base from the study-wide
    /// one that [`check_survival`] checked.
    fn check_jitter_per_cell(&self, sv: &Survival) -> Result<()> {
        for mode in &self.modes {
            for combo in &self.grid_combos() {
                let mut sets: Vec<String> = self
                    .mode_sets(mode)
                    .iter()
                    .chain(&self.fixed_sets())
                    .chain(combo)
                    .map(|(k, v)| format!("{k}={v}"))
                    .collect();
                let cfg = Config::load(None, &sets)?.for_mode(mode)?;
                let cell = || {
                    let axes: Vec<String> =
                        combo.iter().map(|(k, v)| format!("{k} = {v}")).collect();
                    format!(
                        "mode {mode}{}{}",
                        if axes.is_empty() { "" } else { ", " },
                        axes.join(", ")
                    )
                };
                for (k, &w) in &sv.jitter {
                    let base = cfg
                        .number(k)
                        .with_context(|| format!("[search.survival] jitter {k:?}"))?;
                    for v in [base - w, base + w] {
                        sets.push(format!("{k}={v:?}"));
                        Config::load(None, &sets).with_context(|| {
                            format!(
                                "[search.survival] jitter {k:?} = {w} moves the cell {} (base {base:?}) out of range; give a smaller half-width",
                                cell()
                            )
                        })?;
                        sets.pop();
                    }
                }
            }
        }
        Ok(())
    }

    /// A digest of everything that decides the results (not of the file's layout).
    pub fn digest(&self) -> String {
        let text = serde_json::to_string(self).expect("study serializes");
        crate::hash::hex(text.as_bytes())
    }
}

/// A study's fixed settings (`[set]`, the duration), against which each table's values must
/// load.
struct Fixed {
    sets: Vec<String>,
    cfg: Config,
}

impl Fixed {
    /// `key = value` on top of the fixed settings loads; `what` names the study's table.
    fn loads(&self, key: &str, value: String, what: String) -> Result<()> {
        let mut sets = self.sets.clone();
        sets.push(format!("{key}={value}"));
        Config::load(None, &sets).map(drop).context(what)
    }
}

/// `[search.survival]`: its step within the search's range, its samples, and each jittered
/// key numeric, not the searched one, and loadable at its base plus and minus the half-width.
fn check_survival(sv: &Survival, s: &Search, fixed: &Fixed) -> Result<()> {
    if !(sv.step.is_finite() && sv.step > 0.0 && sv.step <= s.hi - s.lo) {
        bail!(
            "[search.survival] step = {:?}: give a step > 0 and at most hi - lo = {}",
            sv.step,
            s.hi - s.lo
        );
    }
    if sv.samples == 0 || sv.samples > MAX_SURVIVAL_SAMPLES {
        bail!(
            "[search.survival] samples = {}: give 1 to {MAX_SURVIVAL_SAMPLES} runs a level",
            sv.samples
        );
    }
    // Levels lo + k step, each `samples` runs: a step too fine for its range would plan
    // runs without end (or levels that round to one value and never move on).
    let runs = (s.hi - s.lo) / sv.step * sv.samples as f64;
    if runs > MAX_SURVIVAL_RUNS {
        bail!(
            "[search.survival] step = {:?} with {} samples: up to {:.3e} runs a cell, more than {MAX_SURVIVAL_RUNS}; give a step of at least {:?} or fewer samples",
            sv.step,
            sv.samples,
            runs,
            (s.hi - s.lo) * sv.samples as f64 / MAX_SURVIVAL_RUNS
        );
    }
    if sv.jitter.is_empty() {
        bail!(
            "[search.survival] jitter is empty: give KEY = HALF_WIDTH, e.g. jitter = {{ \"push.time\" = 0.005 }}"
        );
    }
    for (k, &w) in &sv.jitter {
        if !(w.is_finite() && w > 0.0) {
            bail!("[search.survival] jitter {k:?} = {w}: give a half-width > 0");
        }
        if k == &s.key {
            bail!(
                "[search.survival] jitter {k:?} is the searched key: jitter another key (a time, say)"
            );
        }
        let base = fixed.cfg.number(k).with_context(|| {
                    format!("[search.survival] jitter {k:?}: not a numeric configuration key (`fipm config` lists them)")
                })?;
        for v in [base - w, base + w] {
            fixed.loads(
                k,
                format!("{v:?}"),
                format!("[search.survival] jitter {k:?}"),
            )?;
        }
    }
    Ok(())
}

fn check_random(r: &Random, fixed: &Fixed) -> Result<()> {
    if r.samples == 0 {
        bail!("[random] samples = 0: give at least 1");
    }
    if r.samples > MAX_SAMPLES {
        bail!(
            "[random] samples = {}: at most {MAX_SAMPLES} per mode (the plan is built in memory); split the study with other seeds",
            r.samples
        );
    }
    if r.axes.is_empty() {
        bail!("[random] has no axes: add KEY = {{ min = .., max = .. }}");
    }
    for (k, d) in &r.axes {
        let (a, b) = match *d {
            Distribution::Uniform { min, max } => {
                if !(min.is_finite() && max.is_finite() && min <= max) {
                    bail!("[random] {k:?}: min {min} must not exceed max {max}");
                }
                (min, max)
            }
            Distribution::Normal { mean, sd } => {
                if !(mean.is_finite() && sd.is_finite() && sd >= 0.0) {
                    bail!("[random] {k:?}: sd {sd} must be >= 0");
                }
                (mean, mean)
            }
        };
        for v in [a, b] {
            fixed.loads(k, format!("{v:?}"), format!("[random] {k:?}"))?;
        }
    }
    Ok(())
}

/// The first objective term that runs scenario `name`, for the `[optimize] KEY` table that
/// names it; an error listing the scenarios the terms run if none does.
fn term_running<'t>(terms: &'t [Term], name: &str, key: &str) -> Result<&'t Term> {
    match terms.iter().find(|t| t.scenario.name == name) {
        Some(t) => Ok(t),
        None => {
            let named: std::collections::BTreeSet<_> =
                terms.iter().map(|t| t.scenario.name).collect();
            bail!(
                "[optimize] {key} {name:?}: no objective term runs that scenario (its terms run: {})",
                named.into_iter().collect::<Vec<_>>().join(", ")
            )
        }
    }
}

fn check_optimize(o: &Optimize, kind: &'static Scenario, fixed: &Fixed) -> Result<()> {
    if o.budget == 0 || o.budget > MAX_BUDGET {
        bail!(
            "[optimize] budget = {}: give the number of candidates per mode, 1 to {MAX_BUDGET}",
            o.budget
        );
    }
    if o.keys.is_empty() {
        bail!("[optimize] keys is empty");
    }
    if let Some(g) = o.restart_after
        && !(1..=MAX_RESTART_AFTER).contains(&g)
    {
        bail!(
            "[optimize] restart_after = {g}: give the generations without a gain before a restart, 1 to {MAX_RESTART_AFTER}, or leave it out for one descent"
        );
    }
    if let Some(p) = o.population
        && !(MIN_POPULATION..=MAX_POPULATION).contains(&p)
    {
        bail!(
            "[optimize] population = {p}: give the candidates per generation, {MIN_POPULATION} to {MAX_POPULATION}, or leave it out for {}",
            super::optimize::POPULATION
        );
    }
    for (k, [lo, hi]) in &o.keys {
        if !(lo.is_finite() && hi.is_finite() && lo < hi) {
            bail!("[optimize] keys {k:?}: [{lo}, {hi}] must have lo < hi");
        }
        for v in [lo, hi] {
            fixed.loads(k, format!("{v:?}"), format!("[optimize] keys {k:?}"))?;
        }
    }
    let terms = o.objective.terms(kind)?;
    if terms.is_empty() {
        bail!("[optimize] objective has no terms");
    }
    for (name, &d) in &o.durations {
        term_running(&terms, name, "durations")?;
        if !(d.is_finite() && d > 0.0) {
            bail!("[optimize] durations {name:?} = {d}: give a positive number of seconds");
        }
        fixed.loads(
            "sim.duration",
            format!("{d:?}"),
            format!("[optimize] durations {name:?}"),
        )?;
    }
    for (name, path) in &o.profiles {
        if name == kind.name {
            bail!(
                "[optimize] profiles {name:?}: the study's own scenario; give its profile with the study's `profile` key"
            );
        }
        let t = term_running(&terms, name, "profiles")?;
        if !t.scenario.walks() {
            bail!(
                "[optimize] profiles {name:?}: only a walking scenario follows a profile (not {name}); give none for it"
            );
        }
        crate::profile::Profile::from_csv(path)
            .with_context(|| format!("[optimize] profiles {name:?} = {}", path.display()))?;
    }
    for t in &terms {
        let (s, m) = (t.scenario, &t.metric);
        if !s.task.tunable() {
            bail!(
                "[optimize] objective {s}.{m}: tuning needs a scenario the walking controller runs in (not {s})"
            );
        }
        let known = crate::experiment::metrics::names();
        if !known.contains(m) {
            bail!(
                "[optimize] objective metric {m:?} is not a metric; known: {}",
                known.join(", ")
            );
        }
        // The recovery metrics exist only where something disturbs the robot.
        let recovery =
            crate::experiment::metrics::names_of(&[crate::experiment::metrics::Kind::Recovery]);
        if !s.disturbed && s.walks() && recovery.contains(m) {
            let disturbed: Vec<_> = Scenario::ALL
                .iter()
                .filter(|s| s.disturbed)
                .map(|s| s.name)
                .collect();
            bail!(
                "[optimize] objective {s}.{m}: {s} has no disturbance, so it never produces {m}; use {}",
                disturbed.join(", ")
            );
        }
        // A metric of another task's runs would cost a missing metric on every candidate.
        let own = crate::experiment::metrics::names_of(s.task.metric_kinds(s.disturbed));
        if !own.contains(m) {
            bail!(
                "[optimize] objective {s}.{m}: {s}'s runs have no metric {m}; theirs: {}",
                own.join(", ")
            );
        }
    }
    Ok(())
}

//! Metrics: observers of a run that end in the `metrics` section of `summary.json`.

use serde::Serialize;

use crate::controller::{CONTROL_PERIOD, StepEvent};
use crate::profile::Profile;
use crate::sim::GroundTruth;

use super::observe::{Metrics, Observer, Tick};

/// Metrics of a `stand` run.
#[derive(Debug, Clone, Serialize, serde::Deserialize, Default)]
pub struct StandMetrics {
    /// Trunk COM height the controller aims for (foot height + z0), m.
    pub z_target: f64,
    /// Largest |z(t) - z(1 s)| after the first second: drift of the COM height, m (null in a
    /// run of a second or less, as the offset and the pitch).
    pub com_height_drift: f64,
    /// Mean |z - z_target| after the first second (static sag of the servos), m.
    pub com_height_offset: f64,
    /// Largest |pitch| after the first second, rad.
    pub pitch_max_abs: f64,
    /// Largest |x - x(0)|, m.
    pub x_excursion: f64,
    /// Largest |zmp| (combined centre of pressure relative to the ankles), m.
    pub zmp_max_abs: f64,
}

/// The metrics of `stand`.
#[derive(Debug, Clone, Serialize, serde::Deserialize)]
pub struct StandObserver {
    z_target: f64,
    z_ref: Option<f64>,
    x0: Option<f64>,
    offset_sum: f64,
    n: u64,
    m: StandMetrics,
}

impl StandObserver {
    /// Judged against the trunk COM height `z_target`, m.
    pub fn new(z_target: f64) -> Self {
        StandObserver {
            z_target,
            z_ref: None,
            x0: None,
            offset_sum: 0.0,
            n: 0,
            m: StandMetrics::default(),
        }
    }
}

impl Observer for StandObserver {
    fn observe(&mut self, tick: &Tick) {
        let g = tick.truth;
        let zmp = tick.stance_cop;
        let x0 = *self.x0.get_or_insert(g.x);
        self.m.x_excursion = self.m.x_excursion.max((g.x - x0).abs());
        if zmp.is_finite() {
            self.m.zmp_max_abs = self.m.zmp_max_abs.max(zmp.abs());
        }
        if g.t >= 1.0 {
            let z_ref = *self.z_ref.get_or_insert(g.z);
            self.m.com_height_drift = self.m.com_height_drift.max((g.z - z_ref).abs());
            self.m.pitch_max_abs = self.m.pitch_max_abs.max(g.pitch.abs());
            self.offset_sum += (g.z - self.z_target).abs();
            self.n += 1;
        }
    }
}

impl Metrics for StandObserver {
    type Output = StandMetrics;
    fn finish(mut self) -> StandMetrics {
        self.m.z_target = self.z_target;
        if self.n > 0 {
            self.m.com_height_offset = self.offset_sum / self.n as f64;
        } else {
            // A run shorter than the first second has nothing after it to judge: the three
            // metrics of "after the first second" do not apply (empty), not 0.
            self.m.com_height_offset = f64::NAN;
            self.m.com_height_drift = f64::NAN;
            self.m.pitch_max_abs = f64::NAN;
        }
        self.m
    }
    fn save(&self) -> Option<Vec<u8>> {
        crate::state_bytes::encode(self)
    }
    fn load(&mut self, bytes: &[u8]) -> anyhow::Result<()> {
        *self = crate::state_bytes::decode(bytes, "standing metrics' tallies")?;
        Ok(())
    }
}

/// |error| histogram with 0.05 mm bins up to 0.1 m: percentiles in flat memory.
#[derive(Debug, Clone, Serialize, serde::Deserialize)]
struct Histogram {
    bins: Vec<u64>,
    n: u64,
}

impl Histogram {
    const BIN: f64 = 5e-5;
    fn new() -> Self {
        Histogram {
            bins: vec![0; 2001],
            n: 0,
        }
    }
    fn add(&mut self, v: f64) {
        let i = ((v.abs() / Self::BIN) as usize).min(self.bins.len() - 1);
        self.bins[i] += 1;
        self.n += 1;
    }
    /// Upper edge of the bin holding the `q` quantile (an over-estimate by at most one bin).
    fn quantile(&self, q: f64) -> f64 {
        let want = (q * self.n as f64).ceil() as u64;
        let mut acc = 0;
        for (i, &c) in self.bins.iter().enumerate() {
            acc += c;
            if acc >= want.max(1) {
                return (i + 1) as f64 * Self::BIN;
            }
        }
        f64::NAN
    }
}

/// Metrics of `walk` and `step` (all errors against ground truth).
#[derive(Debug, Clone, Serialize, serde::Deserialize, Default)]
pub struct WalkMetrics {
    /// Trunk COM height the controller aims for (foot height + z0), m.
    pub z_target: f64,
    /// RMS of |z - z_target| after the first second, m.
    pub height_error_rms: f64,
    /// 99th percentile of |z - z_target| after the first second, m.
    pub height_error_p99: f64,
    /// RMS pitch error, rad.
    pub pitch_error_rms: f64,
    /// Largest |pitch error|, rad.
    pub pitch_error_max_abs: f64,
    /// RMS over steps of (mean vx - mean v_d) during the step, m/s.
    pub velocity_error_rms: f64,
    /// Largest |x - x0 - integral of v_d|, m.
    pub displacement_error_max: f64,
    /// Stance-foot centre of pressure relative to its ankle from the contact forces, lowest
    /// and highest, m.
    pub zmp_min: f64,
    /// See `zmp_min`.
    pub zmp_max: f64,
    /// ZMP of eq. 9 on the controller's data (the paper's Figure 14c), lowest and highest, m.
    pub zmp_cmd_min: f64,
    /// See `zmp_cmd_min`.
    pub zmp_cmd_max: f64,
    /// ZMP limits the ankle law used (foot edges less the margin), m.
    pub zmp_limits: [f64; 2],
    /// Commanded placement x_sw at touchdown, lowest and highest, m.
    pub x_sw_min: f64,
    /// See `x_sw_min`.
    pub x_sw_max: f64,
    /// Two-foot position error at touchdown (Figure 14d), largest |value|, m.
    pub foot_error_max_abs: f64,
    /// Touchdowns.
    pub steps: u64,
    /// Time after the profile's last change at which the step-averaged |vx| first fell
    /// below 0.02 m/s (null if never, if the profile does not end at rest, or if it never
    /// moves: nothing to stop from), s.
    pub rest_after_stop: Option<f64>,
    /// Largest step-averaged |vx| over the last 2 s, m/s.
    pub final_speed: f64,
    /// Share of single-support ticks whose measured stance CoP lies within 5 mm of the heel
    /// or the toe (the model's `heel_*`, `toe_*` sites): the foot rolling on its edge. The
    /// first 20 ms after each support change (touchdown transients) are left out, 1.
    pub cop_on_edge: f64,
    /// RMS over single-support ticks of the stance ankle's delivered torque (MuJoCo's
    /// actuator force x arm) minus the commanded one, N m.
    pub ankle_torque_error_rms: f64,
    /// RMS of the commanded stance ankle torque over the same ticks, N m (the scale of the
    /// error above).
    pub ankle_torque_rms: f64,
}

/// Band inside the heel and toe edges that [`WalkMetrics::cop_on_edge`] counts, m.
pub const COP_EDGE_BAND: f64 = 0.005;
/// Ticks after a support change left out of that count.
const COP_SETTLE_TICKS: u32 = 20;

/// The metrics of the walking scenarios.
#[derive(Debug, Clone, Serialize, serde::Deserialize)]
pub struct WalkObserver {
    z_target: f64,
    pitch_des: f64,
    x0: Option<f64>,
    x_des: f64,
    height: Histogram,
    height_sq: f64,
    pitch_sq: f64,
    n: u64,
    n_height: u64,
    step_start: f64,
    step_vx: f64,
    step_vd: f64,
    step_n: u64,
    vel_sq: f64,
    support: Option<crate::controller::Support>,
    since_change: u32,
    /// Heel and toe from the ankle less [`COP_EDGE_BAND`], m.
    cop_inner: (f64, f64),
    cop_n: u64,
    cop_out: u64,
    ankle_n: u64,
    ankle_err_sq: f64,
    ankle_sq: f64,
    stop_time: Option<f64>,
    duration: f64,
    /// Each whole step's end time and mean |vx| (s, m/s), for `final_speed`, which the run's
    /// duration decides at the end: a run that goes on from a saved state may run longer.
    step_speeds: Vec<(f64, f64)>,
    m: WalkMetrics,
}

impl WalkObserver {
    /// Judged against `z_target` (m), `pitch_des` (rad) and the profile's integral; `foot`
    /// is the heel and the toe from the ankle (m).
    pub fn new(
        z_target: f64,
        pitch_des: f64,
        zmp_limits: (f64, f64),
        foot: (f64, f64),
        profile: &Profile,
        duration: f64,
    ) -> Self {
        let ends_at_rest = profile.points().last().is_some_and(|p| p.1 == 0.0);
        WalkObserver {
            z_target,
            pitch_des,
            x0: None,
            x_des: 0.0,
            height: Histogram::new(),
            height_sq: 0.0,
            pitch_sq: 0.0,
            n: 0,
            n_height: 0,
            step_start: 0.0,
            step_vx: 0.0,
            step_vd: 0.0,
            step_n: 0,
            vel_sq: 0.0,
            support: None,
            since_change: 0,
            cop_inner: (foot.0 + COP_EDGE_BAND, foot.1 - COP_EDGE_BAND),
            cop_n: 0,
            cop_out: 0,
            ankle_n: 0,
            ankle_err_sq: 0.0,
            ankle_sq: 0.0,
            // A profile that never moves has no stop to come to rest after (stepping in
            // place, a push, a dumbbell): the metric would read the first touchdown.
            stop_time: (ends_at_rest && profile.points().iter().any(|p| p.1 != 0.0))
                .then(|| profile.last_change()),
            duration,
            step_speeds: Vec::new(),
            m: WalkMetrics {
                z_target,
                zmp_min: f64::INFINITY,
                zmp_max: f64::NEG_INFINITY,
                zmp_cmd_min: f64::INFINITY,
                zmp_cmd_max: f64::NEG_INFINITY,
                zmp_limits: [zmp_limits.0, zmp_limits.1],
                x_sw_min: f64::INFINITY,
                x_sw_max: f64::NEG_INFINITY,
                ..Default::default()
            },
        }
    }
}

impl Observer for WalkObserver {
    fn observe(&mut self, tick: &Tick) {
        let (g, v, zmp) = (tick.truth, tick.view, tick.stance_cop);
        let x0 = *self.x0.get_or_insert(g.x);
        self.x_des += v.vx_des * CONTROL_PERIOD;
        self.m.displacement_error_max = self
            .m
            .displacement_error_max
            .max((g.x - x0 - self.x_des).abs());
        let pe = g.pitch - self.pitch_des;
        self.pitch_sq += pe * pe;
        self.n += 1;
        self.m.pitch_error_max_abs = self.m.pitch_error_max_abs.max(pe.abs());
        if g.t >= 1.0 {
            let he = g.z - self.z_target;
            self.height.add(he);
            self.height_sq += he * he;
            self.n_height += 1;
        }
        if zmp.is_finite() {
            self.m.zmp_min = self.m.zmp_min.min(zmp);
            self.m.zmp_max = self.m.zmp_max.max(zmp);
        }
        self.since_change = if self.support == Some(v.support) {
            self.since_change + 1
        } else {
            0
        };
        self.support = Some(v.support);
        if matches!(v.support, crate::controller::Support::Single(_))
            && self.since_change >= COP_SETTLE_TICKS
            && zmp.is_finite()
        {
            self.cop_n += 1;
            self.cop_out += !(self.cop_inner.0..=self.cop_inner.1).contains(&zmp) as u64;
        }
        if let crate::controller::Support::Single(side) = v.support {
            let k = crate::robot::jidx(side, crate::robot::Joint::Ankle);
            let (want, got) = (g.torque_cmd[k], g.torque_out[k]);
            self.ankle_n += 1;
            self.ankle_err_sq += (got - want).powi(2);
            self.ankle_sq += want * want;
        }
        if v.zmp_cmd.is_finite() {
            self.m.zmp_cmd_min = self.m.zmp_cmd_min.min(v.zmp_cmd);
            self.m.zmp_cmd_max = self.m.zmp_cmd_max.max(v.zmp_cmd);
        }
        self.step_vx += g.vx;
        self.step_vd += v.vx_des;
        self.step_n += 1;
    }

    fn step(&mut self, ev: &StepEvent, g: &GroundTruth) {
        self.m.steps += 1;
        self.m.x_sw_min = self.m.x_sw_min.min(ev.x_sw_cmd);
        self.m.x_sw_max = self.m.x_sw_max.max(ev.x_sw_cmd);
        self.m.foot_error_max_abs = self.m.foot_error_max_abs.max(ev.foot_error.abs());
        if self.step_n > 0 {
            let n = self.step_n as f64;
            let (vx, vd) = (self.step_vx / n, self.step_vd / n);
            self.vel_sq += (vx - vd).powi(2);
            if let Some(stop) = self.stop_time
                && self.step_start >= stop
                && self.m.rest_after_stop.is_none()
                && vx.abs() < 0.02
            {
                self.m.rest_after_stop = Some(g.t - stop);
            }
            self.step_speeds.push((g.t, vx.abs()));
        }
        self.step_start = g.t;
        self.step_vx = 0.0;
        self.step_vd = 0.0;
        self.step_n = 0;
    }
}

impl Metrics for WalkObserver {
    type Output = WalkMetrics;
    fn save(&self) -> Option<Vec<u8>> {
        crate::state_bytes::encode(self)
    }
    fn load(&mut self, bytes: &[u8]) -> anyhow::Result<()> {
        let saved: WalkObserver = crate::state_bytes::decode(bytes, "walking metrics' tallies")?;
        *self = WalkObserver {
            duration: self.duration,
            ..saved
        };
        Ok(())
    }
    fn finish(mut self) -> WalkMetrics {
        let last = self.duration - 2.0;
        self.m.final_speed = self
            .step_speeds
            .iter()
            .filter(|(t, _)| *t >= last)
            .fold(0.0, |m, &(_, v)| f64::max(m, v));
        let nh = self.n_height.max(1) as f64;
        self.m.height_error_rms = (self.height_sq / nh).sqrt();
        self.m.height_error_p99 = self.height.quantile(0.99);
        self.m.pitch_error_rms = (self.pitch_sq / self.n.max(1) as f64).sqrt();
        self.m.velocity_error_rms = (self.vel_sq / self.m.steps.max(1) as f64).sqrt();
        self.m.cop_on_edge = self.cop_out as f64 / self.cop_n.max(1) as f64;
        let na = self.ankle_n.max(1) as f64;
        self.m.ankle_torque_error_rms = (self.ankle_err_sq / na).sqrt();
        self.m.ankle_torque_rms = (self.ankle_sq / na).sqrt();
        self.m
    }
}

/// Metrics of the `reduced` scenario: what each of Figure 7's pushes (A, F, O) did to the
/// reduced model, one mode, as `a_*`, `f_*` and `o_*` (the pushes' sizes and starts, which
/// the setup fixes, are the summary's `disturbance`).
#[derive(Debug, Clone, Default)]
pub struct ReducedMetrics {
    /// A, F, O in order.
    pub pushes: [PushMetrics; 3],
}

/// What one push did to the reduced model ([`crate::reduced::pushes::DisturbanceReport`]).
#[derive(Debug, Clone, Copy, Default, Serialize)]
pub struct PushMetrics {
    /// Orbit energy about the pivot just before the first touchdown, J/kg (Figure 7 (b):
    /// what the ankle left for the step; null: no touchdown).
    pub energy_before_touchdown: Option<f64>,
    /// Largest |energy about the pivot| just before any touchdown, J/kg (null: none).
    pub energy_at_touchdowns_max_abs: Option<f64>,
    /// When the first touchdown came after the push, s (null: none).
    pub first_touchdown: Option<f64>,
    /// Touchdowns in the episode.
    pub steps: u32,
    /// Largest |x - x at the push| in the world, m.
    pub excursion: f64,
    /// Time after the push from which |xdot| < 0.01 m/s to the end, s (null: never rests).
    pub rest_after: Option<f64>,
    /// Largest |energy| over the episode's last second, J/kg.
    pub energy_residual: f64,
    /// Peak-to-peak COM position over the whole steps of the episode's second half, m (null:
    /// fewer than two such steps: no cycle).
    pub cycle_x_peak_to_peak: Option<f64>,
    /// Their mean step period, s.
    pub cycle_period: Option<f64>,
}

impl ReducedMetrics {
    /// From the three pushes' reports, A, F, O in order.
    pub fn of(reports: &[crate::reduced::pushes::DisturbanceReport]) -> Self {
        ReducedMetrics {
            pushes: std::array::from_fn(|k| {
                let r = &reports[k];
                PushMetrics {
                    energy_before_touchdown: r.energy_before_touchdown,
                    energy_at_touchdowns_max_abs: r.energy_at_touchdowns_max_abs,
                    first_touchdown: r.first_touchdown,
                    steps: r.steps,
                    excursion: r.excursion,
                    rest_after: r.rest_after,
                    energy_residual: r.energy_residual,
                    cycle_x_peak_to_peak: r.cycle.map(|c| c.x_peak_to_peak),
                    cycle_period: r.cycle.map(|c| c.period),
                }
            }),
        }
    }
}

/// Flat, as a summary's metrics: each push's fields under its letter (`a_rest_after`).
impl Serialize for ReducedMetrics {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        use serde::ser::{Error, SerializeMap};
        let mut map = s.serialize_map(None)?;
        for (name, p) in crate::reduced::pushes::PUSHES.iter().zip(&self.pushes) {
            let v = serde_json::to_value(p).map_err(S::Error::custom)?;
            for (k, x) in v.as_object().expect("a struct") {
                map.serialize_entry(&format!("{}_{k}", name.to_lowercase()), x)?;
            }
        }
        map.end()
    }
}

/// Metric names a study can report or optimise: the fields of the summaries' metrics (walking
/// and stand) and of a disturbance's recovery, as a study's [`crate::study::exec::Outcome`] names them.
pub fn names() -> Vec<String> {
    names_of(&[
        Kind::Walk,
        Kind::Stand,
        Kind::Slip,
        Kind::Recovery,
        Kind::Reduced,
    ])
}

/// The kinds of metrics a summary may carry ([`names_of`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// A walking run's ([`WalkMetrics`]).
    Walk,
    /// A standing run's ([`StandMetrics`]).
    Stand,
    /// A disturbed run's recovery.
    Recovery,
    /// The reduced model's pushes' ([`ReducedMetrics`]).
    Reduced,
    /// The feet's slip on the floor, every MuJoCo run's ([`super::slip::SlipMetrics`]).
    Slip,
}

/// The metric names of these kinds, in order, each once.
pub fn names_of(kinds: &[Kind]) -> Vec<String> {
    use super::disturbance::Recovery;
    let mut names = Vec::new();
    for kind in kinds {
        let v = match kind {
            Kind::Walk => serde_json::to_value(WalkMetrics::default()),
            Kind::Stand => serde_json::to_value(StandMetrics::default()),
            Kind::Recovery => serde_json::to_value(Recovery::default()),
            Kind::Reduced => serde_json::to_value(ReducedMetrics::default()),
            Kind::Slip => serde_json::to_value(super::slip::SlipMetrics::default()),
        };
        let v = v.expect("metrics serialize");
        for (k, value) in v.as_object().expect("a struct") {
            if (value.is_number() || value.is_null()) && !names.contains(&name(k).to_string()) {
                names.push(name(k).to_string());
            }
        }
    }
    names
}

/// A `summary.json`'s metrics, flat, in its order: the walking or standing metrics, then a
/// disturbance's recovery ([`names`]); null where one does not apply.
pub fn flat(summary: &serde_json::Value) -> Vec<(String, Option<f64>)> {
    let mut metrics = Vec::new();
    for obj in [
        &summary["metrics"],
        &summary["slip"],
        &summary["disturbance"]["recovery"],
    ] {
        if let Some(o) = obj.as_object() {
            for (k, v) in o {
                if v.is_number() || v.is_null() {
                    metrics.push((name(k).to_string(), v.as_f64()));
                }
            }
        }
    }
    metrics
}

/// The unit of the metric `name` ([`names`]), as its field's documentation gives it; "1"
/// for a count or a fraction. A test keeps every metric covered.
pub fn unit(name: &str) -> Option<&'static str> {
    Some(match name {
        "z_target"
        | "height_error_rms"
        | "height_error_p99"
        | "displacement_error_max"
        | "zmp_min"
        | "zmp_max"
        | "zmp_cmd_min"
        | "zmp_cmd_max"
        | "x_sw_min"
        | "x_sw_max"
        | "foot_error_max_abs"
        | "com_height_drift"
        | "com_height_offset"
        | "x_excursion"
        | "zmp_max_abs"
        | "disturbance_x"
        | "excursion"
        | "excursion_signed"
        | "final_offset"
        | "slip_stance_max"
        | "slip_net_max_abs" => "m",
        "pitch_error_rms" | "pitch_error_max_abs" | "pitch_max_abs" => "rad",
        "velocity_error_rms" | "final_speed" => "m/s",
        "rest_after_stop" | "disturbance_time" | "back_within_5cm_after" | "fall_time" => "s",
        "ankle_torque_error_rms" | "ankle_torque_rms" => "N m",
        "steps" | "cop_on_edge" | "fell" | "slip_force_ratio_mean" | "slip_ticks" => "1",
        _ => match name
            .strip_prefix(['a', 'f', 'o'])
            .and_then(|n| n.strip_prefix('_'))
        {
            // The reduced model's pushes ([`ReducedMetrics`]).
            Some(
                "energy_before_touchdown" | "energy_at_touchdowns_max_abs" | "energy_residual",
            ) => "J/kg",
            Some("first_touchdown" | "rest_after" | "cycle_period") => "s",
            Some("excursion" | "cycle_x_peak_to_peak") => "m",
            Some("steps") => "1",
            _ => return None,
        },
    })
}

/// A summary field's name as a metric: the recovery's start is when and where the
/// disturbance struck.
pub fn name(k: &str) -> &str {
    match k {
        "t" => "disturbance_time",
        "x_at" => "disturbance_x",
        k => k,
    }
}

#[cfg(test)]
mod unit_tests {
    #[test]
    fn every_metric_has_its_unit() {
        for n in super::names() {
            assert!(
                super::unit(&n).is_some(),
                "metric {n} has no unit in metrics::unit"
            );
        }
    }
}

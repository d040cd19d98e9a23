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

/// Metrics of `walk` and `step`: every one measured by MuJoCo (the ground truth, the contact
/// forces, the actuators' forces, [`super::touchdown`]'s steps) against the scenario's inputs,
/// for every controller, except the `ctrl_*` ones, which are what the controller reported of
/// itself (its [`crate::controller::ControllerView`] and its
/// [`crate::controller::StepEvent`]s). A metric that does not apply is null: the step metrics
/// of a run with no step, the tracking metrics of a run whose velocity target stays zero.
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
    /// RMS over the steps (MuJoCo's touchdowns) of (mean vx - mean v_d) during the step, m/s
    /// (null: no whole step, or a velocity target that stays zero: nothing tracked).
    pub velocity_error_rms: Option<f64>,
    /// Largest |x - x0 - integral of v_d|, m (with a target that stays zero: how far the
    /// trunk COM strayed from where it began).
    pub displacement_error_max: f64,
    /// Stance-foot centre of pressure relative to its ankle from the contact forces, lowest
    /// and highest, m.
    pub zmp_min: f64,
    /// See `zmp_min`.
    pub zmp_max: f64,
    /// ZMP limits the ankle law used (foot edges less the margin), m.
    pub zmp_limits: [f64; 2],
    /// Touchdowns by MuJoCo's contact forces ([`super::touchdown`]).
    pub steps: u64,
    /// Placement at those touchdowns (the landed ankle's x minus the trunk COM's, world, by
    /// MuJoCo), lowest and highest, m (null: no step).
    pub x_sw_min: Option<f64>,
    /// See `x_sw_min`.
    pub x_sw_max: Option<f64>,
    /// Two-foot position error at those touchdowns (Figure 14d: the placement minus the trunk
    /// COM's x from the stance ankle, by MuJoCo), largest |value|, m (null: no step).
    pub foot_error_max_abs: Option<f64>,
    /// Time after the profile's last change at which the step-averaged |vx| first fell
    /// below 0.02 m/s (null if never, if the profile does not end at rest, or if it never
    /// moves: nothing to stop from), s.
    pub rest_after_stop: Option<f64>,
    /// Largest step-averaged |vx| over the steps that end in the last 2 s, m/s (null: none
    /// does).
    pub final_speed: Option<f64>,
    /// Share of single-support ticks whose measured stance CoP lies within 5 mm of the heel
    /// or the toe (the model's `heel_*`, `toe_*` sites): the foot rolling on its edge. The
    /// first 20 ms after each support change (touchdown transients) are left out, 1 (null:
    /// no such tick).
    pub cop_on_edge: Option<f64>,
    /// RMS over single-support ticks of the stance ankle's delivered torque (MuJoCo's
    /// actuator force x arm) minus the commanded one, N m (null: no single-support tick).
    pub ankle_torque_error_rms: Option<f64>,
    /// RMS of the commanded stance ankle torque over the same ticks, N m (the scale of the
    /// error above).
    pub ankle_torque_rms: Option<f64>,
    /// The controller's: the support exchanges it reported ([`crate::controller::Controller::take_step`]).
    pub ctrl_steps: u64,
    /// The controller's: the ZMP of eq. 9 on its own data (the paper's Figure 14c, `zmp_cmd`
    /// in the trace), lowest and highest, m (null: it reported none).
    pub ctrl_zmp_cmd_min: Option<f64>,
    /// See `ctrl_zmp_cmd_min`.
    pub ctrl_zmp_cmd_max: Option<f64>,
    /// The controller's: its commanded placement x_sw (eq. 24) at the touchdowns it
    /// reported, lowest and highest, m (null: it reported none).
    pub ctrl_x_sw_cmd_min: Option<f64>,
    /// See `ctrl_x_sw_cmd_min`.
    pub ctrl_x_sw_cmd_max: Option<f64>,
    /// The controller's: the two-foot position error it reported at its touchdowns (from its
    /// own kinematics and pendulum point), largest |value|, m (null: it reported none).
    pub ctrl_foot_error_max_abs: Option<f64>,
    /// The controller's: 99th percentile of |zmp_cmd| from the tick the disturbance struck
    /// to the end (Figure 14 (c): "fluctuates continuously in a range of about +/-50 mm"), m
    /// (null: nothing struck).
    pub ctrl_zmp_cmd_p99_after_disturbance: Option<f64>,
    /// The controller's: |two-foot error| it reported at its first touchdown after the
    /// disturbance struck (Figure 14 (d): "about 100 mm" at the impact), m (null: nothing
    /// struck, or no touchdown after).
    pub ctrl_foot_error_first_after_disturbance: Option<f64>,
    /// The controller's: largest |two-foot error| it reported before the disturbance struck
    /// (Figure 14 (d): "near the ZMP size" for small disturbances), m (null: nothing struck,
    /// or no touchdown before).
    pub ctrl_foot_error_max_abs_before_disturbance: Option<f64>,
}

/// Band inside the heel and toe edges that [`WalkMetrics::cop_on_edge`] counts, m.
pub const COP_EDGE_BAND: f64 = 0.005;
/// Ticks after a support change left out of that count.
const COP_SETTLE_TICKS: u32 = 20;

/// A running lowest and highest, none at first.
#[derive(Debug, Clone, Copy, Default, Serialize, serde::Deserialize)]
struct Range(Option<(f64, f64)>);

impl Range {
    fn add(&mut self, v: f64) {
        if v.is_finite() {
            let (lo, hi) = self.0.unwrap_or((v, v));
            self.0 = Some((lo.min(v), hi.max(v)));
        }
    }
    fn min(self) -> Option<f64> {
        self.0.map(|r| r.0)
    }
    fn max(self) -> Option<f64> {
        self.0.map(|r| r.1)
    }
}

/// A running largest |value|, none at first.
fn max_abs(m: &mut Option<f64>, v: f64) {
    if v.is_finite() {
        *m = Some(m.map_or(v.abs(), |m| m.max(v.abs())));
    }
}

/// The metrics of the walking scenarios.
#[derive(Debug, Clone, Serialize, serde::Deserialize)]
pub struct WalkObserver {
    z_target: f64,
    pitch_des: f64,
    /// The desired velocity (the scenario's input, not the controller's word); kept by
    /// [`Metrics::load`] from the observer built for the run.
    #[serde(skip)]
    profile: Option<Profile>,
    /// The velocity target moves at some time (else there is nothing to track).
    tracks: bool,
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
    /// Whole steps in `vel_sq`.
    vel_n: u64,
    touchdowns: super::touchdown::TouchdownDetector,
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
    zmp: Range,
    placement: Range,
    ctrl_zmp_cmd: Range,
    ctrl_x_sw_cmd: Range,
    /// |zmp_cmd| from the tick the disturbance struck on (none until it strikes).
    zmp_after: Option<Histogram>,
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
        let tracks = profile.points().iter().any(|p| p.1 != 0.0);
        WalkObserver {
            z_target,
            pitch_des,
            profile: Some(profile.clone()),
            tracks,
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
            vel_n: 0,
            touchdowns: Default::default(),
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
            stop_time: (ends_at_rest && tracks).then(|| profile.last_change()),
            duration,
            step_speeds: Vec::new(),
            zmp: Range::default(),
            placement: Range::default(),
            ctrl_zmp_cmd: Range::default(),
            ctrl_x_sw_cmd: Range::default(),
            zmp_after: None,
            m: WalkMetrics {
                z_target,
                zmp_limits: [zmp_limits.0, zmp_limits.1],
                ..Default::default()
            },
        }
    }

    /// A touchdown by MuJoCo: the step it ends.
    fn touchdown(&mut self, td: &super::touchdown::Touchdown) {
        self.m.steps += 1;
        self.placement.add(td.placement);
        max_abs(&mut self.m.foot_error_max_abs, td.foot_error);
        if self.step_n > 0 {
            let n = self.step_n as f64;
            let (vx, vd) = (self.step_vx / n, self.step_vd / n);
            self.vel_sq += (vx - vd).powi(2);
            self.vel_n += 1;
            if let Some(stop) = self.stop_time
                && self.step_start >= stop
                && self.m.rest_after_stop.is_none()
                && vx.abs() < 0.02
            {
                self.m.rest_after_stop = Some(td.t - stop);
            }
            self.step_speeds.push((td.t, vx.abs()));
        }
        self.step_start = td.t;
        self.step_vx = 0.0;
        self.step_vd = 0.0;
        self.step_n = 0;
    }
}

impl Observer for WalkObserver {
    fn observe(&mut self, tick: &Tick) {
        let (g, v, zmp) = (tick.truth, tick.view, tick.stance_cop);
        let vx_des = self.profile.as_ref().map_or(0.0, |p| p.at(g.t));
        let x0 = *self.x0.get_or_insert(g.x);
        self.x_des += vx_des * CONTROL_PERIOD;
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
        self.zmp.add(zmp);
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
        self.ctrl_zmp_cmd.add(v.zmp_cmd);
        if self.zmp_after.is_none() && tick.struck_at.is_some() {
            self.zmp_after = Some(Histogram::new());
            // The largest so far is the largest before: this tick's touchdown, if any, comes
            // after ([`Observer::step`] follows `observe`).
            self.m.ctrl_foot_error_max_abs_before_disturbance = self.m.ctrl_foot_error_max_abs;
        }
        if let Some(h) = self.zmp_after.as_mut()
            && v.zmp_cmd.is_finite()
        {
            h.add(v.zmp_cmd);
        }
        self.step_vx += g.vx;
        self.step_vd += vx_des;
        self.step_n += 1;
        for td in self.touchdowns.observe(g).into_iter().flatten() {
            self.touchdown(&td);
        }
    }

    fn step(&mut self, ev: &StepEvent, _g: &GroundTruth) {
        self.m.ctrl_steps += 1;
        self.ctrl_x_sw_cmd.add(ev.x_sw_cmd);
        max_abs(&mut self.m.ctrl_foot_error_max_abs, ev.foot_error);
        if self.zmp_after.is_some()
            && self.m.ctrl_foot_error_first_after_disturbance.is_none()
            && ev.foot_error.is_finite()
        {
            self.m.ctrl_foot_error_first_after_disturbance = Some(ev.foot_error.abs());
        }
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
            profile: self.profile.take(),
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
            .map(|&(_, v)| v)
            .reduce(f64::max);
        let nh = self.n_height.max(1) as f64;
        self.m.height_error_rms = (self.height_sq / nh).sqrt();
        self.m.height_error_p99 = self.height.quantile(0.99);
        self.m.pitch_error_rms = (self.pitch_sq / self.n.max(1) as f64).sqrt();
        self.m.velocity_error_rms =
            (self.tracks && self.vel_n > 0).then(|| (self.vel_sq / self.vel_n as f64).sqrt());
        self.m.zmp_min = self.zmp.min().unwrap_or(f64::NAN);
        self.m.zmp_max = self.zmp.max().unwrap_or(f64::NAN);
        self.m.x_sw_min = self.placement.min();
        self.m.x_sw_max = self.placement.max();
        self.m.cop_on_edge = (self.cop_n > 0).then(|| self.cop_out as f64 / self.cop_n as f64);
        if self.ankle_n > 0 {
            let na = self.ankle_n as f64;
            self.m.ankle_torque_error_rms = Some((self.ankle_err_sq / na).sqrt());
            self.m.ankle_torque_rms = Some((self.ankle_sq / na).sqrt());
        }
        self.m.ctrl_zmp_cmd_min = self.ctrl_zmp_cmd.min();
        self.m.ctrl_zmp_cmd_max = self.ctrl_zmp_cmd.max();
        self.m.ctrl_x_sw_cmd_min = self.ctrl_x_sw_cmd.min();
        self.m.ctrl_x_sw_cmd_max = self.ctrl_x_sw_cmd.max();
        self.m.ctrl_zmp_cmd_p99_after_disturbance = self
            .zmp_after
            .as_ref()
            .filter(|h| h.n > 0)
            .map(|h| h.quantile(0.99));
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
    /// Figure 12's walking session on the laws alone, as `session_*`
    /// ([`crate::reduced::session`]).
    pub session: crate::reduced::session::SessionReport,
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
    pub fn of(
        reports: &[crate::reduced::pushes::DisturbanceReport],
        session: crate::reduced::session::SessionReport,
    ) -> Self {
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
            session,
        }
    }
}

/// Flat, as a summary's metrics: each push's fields under its letter (`a_rest_after`), the
/// session's under `session_`.
impl Serialize for ReducedMetrics {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        use serde::ser::{Error, SerializeMap};
        let mut map = s.serialize_map(None)?;
        // A struct's fields, each under `prefix_`.
        let mut fields = |prefix: &str, v: serde_json::Value| -> Result<(), S::Error> {
            for (k, x) in v.as_object().expect("a struct") {
                map.serialize_entry(&format!("{prefix}_{k}"), x)?;
            }
            Ok(())
        };
        for (name, p) in crate::reduced::pushes::PUSHES.iter().zip(&self.pushes) {
            fields(
                &name.to_lowercase(),
                serde_json::to_value(p).map_err(S::Error::custom)?,
            )?;
        }
        fields(
            "session",
            serde_json::to_value(self.session).map_err(S::Error::custom)?,
        )?;
        map.end()
    }
}

/// Metric names a study can report or optimise: the fields of the summaries' metrics (walking
/// and stand) and of a disturbance's recovery, as a study's `crate::study::exec::Outcome` names them.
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
        | "x_sw_min"
        | "x_sw_max"
        | "foot_error_max_abs"
        | "ctrl_zmp_cmd_min"
        | "ctrl_zmp_cmd_max"
        | "ctrl_x_sw_cmd_min"
        | "ctrl_x_sw_cmd_max"
        | "ctrl_foot_error_max_abs"
        | "ctrl_zmp_cmd_p99_after_disturbance"
        | "ctrl_foot_error_first_after_disturbance"
        | "ctrl_foot_error_max_abs_before_disturbance"
        | "offset_after_8s_max"
        | "com_height_drift"
        | "com_height_offset"
        | "x_excursion"
        | "zmp_max_abs"
        | "disturbance_x"
        | "excursion"
        | "excursion_signed"
        | "final_offset"
        | "slip_stance_max"
        | "slip_net_max_abs"
        | "slide_stance_max"
        | "slide_net_max_abs" => "m",
        "pitch_error_rms" | "pitch_error_max_abs" | "pitch_max_abs" => "rad",
        "velocity_error_rms" | "final_speed" => "m/s",
        "rest_after_stop" | "disturbance_time" | "back_within_5cm_after" | "fall_time" => "s",
        "ankle_torque_error_rms" | "ankle_torque_rms" => "N m",
        "session_displacement_error_max" => "m",
        "session_zmp_at_limit" | "session_steps" => "1",
        "steps"
        | "ctrl_steps"
        | "cop_on_edge"
        | "fell"
        | "slip_force_ratio_mean"
        | "slip_ticks" => "1",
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

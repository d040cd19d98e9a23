//! Disturbances of the paper's anti-disturbance tests (Figures 13-15): the dumbbell impact,
//! force pulses (hand push, foot kick), soft ground (snow) and rough ground (stones).
//!
//! A [`Disturbance`] acts on the simulator between control ticks (external forces, holding
//! the dumbbell until its release) and reports what it did; the controller never sees it.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use serde::Serialize;

pub use crate::config::{DumbbellConfig, GroundConfig, PulseConfig, StonesConfig};
use crate::controller::CONTROL_PERIOD;
use crate::mujoco::{Id, Model, kind};
use crate::rng::SplitMix;
use crate::sim::{CoSim, GroundTruth};
use crate::trace::CsvFile;

/// Acts on the simulation between ticks.
pub trait Disturbance {
    /// Before a tick at time `t`.
    fn before_tick(&mut self, t: f64, sim: &mut CoSim) -> Result<()>;
    /// After the tick, with its ground truth.
    fn after_tick(&mut self, sim: &CoSim, truth: &GroundTruth) -> Result<()>;
    /// Finishes its files and returns its part of `summary.json`.
    fn finish(self: Box<Self>) -> Result<DisturbanceReport>;
    /// Until when, s, it neither acts on the simulation nor keeps anything: a run's state
    /// saved before then carries nothing of it, and a run may go on from such a state with
    /// it made anew (`fipm run --save-state-at`, `--from`). By default 0: it may act or keep
    /// something from the start, and no state is saved or gone on from in its scenario.
    fn quiet_until(&self) -> f64 {
        0.0
    }
    /// When it struck the robot, s ([`Recovery::start`]'s time), once it has: the metrics
    /// read the robot's response from then on (Figure 14 (c), (d)). By default never.
    fn struck_at(&self) -> Option<f64> {
        None
    }
}

/// What a disturbance did: the `disturbance` section of `summary.json`.
#[derive(Debug, Serialize)]
#[serde(untagged)]
pub enum DisturbanceReport {
    /// No disturbance (null).
    None,
    /// The dumbbell.
    Dumbbell(DumbbellSummary),
    /// A force pulse (push, kick).
    Pulse(PulseSummary),
    /// The reduced model's pushes A, F and O (`reduced`): their starts and sizes, which the
    /// setup fixes.
    Pushes(crate::reduced::pushes::PhaseInputs),
    /// A program's own disturbance's: its own fields, and the robot's recovery if it struck
    /// the robot, so that its runs have the recovery metrics the built-in ones have.
    Own(OwnReport),
}

/// What a program's own disturbance did ([`DisturbanceReport::Own`]).
#[derive(Debug, Default, Serialize)]
pub struct OwnReport {
    /// Its own fields, written beside `recovery` in `summary.json`'s `disturbance`.
    #[serde(flatten)]
    pub fields: serde_json::Map<String, serde_json::Value>,
    /// The robot's recovery, tracked with [`Recovery::start`], [`Recovery::track`] and
    /// [`Recovery::finish`]; none: it strikes nothing (no recovery metrics).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub recovery: Option<Recovery>,
}

impl DisturbanceReport {
    /// How far the body was carried and whether it came back, if anything hit it.
    pub fn recovery(&self) -> Option<&Recovery> {
        match self {
            DisturbanceReport::None | DisturbanceReport::Pushes(_) => None,
            DisturbanceReport::Own(o) => o.recovery.as_ref(),
            DisturbanceReport::Dumbbell(d) => Some(&d.recovery),
            DisturbanceReport::Pulse(p) => Some(&p.recovery),
        }
    }
}

/// No disturbance.
pub struct Undisturbed;

impl Disturbance for Undisturbed {
    fn quiet_until(&self) -> f64 {
        f64::INFINITY
    }
    fn before_tick(&mut self, _t: f64, _sim: &mut CoSim) -> Result<()> {
        Ok(())
    }
    fn after_tick(&mut self, _sim: &CoSim, _truth: &GroundTruth) -> Result<()> {
        Ok(())
    }
    fn finish(self: Box<Self>) -> Result<DisturbanceReport> {
        Ok(DisturbanceReport::None)
    }
}

/// From when after a disturbance [`Recovery::offset_after_8s_max`] counts, s: the band of
/// Figure 14 (a)'s return (docs/replication.md), where the paper's Figure 14 shows the body
/// back at its place.
pub const RETURN_AFTER: f64 = 8.0;

/// How far the body was carried by a disturbance and whether it came back.
#[derive(Debug, Clone, Default, Serialize)]
pub struct Recovery {
    /// Time of the disturbance (impact, or pulse start), s.
    pub t: Option<f64>,
    /// Trunk COM x at that time, m.
    pub x_at: Option<f64>,
    /// Largest |x - x_at| afterwards, m.
    pub excursion: f64,
    /// Signed x - x_at at that largest excursion, m (negative: carried backward).
    pub excursion_signed: f64,
    /// Time after the disturbance from which |x - x_at| stays below 0.05 m, s.
    pub back_within_5cm_after: Option<f64>,
    /// |x - x_at| at the end, m.
    pub final_offset: f64,
    /// Largest |x - x_at| from [`RETURN_AFTER`] after the disturbance to the end, m: Figure
    /// 14 (a)'s "returning automatically to its original position" (null: the run ended
    /// sooner).
    pub offset_after_8s_max: Option<f64>,
    #[serde(skip)]
    last_outside: Option<f64>,
}

impl Recovery {
    /// The disturbance struck at `t`, s, with the trunk COM at `x`, m (the first call
    /// counts).
    pub fn start(&mut self, t: f64, x: f64) {
        if self.t.is_none() {
            self.t = Some(t);
            self.x_at = Some(x);
        }
    }
    /// After each tick, with its ground truth (nothing before [`Recovery::start`]).
    pub fn track(&mut self, truth: &GroundTruth) {
        let (Some(t0), Some(x0)) = (self.t, self.x_at) else {
            return;
        };
        let d = truth.x - x0;
        if d.abs() > self.excursion {
            self.excursion = d.abs();
            self.excursion_signed = d;
        }
        if d.abs() >= 0.05 {
            self.last_outside = Some(truth.t);
        }
        self.final_offset = d.abs();
        if truth.t >= t0 + RETURN_AFTER - 0.5 * CONTROL_PERIOD {
            self.offset_after_8s_max = Some(self.offset_after_8s_max.unwrap_or(0.0).max(d.abs()));
        }
        // Back from the tick after the last one outside the 5 cm band.
        self.back_within_5cm_after =
            Some(self.last_outside.map_or(0.0, |t| t + CONTROL_PERIOD - t0));
    }
    /// At the run's end: not back if it ends outside the 5 cm band.
    pub fn finish(mut self) -> Self {
        if self.final_offset >= 0.05 {
            self.back_within_5cm_after = None;
        }
        self
    }
}

/// One row of `dumbbell.csv`.
#[derive(Debug, Serialize)]
struct DumbbellRow {
    #[serde(serialize_with = "crate::precision::decimals::<6, _>")]
    t: f64,
    #[serde(serialize_with = "crate::precision::decimals::<5, _>")]
    x: f64,
    #[serde(serialize_with = "crate::precision::decimals::<5, _>")]
    z: f64,
    #[serde(serialize_with = "crate::precision::decimals::<4, _>")]
    vx: f64,
    #[serde(serialize_with = "crate::precision::decimals::<4, _>")]
    vz: f64,
    /// Contact force of the dumbbell on the robot, world x, N.
    #[serde(serialize_with = "crate::precision::decimals::<1, _>")]
    fx_on_robot: f64,
    /// Running integral of `fx_on_robot`, N s.
    #[serde(serialize_with = "crate::precision::decimals::<4, _>")]
    impulse_x: f64,
}

/// The dumbbell scene's disturbance: holds the dumbbell pulled up, releases it, logs it.
pub struct Dumbbell {
    cfg: DumbbellConfig,
    body: Id<kind::Body>,
    geom: usize,
    qadr: [usize; 2],
    dadr: [usize; 2],
    held: [f64; 2],
    csv: Option<CsvFile>,
    impulse: f64,
    peak_force: f64,
    first_contact: Option<f64>,
    impact_speed: Option<f64>,
    last_vx: f64,
    caught_at: Option<f64>,
    first_impulse: Option<f64>,
    in_contact: bool,
    /// The robot bodies the dumbbell's contact pairs reach: (body index, id).
    struck: Vec<(usize, Id<kind::Body>)>,
    /// Last tick's normal (x) velocity of the dumbbell relative to each of `struck` at the
    /// dumbbell's height, m/s.
    last_rel: Vec<f64>,
    /// The first contact's body (index into `struck`) and its relative velocity as they met.
    approach: Option<(usize, f64)>,
    restitution: Option<f64>,
    recovery: Recovery,
}

/// `summary.json` section of the dumbbell.
#[derive(Debug, Serialize)]
pub struct DumbbellSummary {
    /// The dumbbell as configured (an input, not a result).
    pub config: DumbbellConfig,
    /// First contact with the robot, s.
    pub first_contact_time: Option<f64>,
    /// Dumbbell speed just before it, m/s.
    pub impact_speed: Option<f64>,
    /// Largest contact force on the robot, N.
    pub peak_force_on_robot: f64,
    /// Impulse of the first contact, N s (world x, on the robot).
    pub first_impulse_on_robot_x: Option<f64>,
    /// Impulse of all contacts, N s.
    pub impulse_on_robot_x: f64,
    /// The first contact's restitution as MuJoCo gave it: minus the dumbbell's velocity
    /// relative to the struck body (at the dumbbell's height, along x) as they part, over
    /// that as they met. Compare `config.restitution`, the value asked for.
    pub restitution_measured: Option<f64>,
    /// When the experimenter caught it, s.
    pub caught_at: Option<f64>,
    /// The robot's recovery from the first contact.
    pub recovery: Recovery,
}

/// `summary.json` section of a force pulse.
#[derive(Debug, Serialize)]
pub struct PulseSummary {
    /// The pulse as configured (an input, not a result).
    pub pulse: PulseConfig,
    /// The robot's recovery from the pulse's start.
    pub recovery: Recovery,
}

/// The `<contact><pair>`s `geom` is in: (pair index, the pair's other geom).
fn pairs_of(m: &Model, geom: usize) -> impl Iterator<Item = (usize, usize)> + '_ {
    let (g1, g2) = (m.pair_geom1(), m.pair_geom2());
    (0..g1.len()).filter_map(move |p| {
        let (a, b) = (g1[p] as usize, g2[p] as usize);
        match (a == geom, b == geom) {
            (true, _) => Some((p, b)),
            (_, true) => Some((p, a)),
            _ => None,
        }
    })
}

impl Dumbbell {
    /// Adjusts `model` (models/dumbbell.xml) to the configured mass and rope.
    pub fn configure(model: &mut Model, cfg: &DumbbellConfig) -> Result<()> {
        let b = model.index_of(model.id::<kind::Body>("dumbbell")?)?;
        let hook = model.index_of(model.id::<kind::Site>("hook")?)?;
        let tendon = model.index_of(model.id::<kind::Tendon>("rope")?)?;
        let geom = model.index_of(model.id::<kind::Geom>("dumbbell")?)?;
        let min_time = 10.0 * model.timestep();
        anyhow::ensure!(
            cfg.contact_time >= min_time,
            "dumbbell.contact_time = {} s is under 10 physics steps (sim.timestep = {} s), too \
             short for the step to resolve the impact: set dumbbell.contact_time to at least {} \
             or lower sim.timestep",
            cfg.contact_time,
            model.timestep(),
            min_time
        );
        // The pairs of models/dumbbell.xml: the dumbbell meets the robot through these alone.
        let pairs: Vec<usize> = pairs_of(model, geom).map(|(p, _)| p).collect();
        anyhow::ensure!(
            !pairs.is_empty(),
            "{}: the dumbbell geom is in no <contact><pair>, so its restitution cannot be set; \
             give it the pairs of models/dumbbell.xml",
            model.path().display()
        );
        let solref = super::impact::contact_solref(cfg.restitution, cfg.contact_time);
        let solimp = super::impact::contact_solimp();
        model.edit(|m| {
            for &p in &pairs {
                m.pair_solref_of_mut(p).copy_from_slice(&solref);
                m.pair_solimp_of_mut(p).copy_from_slice(&solimp);
            }
            let scale = cfg.mass / m.body_mass()[b];
            m.body_mass_mut()[b] = cfg.mass;
            for i in 0..3 {
                m.body_inertia_of_mut(b)[i] *= scale;
            }
            let rest_z = m.body_pos_of(b)[2];
            m.site_pos_of_mut(hook)[2] = rest_z + cfg.rope;
            m.tendon_range_of_mut(tendon)[1] = cfg.rope;
        });
        Ok(())
    }

    /// The disturbance for a simulation of the configured model, logging into `out` if given.
    pub fn new(sim: &CoSim, cfg: &DumbbellConfig, out: Option<&Path>) -> Result<Self> {
        let m = sim.data().model();
        let body: Id<kind::Body> = m.id("dumbbell")?;
        let geom: Id<kind::Geom> = m.id("dumbbell")?;
        let jx: Id<kind::Joint> = m.id("dumbbell_x")?;
        let jz: Id<kind::Joint> = m.id("dumbbell_z")?;
        let a = cfg.angle_deg.to_radians();
        let mut struck: Vec<(usize, Id<kind::Body>)> = Vec::new();
        for (p, other) in pairs_of(m, geom.index()) {
            let b = m.geom_bodyid()[other] as usize;
            if struck.iter().all(|&(i, _)| i != b) {
                let name = m
                    .name_of(crate::mujoco::ObjKind::Body, b)
                    .with_context(|| format!("the dumbbell's pair {p} meets an unnamed body"))?;
                struck.push((b, m.id(&name)?));
            }
        }
        Ok(Dumbbell {
            cfg: cfg.clone(),
            body,
            geom: geom.index(),
            qadr: [
                m.jnt_qposadr()[jx.index()] as usize,
                m.jnt_qposadr()[jz.index()] as usize,
            ],
            dadr: [
                m.jnt_dofadr()[jx.index()] as usize,
                m.jnt_dofadr()[jz.index()] as usize,
            ],
            held: [cfg.rope * a.sin(), cfg.rope * (1.0 - a.cos())],
            csv: out
                .map(|o| CsvFile::create(o, super::folder::RunFolder::DUMBBELL))
                .transpose()?,
            impulse: 0.0,
            peak_force: 0.0,
            first_contact: None,
            impact_speed: None,
            last_vx: 0.0,
            caught_at: None,
            first_impulse: None,
            in_contact: false,
            last_rel: vec![0.0; struck.len()],
            struck,
            approach: None,
            restitution: None,
            recovery: Recovery::default(),
        })
    }
}

impl Disturbance for Dumbbell {
    fn struck_at(&self) -> Option<f64> {
        self.recovery.t
    }
    fn before_tick(&mut self, t: f64, sim: &mut CoSim) -> Result<()> {
        let caught = self.cfg.catch_after > 0.0
            && self
                .first_contact
                .is_some_and(|c| t >= c + self.cfg.catch_after);
        if caught && self.caught_at.is_none() {
            self.caught_at = Some(t);
        }
        if t < self.cfg.release_time || caught {
            let d = sim.data_mut();
            d.qpos_mut()[self.qadr[0]] = self.held[0];
            d.qpos_mut()[self.qadr[1]] = self.held[1];
            d.qvel_mut()[self.dadr[0]] = 0.0;
            d.qvel_mut()[self.dadr[1]] = 0.0;
        }
        Ok(())
    }

    fn after_tick(&mut self, sim: &CoSim, truth: &GroundTruth) -> Result<()> {
        let d = sim.data();
        let mut force = nalgebra::Vector3::zeros();
        let mut hit = None;
        for c in d.contacts() {
            if let Some((other, sign)) = c.involving(self.geom)
                && sim.is_robot_geom(other)
            {
                // `sign` gives the force on the dumbbell, so minus that on the robot.
                force -= sign * d.contact_force(&c);
                hit.get_or_insert(d.model().geom_bodyid()[other] as usize);
            }
        }
        let (fx, fz) = (force.x, force.z);
        let b = self.body.index();
        let pos = d.xipos_of(b);
        let vel = d.body_com_velocity(self.body)?;
        // The dumbbell's x velocity relative to each body it may strike, at its own height:
        // that body's COM velocity plus pitch rate x height above the COM. Only until the
        // first contact has ended, the one whose restitution is measured.
        let measuring = self.first_impulse.is_none();
        let mut rel = Vec::new();
        if measuring {
            for &(i, id) in &self.struck {
                let v = d.body_com_velocity(id)?;
                rel.push(vel[3] - (v[3] + v[1] * (pos[2] - d.xipos_of(i)[2])));
            }
        }
        if fx.abs() > 1.0 && self.first_contact.is_none() {
            self.first_contact = Some(truth.t);
            self.impact_speed = Some(self.last_vx.abs());
            self.recovery.start(truth.t, truth.x);
            self.approach = hit
                .and_then(|h| self.struck.iter().position(|&(i, _)| i == h))
                .map(|k| (k, self.last_rel[k]));
        }
        self.last_vx = vel[3];
        self.impulse += fx * CONTROL_PERIOD;
        let touching = fx.abs() > 1.0;
        if self.in_contact && !touching && self.first_impulse.is_none() {
            self.first_impulse = Some(self.impulse);
            self.restitution = self
                .approach
                .filter(|&(_, met)| met != 0.0)
                .map(|(k, met)| -rel[k] / met);
        }
        self.in_contact = touching;
        if measuring {
            self.last_rel = rel;
        }
        self.peak_force = self.peak_force.max(fx.hypot(fz));
        self.recovery.track(truth);
        let Some(csv) = self.csv.as_mut() else {
            return Ok(());
        };
        csv.row(&DumbbellRow {
            t: truth.t,
            x: pos[0],
            z: pos[2],
            vx: vel[3],
            vz: vel[5],
            fx_on_robot: fx,
            impulse_x: self.impulse,
        })
    }

    fn finish(self: Box<Self>) -> Result<DisturbanceReport> {
        let s = *self;
        if let Some(csv) = s.csv {
            csv.commit()?;
        }
        Ok(DisturbanceReport::Dumbbell(DumbbellSummary {
            config: s.cfg,
            first_contact_time: s.first_contact,
            impact_speed: s.impact_speed,
            peak_force_on_robot: s.peak_force,
            first_impulse_on_robot_x: s.first_impulse,
            impulse_on_robot_x: s.impulse,
            restitution_measured: s.restitution,
            caught_at: s.caught_at,
            recovery: s.recovery.finish(),
        }))
    }
}

/// A force pulse.
pub struct Pulse {
    cfg: PulseConfig,
    body: usize,
    recovery: Recovery,
}

impl Pulse {
    /// A pulse on the named body of the simulated model.
    pub fn new(sim: &CoSim, cfg: &PulseConfig) -> Result<Self> {
        let body: Id<kind::Body> = sim.data().model().id(&cfg.body)?;
        Ok(Pulse {
            cfg: cfg.clone(),
            body: body.index(),
            recovery: Recovery::default(),
        })
    }
}

impl Disturbance for Pulse {
    fn struck_at(&self) -> Option<f64> {
        self.recovery.t
    }
    fn quiet_until(&self) -> f64 {
        self.cfg.time
    }
    fn before_tick(&mut self, t: f64, sim: &mut CoSim) -> Result<()> {
        let on = t >= self.cfg.time && t < self.cfg.time + self.cfg.duration;
        sim.data_mut().xfrc_applied_of_mut(self.body)[0] = if on { self.cfg.force } else { 0.0 };
        Ok(())
    }
    fn after_tick(&mut self, _sim: &CoSim, truth: &GroundTruth) -> Result<()> {
        if truth.t >= self.cfg.time {
            self.recovery.start(truth.t, truth.x);
        }
        self.recovery.track(truth);
        Ok(())
    }
    fn finish(self: Box<Self>) -> Result<DisturbanceReport> {
        let s = *self;
        Ok(DisturbanceReport::Pulse(PulseSummary {
            pulse: s.cfg,
            recovery: s.recovery.finish(),
        }))
    }
}

/// Sets the floor's (and every world geom's) friction and softness: the normal stiffness
/// MuJoCo's standard `solref` (`g.timeconst`, `g.dampratio`) would give, 1 / (dmax x
/// timeconst x dampratio)^2, in the direct form beside the ground's own damping, which
/// stays: it is what holds a loaded foot (models/README.md, "Ground"). The result is a
/// ground of the model's damping and `g`'s stiffness, whatever the model's ground was.
pub fn set_ground(model: &mut Model, g: &GroundConfig) -> Result<()> {
    let floor = model.index_of(model.id::<kind::Geom>("floor")?)?;
    let damping = model.geom_solref_of(floor)[1];
    if damping >= 0.0 {
        anyhow::bail!(
            "the model's floor has solref {:?}, not the direct form (-stiffness -damping) whose damping [snow] keeps; give it one (models/robot.xml's ground class)",
            &model.geom_solref_of(floor)[..2]
        );
    }
    model.edit(|m| {
        let bodies = m.geom_bodyid().to_vec();
        for (geom, &b) in bodies.iter().enumerate() {
            if b == 0 || geom == floor {
                let dmax = m.geom_solimp_of(geom)[1];
                let stiffness = 1.0 / (dmax * g.timeconst * g.dampratio).powi(2);
                m.geom_friction_of_mut(geom)[0] = g.friction;
                m.geom_solref_of_mut(geom)[..2].copy_from_slice(&[-stiffness, damping]);
            }
        }
    });
    Ok(())
}

/// Writes a scene with the robot of `robot_xml` and stones into `dir`; returns its path.
/// The stones are flat-topped boxes (2-10 cm long, up to `max_height` high) laid on the
/// floor, none under the feet where they stand at the start (they would start inside one):
/// `foot` is the sole's reach from the ankle, m, as (heel, toe).
pub fn stones_scene(
    robot_xml: &Path,
    foot: (f64, f64),
    cfg: &StonesConfig,
    dir: &Path,
) -> Result<PathBuf> {
    let robot = std::fs::canonicalize(robot_xml)
        .with_context(|| format!("cannot find model {}", robot_xml.display()))?;
    let mut rng = SplitMix::new(cfg.seed);
    // 5 mm of clearance: a stone touching the sole's edge at the start would tilt the foot.
    let reach = foot.0.abs().max(foot.1.abs()) + 0.005;
    let mut geoms = String::new();
    let n = ((cfg.from + cfg.to) * cfg.density).round() as usize;
    for i in 0..n {
        let x = -cfg.from + (cfg.from + cfg.to) * rng.uniform();
        let len = 0.02 + 0.08 * rng.uniform();
        let h = cfg.max_height * (0.25 + 0.75 * rng.uniform());
        if x.abs() < reach + len / 2.0 {
            continue;
        }
        geoms.push_str(&format!(
            "    <geom name=\"stone{i}\" type=\"box\" pos=\"{x:.4} 0 {:.4}\" size=\"{:.4} 0.3 {:.4}\" class=\"ground\" rgba=\"0.5 0.45 0.4 1\"/>\n",
            h / 2.0,
            len / 2.0,
            h / 2.0
        ));
    }
    // The scene is the robot's file with the stones added. MuJoCo 2.2.2 resolves every
    // include, nested ones too, against the folder of the file it loads, and joins even an
    // absolute path to it; so the robot file's includes are rewritten relative to `dir`
    // (through the root).
    let dir = std::fs::canonicalize(dir)
        .with_context(|| format!("cannot use folder {}", dir.display()))?;
    let up = "../".repeat(dir.components().count().saturating_sub(1));
    let base = robot.parent().unwrap_or(Path::new("/"));
    let text = std::fs::read_to_string(&robot)
        .with_context(|| format!("cannot read model {}", robot.display()))?;
    let mut xml = String::new();
    let mut rest = text.as_str();
    const INCLUDE: &str = "<include file=\"";
    while let Some(i) = rest.find(INCLUDE) {
        let (head, tail) = rest.split_at(i + INCLUDE.len());
        let end = tail
            .find('"')
            .with_context(|| format!("{}: unterminated include", robot.display()))?;
        let target = base.join(&tail[..end]);
        xml.push_str(head);
        xml.push_str(&format!(
            "{up}{}",
            target.strip_prefix("/").unwrap_or(&target).display()
        ));
        rest = &tail[end..];
    }
    xml.push_str(rest);
    let close = xml
        .rfind("</mujoco>")
        .with_context(|| format!("{}: no </mujoco>", robot.display()))?;
    xml.insert_str(close, &format!("  <worldbody>\n{geoms}  </worldbody>\n"));
    // Unique per process and call: a sweep prepares several scenes at once.
    static SCENES: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
    let n = SCENES.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let path = dir.join(format!("fipm-stones-{}-{n}.xml", std::process::id()));
    // In a shared temporary folder: created where nothing is and never through a link
    // planted at the name (`create_new`), or another user could make fipm overwrite a file.
    let written = crate::outdir::create_new(&path).and_then(|mut f| {
        use std::io::Write;
        f.write_all(xml.as_bytes())
    });
    if let Err(e) = written {
        if e.kind() != std::io::ErrorKind::AlreadyExists {
            let _ = std::fs::remove_file(&path);
        }
        anyhow::bail!("{}", crate::outdir::create_new_error(&path, &e));
    }
    Ok(path)
}

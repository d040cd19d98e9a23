//! Model error: the robot simulated differs from the robot the controller believes in.
//!
//! The scenario's model stays the controller's (its [`crate::robot::RobotParams`]); the physics runs on an
//! edited copy whose derived constants MuJoCo recomputes (`Model::edit` ends in
//! `mj_setConst`). Sensor noise is the other half of a robustness study: see
//! [`crate::sim::CoSim::set_noise`].

use anyhow::Result;

use crate::config::{Config, ModelErrorConfig};
use crate::mujoco::{Model, ObjKind};
use crate::robot::Side;
use crate::robot_reader::RobotIds;

/// What a model error edits, as indices into the model's arrays.
struct Targets {
    /// The trunk body.
    trunk: usize,
    /// The legs' bodies (thigh, calf, foot of each).
    legs: Vec<usize>,
    /// The ground's geoms (the world body's).
    world_geoms: Vec<usize>,
    /// The six cylinders.
    cylinders: Vec<usize>,
    /// Each foot's box, heel and toe sites and sole (touch) site.
    feet: Vec<super::feet::FootParts>,
    /// Each ankle: its cylinder and its DOF.
    ankles: Vec<(usize, usize)>,
}

impl Targets {
    fn of(m: &Model) -> Result<Self> {
        let ids = RobotIds::resolve(m)?;
        let legs = Side::BOTH
            .iter()
            .flat_map(|s| {
                let l = &ids.legs[s.index()];
                [l.thigh.index(), l.calf.index(), l.foot.index()]
            })
            .collect();
        let world_geoms = (0..m.ngeom())
            .filter(|&g| m.geom_bodyid()[g] == 0)
            .collect();
        let cylinders: Vec<usize> = Side::BOTH
            .iter()
            .flat_map(|s| ids.legs[s.index()].actuators.map(|a| a.index()))
            .collect();
        debug_assert!(
            cylinders
                .iter()
                .all(|&a| m.name_of(ObjKind::Actuator, a).is_some())
        );
        // Each foot: its box (half-length and centre along x), the touch sensor's zone, and
        // the heel and toe sites, all scaled about the ankle.
        let feet = super::feet::parts(m)?;
        let ankles = Side::BOTH
            .iter()
            .map(|s| {
                let l = &ids.legs[s.index()];
                let dof = m.jnt_dofadr()[l.joints[2].index()] as usize;
                (l.actuators[2].index(), dof)
            })
            .collect();
        Ok(Targets {
            trunk: ids.trunk.index(),
            legs,
            world_geoms,
            cylinders,
            feet,
            ankles,
        })
    }
}

/// The model error a run of `cfg` (one mode's, [`Config::for_mode`]) simulates: `[model]`,
/// with the ankles' passive damping zeroed under `walk.limp_ankles` (the IPM's point foot),
/// as `model.ankle_passive_scale = 0` does.
pub fn simulated_error(cfg: &Config) -> ModelErrorConfig {
    ModelErrorConfig {
        ankle_passive_scale: if cfg.walk.limp_ankles {
            0.0
        } else {
            cfg.model.ankle_passive_scale
        },
        ..cfg.model.clone()
    }
}

/// Whether a run of `cfg` simulates the loaded model itself ([`physics_model`] makes no
/// copy): what a state saved on that model, as a branch's, needs.
pub fn simulates_loaded(cfg: &Config) -> bool {
    simulated_error(cfg).is_nominal()
}

/// The model to simulate under `error` ([`simulated_error`] for a run): `None` when there
/// is none (simulate `believed` itself), else an edited copy.
pub fn physics_model(believed: &Model, error: &ModelErrorConfig) -> Result<Option<Model>> {
    if error.is_nominal() {
        return Ok(None);
    }
    let mut m = believed.duplicate();
    let Targets {
        trunk,
        legs,
        world_geoms,
        cylinders,
        feet,
        ankles,
    } = Targets::of(&m)?;
    m.edit(|e| {
        let scale_body = |e: &mut crate::mujoco::ModelEdit, b: usize, k: f64| {
            e.body_mass_mut()[b] *= k;
            for x in e.body_inertia_of_mut(b) {
                *x *= k;
            }
        };
        scale_body(e, trunk, error.trunk_mass_scale);
        for &b in &legs {
            scale_body(e, b, error.leg_mass_scale);
        }
        for &a in &cylinders {
            e.actuator_dynprm_of_mut(a)[0] *= error.valve_timeconst_scale;
            // bias = b0 + b1 length + b2 velocity: b2 is the leakage.
            e.actuator_biasprm_of_mut(a)[2] *= error.leakage_scale;
        }
        for &g in &world_geoms {
            e.geom_friction_of_mut(g)[0] *= error.friction_scale;
        }
        for &(a, dof) in &ankles {
            e.actuator_biasprm_of_mut(a)[2] *= error.ankle_passive_scale;
            e.dof_damping_mut()[dof] *= error.ankle_passive_scale;
        }
        let k = error.foot_length_scale;
        for f in &feet {
            e.geom_size_of_mut(f.geom)[0] *= k;
            e.geom_pos_of_mut(f.geom)[0] *= k;
            super::feet::set_rbound(e, f.geom);
            for s in [f.heel, f.toe] {
                e.site_pos_of_mut(s)[0] *= k;
            }
            e.site_size_of_mut(f.sole)[0] *= k;
        }
    });
    Ok(Some(m))
}

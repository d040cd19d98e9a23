//! The robot's feet as `[robot]` sets them: the sole's heel and toe about the ankle, edited on
//! the compiled model that both MuJoCo and the controller read (the controller takes its
//! support region from the `heel_*` and `toe_*` sites, [`crate::robot::RobotParams`]). This is
//! the robot itself, not model error ([`super::perturb`]), so a fit may move the foot the
//! paper never gives.

use anyhow::Result;

use crate::config::RobotConfig;
use crate::mujoco::Model;
use crate::robot::Side;
use crate::robot_reader::RobotIds;

/// Gap between the touch sensor's zone and the sole's edge, m: the model file's zone is 1 mm
/// wider than the sole at each end, so a contact on the very edge still counts.
const TOUCH_ZONE_MARGIN: f64 = 0.001;

/// What makes up one foot in the model, as indices into its arrays: its collision box, its
/// heel and toe sites, and its sole (touch sensor) site.
#[derive(Debug, Clone, Copy)]
pub(crate) struct FootParts {
    pub geom: usize,
    pub heel: usize,
    pub toe: usize,
    pub sole: usize,
}

/// Both feet's parts, left then right.
pub(crate) fn parts(model: &Model) -> Result<Vec<FootParts>> {
    let ids = RobotIds::resolve(model)?;
    Side::BOTH
        .iter()
        .map(|s| {
            let l = &ids.legs[s.index()];
            let sole = model.index_of(
                model.id::<crate::mujoco::kind::Site>(&format!("sole_{}", s.suffix()))?,
            )?;
            Ok(FootParts {
                geom: l.foot_geom.index(),
                heel: l.heel.index(),
                toe: l.toe.index(),
                sole,
            })
        })
        .collect()
}

/// Edits each foot of `model` to `robot`'s sole (nothing when it is the file's); ends in
/// `mj_setConst` ([`Model::edit`]).
pub fn apply(model: &mut Model, robot: &RobotConfig) -> Result<()> {
    if robot.is_nominal() {
        return Ok(());
    }
    let feet = parts(model)?;
    model.edit(|e| {
        for &FootParts {
            geom: g,
            heel,
            toe,
            sole,
        } in &feet
        {
            let h = e.site_pos_of_mut(heel)[0] * robot.heel_scale;
            let t = e.site_pos_of_mut(toe)[0] * robot.toe_scale;
            e.site_pos_of_mut(heel)[0] = h;
            e.site_pos_of_mut(toe)[0] = t;
            let (half, centre) = (0.5 * (t - h), 0.5 * (t + h));
            e.geom_size_of_mut(g)[0] = half;
            e.geom_pos_of_mut(g)[0] = centre;
            // The file's box sits at its body's inertial frame, so MuJoCo copies that frame
            // (geom_sameframe 2) and would ignore the new position.
            e.geom_sameframe_mut()[g] = 0;
            set_rbound(e, g);
            e.site_size_of_mut(sole)[0] = half + TOUCH_ZONE_MARGIN;
            e.site_pos_of_mut(sole)[0] = centre;
        }
    });
    Ok(())
}

/// The geom's bounding-sphere radius from its box's half-lengths: the broad phase culls by
/// it, and `mj_setConst` does not recompute it.
pub(crate) fn set_rbound(e: &mut crate::mujoco::ModelEdit, g: usize) {
    let r = e
        .geom_size_of_mut(g)
        .iter()
        .map(|x| x * x)
        .sum::<f64>()
        .sqrt();
    e.geom_rbound_mut()[g] = r;
}

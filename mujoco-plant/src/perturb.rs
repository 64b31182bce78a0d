//! Model perturbations applied at build time, so robustness studies need no edited copy of the
//! MJCF: the file stays the nominal model a controller was designed for, and the plant carries
//! the deviation.

use std::path::Path;

use mujoco_rs::prelude::{MjData, MjModel, MjSpec, MjtObjBase as mjtObj};

use crate::check::{finite, positive, unknown};
use crate::error::PlantError;
use crate::names;

/// One deviation from the nominal model.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum Perturbation {
    /// Multiply a body's mass and inertia by `factor` (centre of mass unchanged): a heavier or
    /// lighter link of the same shape, e.g. paper 001's links at 1.1 / 1.2 / 1.3 x.
    ScaleBodyMass {
        /// Body name.
        body: String,
        /// Positive factor.
        factor: f64,
    },
    /// Attach a point mass to a body at `pos` in the body's frame (a payload, the 2 g tip
    /// mass of paper 003). MuJoCo composes the inertia, so centre of mass and principal axes
    /// move as physics says.
    AddPointMass {
        /// Body name.
        body: String,
        /// Mass in kg, positive.
        mass: f64,
        /// Position in the body frame, m.
        pos: [f64; 3],
    },
    /// Multiply an actuator's gain (`gainprm[0]`) by `factor`: the process-gain errors of
    /// paper 002 (x2 / x4 / x8). Bias terms (back-EMF, friction) are left alone.
    ScaleActuatorGain {
        /// Actuator (= input) name.
        actuator: String,
        /// Factor (may be negative to model a sign error).
        factor: f64,
    },
    /// Coulomb friction (MuJoCo `frictionloss`) on a joint, in N or N·m: the motor dead zone
    /// paper 002 blames for the FOPI's steady-state error. Off in the nominal models.
    JointFriction {
        /// Joint name.
        joint: String,
        /// Friction force or torque, non-negative.
        value: f64,
    },
    /// Set a joint's armature (MuJoCo `armature`: reflected rotor inertia, in kg or kg·m²):
    /// with the crane's drives, whose `armature` is calibrated, this sets the time constant
    /// T = (m + armature)/b of paper 002's model (its time-constant errors ×0.3 / ×1.5 / ×4).
    JointArmature {
        /// Joint name.
        joint: String,
        /// Armature, non-negative.
        value: f64,
    },
    /// Switch gravity off (e.g. to identify a drive without gravity load).
    NoGravity,
}

impl Perturbation {
    fn needs_spec(&self) -> bool {
        matches!(self, Self::AddPointMass { .. })
    }
}

/// Loads the model at `path` with the structural perturbations (those that add elements)
/// applied through MjSpec, or directly when there are none.
pub(crate) fn load(path: &Path, perturbations: &[Perturbation]) -> Result<MjModel, PlantError> {
    let load_err = |message: String| PlantError::Load {
        path: path.to_owned(),
        message,
    };
    if !perturbations.iter().any(Perturbation::needs_spec) {
        return MjModel::from_xml(path).map_err(|e| load_err(e.to_string()));
    }
    let mut spec = MjSpec::from_xml(path).map_err(|e| load_err(e.to_string()))?;
    for p in perturbations {
        if let Perturbation::AddPointMass { body, mass, pos } = p {
            positive("added point mass (kg)", *mass)?;
            let Some(parent) = (!body.contains('\0'))
                .then(|| spec.world_body_mut().child_mut(body))
                .flatten()
            else {
                // Compile the unperturbed spec to list the valid names.
                let model = MjModel::from_xml(path).map_err(|e| load_err(e.to_string()))?;
                return Err(unknown(path, &model, "body", mjtObj::mjOBJ_BODY, body));
            };
            // A tiny sphere's inertia: a point mass for dynamics, but positive as MuJoCo wants.
            let i = 0.4 * mass * 1e-6;
            // The inertial frame is set explicitly: a new spec body's `ipos` is not at its
            // origin by default.
            parent
                .add_body()
                .with_pos(*pos)
                .with_ipos([0.0; 3])
                .with_mass(*mass)
                .with_inertia([i, i, i])
                .with_explicitinertial(true);
        }
    }
    spec.compile().map_err(|e| load_err(e.to_string()))
}

/// Applies the parameter perturbations to a compiled model. `mj_setConst` must follow (see
/// [`finish`]) because masses enter derived constants.
pub(crate) fn apply(
    path: &Path,
    model: &mut MjModel,
    perturbations: &[Perturbation],
) -> Result<(), PlantError> {
    for p in perturbations {
        match p {
            Perturbation::ScaleBodyMass { body, factor } => {
                positive("body mass factor", *factor)?;
                let id = find(path, model, "body", mjtObj::mjOBJ_BODY, body)?;
                model.body_mass_mut()[id] *= factor;
                for v in &mut model.body_inertia_mut()[id] {
                    *v *= factor;
                }
            }
            Perturbation::ScaleActuatorGain { actuator, factor } => {
                finite("actuator gain factor", *factor)?;
                let id = find(path, model, "actuator", mjtObj::mjOBJ_ACTUATOR, actuator)?;
                // SAFETY: only the numeric value of gainprm[0] changes; no size, index or
                // address of the model is touched.
                let gains = unsafe { model.actuator_gainprm_mut() };
                gains[id][0] *= factor;
            }
            Perturbation::JointFriction { joint, value } => set_dofs(
                path,
                model,
                joint,
                *value,
                ("friction on", "give a non-negative force or torque"),
                MjModel::dof_frictionloss_mut,
            )?,
            Perturbation::JointArmature { joint, value } => set_dofs(
                path,
                model,
                joint,
                *value,
                ("armature of", "give a non-negative inertia (kg or kg·m²)"),
                MjModel::dof_armature_mut,
            )?,
            Perturbation::NoGravity => model.opt_mut().gravity = [0.0; 3],
            Perturbation::AddPointMass { .. } => {}
        }
    }
    Ok(())
}

/// Recomputes the model constants that depend on masses (`mj_setConst`), then returns the data
/// to the initial state: `mj_setConst` leaves `qpos` at zero rather than at `qpos0`, which for
/// joints with a `ref` (the crane's alpha = pi/2) is a different configuration.
pub(crate) fn finish(data: &mut MjData<Box<MjModel>>, perturbations: &[Perturbation]) {
    if perturbations.iter().any(|p| {
        matches!(
            p,
            Perturbation::ScaleBodyMass { .. } | Perturbation::JointArmature { .. }
        )
    }) {
        data.set_const();
        data.reset();
    }
}

/// Sets a per-degree-of-freedom parameter (`field`) of every dof of `joint` to a non-negative
/// `value`; `what` names it in the error ("friction on", the fix).
fn set_dofs(
    path: &Path,
    model: &mut MjModel,
    joint: &str,
    value: f64,
    what: (&str, &'static str),
    field: fn(&mut MjModel) -> &mut [f64],
) -> Result<(), PlantError> {
    if !(value.is_finite() && value >= 0.0) {
        return Err(PlantError::InvalidParameter {
            what: format!("{} joint `{joint}`", what.0),
            value,
            fix: what.1,
        });
    }
    let id = find(path, model, "joint", mjtObj::mjOBJ_JOINT, joint)?;
    let (adr, n) = (model.jnt_dofadr()[id] as usize, dofs(model, id));
    field(model)[adr..adr + n].fill(value);
    Ok(())
}

fn dofs(model: &MjModel, joint: usize) -> usize {
    use mujoco_rs::mujoco_c::mjtJoint;
    match model.jnt_type()[joint] {
        mjtJoint::mjJNT_FREE => 6,
        mjtJoint::mjJNT_BALL => 3,
        _ => 1,
    }
}

fn find(
    path: &Path,
    model: &MjModel,
    kind: &'static str,
    obj: mjtObj,
    name: &str,
) -> Result<usize, PlantError> {
    names::id(model, obj, name).ok_or_else(|| unknown(path, model, kind, obj, name))
}

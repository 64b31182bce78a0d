//! Checks of the arguments the builder, the perturbations, the disturbances and the plant
//! take, each failing with the [`PlantError`] that names the value and the fix. They sit below
//! all of those modules, which share them.

use std::path::Path;

use mujoco_rs::prelude::{MjModel, MjtObjBase as mjtObj};

use crate::error::PlantError;
use crate::names;

/// Relative tolerance for "the communication step is a whole number of timesteps": loose enough
/// for decimal step sizes such as 0.01 / 0.001 that are not exact in binary, tight enough that a
/// real mismatch (0.0105 s at 1 ms) is caught.
const COMM_STEP_REL_TOL: f64 = 1e-9;

/// `h / timestep` as a whole number, or the error that explains why it is not one.
pub(crate) fn substeps_for(path: &Path, h: f64, timestep: f64) -> Result<usize, PlantError> {
    let err = || PlantError::CommStep {
        path: path.to_owned(),
        comm_step: h,
        timestep,
    };
    if !(h.is_finite() && h > 0.0 && timestep > 0.0) {
        return Err(err());
    }
    let ratio = h / timestep;
    let n = ratio.round();
    if n < 1.0 || (ratio - n).abs() > COMM_STEP_REL_TOL * ratio || n > u32::MAX as f64 {
        return Err(err());
    }
    Ok(n as usize)
}

/// `Ok` for a finite value, the error naming `what` otherwise.
pub(crate) fn finite(what: &str, value: f64) -> Result<(), PlantError> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(PlantError::InvalidParameter {
            what: what.to_owned(),
            value,
            fix: "give a finite number",
        })
    }
}

/// `Ok` for a positive finite value, the error naming `what` otherwise.
pub(crate) fn positive(what: &str, value: f64) -> Result<(), PlantError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(PlantError::InvalidParameter {
            what: what.to_owned(),
            value,
            fix: "give a positive finite number",
        })
    }
}

/// The error for an object of `kind` called `name` that `model` (loaded from `path`) does not
/// have, listing the names it has.
pub(crate) fn unknown(
    path: &Path,
    model: &MjModel,
    kind: &'static str,
    obj: mjtObj,
    name: &str,
) -> PlantError {
    PlantError::UnknownObject {
        path: path.to_owned(),
        kind,
        name: name.to_owned(),
        valid: names::all(model, obj),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn decimal_steps_fit_but_fractions_do_not() {
        let p = Path::new("m.xml");
        assert_eq!(substeps_for(p, 0.01, 0.001).ok(), Some(10));
        assert_eq!(substeps_for(p, 0.001, 0.0001).ok(), Some(10));
        assert_eq!(substeps_for(p, 0.001, 0.001).ok(), Some(1));
        assert!(substeps_for(p, 0.0105, 0.001).is_err());
        assert!(substeps_for(p, 0.0004, 0.001).is_err());
        assert!(substeps_for(p, -0.01, 0.001).is_err());
        assert!(substeps_for(p, f64::NAN, 0.001).is_err());
    }
}

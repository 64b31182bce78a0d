//! The controllers this binary provides: one line per controller.

use crate::controller::ControllerInfo;
use crate::controllers;
use crate::description;
use crate::variables::{Causality, Kind};

/// Every exported controller, in packaging order.
pub static CONTROLLERS: &[&ControllerInfo] = &[&controllers::pi::INFO];

/// Looks a controller up by modelIdentifier.
pub fn find(model_identifier: &str) -> Option<&'static ControllerInfo> {
    CONTROLLERS
        .iter()
        .copied()
        .find(|c| c.model_identifier == model_identifier)
}

/// Start values of `info` with `overrides` applied, or why an override does not fit: only
/// parameters can be overridden, with values that pass their declared checks.
pub fn apply_overrides(
    info: &ControllerInfo,
    overrides: &[(String, f64)],
) -> Result<Vec<f64>, String> {
    let mut starts = info.start_values();
    for (name, value) in overrides {
        let v = info
            .variable(name)
            .ok_or_else(|| format!("`{}` has no variable `{name}`", info.model_identifier))?;
        if v.causality != Causality::Parameter {
            return Err(format!("`{name}` is not a parameter"));
        }
        v.check(*value).map_err(|e| format!("`{name}`: {e}"))?;
        let ok = match v.kind {
            Kind::Real => true,
            Kind::Integer => value.fract() == 0.0 && value.abs() <= f64::from(i32::MAX),
            Kind::Boolean => *value == 0.0 || *value == 1.0,
        };
        if !ok {
            return Err(format!(
                "`{name}` = {value} is not a valid {} value",
                v.kind.xml()
            ));
        }
        starts[v.vr as usize] = *value;
    }
    Ok(starts)
}

/// The controller (and its start values) whose description has this GUID.
pub fn match_guid(
    guid: &str,
    overrides: &[(String, f64)],
) -> Option<(&'static ControllerInfo, Vec<f64>)> {
    CONTROLLERS.iter().copied().find_map(|info| {
        if overrides.is_empty() {
            (description::default_guid(info) == guid).then(|| (info, info.start_values()))
        } else {
            let starts = apply_overrides(info, overrides).ok()?;
            (description::guid_for(info, &starts) == guid).then_some((info, starts))
        }
    })
}

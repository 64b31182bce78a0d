//! The controllers this binary provides: one line per controller.

use crate::controller::ControllerInfo;
use crate::controllers;
use crate::description;
use crate::variables::{Causality, Kind};

/// Every exported controller, in packaging order.
pub static CONTROLLERS: &[&ControllerInfo] = &[
    &controllers::pid::INFO,
    &controllers::computed_torque::INFO,
    &controllers::fo_lag::INFO,
    &controllers::pi::INFO,
    &controllers::fopi::INFO,
    &controllers::pd::INFO,
    &controllers::fopd::INFO,
];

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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::units;

    #[test]
    fn declarations_are_consistent() {
        let mut ids = std::collections::HashSet::new();
        for info in CONTROLLERS {
            assert!(
                ids.insert(info.model_identifier),
                "duplicate {}",
                info.model_identifier
            );
            let id = info.model_identifier;
            assert!(
                id.chars().all(|c| c.is_ascii_alphanumeric() || c == '_')
                    && !id.starts_with(|c: char| c.is_ascii_digit())
            );
            let mut names = std::collections::HashSet::new();
            for (i, v) in info.variables.iter().enumerate() {
                assert_eq!(
                    v.vr as usize, i,
                    "{id}.{}: value reference must equal its position",
                    v.name
                );
                assert!(names.insert(v.name), "{id}: duplicate variable {}", v.name);
                if let Some(u) = v.unit {
                    assert!(
                        units::find(u).is_some(),
                        "{id}.{}: unit {u} is not defined",
                        v.name
                    );
                }
                if let Some(s) = v.start {
                    assert!(
                        v.check(s).is_ok(),
                        "{id}.{}: start value violates its own bounds",
                        v.name
                    );
                }
            }
            assert_eq!(
                info.feedthrough.len(),
                info.outputs().count(),
                "{id}: one feedthrough list per output"
            );
            // Every controller configures and steps with its defaults.
            let mut values = info.start_values();
            let mut c = (info.new)();
            c.configure(&mut values).unwrap();
            c.initialize(&values);
            c.step(&values, info.default_step).unwrap();
            c.outputs(&mut values);
            assert!(values.iter().all(|x| x.is_finite()), "{id}: {values:?}");
        }
    }

    #[test]
    fn guids_are_distinct_and_follow_start_values() {
        let guids: std::collections::HashSet<&str> = CONTROLLERS
            .iter()
            .map(|c| description::default_guid(c))
            .collect();
        assert_eq!(guids.len(), CONTROLLERS.len());
        for info in CONTROLLERS {
            assert_eq!(
                description::default_guid(info),
                description::guid_for(info, &info.start_values())
            );
        }
        let pi = find("pi").unwrap();
        let starts = apply_overrides(pi, &[("Kp".into(), 3.0)]).unwrap();
        assert_ne!(
            description::guid_for(pi, &starts),
            description::default_guid(pi)
        );
        assert_eq!(
            match_guid(&description::guid_for(pi, &starts), &[("Kp".into(), 3.0)])
                .map(|(i, _)| i.model_identifier),
            Some("pi")
        );
        assert!(apply_overrides(pi, &[("u".into(), 1.0)]).is_err());
        assert!(apply_overrides(pi, &[("nope".into(), 1.0)]).is_err());
        assert!(apply_overrides(pi, &[("limit".into(), 0.5)]).is_err());
    }
}

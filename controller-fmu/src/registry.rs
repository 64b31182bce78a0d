//! The controllers this binary provides ([`CONTROLLERS`], declared by the one registry line in
//! `controllers/mod.rs`) and how `fmi2Instantiate` finds them.

use std::path::Path;

use fmi2_export::ModelError;
use fmi2_export::model::{Family, FmiVersion, Info, Instantiation, Key};

use crate::controller::ControllerInfo;
use crate::{reference, resources};

pub use crate::controllers::CONTROLLERS;

/// Looks a controller up by modelIdentifier.
pub fn find(model_identifier: &str) -> Option<&'static ControllerInfo> {
    CONTROLLERS
        .iter()
        .copied()
        .find(|c| c.model_identifier == model_identifier)
}

/// Start values of `info` with `overrides` applied (see [`ControllerInfo::apply_overrides`]).
pub fn apply_overrides(
    info: &ControllerInfo,
    overrides: &[(String, f64)],
) -> Result<Vec<f64>, ModelError> {
    info.apply_overrides(overrides)
}

/// The controller (and its start values) whose description has this GUID or token.
pub fn match_key(
    key: Key<'_>,
    overrides: &[(String, f64)],
) -> Option<(&'static ControllerInfo, Vec<f64>)> {
    CONTROLLERS.iter().copied().find_map(|info| {
        let starts = if overrides.is_empty() {
            info.start_values()
        } else {
            info.apply_overrides(overrides).ok()?
        };
        key.matches(info, &starts, !overrides.is_empty())
            .then_some((info, starts))
    })
}

/// The controller (and its start values) whose FMI 2 description has this GUID.
pub fn match_guid(
    guid: &str,
    overrides: &[(String, f64)],
) -> Option<(&'static ControllerInfo, Vec<f64>)> {
    match_key(
        Key {
            fmi: FmiVersion::Fmi2,
            value: guid,
        },
        overrides,
    )
}

/// This family, as `fmi2Instantiate` sees it: a controller is found by the GUID of its
/// description, with the start values of `resources/start_values.txt` when the FMU was packaged
/// with tuned parameters.
#[derive(Debug)]
pub struct Controllers;

/// A GUID that matches none of [`CONTROLLERS`] (with the start values of the resources, if
/// any): the description and the binary come from different builds.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error(
    "{key_name} {guid} matches no controller in this binary (it provides {}{}). \
     The modelDescription and binary come from different builds: rebuild the FMU with `cargo fmu`.",
    provides.join(", "),
    if *with_resources { ", with the start values from resources/" } else { "" }
)]
pub struct UnknownGuid {
    /// What the master passed (`fmuGUID`, `instantiationToken`).
    pub key_name: &'static str,
    /// The GUID or token the master passed.
    pub guid: String,
    /// Each controller's `modelIdentifier GUID` (or token).
    pub provides: Vec<String>,
    /// Whether start values from `resources/` were applied before matching.
    pub with_resources: bool,
}

impl Family for Controllers {
    type Error = UnknownGuid;

    fn instantiate(key: Key<'_>, resources: Option<&Path>) -> Result<Instantiation, UnknownGuid> {
        let mut warnings = Vec::new();
        let overrides = resources::read_start_values(resources).unwrap_or_else(|e| {
            warnings.push(format!("ignoring resources: {e}"));
            Vec::new()
        });
        let Some((info, starts)) = match_key(key, &overrides) else {
            return Err(UnknownGuid {
                key_name: key.fmi.key_name(),
                guid: key.value.to_owned(),
                provides: CONTROLLERS
                    .iter()
                    .map(|i| format!("{} {}", i.model_identifier, key.default_of(i)))
                    .collect(),
                with_resources: !overrides.is_empty(),
            });
        };
        Ok(Instantiation {
            info: Info::Static(info),
            starts,
            warnings,
        })
    }
}

/// The committed variable reference, `controller-fmu/VARIABLES.md`.
pub const DOCUMENT: reference::Document<'static> = reference::Document {
    title: "Controller FMU variables",
    regenerate: "cargo fmu --docs",
    defaults: "the papers' values",
};

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{description, units};

    #[test]
    fn declarations_are_consistent() {
        let mut ids = std::collections::HashSet::new();
        for info in CONTROLLERS {
            assert!(
                ids.insert(info.model_identifier.as_ref()),
                "duplicate {}",
                info.model_identifier
            );
            let id = info.model_identifier.as_ref();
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
                assert!(
                    names.insert(v.name.as_ref()),
                    "{id}: duplicate variable {}",
                    v.name
                );
                if let Some(u) = v.unit.as_deref() {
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
            let mut c = info.new.make();
            c.configure(&mut values).unwrap();
            c.initialize(&values);
            c.step(&values, info.default_step).unwrap();
            c.outputs(&mut values);
            assert!(values.iter().all(|x| x.is_finite()), "{id}: {values:?}");
        }
    }

    #[test]
    fn committed_markdown_is_up_to_date() {
        let path = std::path::Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/VARIABLES.md"));
        if let Err(e) = reference::check_committed(path, DOCUMENT, CONTROLLERS) {
            panic!("{e}");
        }
    }

    #[test]
    fn rows_follow_the_declarations_and_the_packaged_starts() {
        let pi = find("pi").unwrap();
        let starts = apply_overrides(pi, &[("Kp".into(), 3.5)]).unwrap();
        let rows = reference::rows(pi, &starts);
        assert_eq!(rows.len(), pi.variables.len());
        let kp = rows.iter().find(|r| r[0] == "Kp").unwrap();
        assert_eq!(
            &kp[1..7],
            ["3", "parameter", "tunable", "exact", "1/m", "3.5"]
        );
        let u = rows.iter().find(|r| r[0] == "u").unwrap();
        // An output has no start value and initial="calculated", as in the XML.
        assert_eq!((u[4].as_str(), u[6].as_str()), ("calculated", ""));
        let r = rows.iter().find(|r| r[0] == "r").unwrap();
        assert_eq!((r[2].as_str(), r[4].as_str()), ("input", ""));
        let limit = rows.iter().find(|r| r[0] == "limit").unwrap();
        assert_eq!(limit[6], "false");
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
                .map(|(i, _)| i.model_identifier.as_ref()),
            Some("pi")
        );
        assert!(apply_overrides(pi, &[("u".into(), 1.0)]).is_err());
        assert!(apply_overrides(pi, &[("nope".into(), 1.0)]).is_err());
        assert!(apply_overrides(pi, &[("limit".into(), 0.5)]).is_err());
    }
}

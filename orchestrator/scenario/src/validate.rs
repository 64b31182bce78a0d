//! The checks serde cannot make on a parsed scenario: positive times, legal and unique names,
//! well-formed signal references, finite numbers. The first problem found is the error, so the
//! sections are checked in the order of the file format's documentation: the name, `[run]`, the
//! components (`[[controller]]`, `[[fmu]]`, `[[component]]`), `[[connection]]`,
//! `[[reference]]`, `[[disturbance]]`, `[plant]`, `[telemetry]`.

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

use cosim_core::system::model::PortRef;

use crate::{
    ComponentSection, ConnectionSection, ControllerSection, DisturbanceSection, FmuSection, HOSTS,
    Hosting, ParameterValue, PlantSection, ReferenceSection, Scenario, ScenarioError,
};

type Result<T = (), E = ScenarioError> = std::result::Result<T, E>;

impl Scenario {
    /// Checks what serde cannot: positive times, legal names, no duplicate signals.
    pub fn validate(&self, path: &Path) -> Result {
        let mut check = Checker {
            path,
            names: BTreeSet::new(),
        };
        check.name_and_run(self)?;
        for (i, c) in self.controllers.iter().enumerate() {
            check.controller(i, c)?;
        }
        for (i, f) in self.fmus.iter().enumerate() {
            check.fmu(i, f)?;
        }
        for (i, c) in self.components.iter().enumerate() {
            check.general_component(i, c)?;
        }
        for (i, c) in self.connections.iter().enumerate() {
            check.connection(i, c)?;
        }
        check.references(&self.references)?;
        for (i, d) in self.disturbances.iter().enumerate() {
            check.disturbance(i, d)?;
        }
        if let Some(p) = &self.plant {
            check.plant("plant", p)?;
        }
        check.telemetry(self)
    }
}

/// The state of one validation: the file (for the messages) and the component names taken so
/// far (they must be unique across `[[controller]]`, `[[fmu]]` and `[[component]]`).
struct Checker<'a> {
    path: &'a Path,
    names: BTreeSet<String>,
}

impl Checker<'_> {
    /// The error for `key = value`, with the fix.
    fn invalid(&self, key: &str, value: String, fix: &str) -> ScenarioError {
        ScenarioError::Invalid {
            path: self.path.to_path_buf(),
            key: key.into(),
            value,
            fix: fix.into(),
        }
    }

    /// The run's name (a folder and a Zenoh key) and `[run]`'s times.
    fn name_and_run(&self, s: &Scenario) -> Result {
        if !valid_name(&s.name) {
            return Err(self.invalid(
                "name",
                format!("{:?}", s.name),
                "use letters, digits, '_' and '-' only (it becomes a folder and a Zenoh key)",
            ));
        }
        if !(s.run.step.is_finite() && s.run.step > 0.0) {
            return Err(self.invalid(
                "run.step",
                s.run.step.to_string(),
                "the communication step must be a positive number of seconds",
            ));
        }
        if !s.run.start_time.is_finite() {
            return Err(self.invalid(
                "run.start_time",
                s.run.start_time.to_string(),
                "must be a number of seconds (default 0)",
            ));
        }
        if !(s.run.stop_time.is_finite() && s.run.stop_time - s.run.start_time >= s.run.step) {
            return Err(self.invalid(
                "run.stop_time",
                s.run.stop_time.to_string(),
                "must be a number of seconds ≥ run.start_time + run.step",
            ));
        }
        Ok(())
    }

    /// What every component of the FMU forms has, at key `at`: a name that is legal and not
    /// yet taken, and a step multiple ≥ 1.
    fn name_and_step(&mut self, at: &str, name: &str, step_multiple: u32) -> Result {
        self.component_name(format!("{at}.name"), name)?;
        if step_multiple == 0 {
            return Err(self.invalid(
                &format!("{at}.step_multiple"),
                "0".into(),
                "a step multiple is a whole number ≥ 1",
            ));
        }
        Ok(())
    }

    /// A component name: legal, not one of the reserved signal prefixes, and unique.
    fn component_name(&mut self, key: String, n: &str) -> Result {
        if !valid_name(n) || ["plant", "ref", "time"].contains(&n) {
            return Err(self.invalid(
                &key,
                format!("{n:?}"),
                "use letters, digits, '_' and '-', not 'plant', 'ref' or 'time'",
            ));
        }
        if !self.names.insert(n.to_string()) {
            return Err(self.invalid(&key, format!("{n:?}"), "component names must be unique"));
        }
        Ok(())
    }

    /// Parameter values are finite: an infinite or NaN start value would reach the FMU.
    fn parameters(&self, at: &str, parameters: &BTreeMap<String, ParameterValue>) -> Result {
        for (var, value) in parameters {
            if matches!(value, ParameterValue::Real(x) if !x.is_finite()) {
                return Err(self.invalid(
                    &format!("{at}.parameters.{var}"),
                    value.to_string(),
                    "parameters must be finite numbers",
                ));
            }
        }
        Ok(())
    }

    /// `[[controller]]` number `i`: besides name, step and parameters, its `outputs` and
    /// `inputs` maps must name ports (the wiring resolves them later, by these spellings).
    fn controller(&mut self, i: usize, c: &ControllerSection) -> Result {
        let at = format!("controller[{i}]");
        self.name_and_step(&at, &c.name, c.step_multiple)?;
        self.hosting(&at, &c.hosting())?;
        for (var, target) in &c.outputs {
            if PortRef::parse(target).is_none() {
                return Err(self.invalid(
                    &format!("{at}.outputs.{var}"),
                    format!("{target:?}"),
                    "an output drives an input: write \"<component>.<input>\", e.g. \"plant.ux\"",
                ));
            }
        }
        for (var, source) in &c.inputs {
            if source != "time" && PortRef::parse(source).is_none() {
                return Err(self.invalid(
                    &format!("{at}.inputs.{var}"),
                    format!("{source:?}"),
                    "an input is fed by a signal: write \"<component>.<output>\", e.g. \"plant.x\"",
                ));
            }
        }
        self.parameters(&at, &c.parameters)
    }

    /// `[[fmu]]` number `i`.
    fn fmu(&mut self, i: usize, f: &FmuSection) -> Result {
        let at = format!("fmu[{i}]");
        self.name_and_step(&at, &f.name, f.step_multiple)?;
        self.hosting(&at, &f.hosting())?;
        self.parameters(&at, &f.parameters)
    }

    /// `host` is one this build knows; the timeout and the snapshot interval are positive.
    fn hosting(&self, at: &str, h: &Hosting) -> Result {
        if !HOSTS.contains(&h.host.as_str()) {
            return Err(self.invalid(
                &format!("{at}.host"),
                format!("{:?}", h.host),
                "write host = \"local\" (in this process) or host = \"process\" (a child \
                 process of its own); remote hosts (`cosim serve`) are not available yet",
            ));
        }
        for (key, value) in [
            ("call_timeout", h.call_timeout),
            ("snapshot_every", h.snapshot_every),
        ] {
            if !(value.is_finite() && value > 0.0) {
                return Err(self.invalid(
                    &format!("{at}.{key}"),
                    value.to_string(),
                    "a positive number of seconds",
                ));
            }
        }
        Ok(())
    }

    /// `[[component]]` number `i`: exactly one of an FMU and a native plant; a native plant
    /// has no FMU parameters and no step multiple (it steps at the base step).
    fn general_component(&mut self, i: usize, c: &ComponentSection) -> Result {
        let at = format!("component[{i}]");
        self.name_and_step(&at, &c.name, c.step_multiple)?;
        self.parameters(&at, &c.parameters)?;
        match (&c.fmu, &c.plant) {
            (Some(_), None) => Ok(()),
            (None, Some(p)) => {
                self.plant(&format!("{at}.plant"), p)?;
                if c.step_multiple != 1 || !c.parameters.is_empty() {
                    return Err(self.invalid(
                        &at,
                        format!("{:?}", c.name),
                        "a native plant takes its perturbations inside `plant = {…}`, and steps at the base step",
                    ));
                }
                Ok(())
            }
            _ => Err(self.invalid(
                &at,
                format!("{:?}", c.name),
                "give exactly one of `fmu = \"….fmu\"` and `plant = { model = \"….xml\" }`",
            )),
        }
    }

    /// `[[connection]]` number `i`: its ends name ports and its transformation is finite.
    fn connection(&self, i: usize, c: &ConnectionSection) -> Result {
        if c.from != "time" && PortRef::parse(&c.from).is_none() {
            return Err(self.invalid(
                &format!("connection[{i}].from"),
                format!("{:?}", c.from),
                "write \"<component>.<output>\" (or \"time\")",
            ));
        }
        if PortRef::parse(&c.to).is_none() {
            return Err(self.invalid(
                &format!("connection[{i}].to"),
                format!("{:?}", c.to),
                "write \"<component>.<input>\"",
            ));
        }
        for (key, v) in [("factor", c.factor), ("offset", c.offset)] {
            if let Some(v) = v
                && !v.is_finite()
            {
                return Err(self.invalid(
                    &format!("connection[{i}].{key}"),
                    v.to_string(),
                    "must be a finite number",
                ));
            }
        }
        Ok(())
    }

    /// `[[reference]]` names: legal and unique among the references (they are the signals
    /// `ref.<name>`, a namespace of their own).
    fn references(&self, references: &[ReferenceSection]) -> Result {
        let mut refs = BTreeSet::new();
        for (i, r) in references.iter().enumerate() {
            if !valid_name(&r.name) || !refs.insert(r.name.clone()) {
                return Err(self.invalid(
                    &format!("reference[{i}].name"),
                    format!("{:?}", r.name),
                    "reference names must be unique and use letters, digits, '_' and '-'",
                ));
            }
        }
        Ok(())
    }

    /// `[[disturbance]]` number `i`: its target names an input.
    fn disturbance(&self, i: usize, d: &DisturbanceSection) -> Result {
        if PortRef::parse(&d.target).is_none() {
            return Err(self.invalid(
                &format!("disturbance[{i}].target"),
                format!("{:?}", d.target),
                "a disturbance is added to an input: write \"<component>.<input>\", e.g. \"plant.ux\"",
            ));
        }
        Ok(())
    }

    /// The perturbations of a plant section at key `at` (`plant`, or a `[[component]]`'s):
    /// factors and values the plant can apply.
    fn plant(&self, at: &str, p: &PlantSection) -> Result {
        for (body, f) in &p.mass_scale {
            if !(f.is_finite() && *f > 0.0) {
                return Err(self.invalid(
                    &format!("{at}.mass_scale.{body}"),
                    f.to_string(),
                    "a mass factor must be a positive number (1.1 = +10 %)",
                ));
            }
        }
        for (actuator, f) in &p.gain_scale {
            if !f.is_finite() {
                return Err(self.invalid(
                    &format!("{at}.gain_scale.{actuator}"),
                    f.to_string(),
                    "a gain factor must be a finite number",
                ));
            }
        }
        for (key, map) in [("friction", &p.friction), ("armature", &p.armature)] {
            for (joint, v) in map {
                if !(v.is_finite() && *v >= 0.0) {
                    return Err(self.invalid(
                        &format!("{at}.{key}.{joint}"),
                        v.to_string(),
                        "give a non-negative number (N or N·m for friction, kg or kg·m² for armature)",
                    ));
                }
            }
        }
        for (i, m) in p.point_mass.iter().enumerate() {
            if !(m.mass.is_finite() && m.mass > 0.0) {
                return Err(self.invalid(
                    &format!("{at}.point_mass[{i}].mass"),
                    m.mass.to_string(),
                    "a point mass must be positive, in kg",
                ));
            }
        }
        Ok(())
    }

    /// `[telemetry] mode`: Zenoh's two session modes this run can open.
    fn telemetry(&self, s: &Scenario) -> Result {
        if s.telemetry.mode != "peer" && s.telemetry.mode != "client" {
            return Err(self.invalid(
                "telemetry.mode",
                format!("{:?}", s.telemetry.mode),
                "use \"peer\" or \"client\"",
            ));
        }
        Ok(())
    }
}

/// A name that can be a folder, a Zenoh key segment and a signal prefix.
pub(crate) fn valid_name(s: &str) -> bool {
    !s.is_empty()
        && s.chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
}

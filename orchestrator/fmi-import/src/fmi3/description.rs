//! An FMI 3.0 modelDescription.xml read into the importer's version-neutral
//! [`ModelDescription`], plus what only the FMI 3 calls need: the C type of every variable
//! ([`Kind`]), since FMI 3 has one Get/Set function per width where FMI 2 had one per base type.
//!
//! The same tolerance as the FMI 2 reader (`model_description`): unknown attributes and child
//! elements are warnings. Mapped: Float64 and Float32 to Real, the eight integer widths to
//! Integer, Boolean, Enumeration (an Int64 in FMI 3), String. Skipped with a warning: Binary
//! ports (the bus carries numbers) and arrays (`<Dimension>`). Refused: clocks, which need
//! event mode, which this importer does not use (every FMU is instantiated with
//! `eventModeUsed = false`). The independent variable (time) is no port and is left out.

use std::collections::HashMap;

use crate::model_description::{
    Causality, ModelDescription, ModelDescriptionError, ScalarVariable, VariableType, child,
    default_experiment, name_and_reference, quoted, required, unknown_children, variable_f64,
    vocabulary,
};

type Result<T, E = ModelDescriptionError> = std::result::Result<T, E>;

/// The C type of an FMI 3 variable: which `fmi3Get/Set<Type>` reads and writes it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Kind {
    Float64,
    Float32,
    Int8,
    UInt8,
    Int16,
    UInt16,
    Int32,
    UInt32,
    Int64,
    UInt64,
    Boolean,
    /// Read and written as Int64.
    Enumeration,
    String,
}

impl Kind {
    fn of(element: &str) -> Option<Self> {
        Some(match element {
            "Float64" => Self::Float64,
            "Float32" => Self::Float32,
            "Int8" => Self::Int8,
            "UInt8" => Self::UInt8,
            "Int16" => Self::Int16,
            "UInt16" => Self::UInt16,
            "Int32" => Self::Int32,
            "UInt32" => Self::UInt32,
            "Int64" => Self::Int64,
            "UInt64" => Self::UInt64,
            "Boolean" => Self::Boolean,
            "Enumeration" => Self::Enumeration,
            "String" => Self::String,
            _ => return None,
        })
    }
}

/// The kinds by value reference (unique across an FMI 3 FMU's variables).
pub type Kinds = HashMap<u32, Kind>;

/// The child elements of `<fmiModelDescription>` in FMI 3.0.
const ROOT_CHILDREN: &[&str] = &[
    "ModelExchange",
    "CoSimulation",
    "ScheduledExecution",
    "UnitDefinitions",
    "TypeDefinitions",
    "LogCategories",
    "DefaultExperiment",
    "ModelVariables",
    "ModelStructure",
    "Annotations",
];

/// The attributes FMI 3.0 defines on a variable element (any type).
const VARIABLE_ATTRIBUTES: &[&str] = &[
    "name",
    "valueReference",
    "description",
    "causality",
    "variability",
    "canHandleMultipleSetPerTimeInstant",
    "intermediateUpdate",
    "previous",
    "clocks",
    "declaredType",
    "initial",
    "quantity",
    "unit",
    "displayUnit",
    "relativeQuantity",
    "unbounded",
    "min",
    "max",
    "nominal",
    "start",
    "derivative",
    "reinit",
    "mimeType",
    "maxSize",
];

/// Parses an FMI 3.0 description (the root's `fmiVersion` starts with "3.").
pub fn parse(xml: &str) -> Result<(ModelDescription, Kinds)> {
    let doc = roxmltree::Document::parse(xml).map_err(ModelDescriptionError::NotXml)?;
    let root = doc.root_element();
    if root.tag_name().name() != "fmiModelDescription" {
        return Err(ModelDescriptionError::NotModelDescription);
    }
    let fmi_version = required(&root, "fmiVersion")?.to_string();
    let cs = child(&root, "CoSimulation").ok_or(ModelDescriptionError::NotCoSimulation)?;
    let mut warnings: Vec<String> = unknown_children(&root, ROOT_CHILDREN, "3.0")
        .into_iter()
        .collect();
    let mut read = Read::default();
    if let Some(list) = child(&root, "ModelVariables") {
        for node in list.children().filter(|n| n.is_element()) {
            read.variable(&node)?;
        }
    }
    read.warn(&mut warnings);
    let output_dependencies = read.dependencies(&root)?;
    let default_experiment = default_experiment(&root)?;
    let flag = |name: &str| cs.attribute(name) == Some("true");
    let md = ModelDescription {
        output_dependencies,
        fmi_version,
        model_name: required(&root, "modelName")?.to_string(),
        guid: required(&root, "instantiationToken")?.to_string(),
        model_identifier: required(&cs, "modelIdentifier")?.to_string(),
        can_handle_variable_step: flag("canHandleVariableCommunicationStepSize"),
        instantiate_once: flag("canBeInstantiatedOnlyOncePerProcess"),
        can_get_and_set_state: flag("canGetAndSetFMUState"),
        can_serialize_state: flag("canSerializeFMUState"),
        variables: read.variables,
        default_experiment,
        warnings,
    };
    Ok((md, read.kinds))
}

/// The variables as they are read, with what is skipped, for the warnings.
#[derive(Default)]
struct Read {
    variables: Vec<ScalarVariable>,
    kinds: Kinds,
    /// Every value reference seen, with its variable's name (FMI 3: unique across the FMU).
    names: HashMap<u32, String>,
    binaries: Vec<String>,
    arrays: Vec<String>,
    odd_attributes: Vec<(String, Vec<String>)>,
}

impl Read {
    fn variable(&mut self, node: &roxmltree::Node<'_, '_>) -> Result<()> {
        let element = node.tag_name().name();
        let index = self.names.len() + 1;
        let (name, value_reference) = name_and_reference(node, index)?;
        if let Some(first) = self.names.insert(value_reference, name.clone()) {
            return Err(ModelDescriptionError::SharedValueReference {
                first,
                second: name,
                base_type: "FMI 3.0 (references are unique across all variables)",
                value_reference,
            });
        }
        for a in node.attributes() {
            if !VARIABLE_ATTRIBUTES.contains(&a.name()) {
                match self.odd_attributes.iter_mut().find(|(n, _)| n == a.name()) {
                    Some((_, vars)) => vars.push(name.clone()),
                    None => self
                        .odd_attributes
                        .push((a.name().into(), vec![name.clone()])),
                }
            }
        }
        if element == "Clock" || node.attribute("clocks").is_some() {
            return Err(ModelDescriptionError::Clocked { variable: name });
        }
        let causality = match node.attribute("causality") {
            // Time: the engine's clock, not a port.
            Some("independent") => return Ok(()),
            Some("structuralParameter") => Causality::Parameter,
            _ => vocabulary(node, "causality", &name)?,
        };
        if element == "Binary" {
            if matches!(causality, Causality::Input | Causality::Output) {
                self.binaries.push(name);
            }
            return Ok(());
        }
        if node.children().any(|n| n.has_tag_name("Dimension")) {
            self.arrays.push(name);
            return Ok(());
        }
        let kind = Kind::of(element).ok_or_else(|| ModelDescriptionError::UnknownType {
            variable: name.clone(),
            element: element.into(),
        })?;
        let integer_start = || -> Result<Option<i64>> {
            node.attribute("start")
                .map(|s| {
                    s.trim()
                        .parse()
                        .map_err(|_| ModelDescriptionError::NotAnInteger {
                            variable: name.clone(),
                            value: s.into(),
                        })
                })
                .transpose()
        };
        let neutral = match kind {
            Kind::Float64 | Kind::Float32 => VariableType::Real {
                unit: node.attribute("unit").map(str::to_string),
                start: variable_f64(node, "start", &name)?,
                min: variable_f64(node, "min", &name)?,
                max: variable_f64(node, "max", &name)?,
            },
            Kind::Boolean => VariableType::Boolean {
                start: node.attribute("start").map(|s| s == "true" || s == "1"),
            },
            Kind::Enumeration => VariableType::Enumeration,
            Kind::String => VariableType::String {
                start: child(node, "Start")
                    .and_then(|s| s.attribute("value"))
                    .map(str::to_string),
            },
            _ => VariableType::Integer {
                start: integer_start()?,
            },
        };
        let variability = vocabulary(node, "variability", &name)?;
        self.kinds.insert(value_reference, kind);
        self.variables.push(ScalarVariable {
            name,
            value_reference,
            causality,
            variability,
            description: node
                .attribute("description")
                .unwrap_or_default()
                .to_string(),
            kind: neutral,
        });
        Ok(())
    }

    fn warn(&self, warnings: &mut Vec<String>) {
        for (attr, vars) in &self.odd_attributes {
            warnings.push(format!(
                "variable attribute '{attr}' is not FMI 3.0 (on {}); ignored",
                quoted(vars)
            ));
        }
        if !self.binaries.is_empty() {
            warnings.push(format!(
                "Binary ports {} are skipped: connections carry numbers, not bytes",
                quoted(&self.binaries)
            ));
        }
        if !self.arrays.is_empty() {
            warnings.push(format!(
                "array variables {} are skipped: this importer reads scalars only",
                quoted(&self.arrays)
            ));
        }
    }

    /// `<ModelStructure><Output valueReference dependencies>`, by value reference, as indices
    /// into the variables. Dependencies on skipped variables (time, arrays) are dropped.
    fn dependencies(
        &self,
        root: &roxmltree::Node<'_, '_>,
    ) -> Result<Vec<(usize, Option<Vec<usize>>)>> {
        let index: HashMap<u32, usize> = self
            .variables
            .iter()
            .enumerate()
            .map(|(i, v)| (v.value_reference, i))
            .collect();
        let vr = |text: &str| -> Result<u32> {
            text.parse::<u32>()
                .ok()
                .filter(|r| self.names.contains_key(r))
                .ok_or_else(|| ModelDescriptionError::BadOutputReference {
                    value_reference: text.into(),
                })
        };
        let mut out = Vec::new();
        let Some(ms) = child(root, "ModelStructure") else {
            return Ok(out);
        };
        for o in ms.children().filter(|n| n.has_tag_name("Output")) {
            let Some(&output) = index.get(&vr(required(&o, "valueReference")?)?) else {
                continue;
            };
            let deps = o
                .attribute("dependencies")
                .map(|d| {
                    d.split_whitespace()
                        .map(|t| vr(t).map(|r| index.get(&r).copied()))
                        .collect::<Result<Vec<_>>>()
                        .map(|v| v.into_iter().flatten().collect())
                })
                .transpose()?;
            out.push((output, deps));
        }
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn xml(variables: &str, structure: &str) -> String {
        format!(
            r#"<fmiModelDescription fmiVersion="3.0" modelName="m" instantiationToken="{{t}}">
  <CoSimulation modelIdentifier="m" canGetAndSetFMUState="true" canSerializeFMUstate="true"/>
  <ModelVariables>
    <Float64 name="time" valueReference="0" causality="independent" variability="continuous"/>
    {variables}
  </ModelVariables>
  <ModelStructure>{structure}</ModelStructure>
</fmiModelDescription>"#
        )
    }

    #[test]
    fn every_scalar_type_maps_to_a_neutral_one_with_its_c_type() {
        let (md, kinds) = parse(&xml(
            r#"<Float32 name="f" valueReference="1" causality="input" start="0.5" unit="m"/>
               <UInt16 name="n" valueReference="2" causality="output" variability="discrete"/>
               <Enumeration name="e" declaredType="E" valueReference="3" causality="output" variability="discrete"/>
               <Boolean name="b" valueReference="4" causality="parameter" variability="fixed" start="true"/>
               <String name="s" valueReference="5" causality="parameter" variability="fixed"><Start value="hi"/></String>"#,
            r#"<Output valueReference="2" dependencies="1"/><Output valueReference="3" dependencies=""/>"#,
        ))
        .unwrap();
        assert_eq!(md.fmi_version, "3.0");
        assert_eq!(md.guid, "{t}");
        let names: Vec<&str> = md.variables.iter().map(|v| v.name.as_str()).collect();
        assert_eq!(names, ["f", "n", "e", "b", "s"], "time is no port");
        assert_eq!(md.variables[0].unit(), "m");
        assert_eq!(
            md.variables[4].kind,
            VariableType::String {
                start: Some("hi".into())
            }
        );
        assert_eq!(kinds[&1], Kind::Float32);
        assert_eq!(kinds[&2], Kind::UInt16);
        assert_eq!(kinds[&3], Kind::Enumeration);
        assert_eq!(md.dependencies_of("n"), Some(vec!["f"]));
        assert_eq!(md.dependencies_of("e"), Some(vec![]));
        // The FMI 3 spelling is read; the FMI 2 spelling of the other flag is not FMI 3.
        assert!(md.can_get_and_set_state && !md.can_serialize_state);
        assert!(md.warnings.is_empty(), "{:?}", md.warnings);
    }

    #[test]
    fn binaries_and_arrays_are_skipped_with_a_warning_and_odd_attributes_warned() {
        let (md, _) = parse(&xml(
            r#"<Binary name="blob" valueReference="1" causality="output"/>
               <Float64 name="v" valueReference="2" causality="output"><Dimension start="3"/></Float64>
               <Float64 name="w" valueReference="3" causality="output" vendorFlag="1"/>"#,
            "",
        ))
        .unwrap();
        assert_eq!(md.variables.len(), 1);
        let all = md.warnings.join("\n");
        assert!(all.contains("Binary ports 'blob' are skipped"), "{all}");
        assert!(all.contains("array variables 'v' are skipped"), "{all}");
        assert!(
            all.contains("'vendorFlag' is not FMI 3.0 (on 'w')"),
            "{all}"
        );
    }

    #[test]
    fn clocks_are_refused_naming_event_mode() {
        let err = parse(&xml(
            r#"<Clock name="tick" valueReference="1" causality="input" intervalVariability="triggered"/>"#,
            "",
        ))
        .unwrap_err()
        .to_string();
        assert!(
            err.contains("'tick'") && err.contains("event mode"),
            "{err}"
        );
    }

    #[test]
    fn a_value_reference_used_twice_is_an_error_naming_both() {
        let err = parse(&xml(
            r#"<Float64 name="a" valueReference="1" causality="output"/>
               <Int32 name="b" valueReference="1" causality="output"/>"#,
            "",
        ))
        .unwrap_err()
        .to_string();
        assert!(err.contains("'a' and 'b'") && err.contains("1"), "{err}");
    }

    #[test]
    fn the_version_is_told_before_the_parse() {
        assert!(crate::model_description::is_fmi3(&xml("", "")));
        let fmi2 = xml("", "").replace("fmiVersion=\"3.0\"", "fmiVersion=\"2.0\"");
        assert!(!crate::model_description::is_fmi3(&fmi2));
    }
}

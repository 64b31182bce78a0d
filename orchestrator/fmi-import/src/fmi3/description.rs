//! An FMI 3.0 modelDescription.xml read into the importer's version-neutral
//! [`ModelDescription`], plus what only the FMI 3 calls need: the C type of every variable
//! ([`Kind`]), since FMI 3 has one Get/Set function per width where FMI 2 had one per base type.
//!
//! The same tolerance as the FMI 2 reader (`model_description`): unknown attributes and child
//! elements are warnings. Mapped: Float64 and Float32 to Real, the eight integer widths to
//! Integer, Boolean, Enumeration (an Int64 in FMI 3), String. Arrays whose sizes are numbers or
//! structural parameters (fixed at their start values) become one port per element in
//! row-major order (the order of `fmi3Get/Set`), named `name[i]`, `name[i][j]`, 1-based as in
//! the standard's structured naming convention (§2.4.7.5.1 FMI 3.0, §2.2.9 FMI 2.0), which
//! writes a matrix element `name[i,j]`: a comma would split the column of a CSV header and the
//! `a=1,b=2` lists of the command line, so the indices are bracketed one by one (as C and
//! Modelica's `name[i][j]` allow too). FMPy numbers from 0 (`numpy.ndindex`); SSP 1.0 has no
//! element syntax.
//! Skipped with a warning: Binary ports (the bus carries numbers). Refused: clocks, which need
//! event mode, which this importer does not use (every FMU is instantiated with
//! `eventModeUsed = false`). The independent variable (time) is no port and is left out.

use std::collections::HashMap;

use crate::model_description::{
    Causality, ModelDescription, ModelDescriptionError, ScalarVariable, VariableType, child,
    default_experiment, name_and_reference, parse_xml, quoted, required, unknown_children,
    variable_f64, vocabulary,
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

/// Where a port's value lives in the FMU: the C type, the FMU's own valueReference and, for an
/// element of an array, its place in the row-major order of the array's `len` values.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Slot {
    pub kind: Kind,
    pub vr: u32,
    pub element: Option<Element>,
}

/// The position of an array element among the array's values.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Element {
    pub index: usize,
    pub len: usize,
}

/// The slots by port value reference. A scalar's port reference is its own; an array element's
/// is a number after every reference of the FMU (the neutral description needs one per port).
pub type Kinds = HashMap<u32, Slot>;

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
    let doc = parse_xml(xml)?;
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
        let nodes: Vec<_> = list.children().filter(|n| n.is_element()).collect();
        read.prepare(&nodes);
        for node in &nodes {
            read.variable(node).map_err(|e| at_line(&doc, node, e))?;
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

/// `error` of variable element `node`, with the element and its line.
fn at_line(
    doc: &roxmltree::Document<'_>,
    node: &roxmltree::Node<'_, '_>,
    error: ModelDescriptionError,
) -> ModelDescriptionError {
    ModelDescriptionError::AtLine {
        line: doc.text_pos_at(node.range().start).row,
        element: node.tag_name().name().into(),
        problem: Box::new(error),
    }
}

/// The variables as they are read, with what is skipped, for the warnings.
#[derive(Default)]
struct Read {
    variables: Vec<ScalarVariable>,
    kinds: Kinds,
    /// Every value reference seen, with its variable's name (FMI 3: unique across the FMU).
    names: HashMap<u32, String>,
    /// The ports of each variable by its valueReference (an array: one per element).
    ports: HashMap<u32, Vec<usize>>,
    /// The start values of every variable, by reference: a `<Dimension valueReference>`
    /// takes its structural parameter's.
    starts: HashMap<u32, String>,
    /// The structural parameters a `<Dimension>` refers to: fixed at their start values.
    dimension_parameters: Vec<u32>,
    /// The next port reference for an array element.
    next_element_reference: u32,
    binaries: Vec<String>,
    odd_attributes: Vec<(String, Vec<String>)>,
}

impl Read {
    /// What the variables need from each other before they are read: the start values (for
    /// dimensions), and the first reference free for array elements.
    fn prepare(&mut self, nodes: &[roxmltree::Node<'_, '_>]) {
        let mut last = 0u32;
        for node in nodes {
            let Some(vr) = node
                .attribute("valueReference")
                .and_then(|v| v.parse::<u32>().ok())
            else {
                continue;
            };
            last = last.max(vr);
            if let Some(start) = node.attribute("start") {
                self.starts.insert(vr, start.to_string());
            }
            for d in node.children().filter(|n| n.has_tag_name("Dimension")) {
                if let Some(r) = d.attribute("valueReference").and_then(|v| v.parse().ok()) {
                    self.dimension_parameters.push(r);
                }
            }
        }
        self.next_element_reference = last.saturating_add(1);
    }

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
            // Fixed at its start value: the array sizes depend on it (no Configuration Mode).
            Some("structuralParameter") if self.dimension_parameters.contains(&value_reference) => {
                Causality::CalculatedParameter
            }
            Some("structuralParameter") => Causality::Parameter,
            _ => vocabulary(node, "causality", &name)?,
        };
        if element == "Binary" {
            if matches!(causality, Causality::Input | Causality::Output) {
                self.binaries.push(name);
            }
            return Ok(());
        }
        let kind = Kind::of(element).ok_or_else(|| ModelDescriptionError::UnknownType {
            variable: name.clone(),
            element: element.into(),
        })?;
        let variability = vocabulary(node, "variability", &name)?;
        let dimensions = self.dimensions(node, &name)?;
        let len: usize = dimensions.iter().product();
        let starts = self.element_starts(node, kind, &name, len)?;
        let mut ports = Vec::with_capacity(len);
        for (i, start) in starts.into_iter().enumerate() {
            let (port_name, port, element) = if dimensions.is_empty() {
                (name.clone(), value_reference, None)
            } else {
                let r = self.next_element_reference;
                self.next_element_reference =
                    r.checked_add(1)
                        .ok_or_else(|| ModelDescriptionError::TooManyElements {
                            variable: name.clone(),
                        })?;
                (
                    format!("{name}{}", row_major_index(&dimensions, i)),
                    r,
                    Some(Element { index: i, len }),
                )
            };
            let neutral = neutral_type(node, kind, &port_name, start.as_deref())?;
            self.kinds.insert(
                port,
                Slot {
                    kind,
                    vr: value_reference,
                    element,
                },
            );
            ports.push(self.variables.len());
            self.variables.push(ScalarVariable {
                name: port_name,
                value_reference: port,
                causality,
                variability,
                description: node
                    .attribute("description")
                    .unwrap_or_default()
                    .to_string(),
                kind: neutral,
            });
        }
        self.ports.insert(value_reference, ports);
        Ok(())
    }

    /// The sizes of `<Dimension start>` or `<Dimension valueReference>` (a structural
    /// parameter, at its start value); none for a scalar.
    fn dimensions(&self, node: &roxmltree::Node<'_, '_>, name: &str) -> Result<Vec<usize>> {
        node.children()
            .filter(|n| n.has_tag_name("Dimension"))
            .map(|d| {
                let text = match (d.attribute("start"), d.attribute("valueReference")) {
                    (Some(s), _) => s.to_string(),
                    (None, Some(r)) => r
                        .parse::<u32>()
                        .ok()
                        .and_then(|r| self.starts.get(&r))
                        .cloned()
                        .ok_or_else(|| ModelDescriptionError::BadDimension {
                            variable: name.into(),
                            problem: format!(
                                "valueReference=\"{r}\" names no variable with a start value"
                            ),
                        })?,
                    (None, None) => {
                        return Err(ModelDescriptionError::BadDimension {
                            variable: name.into(),
                            problem: "has neither start nor valueReference".into(),
                        });
                    }
                };
                text.trim()
                    .parse::<usize>()
                    .ok()
                    .filter(|&n| n > 0)
                    .ok_or_else(|| ModelDescriptionError::BadDimension {
                        variable: name.into(),
                        problem: format!("size \"{text}\" is not a positive integer"),
                    })
            })
            .collect()
    }

    /// Each element's start text: a scalar's `start` (or `<Start value>` for a String), an
    /// array's whitespace-separated list (one value for all, or one per element).
    fn element_starts(
        &self,
        node: &roxmltree::Node<'_, '_>,
        kind: Kind,
        name: &str,
        len: usize,
    ) -> Result<Vec<Option<String>>> {
        let start = match kind {
            Kind::String => child(node, "Start")
                .and_then(|s| s.attribute("value"))
                .map(str::to_string),
            _ => node.attribute("start").map(str::to_string),
        };
        let has_dimension = node.children().any(|n| n.has_tag_name("Dimension"));
        Ok(match start {
            None => vec![None; len],
            Some(s) if !has_dimension => vec![Some(s)],
            Some(s) => {
                let items: Vec<&str> = s.split_whitespace().collect();
                match items.len() {
                    1 => vec![Some(items[0].to_string()); len],
                    n if n == len => items.into_iter().map(|i| Some(i.to_string())).collect(),
                    n => {
                        return Err(ModelDescriptionError::BadDimension {
                            variable: name.into(),
                            problem: format!("start has {n} values for {len} elements"),
                        });
                    }
                }
            }
        })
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
    }

    /// `<ModelStructure><Output valueReference dependencies>`, by value reference, as indices
    /// into the variables (an array: each of its elements). Dependencies on variables that are
    /// no port (time, Binary) are dropped.
    fn dependencies(
        &self,
        root: &roxmltree::Node<'_, '_>,
    ) -> Result<Vec<(usize, Option<Vec<usize>>)>> {
        let none = Vec::new();
        let vr = |text: &str| -> Result<&Vec<usize>> {
            text.parse::<u32>()
                .ok()
                .filter(|r| self.names.contains_key(r))
                .map(|r| self.ports.get(&r).unwrap_or(&none))
                .ok_or_else(|| ModelDescriptionError::BadOutputReference {
                    value_reference: text.into(),
                })
        };
        let mut out = Vec::new();
        let Some(ms) = child(root, "ModelStructure") else {
            return Ok(out);
        };
        for o in ms.children().filter(|n| n.has_tag_name("Output")) {
            let outputs = vr(required(&o, "valueReference")?)?;
            let deps = o
                .attribute("dependencies")
                .map(|d| {
                    d.split_whitespace()
                        .map(|t| vr(t).cloned())
                        .collect::<Result<Vec<_>>>()
                        .map(|v| v.into_iter().flatten().collect::<Vec<_>>())
                })
                .transpose()?;
            out.extend(outputs.iter().map(|&output| (output, deps.clone())));
        }
        Ok(out)
    }
}

/// The index of element `i` (row-major, 1-based): "[3]" or "[2][1]".
fn row_major_index(dimensions: &[usize], mut i: usize) -> String {
    let mut index = vec![0; dimensions.len()];
    for (k, &d) in dimensions.iter().enumerate().rev() {
        index[k] = i % d + 1;
        i /= d;
    }
    index.iter().map(|k| format!("[{k}]")).collect()
}

/// The neutral type of one port of `kind` with the start text `start`.
fn neutral_type(
    node: &roxmltree::Node<'_, '_>,
    kind: Kind,
    name: &str,
    start: Option<&str>,
) -> Result<VariableType> {
    let number = |s: &str| -> Result<f64> {
        s.trim()
            .parse::<f64>()
            .map_err(|_| ModelDescriptionError::InVariable {
                variable: name.into(),
                problem: Box::new(ModelDescriptionError::NotANumber {
                    element: node.tag_name().name().into(),
                    attribute: "start".into(),
                    value: s.into(),
                }),
            })
    };
    Ok(match kind {
        Kind::Float64 | Kind::Float32 => VariableType::Real {
            unit: node.attribute("unit").map(str::to_string),
            start: start.map(number).transpose()?,
            min: variable_f64(node, "min", name)?,
            max: variable_f64(node, "max", name)?,
        },
        Kind::Boolean => VariableType::Boolean {
            start: start.map(|s| s == "true" || s == "1"),
        },
        Kind::Enumeration => VariableType::Enumeration,
        Kind::String => VariableType::String {
            start: start.map(str::to_string),
        },
        _ => VariableType::Integer {
            start: start
                .map(|s| {
                    s.trim()
                        .parse()
                        .map_err(|_| ModelDescriptionError::NotAnInteger {
                            variable: name.into(),
                            value: s.into(),
                        })
                })
                .transpose()?,
        },
    })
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

    /// The error of parsing `variables`.
    fn error_of(variables: &str) -> String {
        parse(&xml(variables, "")).unwrap_err().to_string()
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
        assert_eq!(kinds[&1].kind, Kind::Float32);
        assert_eq!(kinds[&2].kind, Kind::UInt16);
        assert_eq!(kinds[&3].kind, Kind::Enumeration);
        assert_eq!(md.dependencies_of("n"), Some(vec!["f"]));
        assert_eq!(md.dependencies_of("e"), Some(vec![]));
        // The FMI 3 spelling is read; the FMI 2 spelling of the other flag is not FMI 3.
        assert!(md.can_get_and_set_state && !md.can_serialize_state);
        assert!(md.warnings.is_empty(), "{:?}", md.warnings);
    }

    #[test]
    fn binaries_are_skipped_with_a_warning_and_odd_attributes_warned() {
        let (md, _) = parse(&xml(
            r#"<Binary name="blob" valueReference="1" causality="output"/>
               <Float64 name="w" valueReference="3" causality="output" vendorFlag="1"/>"#,
            "",
        ))
        .unwrap();
        assert_eq!(md.variables.len(), 1);
        let all = md.warnings.join("\n");
        assert!(all.contains("Binary ports 'blob' are skipped"), "{all}");
        assert!(
            all.contains("'vendorFlag' is not FMI 3.0 (on 'w')"),
            "{all}"
        );
    }

    #[test]
    fn arrays_become_one_port_per_element_in_row_major_order() {
        let (md, kinds) = parse(&xml(
            r#"<UInt64 name="n" valueReference="1" causality="structuralParameter" variability="fixed" start="2"/>
               <Float64 name="u" valueReference="2" causality="input" start="1 2 3"><Dimension start="3"/></Float64>
               <Int32 name="m" valueReference="3" causality="output" variability="discrete">
                 <Dimension valueReference="1"/><Dimension start="3"/></Int32>
               <Float64 name="k" valueReference="4" causality="parameter" variability="fixed" start="0.5"><Dimension start="2"/></Float64>"#,
            r#"<Output valueReference="3" dependencies="2"/>"#,
        ))
        .unwrap();
        let names: Vec<&str> = md.variables.iter().map(|v| v.name.as_str()).collect();
        assert_eq!(
            names,
            [
                "n", "u[1]", "u[2]", "u[3]", "m[1][1]", "m[1][2]", "m[1][3]", "m[2][1]", "m[2][2]",
                "m[2][3]", "k[1]", "k[2]"
            ]
        );
        // The size parameter is fixed at its start value: not settable.
        assert_eq!(md.variables[0].causality, Causality::CalculatedParameter);
        assert_eq!(
            md.variable("u[2]").unwrap().kind,
            VariableType::Real {
                unit: None,
                start: Some(2.0),
                min: None,
                max: None
            }
        );
        assert!(matches!(
            md.variable("k[2]").unwrap().kind,
            VariableType::Real {
                start: Some(0.5),
                ..
            }
        ));
        let m21 = md.variable("m[2][1]").unwrap().value_reference;
        assert!(m21 > 4, "element references come after the FMU's own");
        assert_eq!(
            kinds[&m21],
            Slot {
                kind: Kind::Int32,
                vr: 3,
                element: Some(Element { index: 3, len: 6 })
            }
        );
        assert_eq!(
            md.dependencies_of("m[2][3]"),
            Some(vec!["u[1]", "u[2]", "u[3]"])
        );
        assert!(md.warnings.is_empty(), "{:?}", md.warnings);
    }

    #[test]
    fn a_dimension_without_a_size_names_the_array_and_its_line() {
        let err = error_of(
            r#"<Float64 name="v" valueReference="1" causality="output"><Dimension valueReference="9"/></Float64>"#,
        );
        assert!(
            err.contains("line 5, <Float64>") && err.contains("'v'") && err.contains("\"9\""),
            "{err}"
        );
    }

    #[test]
    fn a_truncated_description_names_the_open_element_and_its_line() {
        let full = xml(
            r#"<Float64 name="v" valueReference="1" causality="output"/>"#,
            "",
        );
        let cut = &full[..full.find("<ModelStructure>").unwrap()];
        let err = parse(cut).unwrap_err().to_string();
        assert!(
            err.contains("not well-formed XML at line 7")
                && err.contains("inside <fmiModelDescription> opened at line 1"),
            "{err}"
        );
        let cut = &full[..full.find("name=\"v\"").unwrap()];
        let err = parse(cut).unwrap_err().to_string();
        assert!(err.contains("inside <Float64> opened at line 5"), "{err}");
    }

    #[test]
    fn a_mismatched_close_tag_names_both_elements_and_the_line() {
        let bad = xml(
            r#"<Float64 name="v" valueReference="1" causality="output"/>"#,
            "",
        )
        .replace("</ModelVariables>", "</ModelVariable>");
        let err = parse(&bad).unwrap_err().to_string();
        assert!(
            err.contains("line 6")
                && err.contains("ModelVariables")
                && err.contains("ModelVariable'"),
            "{err}"
        );
        assert!(
            err.contains("inside <ModelVariables> opened at line 3"),
            "{err}"
        );
    }

    #[test]
    fn an_error_in_a_variable_names_its_element_and_line() {
        let err = error_of(
            r#"<Float64 name="a" valueReference="1" causality="output"/>
    <Int32 name="b" valueReference="2" causality="sideways"/>"#,
        );
        assert!(
            err.contains("line 6, <Int32>") && err.contains("sideways"),
            "{err}"
        );
    }

    #[test]
    fn clocks_are_refused_naming_event_mode() {
        let err = error_of(
            r#"<Clock name="tick" valueReference="1" causality="input" intervalVariability="triggered"/>"#,
        );
        assert!(
            err.contains("'tick'") && err.contains("event mode"),
            "{err}"
        );
    }

    #[test]
    fn a_value_reference_used_twice_is_an_error_naming_both() {
        let err = error_of(
            r#"<Float64 name="a" valueReference="1" causality="output"/>
               <Int32 name="b" valueReference="1" causality="output"/>"#,
        );
        assert!(err.contains("'a' and 'b'") && err.contains("1"), "{err}");
    }

    #[test]
    fn the_version_is_told_before_the_parse() {
        assert!(crate::model_description::is_fmi3(&xml("", "")));
        let fmi2 = xml("", "").replace("fmiVersion=\"3.0\"", "fmiVersion=\"2.0\"");
        assert!(!crate::model_description::is_fmi3(&fmi2));
    }
}

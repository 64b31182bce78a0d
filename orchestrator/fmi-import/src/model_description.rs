//! The parts of an FMI 2.0 modelDescription.xml the importer uses.
//!
//! Tolerance: real-world FMUs bend the standard, and FMPy and libcosim run them. A deviation the
//! importer can run through correctly is recorded in [`ModelDescription::warnings`] (one line per
//! deviation, naming it and what is assumed; `Fmu::load` prints them), and is not an error:
//!
//! - an input or parameter without a start value (FMI 2.0 requires one): the FMU's own initial
//!   value applies until something sets it;
//! - attributes on `<ScalarVariable>` that FMI 2.0 does not define: ignored;
//! - child elements of `<fmiModelDescription>` that FMI 2.0 does not define: ignored
//!   (`<VendorAnnotations>` is standard and needs no warning);
//! - no `<ModelStructure>` (required): every output is taken to depend on every input, which is
//!   also what an `<Unknown>` without `dependencies` means.
//!
//! Errors remain where running would be wrong or impossible: not XML, another root element, not
//! FMI 2.0, no `<CoSimulation>`, a variable without name or valueReference, an unknown causality,
//! variability or type, a number that is not one, an index in `<ModelStructure>` that names no
//! variable, and two settable variables (inputs, parameters) of the same base type sharing a
//! valueReference (setting one would overwrite the other). The same valueReference on variables
//! of different base types is legal in FMI 2.0 (a reference is unique per base type), and so are
//! aliases of the same type as long as at most one of them is settable.

use fmi2_abi::XmlName;
pub use fmi2_abi::{Causality, Variability};

/// Why a modelDescription.xml cannot be used: each variant names the element, attribute or
/// variable at fault and carries the offending text.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ModelDescriptionError {
    /// Not well-formed XML: what the parser says, where, and the element left open there (a
    /// truncated file ends inside one).
    #[error("modelDescription.xml is not well-formed XML at line {line}, column {column}{}: {problem}",
        .open.as_ref().map(|(e, l)| format!(", inside <{e}> opened at line {l}")).unwrap_or_default())]
    NotXml {
        problem: String,
        line: u32,
        column: u32,
        open: Option<(String, u32)>,
    },
    /// A problem in one element, with the element and its line.
    #[error("modelDescription.xml line {line}, <{element}>: {problem}")]
    AtLine {
        line: u32,
        element: String,
        problem: Box<ModelDescriptionError>,
    },
    #[error("modelDescription.xml: the root element is not <fmiModelDescription>")]
    NotModelDescription,
    #[error("fmiVersion is \"{version}\"; only FMI 2.0 and 3.0 FMUs are supported")]
    NotFmi2 { version: String },
    #[error("is not a Co-Simulation FMU (no <CoSimulation> element); only FMI 2.0 CS is supported")]
    NotCoSimulation,
    #[error("<{element}> lacks the required attribute '{attribute}'")]
    MissingAttribute { element: String, attribute: String },
    #[error("<{element}> attribute {attribute}=\"{value}\" is not a number")]
    NotANumber {
        element: String,
        attribute: String,
        value: String,
    },
    #[error("<ScalarVariable> {index} (1-based) lacks the required attribute 'name'")]
    NamelessVariable { index: usize },
    #[error("variable '{variable}': valueReference=\"{value}\" is not an unsigned integer")]
    BadValueReference { variable: String, value: String },
    #[error("variable '{variable}': unknown {attribute} \"{value}\"")]
    UnknownValue {
        variable: String,
        attribute: String,
        value: String,
    },
    #[error("variable '{variable}' has no type element (<Real>, <Integer> …)")]
    NoTypeElement { variable: String },
    #[error("variable '{variable}': unknown type element <{element}>")]
    UnknownType { variable: String, element: String },
    #[error("variable '{variable}': <Integer> attribute start=\"{value}\" is not an integer")]
    NotAnInteger { variable: String, value: String },
    /// An attribute error of a variable's type element, prefixed with the variable.
    #[error("variable '{variable}': {problem}")]
    InVariable {
        variable: String,
        problem: Box<ModelDescriptionError>,
    },
    #[error(
        "variables '{first}' and '{second}' are both settable and share the {base_type} \
         valueReference {value_reference}; setting one would overwrite the other"
    )]
    SharedValueReference {
        first: String,
        second: String,
        base_type: &'static str,
        value_reference: u32,
    },
    #[error("<ModelStructure>: index \"{index}\" names no ScalarVariable")]
    BadIndex { index: String },
    #[error("<ModelStructure>: <Output valueReference=\"{value_reference}\"> names no variable")]
    BadOutputReference { value_reference: String },
    #[error(
        "variable '{variable}' is or uses a clock, and clocks need event mode, which cosim does \
         not use yet (it instantiates FMI 3 FMUs with eventModeUsed = false): this FMU cannot \
         run here; one without clocks, or its FMI 2 version, can"
    )]
    Clocked { variable: String },
    #[error("array variable '{variable}': <Dimension> {problem}")]
    BadDimension { variable: String, problem: String },
    #[error("array variable '{variable}' has more elements than value references can number")]
    TooManyElements { variable: String },
    #[error("the FMU has no parameter '{name}' (its parameters: {})", .parameters.join(", "))]
    NoParameter {
        name: String,
        parameters: Vec<String>,
    },
}

type Result<T, E = ModelDescriptionError> = std::result::Result<T, E>;

/// The type of a scalar variable and its type-specific attributes.
#[derive(Debug, Clone, PartialEq)]
pub enum VariableType {
    Real {
        unit: Option<String>,
        start: Option<f64>,
        min: Option<f64>,
        max: Option<f64>,
    },
    Integer {
        start: Option<i64>,
    },
    Boolean {
        start: Option<bool>,
    },
    String {
        start: Option<String>,
    },
    Enumeration,
}

#[derive(Debug, Clone, PartialEq)]
pub struct ScalarVariable {
    pub name: String,
    pub value_reference: u32,
    pub causality: Causality,
    pub variability: Variability,
    pub description: String,
    pub kind: VariableType,
}

impl ScalarVariable {
    /// The unit of a Real variable ("" when none is declared, or for other types).
    pub fn unit(&self) -> &str {
        match &self.kind {
            VariableType::Real { unit: Some(u), .. } => u,
            _ => "",
        }
    }

    /// Whether the type element has a `start` attribute.
    pub fn has_start(&self) -> bool {
        match &self.kind {
            VariableType::Real { start, .. } => start.is_some(),
            VariableType::Integer { start } => start.is_some(),
            VariableType::Boolean { start } => start.is_some(),
            VariableType::String { start } => start.is_some(),
            VariableType::Enumeration => true,
        }
    }

    pub fn is_real(&self) -> bool {
        matches!(self.kind, VariableType::Real { .. })
    }
}

#[derive(Debug, Clone, PartialEq, Default)]
pub struct DefaultExperiment {
    pub start_time: Option<f64>,
    pub stop_time: Option<f64>,
    pub step_size: Option<f64>,
}

#[derive(Debug, Clone, PartialEq)]
pub struct ModelDescription {
    pub fmi_version: String,
    pub model_name: String,
    pub guid: String,
    pub model_identifier: String,
    pub can_handle_variable_step: bool,
    /// `canBeInstantiatedOnlyOncePerProcess`: a second instance needs its own copy of the
    /// binary.
    pub instantiate_once: bool,
    /// `canGetAndSetFMUstate`: the instance can save and restore its state.
    pub can_get_and_set_state: bool,
    /// `canSerializeFMUstate`: a saved state can be turned into bytes and back.
    pub can_serialize_state: bool,
    pub variables: Vec<ScalarVariable>,
    pub default_experiment: DefaultExperiment,
    /// `<ModelStructure><Outputs>`: per output (index into `variables`), the variables it
    /// depends on directly (indices into `variables`); `None` when the `dependencies`
    /// attribute is absent (the output may depend on every input).
    pub output_dependencies: Vec<(usize, Option<Vec<usize>>)>,
    /// The deviations from FMI 2.0 tolerated while parsing, one line each:
    /// `<deviation>; <what is assumed>` (see the module documentation).
    pub warnings: Vec<String>,
}

/// Parses the XML; the error of a malformed file names the line, the column and the element
/// left open there. roxmltree reports a truncated file at 1:1 ("unexpected end of stream", "the
/// root node was opened but never closed"), so
/// the position is then the end of the text.
pub(crate) fn parse_xml(xml: &str) -> Result<roxmltree::Document<'_>> {
    roxmltree::Document::parse(xml).map_err(|e| {
        let (offset, line, column) = match e {
            roxmltree::Error::UnexpectedEndOfStream | roxmltree::Error::UnclosedRootNode => {
                let line = xml.lines().count().max(1);
                let column = xml.lines().last().map_or(0, str::len) + 1;
                (xml.len(), line as u32, column as u32)
            }
            _ => {
                let pos = e.pos();
                (offset_of(xml, pos.row, pos.col), pos.row, pos.col)
            }
        };
        ModelDescriptionError::NotXml {
            problem: e.to_string(),
            line,
            column,
            open: open_element(&xml[..offset]),
        }
    })
}

/// The byte offset of 1-based `row`, `col` (columns count characters).
fn offset_of(xml: &str, row: u32, col: u32) -> usize {
    let start: usize = xml
        .split_inclusive('\n')
        .take(row.saturating_sub(1) as usize)
        .map(str::len)
        .sum();
    let rest = &xml[start.min(xml.len())..];
    start
        + rest
            .char_indices()
            .nth(col.saturating_sub(1) as usize)
            .map_or(rest.len(), |(i, _)| i)
}

/// The innermost element still open at the end of `text`, with its line: a scan of the tags
/// (comments, processing instructions and declarations skipped), enough to say where a broken
/// file was broken.
fn open_element(text: &str) -> Option<(String, u32)> {
    let mut open: Vec<(String, u32)> = Vec::new();
    let mut rest = text;
    let mut line = 1u32;
    while let Some(i) = rest.find('<') {
        line += rest[..i].matches('\n').count() as u32;
        rest = &rest[i..];
        let end = if rest.starts_with("<!--") {
            rest.find("-->").map(|e| e + 3)
        } else {
            rest.find('>').map(|e| e + 1)
        };
        let tag = &rest[..end.unwrap_or(rest.len())];
        let name: String = tag
            .trim_start_matches(['<', '/'])
            .chars()
            .take_while(|c| !c.is_whitespace() && *c != '>' && *c != '/')
            .collect();
        if tag.starts_with("</") {
            if let Some(k) = open.iter().rposition(|(n, _)| *n == name) {
                open.truncate(k);
            }
        } else if !tag.starts_with("<?")
            && !tag.starts_with("<!")
            && !tag.ends_with("/>")
            && !name.is_empty()
        {
            open.push((name, line));
        }
        line += tag.matches('\n').count() as u32;
        rest = &rest[tag.len()..];
    }
    open.pop()
}

/// Whether the description is FMI 3 (`fmiVersion="3.x"`), read cheaply before the full parse.
pub fn is_fmi3(xml: &str) -> bool {
    roxmltree::Document::parse(xml).is_ok_and(|d| {
        d.root_element()
            .attribute("fmiVersion")
            .is_some_and(|v| v.starts_with("3."))
    })
}

impl ModelDescription {
    /// Parses FMI 2.0 XML (FMI 3.0: `fmi3::description::parse`, into the same neutral form); the error says which element or attribute is wrong.
    pub fn parse(xml: &str) -> Result<Self> {
        let doc = parse_xml(xml)?;
        let root = doc.root_element();
        if root.tag_name().name() != "fmiModelDescription" {
            return Err(ModelDescriptionError::NotModelDescription);
        }
        let fmi_version = required(&root, "fmiVersion")?.to_string();
        if fmi_version != "2.0" {
            return Err(ModelDescriptionError::NotFmi2 {
                version: fmi_version,
            });
        }
        let cs = child(&root, "CoSimulation").ok_or(ModelDescriptionError::NotCoSimulation)?;
        let mut warnings: Vec<String> = unknown_children(&root, ROOT_CHILDREN, "2.0")
            .into_iter()
            .collect();
        let mut variables = Vec::new();
        // Attributes FMI 2.0 does not define on <ScalarVariable>: name -> the variables.
        let mut odd_attributes: Vec<(String, Vec<String>)> = Vec::new();
        if let Some(list) = child(&root, "ModelVariables") {
            for (i, sv) in list
                .children()
                .filter(|n| n.has_tag_name("ScalarVariable"))
                .enumerate()
            {
                let v = parse_variable(&sv, i + 1)?;
                for a in sv.attributes() {
                    if !SCALAR_VARIABLE_ATTRIBUTES.contains(&a.name()) {
                        match odd_attributes.iter_mut().find(|(n, _)| n == a.name()) {
                            Some((_, vars)) => vars.push(v.name.clone()),
                            None => odd_attributes.push((a.name().into(), vec![v.name.clone()])),
                        }
                    }
                }
                variables.push(v);
            }
        }
        for (attr, vars) in &odd_attributes {
            warnings.push(format!(
                "<ScalarVariable> attribute '{attr}' is not FMI 2.0 (on {}); ignored",
                quoted(vars)
            ));
        }
        let no_start: Vec<String> = variables
            .iter()
            .filter(|v| settable(v) && !v.has_start())
            .map(|v| v.name.clone())
            .collect();
        if !no_start.is_empty() {
            warnings.push(format!(
                "{} {} no start value (FMI 2.0 requires one on inputs and parameters); the \
                 FMU's own initial value applies until a connection or parameter sets it",
                quoted(&no_start),
                if no_start.len() == 1 { "has" } else { "have" }
            ));
        }
        check_value_references(&variables)?;
        let default_experiment = default_experiment(&root)?;
        let mut output_dependencies = Vec::new();
        let model_structure = child(&root, "ModelStructure");
        if model_structure.is_none() {
            warnings.push(
                "has no <ModelStructure> (FMI 2.0 requires one); every output is assumed to \
                 depend directly on every input"
                    .into(),
            );
        }
        if let Some(outputs) = model_structure.and_then(|ms| child(&ms, "Outputs")) {
            for u in outputs.children().filter(|n| n.has_tag_name("Unknown")) {
                let index = |text: &str| -> Result<usize> {
                    text.parse::<usize>()
                        .ok()
                        .filter(|&i| i >= 1 && i <= variables.len())
                        .map(|i| i - 1)
                        .ok_or_else(|| ModelDescriptionError::BadIndex { index: text.into() })
                };
                let output = index(required(&u, "index")?)?;
                let dependencies = u
                    .attribute("dependencies")
                    .map(|d| {
                        d.split_whitespace()
                            .map(index)
                            .collect::<Result<Vec<_>, _>>()
                    })
                    .transpose()?;
                output_dependencies.push((output, dependencies));
            }
        }
        Ok(Self {
            output_dependencies,
            fmi_version,
            model_name: required(&root, "modelName")?.to_string(),
            guid: required(&root, "guid")?.to_string(),
            model_identifier: required(&cs, "modelIdentifier")?.to_string(),
            can_handle_variable_step: cs.attribute("canHandleVariableCommunicationStepSize")
                == Some("true"),
            instantiate_once: cs.attribute("canBeInstantiatedOnlyOncePerProcess") == Some("true"),
            can_get_and_set_state: cs.attribute("canGetAndSetFMUstate") == Some("true"),
            can_serialize_state: cs.attribute("canSerializeFMUstate") == Some("true"),
            variables,
            default_experiment,
            warnings,
        })
    }

    pub fn variable(&self, name: &str) -> Option<&ScalarVariable> {
        self.variables.iter().find(|v| v.name == name)
    }

    /// The parameter called `name`, or the message that lists the parameters there are.
    pub fn parameter(&self, name: &str) -> Result<&ScalarVariable> {
        self.variable(name)
            .filter(|v| v.causality == Causality::Parameter)
            .ok_or_else(|| ModelDescriptionError::NoParameter {
                name: name.into(),
                parameters: self
                    .with_causality(Causality::Parameter)
                    .map(|v| v.name.clone())
                    .collect(),
            })
    }

    /// The inputs output `name` depends on directly, by name; `None`: all inputs (no
    /// `dependencies` given, or the output is not listed in `<ModelStructure>`).
    pub fn dependencies_of(&self, name: &str) -> Option<Vec<&str>> {
        let i = self.variables.iter().position(|v| v.name == name)?;
        let (_, deps) = self.output_dependencies.iter().find(|(o, _)| *o == i)?;
        deps.as_ref().map(|d| {
            d.iter()
                .map(|&j| self.variables[j].name.as_str())
                .filter(|n| {
                    self.variable(n)
                        .is_some_and(|v| v.causality == Causality::Input)
                })
                .collect()
        })
    }

    pub fn with_causality(&self, causality: Causality) -> impl Iterator<Item = &ScalarVariable> {
        self.variables
            .iter()
            .filter(move |v| v.causality == causality)
    }
}

/// The child elements of `<fmiModelDescription>` in FMI 2.0.
const ROOT_CHILDREN: &[&str] = &[
    "ModelExchange",
    "CoSimulation",
    "UnitDefinitions",
    "TypeDefinitions",
    "LogCategories",
    "DefaultExperiment",
    "VendorAnnotations",
    "ModelVariables",
    "ModelStructure",
];

/// The attributes of `<ScalarVariable>` in FMI 2.0.
const SCALAR_VARIABLE_ATTRIBUTES: &[&str] = &[
    "name",
    "valueReference",
    "description",
    "causality",
    "variability",
    "initial",
    "canHandleMultipleSetPerTimeInstant",
];

/// The warning for child elements of `<fmiModelDescription>` the standard (`version`) does not
/// define, if there are any.
pub(crate) fn unknown_children(
    root: &roxmltree::Node<'_, '_>,
    known: &[&str],
    version: &str,
) -> Option<String> {
    let unknown: Vec<String> = root
        .children()
        .filter(|n| n.is_element() && !known.contains(&n.tag_name().name()))
        .map(|n| format!("<{}>", n.tag_name().name()))
        .collect();
    (!unknown.is_empty()).then(|| {
        format!(
            "<fmiModelDescription> has elements FMI {version} does not define ({}); ignored",
            unknown.join(", ")
        )
    })
}

/// `<DefaultExperiment>` (the same in FMI 2 and FMI 3), all fields absent without one.
pub(crate) fn default_experiment(root: &roxmltree::Node<'_, '_>) -> Result<DefaultExperiment> {
    child(root, "DefaultExperiment")
        .map(|de| -> Result<DefaultExperiment> {
            Ok(DefaultExperiment {
                start_time: optional_f64(&de, "startTime")?,
                stop_time: optional_f64(&de, "stopTime")?,
                step_size: optional_f64(&de, "stepSize")?,
            })
        })
        .transpose()
        .map(Option::unwrap_or_default)
}

/// `'a', 'b'`: names for a message.
pub(crate) fn quoted(names: &[String]) -> String {
    let q: Vec<String> = names.iter().map(|n| format!("'{n}'")).collect();
    q.join(", ")
}

/// Whether the importer may set the variable: an input or a parameter.
fn settable(v: &ScalarVariable) -> bool {
    matches!(v.causality, Causality::Input | Causality::Parameter)
}

/// FMI 2.0 base types, whose valueReferences are separate: Integer and Enumeration share one.
fn base_type(kind: &VariableType) -> &'static str {
    match kind {
        VariableType::Real { .. } => "Real",
        VariableType::Integer { .. } | VariableType::Enumeration => "Integer",
        VariableType::Boolean { .. } => "Boolean",
        VariableType::String { .. } => "String",
    }
}

/// Refuses two settable variables of one base type with the same valueReference: writing one
/// would overwrite the other. Aliases with at most one settable member are legal FMI 2.0.
fn check_value_references(variables: &[ScalarVariable]) -> Result<()> {
    let mut seen: std::collections::HashMap<(&str, u32), &str> = Default::default();
    for v in variables.iter().filter(|v| settable(v)) {
        let key = (base_type(&v.kind), v.value_reference);
        if let Some(first) = seen.insert(key, &v.name) {
            return Err(ModelDescriptionError::SharedValueReference {
                first: first.into(),
                second: v.name.clone(),
                base_type: key.0,
                value_reference: key.1,
            });
        }
    }
    Ok(())
}

pub(crate) fn child<'a, 'i>(
    node: &roxmltree::Node<'a, 'i>,
    name: &str,
) -> Option<roxmltree::Node<'a, 'i>> {
    node.children().find(|n| n.has_tag_name(name))
}

pub(crate) fn required<'a>(node: &roxmltree::Node<'a, '_>, attr: &str) -> Result<&'a str> {
    node.attribute(attr)
        .ok_or_else(|| ModelDescriptionError::MissingAttribute {
            element: node.tag_name().name().into(),
            attribute: attr.into(),
        })
}

pub(crate) fn optional_f64(node: &roxmltree::Node<'_, '_>, attr: &str) -> Result<Option<f64>> {
    node.attribute(attr)
        .map(|s| {
            s.trim()
                .parse::<f64>()
                .map_err(|_| ModelDescriptionError::NotANumber {
                    element: node.tag_name().name().into(),
                    attribute: attr.into(),
                    value: s.into(),
                })
        })
        .transpose()
}

/// [`optional_f64`] on a variable's type element: the error names the variable.
pub(crate) fn variable_f64(
    node: &roxmltree::Node<'_, '_>,
    attr: &str,
    variable: &str,
) -> Result<Option<f64>> {
    optional_f64(node, attr).map_err(|e| ModelDescriptionError::InVariable {
        variable: variable.into(),
        problem: Box::new(e),
    })
}

/// An enumerated attribute of `<ScalarVariable>`: the XSD default when absent, an error naming
/// the variable for a value the standard does not define.
pub(crate) fn vocabulary<T: XmlName + Default>(
    sv: &roxmltree::Node<'_, '_>,
    attr: &str,
    name: &str,
) -> Result<T> {
    match sv.attribute(attr) {
        None => Ok(T::default()),
        Some(text) => T::from_xml(text).ok_or_else(|| ModelDescriptionError::UnknownValue {
            variable: name.into(),
            attribute: attr.into(),
            value: text.into(),
        }),
    }
}

/// A variable's `name` and `valueReference` (both required in FMI 2 and FMI 3); `index` is
/// its 1-based position, for the message when it has no name.
pub(crate) fn name_and_reference(
    node: &roxmltree::Node<'_, '_>,
    index: usize,
) -> Result<(String, u32)> {
    let name = node
        .attribute("name")
        .ok_or(ModelDescriptionError::NamelessVariable { index })?
        .to_string();
    let text = required(node, "valueReference")?;
    let value_reference =
        text.parse::<u32>()
            .map_err(|_| ModelDescriptionError::BadValueReference {
                variable: name.clone(),
                value: text.into(),
            })?;
    Ok((name, value_reference))
}

/// `<ScalarVariable>` number `index` (1-based, as `<ModelStructure>` counts).
fn parse_variable(sv: &roxmltree::Node<'_, '_>, index: usize) -> Result<ScalarVariable> {
    let (name, value_reference) = name_and_reference(sv, index)?;
    let causality: Causality = vocabulary(sv, "causality", &name)?;
    let variability: Variability = vocabulary(sv, "variability", &name)?;
    let type_node = sv.children().find(|n| n.is_element()).ok_or_else(|| {
        ModelDescriptionError::NoTypeElement {
            variable: name.clone(),
        }
    })?;
    let kind = match type_node.tag_name().name() {
        "Real" => VariableType::Real {
            unit: type_node.attribute("unit").map(str::to_string),
            start: variable_f64(&type_node, "start", &name)?,
            min: variable_f64(&type_node, "min", &name)?,
            max: variable_f64(&type_node, "max", &name)?,
        },
        "Integer" => VariableType::Integer {
            start: type_node
                .attribute("start")
                .map(|s| {
                    s.trim()
                        .parse()
                        .map_err(|_| ModelDescriptionError::NotAnInteger {
                            variable: name.clone(),
                            value: s.into(),
                        })
                })
                .transpose()?,
        },
        "Boolean" => VariableType::Boolean {
            start: type_node
                .attribute("start")
                .map(|s| s == "true" || s == "1"),
        },
        "String" => VariableType::String {
            start: type_node.attribute("start").map(str::to_string),
        },
        "Enumeration" => VariableType::Enumeration,
        other => {
            return Err(ModelDescriptionError::UnknownType {
                variable: name,
                element: other.into(),
            });
        }
    };
    Ok(ScalarVariable {
        name,
        value_reference,
        causality,
        variability,
        description: sv.attribute("description").unwrap_or_default().to_string(),
        kind,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const XML: &str = r#"<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="pi" guid="{abc}">
  <CoSimulation modelIdentifier="pi" canHandleVariableCommunicationStepSize="true"/>
  <DefaultExperiment startTime="0" stopTime="10" stepSize="0.01"/>
  <ModelVariables>
    <ScalarVariable name="Kp" valueReference="0" causality="parameter" variability="tunable"><Real start="25.32"/></ScalarVariable>
    <ScalarVariable name="r" valueReference="2" causality="input"><Real unit="m" start="0"/></ScalarVariable>
    <ScalarVariable name="u" valueReference="4" causality="output"><Real unit="1"/></ScalarVariable>
  </ModelVariables>
  <ModelStructure><Outputs><Unknown index="3" dependencies="2"/></Outputs></ModelStructure>
</fmiModelDescription>"#;

    #[test]
    fn parses_variables_and_units() {
        let md = ModelDescription::parse(XML).unwrap();
        assert_eq!(md.model_identifier, "pi");
        assert!(md.can_handle_variable_step);
        assert_eq!(md.default_experiment.step_size, Some(0.01));
        assert_eq!(md.dependencies_of("u"), Some(vec!["r"]));
        let r = md.variable("r").unwrap();
        assert_eq!(
            (r.value_reference, r.causality, r.unit()),
            (2, Causality::Input, "m")
        );
        assert_eq!(
            md.variable("Kp").unwrap().kind,
            VariableType::Real {
                unit: None,
                start: Some(25.32),
                min: None,
                max: None
            }
        );
    }

    #[test]
    fn absent_attributes_take_the_schema_defaults_and_unknown_ones_are_named() {
        let md = ModelDescription::parse(&XML.replace(" causality=\"output\"", "")).unwrap();
        let u = md.variable("u").unwrap();
        assert_eq!(
            (u.causality, u.variability),
            (Causality::Local, Variability::Continuous)
        );
        assert_eq!(md.variable("Kp").unwrap().variability, Variability::Tunable);
        let e = ModelDescription::parse(&XML.replace("\"tunable\"", "\"Tunable\""))
            .unwrap_err()
            .to_string();
        assert_eq!(e, "variable 'Kp': unknown variability \"Tunable\"");
        let e = ModelDescription::parse(&XML.replace("\"input\"", "\"in\""))
            .unwrap_err()
            .to_string();
        assert_eq!(e, "variable 'r': unknown causality \"in\"");
    }

    #[test]
    fn rejects_fmi1_and_model_exchange_only() {
        let e = ModelDescription::parse(&XML.replace("fmiVersion=\"2.0\"", "fmiVersion=\"1.0\""))
            .unwrap_err()
            .to_string();
        assert!(e.contains("only FMI 2.0 and 3.0"), "{e}");
        let e = ModelDescription::parse(&XML.replace("CoSimulation", "ModelExchange"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("Co-Simulation"), "{e}");
    }

    /// A third party's modelDescription.xml (PythonFMU 0.7.0), see tests/fixtures/fmi/.
    const PYTHONFMU: &str = include_str!("../tests/fixtures/fmi/pythonfmu_lag.xml");

    #[test]
    fn a_pythonfmu_model_description_parses_without_warnings() {
        let md = ModelDescription::parse(PYTHONFMU).unwrap();
        assert_eq!(md.warnings, Vec::<String>::new());
        assert_eq!(md.guid, "af473c56-f86c-11f1-b569-02fc00000001");
        assert_eq!(md.dependencies_of("y"), None);
        // Standard, so no warning either: a vendor annotation, no naming convention.
        let md = ModelDescription::parse(
            &PYTHONFMU
                .replace(" variableNamingConvention=\"structured\"", "")
                .replace(
                    "<ModelVariables>",
                    "<VendorAnnotations><Tool name=\"x\"><a b=\"c\"/></Tool></VendorAnnotations>\n<ModelVariables>",
                ),
        )
        .unwrap();
        assert_eq!(md.warnings, Vec::<String>::new());
    }

    fn one_warning(xml: &str) -> String {
        let md = ModelDescription::parse(xml).unwrap();
        assert_eq!(md.warnings.len(), 1, "{:?}", md.warnings);
        md.warnings[0].clone()
    }

    #[test]
    fn tolerated_deviations_give_one_warning_each() {
        let w = one_warning(&PYTHONFMU.replace("<Real start=\"0\"/>", "<Real/>"));
        assert!(w.starts_with("'u' has no start value"), "{w}");
        let w = one_warning(&PYTHONFMU.replace(
            "causality=\"input\"",
            "causality=\"input\" vendorFlag=\"1\"",
        ));
        assert_eq!(
            w,
            "<ScalarVariable> attribute 'vendorFlag' is not FMI 2.0 (on 'u'); ignored"
        );
        let start = PYTHONFMU.find("\t<ModelStructure>").unwrap();
        let end = PYTHONFMU.find("</fmiModelDescription>").unwrap();
        let w = one_warning(&format!("{}{}", &PYTHONFMU[..start], &PYTHONFMU[end..]));
        assert!(w.starts_with("has no <ModelStructure>"), "{w}");
        let w = one_warning(&PYTHONFMU.replace("<ModelVariables>", "<Extras/><ModelVariables>"));
        assert!(w.contains("(<Extras>); ignored"), "{w}");
    }

    #[test]
    fn deviations_that_would_run_wrong_are_refused() {
        let e = ModelDescription::parse(&PYTHONFMU.replace("name=\"y\" ", ""))
            .unwrap_err()
            .to_string();
        assert_eq!(
            e,
            "<ScalarVariable> 3 (1-based) lacks the required attribute 'name'"
        );
        // Two settable Reals on one reference: refused. Different base types: legal FMI 2.0.
        let e = ModelDescription::parse(
            &PYTHONFMU.replace("valueReference=\"1\"", "valueReference=\"0\""),
        )
        .unwrap_err()
        .to_string();
        assert!(
            e.contains("'T' and 'u'") && e.contains("Real valueReference 0"),
            "{e}"
        );
        let md = ModelDescription::parse(
            &PYTHONFMU
                .replace("valueReference=\"1\"", "valueReference=\"0\"")
                .replace("<Real start=\"0\"/>", "<Integer start=\"0\"/>"),
        )
        .unwrap();
        assert_eq!(md.warnings, Vec::<String>::new());
        let e = ModelDescription::parse(
            &PYTHONFMU.replace("<Real start=\"0\"/>", "<Integer start=\"0.5\"/>"),
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("is not an integer"), "{e}");
    }
}

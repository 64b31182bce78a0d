//! `modelDescription.xml` and the GUID, generated from the variable table.
//!
//! The GUID is the SHA-256 of the description written with an empty `guid` attribute, so it
//! changes exactly when something an importer can see changes (a variable, a start value, a
//! capability flag) and is identical on every rebuild. No date or version goes into the text for
//! that reason. The binary recomputes it from the same code at `fmi2Instantiate`, which is how one
//! shared library can serve every model of a family and still reject a foreign modelDescription.

use std::fmt::Write as _;

use sha2::{Digest, Sha256};

use crate::logging::CATEGORIES;
use crate::model::ModelInfo;
use crate::units;
use crate::variables::{Causality, Initial, Kind, Variable, XmlName};

/// Escapes text for an XML attribute value.
pub(crate) fn esc(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for ch in text.chars() {
        match ch {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\n' => out.push_str("&#10;"),
            c => out.push(c),
        }
    }
    out
}

/// Formats a number so that it parses back to the same `f64` (Rust's shortest round-trip form,
/// which is also a valid `xs:double`).
pub fn num(value: f64) -> String {
    format!("{value}")
}

/// The `start` attribute as written for `v` with value `start`, or `None` where the description
/// has none (calculated variables, and variables declared without a start value).
pub fn start_text(v: &Variable, start: f64) -> Option<String> {
    if v.initial() == Some(Initial::Calculated) || v.start.is_none() {
        return None;
    }
    Some(match v.kind {
        Kind::Real => num(start),
        Kind::Integer => (start as i64).to_string(),
        Kind::Boolean => (start != 0.0).to_string(),
    })
}

/// The `<UnitDefinitions>` of the units `info`'s Real variables use (empty if none): the same
/// element in FMI 2 and FMI 3.
pub(crate) fn unit_definitions(info: &ModelInfo) -> String {
    let mut used: Vec<&units::Unit> = Vec::new();
    for v in info.variables.iter() {
        if let Some(name) = &v.unit
            && v.kind == Kind::Real
            && let Some(unit) = units::find(name)
            && !used.iter().any(|u| u.name == unit.name)
        {
            used.push(unit);
        }
    }
    let mut x = String::new();
    if !used.is_empty() {
        x.push_str("  <UnitDefinitions>\n");
        for unit in &used {
            x.push_str(&units::xml(unit));
        }
        x.push_str("  </UnitDefinitions>\n");
    }
    x
}

/// `<LogCategories>`, the descriptions naming the statuses and functions of the API whose
/// prefix is `api` (`"fmi2"`, `"fmi3"`).
pub(crate) fn log_categories(api: &str) -> String {
    let mut x = String::from("  <LogCategories>\n");
    for cat in CATEGORIES {
        let _ = writeln!(
            x,
            "    <Category name=\"{}\" description=\"{}\"/>",
            cat.name,
            esc(&cat.description.replace("fmi2", api))
        );
    }
    x.push_str("  </LogCategories>\n");
    x
}

/// One `<ScalarVariable>` element.
fn scalar_variable(v: &Variable, start: f64) -> String {
    let mut s = format!(
        "    <ScalarVariable name=\"{}\" valueReference=\"{}\" description=\"{}\" causality=\"{}\" variability=\"{}\"",
        esc(&v.name),
        v.vr,
        esc(&v.description),
        v.causality.xml(),
        v.variability.xml()
    );
    if let Some(initial) = v.initial() {
        let _ = write!(s, " initial=\"{}\"", initial.xml());
    }
    s.push_str(">\n      <");
    s.push_str(v.kind.xml());
    if let Some(unit) = &v.unit
        && v.kind == Kind::Real
    {
        let _ = write!(s, " unit=\"{}\"", esc(unit));
    }
    if let Some(min) = v.min {
        let _ = write!(s, " min=\"{}\"", num(min));
    }
    if let Some(max) = v.max {
        let _ = write!(s, " max=\"{}\"", num(max));
    }
    if let Some(text) = start_text(v, start) {
        let _ = write!(s, " start=\"{text}\"");
    }
    s.push_str("/>\n    </ScalarVariable>\n");
    s
}

/// The whole description, with `starts` (indexed by value reference) as start values and `guid`
/// in the header.
pub(crate) fn render(info: &ModelInfo, starts: &[f64], guid: &str) -> String {
    let id = &info.model_identifier;
    let mut x = String::with_capacity(8192);
    x.push_str("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    let _ = writeln!(
        x,
        "<fmiModelDescription fmiVersion=\"2.0\" modelName=\"{id}\" guid=\"{guid}\" description=\"{}\" \
         generationTool=\"{}\" variableNamingConvention=\"structured\">",
        esc(&info.description),
        info.generation_tool
    );
    let _ = writeln!(
        x,
        "  <CoSimulation modelIdentifier=\"{id}\" needsExecutionTool=\"false\" \
         canHandleVariableCommunicationStepSize=\"{}\" canInterpolateInputs=\"false\" \
         maxOutputDerivativeOrder=\"0\" canRunAsynchronuously=\"false\" \
         canBeInstantiatedOnlyOncePerProcess=\"false\" canNotUseMemoryManagementFunctions=\"true\" \
         canGetAndSetFMUstate=\"true\" canSerializeFMUstate=\"true\" \
         providesDirectionalDerivative=\"false\"/>",
        info.variable_step
    );

    x.push_str(&unit_definitions(info));
    x.push_str(&log_categories("fmi2"));
    let _ = writeln!(
        x,
        "  <DefaultExperiment startTime=\"0\" stopTime=\"{}\" stepSize=\"{}\"/>",
        num(info.default_stop),
        num(info.default_step)
    );

    x.push_str("  <ModelVariables>\n");
    for (i, v) in info.variables.iter().enumerate() {
        let _ = writeln!(x, "    <!-- index=\"{}\" -->", i + 1);
        x.push_str(&scalar_variable(v, starts.get(i).copied().unwrap_or(0.0)));
    }
    x.push_str("  </ModelVariables>\n");

    // ModelStructure refers to variables by 1-based position in ModelVariables.
    let index = |vr: u32| {
        info.variables
            .iter()
            .position(|v| v.vr == vr)
            .map(|p| p + 1)
            .unwrap_or(0)
    };
    x.push_str("  <ModelStructure>\n    <Outputs>\n");
    for (k, out) in info.outputs().enumerate() {
        let deps: Vec<String> = info
            .feedthrough
            .get(k)
            .copied()
            .unwrap_or(&[])
            .iter()
            .map(|vr| index(*vr).to_string())
            .collect();
        let _ = writeln!(
            x,
            "      <Unknown index=\"{}\" dependencies=\"{}\"/>",
            index(out.vr),
            deps.join(" ")
        );
    }
    x.push_str("    </Outputs>\n    <InitialUnknowns>\n");
    for v in info.variables.iter() {
        let initial_unknown = match v.causality {
            Causality::Output => v.initial() == Some(Initial::Calculated),
            Causality::CalculatedParameter => true,
            _ => false,
        };
        if initial_unknown {
            let _ = writeln!(x, "      <Unknown index=\"{}\"/>", index(v.vr));
        }
    }
    x.push_str("    </InitialUnknowns>\n  </ModelStructure>\n</fmiModelDescription>\n");
    x
}

/// The GUID for a description with the given start values: `{8-4-4-4-12}` hex of SHA-256.
pub fn guid_for(info: &ModelInfo, starts: &[f64]) -> String {
    hash_key(&render(info, starts, ""))
}

/// `{8-4-4-4-12}` hex of the SHA-256 of `text`: the GUID of an FMI 2 description, the
/// instantiation token of an FMI 3 one (each written with the key left empty).
pub(crate) fn hash_key(text: &str) -> String {
    let digest = Sha256::digest(text.as_bytes());
    let h: String = digest.iter().take(16).map(|b| format!("{b:02x}")).collect();
    format!(
        "{{{}-{}-{}-{}-{}}}",
        &h[0..8],
        &h[8..12],
        &h[12..16],
        &h[16..20],
        &h[20..32]
    )
}

/// Length of a GUID as written by [`guid_for`] (declared with the cache it sizes).
pub use crate::model::GUID_LEN;

/// The GUID for the declared start values (cached, see [`ModelInfo::guid_cache`]).
pub fn default_guid(info: &ModelInfo) -> &str {
    cached_key(&info.guid_cache, || guid_for(info, &info.start_values()))
}

/// A key of [`GUID_LEN`] bytes, computed once into `cache`.
pub(crate) fn cached_key(
    cache: &std::sync::OnceLock<[u8; GUID_LEN]>,
    compute: impl FnOnce() -> String,
) -> &str {
    let bytes = cache.get_or_init(|| {
        let mut cached = [0u8; GUID_LEN];
        for (slot, byte) in cached.iter_mut().zip(compute().bytes()) {
            *slot = byte;
        }
        cached
    });
    // Hex digits, braces and dashes only: always UTF-8.
    std::str::from_utf8(bytes).unwrap_or_default()
}

/// The complete `modelDescription.xml` for the given start values.
pub fn model_description(info: &ModelInfo, starts: &[f64]) -> String {
    render(info, starts, &guid_for(info, starts))
}

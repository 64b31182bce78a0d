//! The FMI 3.0 `modelDescription.xml` and instantiation token, from the same [`ModelInfo`] as
//! the FMI 2 description ([`crate::description`]).
//!
//! What changes from FMI 2 (FMI 3.0 §2.4): typed elements (`<Float64>`, `<Int32>`,
//! `<Boolean>`) instead of `<ScalarVariable>`; one `causality="independent"` time variable,
//! whose value reference is the first free one (the table's length: our value references are
//! positions, so already unique across types as FMI 3 requires); `<ModelStructure>` by value
//! reference; the FMI 3 capability flags, spelled as the standard does (the schema accepts any
//! attribute, so a misspelled flag would pass validation and read as false). The token is the
//! SHA-256 of this text written with an empty token, as the GUID is of the FMI 2 text, so a
//! GUID never passes as a token.

use std::fmt::Write as _;

use crate::description::{
    cached_key, esc, hash_key, log_categories, num, start_text, unit_definitions,
};
use crate::model::ModelInfo;
use crate::variables::{Causality, Initial, Kind, Variable, XmlName};

/// The FMI 3 element of a variable kind.
pub fn element(kind: Kind) -> &'static str {
    match kind {
        Kind::Real => "Float64",
        Kind::Integer => "Int32",
        Kind::Boolean => "Boolean",
    }
}

/// The name of the independent (time) variable: `time`, or `t` where the table already has a
/// `time` (the waveform's start-time parameter), else `time` with underscores until free.
pub fn independent_name(info: &ModelInfo) -> String {
    let taken = |name: &str| info.variable(name).is_some();
    if !taken("time") {
        return "time".into();
    }
    if !taken("t") {
        return "t".into();
    }
    let mut name = String::from("time_");
    while taken(&name) {
        name.push('_');
    }
    name
}

/// The value reference of the independent variable: the first one after the table.
pub fn independent_vr(info: &ModelInfo) -> u32 {
    info.variables.len() as u32
}

/// One typed variable element.
fn variable(v: &Variable, start: f64) -> String {
    let mut s = format!(
        "    <{} name=\"{}\" valueReference=\"{}\" description=\"{}\" causality=\"{}\" variability=\"{}\"",
        element(v.kind),
        esc(&v.name),
        v.vr,
        esc(&v.description),
        v.causality.xml(),
        v.variability.xml()
    );
    if let Some(initial) = v.initial() {
        let _ = write!(s, " initial=\"{}\"", initial.xml());
    }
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
    s.push_str("/>\n");
    s
}

/// The `<CoSimulation>` element: what an FMI 3 importer may rely on.
fn co_simulation(info: &ModelInfo) -> String {
    let fixed = info
        .fixed_internal_step
        .map(|h| format!(" fixedInternalStepSize=\"{}\"", num(h)))
        .unwrap_or_default();
    format!(
        "  <CoSimulation modelIdentifier=\"{}\" needsExecutionTool=\"false\" \
         canBeInstantiatedOnlyOncePerProcess=\"false\" canGetAndSetFMUState=\"true\" \
         canSerializeFMUState=\"true\" providesDirectionalDerivatives=\"false\" \
         providesAdjointDerivatives=\"false\" providesPerElementDependencies=\"false\" \
         providesEvaluateDiscreteStates=\"false\" \
         canHandleVariableCommunicationStepSize=\"{}\"{fixed} maxOutputDerivativeOrder=\"0\" \
         providesIntermediateUpdate=\"false\" mightReturnEarlyFromDoStep=\"false\" \
         canReturnEarlyAfterIntermediateUpdate=\"false\" hasEventMode=\"false\"/>\n",
        info.model_identifier, info.variable_step
    )
}

/// The whole FMI 3 description with `starts` (indexed by value reference) and `token`.
fn render(info: &ModelInfo, starts: &[f64], token: &str) -> String {
    let id = &info.model_identifier;
    let mut x = String::with_capacity(8192);
    x.push_str("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    let _ = writeln!(
        x,
        "<fmiModelDescription fmiVersion=\"3.0\" modelName=\"{id}\" instantiationToken=\"{token}\" \
         description=\"{}\" generationTool=\"{}\" variableNamingConvention=\"structured\">",
        esc(&info.description),
        info.generation_tool
    );
    x.push_str(&co_simulation(info));
    x.push_str(&unit_definitions(info));
    x.push_str(&log_categories("fmi3"));
    let _ = writeln!(
        x,
        "  <DefaultExperiment startTime=\"0\" stopTime=\"{}\" stepSize=\"{}\"/>",
        num(info.default_stop),
        num(info.default_step)
    );
    x.push_str("  <ModelVariables>\n");
    let _ = writeln!(
        x,
        "    <Float64 name=\"{}\" valueReference=\"{}\" description=\"Simulation time\" \
         causality=\"independent\" variability=\"continuous\"/>",
        independent_name(info),
        independent_vr(info)
    );
    for (i, v) in info.variables.iter().enumerate() {
        x.push_str(&variable(v, starts.get(i).copied().unwrap_or(0.0)));
    }
    x.push_str("  </ModelVariables>\n  <ModelStructure>\n");
    for (k, out) in info.outputs().enumerate() {
        let deps: Vec<String> = info
            .feedthrough
            .get(k)
            .copied()
            .unwrap_or(&[])
            .iter()
            .map(u32::to_string)
            .collect();
        let _ = writeln!(
            x,
            "    <Output valueReference=\"{}\" dependencies=\"{}\"/>",
            out.vr,
            deps.join(" ")
        );
    }
    for v in info.variables.iter() {
        let initial_unknown = match v.causality {
            Causality::Output => matches!(v.initial(), Some(Initial::Approx | Initial::Calculated)),
            Causality::CalculatedParameter => true,
            _ => false,
        };
        if initial_unknown {
            let _ = writeln!(x, "    <InitialUnknown valueReference=\"{}\"/>", v.vr);
        }
    }
    x.push_str("  </ModelStructure>\n</fmiModelDescription>\n");
    x
}

/// The instantiation token for a description with the given start values.
pub fn token_for(info: &ModelInfo, starts: &[f64]) -> String {
    hash_key(&render(info, starts, ""))
}

/// The token for the declared start values (cached, see [`ModelInfo::token_cache`]).
pub fn default_token(info: &ModelInfo) -> &str {
    cached_key(&info.token_cache, || token_for(info, &info.start_values()))
}

/// The complete FMI 3 `modelDescription.xml` for the given start values.
pub fn model_description(info: &ModelInfo, starts: &[f64]) -> String {
    render(info, starts, &token_for(info, starts))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::capi::tests::ECHO;

    #[test]
    fn the_token_is_not_the_guid_and_the_time_vr_is_free() {
        let starts = ECHO.start_values();
        let xml = model_description(&ECHO, &starts);
        assert!(xml.contains(&format!("instantiationToken=\"{}\"", default_token(&ECHO))));
        assert_ne!(
            default_token(&ECHO),
            crate::description::default_guid(&ECHO)
        );
        assert!(xml.contains(
            "<Float64 name=\"time\" valueReference=\"2\" description=\"Simulation time\" causality=\"independent\""
        ));
        assert!(xml.contains("<Output valueReference=\"1\" dependencies=\"0\"/>"));
        for flag in [
            "canGetAndSetFMUState=\"true\"",
            "canSerializeFMUState=\"true\"",
            "hasEventMode=\"false\"",
        ] {
            assert!(xml.contains(flag), "{flag}");
        }
    }
}

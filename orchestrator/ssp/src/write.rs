//! Writing SSP 1.0: the `.ssd` text of a [`SystemFile`] and the `.ssp` archive around it.
//!
//! The `.ssd` is plain SSP 1.0 (it validates against the standard's XSD, as FMPy ships it in
//! `fmpy/ssp/schema/`) plus the annotations libcosim reads, spelled as its `ssp_parser.cpp`
//! looks them up (boost property-tree paths, so the prefixes matter, not only the namespaces):
//!
//! ```xml
//! <ssd:DefaultExperiment startTime="0" stopTime="10">
//!   <ssd:Annotations>
//!     <ssc:Annotation type="com.opensimulationplatform">
//!       <osp:Algorithm><osp:FixedStepAlgorithm baseStepSize="0.01"/></osp:Algorithm>
//!     </ssc:Annotation>
//!   </ssd:Annotations>
//! </ssd:DefaultExperiment>
//! <!-- in a component: -->
//! <ssd:Annotations>
//!   <ssc:Annotation type="com.opensimulationplatform"><osp:StepSizeHint value="0.01"/></ssc:Annotation>
//! </ssd:Annotations>
//! ```
//!
//! Every namespace is declared on the root element only: libcosim iterates the children of
//! `ssd:Connections`, `ssd:Elements`, `osp:Algorithm` and `ssv:Parameters` and takes an
//! attribute there (an `xmlns` included) for a child it does not know.
//!
//! A connection between Real connectors of different declared units is written with
//! `suppressUnitConversion="true"` (the value passes as it is; see [`write_ssd`]).
//!
//! Parameter values are written inline (`ssd:ParameterValues/ssv:ParameterSet`, valid against
//! `SystemStructureParameterValues.xsd` too), one binding per component. Reals are written in
//! their shortest round-trip form, so a value read back is the same `f64`.
//!
//! Not written: `ssd:Units`. The standard says a connector's `unit` names a unit defined there;
//! the XSD does not enforce it and neither libcosim nor FMPy reads it, and the unit names are
//! the FMUs' own (their `modelDescription.xml` defines them).

use std::collections::BTreeSet;
use std::fmt::Write as _;
use std::io::Write as _;
use std::path::{Path, PathBuf};

use zip::CompressionMethod;
use zip::result::ZipError;
use zip::write::SimpleFileOptions;

use super::{Component, ConnectorType, Experiment, ParameterValue, SystemFile};

/// Why an `.ssp` archive could not be written.
#[derive(Debug, thiserror::Error)]
pub enum WriteError {
    /// An entry name that is absolute, has `..`, `.`, an empty segment or a backslash.
    #[error("archive entry '{name}': use a relative path with forward slashes, no '..'")]
    BadEntryName { name: String },
    /// An entry name given twice (or the system file's own name).
    #[error("archive entry '{name}' appears twice")]
    DuplicateEntry { name: String },
    /// A component whose source is not among the FMUs.
    #[error("component '{component}': its source '{source_name}' is not among the archive's FMUs")]
    MissingSource {
        component: String,
        source_name: String,
    },
    /// The output's folder does not exist.
    #[error(
        "cannot write '{}': the folder '{}' does not exist",
        out.display(),
        dir.display()
    )]
    NoFolder { out: PathBuf, dir: PathBuf },
    /// The temporary file beside the output could not be created.
    #[error("cannot write in '{}'", dir.display())]
    TempFile {
        dir: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// An FMU could not be read.
    #[error("cannot read FMU '{}'", path.display())]
    ReadFmu {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// The archive could not be finished.
    #[error("cannot write '{}'", out.display())]
    Finish {
        out: PathBuf,
        #[source]
        source: ZipError,
    },
    /// The finished archive could not be moved to the output.
    #[error("cannot write '{}'", out.display())]
    Persist {
        out: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// Writing an entry of the archive.
    #[error(transparent)]
    Zip(#[from] ZipError),
    /// Writing an entry's bytes.
    #[error(transparent)]
    Io(#[from] std::io::Error),
}

/// The namespace of the SSP 1.0 system structure description.
pub const NS_SSD: &str = "http://ssp-standard.org/SSP1/SystemStructureDescription";
/// The namespace of the SSP 1.0 common types.
pub const NS_SSC: &str = "http://ssp-standard.org/SSP1/SystemStructureCommon";
/// The namespace of the SSP 1.0 parameter values.
pub const NS_SSV: &str = "http://ssp-standard.org/SSP1/SystemStructureParameterValues";
/// The namespace of the OSP annotations (libcosim matches the `osp:` prefix and the
/// annotation type [`OSP_ANNOTATION_TYPE`]).
pub const NS_OSP: &str = "http://opensimulationplatform.com/SSP/OSPAnnotations";
/// `ssc:Annotation type` of the OSP annotations.
pub const OSP_ANNOTATION_TYPE: &str = "com.opensimulationplatform";
/// The name of the system structure description at the root of an `.ssp` archive (libcosim
/// and FMPy look for this name).
pub const SSD_NAME: &str = "SystemStructure.ssd";
/// `ssd:Component type` of an FMU.
pub const FMU_TYPE: &str = "application/x-fmu-sharedlibrary";

/// The `.ssd` XML of a system (UTF-8, two-space indent, a final newline). Component sources
/// are written as given, with forward slashes.
pub fn write_ssd(system: &SystemFile) -> String {
    let mut x = String::new();
    x.push_str("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    let _ = writeln!(
        x,
        "<ssd:SystemStructureDescription xmlns:ssd=\"{NS_SSD}\" xmlns:ssc=\"{NS_SSC}\" \
         xmlns:ssv=\"{NS_SSV}\" xmlns:osp=\"{NS_OSP}\" version=\"1.0\" name=\"{}\" \
         generationTool=\"cosim {}\">",
        esc(&system.name),
        env!("CARGO_PKG_VERSION"),
    );
    let _ = writeln!(x, "  <ssd:System name=\"{}\">", esc(&system.system));
    if !system.components.is_empty() {
        x.push_str("    <ssd:Elements>\n");
        for c in &system.components {
            component(&mut x, c);
        }
        x.push_str("    </ssd:Elements>\n");
    }
    if !system.connections.is_empty() {
        x.push_str("    <ssd:Connections>\n");
        for c in &system.connections {
            let _ = write!(
                x,
                "      <ssd:Connection startElement=\"{}\" startConnector=\"{}\" \
                 endElement=\"{}\" endConnector=\"{}\"",
                esc(&c.start.0),
                esc(&c.start.1),
                esc(&c.end.0),
                esc(&c.end.1)
            );
            if units_differ(system, c) {
                x.push_str(" suppressUnitConversion=\"true\"");
            }
            match c.transform {
                None => x.push_str("/>\n"),
                Some(l) => {
                    let _ = writeln!(
                        x,
                        ">\n        <ssc:LinearTransformation factor=\"{}\" offset=\"{}\"/>\n      \
                         </ssd:Connection>",
                        real(l.factor),
                        real(l.offset)
                    );
                }
            }
        }
        x.push_str("    </ssd:Connections>\n");
    }
    x.push_str("  </ssd:System>\n");
    experiment(&mut x, &system.experiment);
    x.push_str("</ssd:SystemStructureDescription>\n");
    x
}

/// Whether both ends of a connection declare a unit and they differ. Such a connection is
/// written with `suppressUnitConversion="true"`: the value passes as it is, which is what the
/// systems this crate writes mean (the signal-source FMUs are declared dimensionless, `1`, as
/// FMI fixes a variable's unit, and feed signals in m or rad). SSP readers that check units
/// (ours does) accept it; libcosim and FMPy do not convert units anyway.
fn units_differ(system: &SystemFile, c: &super::Connection) -> bool {
    let unit = |(element, connector): &(String, String)| {
        system
            .components
            .iter()
            .find(|k| k.name == *element)
            .and_then(|k| k.connectors.iter().find(|n| n.name == *connector))
            .and_then(|n| match &n.ty {
                ConnectorType::Real { unit } => unit.clone(),
                _ => None,
            })
    };
    matches!((unit(&c.start), unit(&c.end)), (Some(a), Some(b)) if a != b)
}

fn component(x: &mut String, c: &Component) {
    let _ = write!(
        x,
        "      <ssd:Component name=\"{}\" type=\"{FMU_TYPE}\" source=\"{}\"",
        esc(&c.name),
        esc(&source(&c.source))
    );
    if c.connectors.is_empty() && c.parameters.is_empty() && c.step_size_hint.is_none() {
        x.push_str("/>\n");
        return;
    }
    x.push_str(">\n");
    if !c.connectors.is_empty() {
        x.push_str("        <ssd:Connectors>\n");
        for k in &c.connectors {
            let _ = write!(
                x,
                "          <ssd:Connector name=\"{}\" kind=\"{}\">",
                esc(&k.name),
                k.kind.xml()
            );
            match &k.ty {
                ConnectorType::Real { unit: Some(u) } => {
                    let _ = write!(x, "<ssc:Real unit=\"{}\"/>", esc(u));
                }
                ConnectorType::Real { unit: None } => x.push_str("<ssc:Real/>"),
                ConnectorType::Integer => x.push_str("<ssc:Integer/>"),
                ConnectorType::Boolean => x.push_str("<ssc:Boolean/>"),
            }
            x.push_str("</ssd:Connector>\n");
        }
        x.push_str("        </ssd:Connectors>\n");
    }
    if !c.parameters.is_empty() {
        x.push_str("        <ssd:ParameterBindings>\n          <ssd:ParameterBinding>\n");
        x.push_str("            <ssd:ParameterValues>\n");
        let _ = writeln!(
            x,
            "              <ssv:ParameterSet version=\"1.0\" name=\"{}\">",
            esc(&c.name)
        );
        x.push_str("                <ssv:Parameters>\n");
        for (name, value) in &c.parameters {
            let typed = match value {
                ParameterValue::Real(v) => format!("<ssv:Real value=\"{}\"/>", real(*v)),
                ParameterValue::Integer(i) => format!("<ssv:Integer value=\"{i}\"/>"),
                ParameterValue::Bool(b) => format!("<ssv:Boolean value=\"{b}\"/>"),
            };
            let _ = writeln!(
                x,
                "                  <ssv:Parameter name=\"{}\">{typed}</ssv:Parameter>",
                esc(name)
            );
        }
        x.push_str("                </ssv:Parameters>\n              </ssv:ParameterSet>\n");
        x.push_str("            </ssd:ParameterValues>\n");
        x.push_str("          </ssd:ParameterBinding>\n        </ssd:ParameterBindings>\n");
    }
    if let Some(h) = c.step_size_hint {
        let _ = writeln!(
            x,
            "        <ssd:Annotations>\n          <ssc:Annotation type=\"{OSP_ANNOTATION_TYPE}\">\
             <osp:StepSizeHint value=\"{}\"/></ssc:Annotation>\n        </ssd:Annotations>",
            real(h)
        );
    }
    x.push_str("      </ssd:Component>\n");
}

fn experiment(x: &mut String, e: &Experiment) {
    let _ = write!(
        x,
        "  <ssd:DefaultExperiment startTime=\"{}\"",
        real(e.start)
    );
    if let Some(stop) = e.stop {
        let _ = write!(x, " stopTime=\"{}\"", real(stop));
    }
    match e.base_step {
        None => x.push_str("/>\n"),
        Some(h) => {
            let _ = writeln!(
                x,
                ">\n    <ssd:Annotations>\n      <ssc:Annotation type=\"{OSP_ANNOTATION_TYPE}\">\n        \
                 <osp:Algorithm><osp:FixedStepAlgorithm baseStepSize=\"{}\"/></osp:Algorithm>\n      \
                 </ssc:Annotation>\n    </ssd:Annotations>\n  </ssd:DefaultExperiment>",
                real(h)
            );
        }
    }
}

/// An `xs:double` in its shortest round-trip spelling (`0.01`, `25.32`, `1e-7`, `NaN`, `INF`).
fn real(v: f64) -> String {
    if v.is_nan() {
        "NaN".into()
    } else if v.is_infinite() {
        if v > 0.0 { "INF".into() } else { "-INF".into() }
    } else {
        // Debug is Rust's shortest round-trip form and switches to an exponent for very large
        // and very small magnitudes, which xs:double accepts.
        format!("{v:?}")
    }
}

/// A relative source with forward slashes, whatever the platform.
fn source(p: &Path) -> String {
    p.components()
        .map(|c| c.as_os_str().to_string_lossy())
        .collect::<Vec<_>>()
        .join("/")
}

/// Escapes text for an attribute value.
fn esc(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for ch in s.chars() {
        match ch {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            '\n' => out.push_str("&#10;"),
            '\t' => out.push_str("&#9;"),
            '\r' => out.push_str("&#13;"),
            c => out.push(c),
        }
    }
    out
}

/// Writes `out` (an `.ssp` zip): `SystemStructure.ssd` at the root, then each FMU, as
/// `(name in the archive, file on disk)`; the names are the components' sources, such as
/// `resources/pi.fmu`. The archive is deterministic: entries in the given order, fixed
/// timestamps (1980-01-01) and permissions; the same inputs give the same bytes. It is written
/// to a temporary file beside `out` and renamed, so a failed export leaves no partial archive.
///
/// Errors: a name that is absolute, has `..`, a backslash or appears twice; a component whose
/// source is not among the FMUs; an FMU that cannot be read; the output folder not writable.
pub fn write_archive(
    system: &SystemFile,
    fmus: &[(String, PathBuf)],
    out: &Path,
) -> Result<(), WriteError> {
    let mut names = BTreeSet::new();
    for (name, _) in fmus {
        if name.is_empty()
            || name.starts_with('/')
            || name.contains('\\')
            || name
                .split('/')
                .any(|p| p == ".." || p == "." || p.is_empty())
        {
            return Err(WriteError::BadEntryName { name: name.clone() });
        }
        if name == SSD_NAME || !names.insert(name.as_str()) {
            return Err(WriteError::DuplicateEntry { name: name.clone() });
        }
    }
    for c in &system.components {
        let s = source(&c.source);
        if !names.contains(s.as_str()) {
            return Err(WriteError::MissingSource {
                component: c.name.clone(),
                source_name: s,
            });
        }
    }
    let ssd = write_ssd(system);
    let dir = match out.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    if !dir.is_dir() {
        return Err(WriteError::NoFolder {
            out: out.to_path_buf(),
            dir,
        });
    }
    let tmp = tempfile::Builder::new()
        .prefix(".cosim-ssp-")
        .suffix(".tmp")
        .tempfile_in(&dir)
        .map_err(|source| WriteError::TempFile {
            dir: dir.clone(),
            source,
        })?;
    {
        let mut zip = zip::ZipWriter::new(tmp.as_file());
        let opts = |method| {
            SimpleFileOptions::default()
                .compression_method(method)
                .last_modified_time(zip::DateTime::default())
                .unix_permissions(0o644)
        };
        zip.start_file(SSD_NAME, opts(CompressionMethod::Deflated))?;
        zip.write_all(ssd.as_bytes())?;
        for (name, path) in fmus {
            let bytes = std::fs::read(path).map_err(|source| WriteError::ReadFmu {
                path: path.clone(),
                source,
            })?;
            // An FMU is a zip already: storing it again costs nothing and loads faster.
            zip.start_file(name.as_str(), opts(CompressionMethod::Stored))?;
            zip.write_all(&bytes)?;
        }
        zip.finish().map_err(|source| WriteError::Finish {
            out: out.to_path_buf(),
            source,
        })?;
    }
    tmp.persist(out).map_err(|e| WriteError::Persist {
        out: out.to_path_buf(),
        source: e.error,
    })?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::super::{Connection, Connector, ConnectorKind, Linear};
    use super::*;

    fn system() -> SystemFile {
        SystemFile {
            name: "s<&>".into(),
            system: "sys".into(),
            components: vec![Component {
                name: "a".into(),
                source: PathBuf::from("resources").join("a.fmu"),
                connectors: vec![
                    Connector {
                        name: "y".into(),
                        kind: ConnectorKind::Output,
                        ty: ConnectorType::Real {
                            unit: Some("m".into()),
                        },
                    },
                    Connector {
                        name: "u".into(),
                        kind: ConnectorKind::Input,
                        ty: ConnectorType::Real { unit: None },
                    },
                ],
                parameters: vec![
                    ("k".into(), ParameterValue::Real(0.1)),
                    ("n".into(), ParameterValue::Integer(3)),
                    ("on".into(), ParameterValue::Bool(true)),
                ],
                step_size_hint: Some(0.02),
                hosting: None,
            }],
            connections: vec![Connection {
                start: ("a".into(), "y".into()),
                end: ("a".into(), "u".into()),
                transform: Some(Linear {
                    factor: -1.0,
                    offset: 1e-7,
                }),
            }],
            experiment: Experiment {
                start: 0.0,
                stop: Some(10.0),
                base_step: Some(0.01),
            },
        }
    }

    #[test]
    fn ssd_text() {
        let x = write_ssd(&system());
        for want in [
            "name=\"s&lt;&amp;&gt;\"",
            "source=\"resources/a.fmu\"",
            "<ssc:Real unit=\"m\"/>",
            "<ssv:Real value=\"0.1\"/>",
            "<ssv:Integer value=\"3\"/>",
            "<ssv:Boolean value=\"true\"/>",
            "<osp:StepSizeHint value=\"0.02\"/>",
            "<ssc:LinearTransformation factor=\"-1.0\" offset=\"1e-7\"/>",
            "<osp:FixedStepAlgorithm baseStepSize=\"0.01\"/>",
            "stopTime=\"10.0\"",
        ] {
            assert!(x.contains(want), "{want} missing in\n{x}");
        }
        roxmltree::Document::parse(&x).unwrap();
        assert!(!x.contains("suppressUnitConversion"), "{x}");
        let mut s = system();
        s.components[0].connectors[1].ty = ConnectorType::Real {
            unit: Some("1".into()),
        };
        assert!(write_ssd(&s).contains(" suppressUnitConversion=\"true\">"));
    }

    #[test]
    fn reals_round_trip() {
        for v in [0.1, 0.27, 1.0 / 3.0, 1e-300, 6.02e23, -0.0, 25.32] {
            assert_eq!(real(v).parse::<f64>().unwrap().to_bits(), v.to_bits());
        }
        assert_eq!(real(f64::INFINITY), "INF");
    }

    #[test]
    fn archive_names_are_checked() {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("x.ssp");
        let e = write_archive(&system(), &[], &out).unwrap_err().to_string();
        assert!(e.contains("resources/a.fmu"), "{e}");
        let e = write_archive(&system(), &[("../a.fmu".into(), "a".into())], &out)
            .unwrap_err()
            .to_string();
        assert!(e.contains("'..'"), "{e}");
        assert!(!out.exists());
    }
}

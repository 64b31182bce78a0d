//! Reading SSP 1.0 (`cosim_ssp::read`): the full-featured fixture as a folder, as an
//! `.ssd` file and as a zipped archive; one bad file per error class, each giving a one-line
//! error that names the file, the line, the element and the fix; and the fixture checked against
//! the SSP 1.0 schema with xmllint, so it is real SSP.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};

use cosim_ssp::read::{self, SspError};
use cosim_ssp::{
    Component, Connection, Connector, ConnectorKind, ConnectorType, Experiment, Linear,
    ParameterValue, SystemFile,
};

#[path = "../../../tests/support/required_tools.rs"]
mod required_tools;

fn fixtures() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/ssp")
}

fn valid() -> PathBuf {
    fixtures().join("valid")
}

fn bad() -> PathBuf {
    fixtures().join("bad")
}

fn real(unit: &str) -> ConnectorType {
    ConnectorType::Real {
        unit: Some(unit.to_string()),
    }
}

fn connector(name: &str, kind: ConnectorKind, ty: ConnectorType) -> Connector {
    Connector {
        name: name.into(),
        kind,
        ty,
    }
}

fn param(name: &str, value: ParameterValue) -> (String, ParameterValue) {
    (name.to_string(), value)
}

/// What the valid fixture says, with the FMUs under `root`.
fn expected(root: &Path) -> SystemFile {
    use ConnectorKind::*;
    use ParameterValue::*;
    SystemFile {
        name: "crane_pi".into(),
        system: "crane_x".into(),
        components: vec![
            Component {
                name: "crane".into(),
                source: root.join("resources/crane3d.fmu"),
                connectors: vec![
                    connector("ux", Input, real("1")),
                    connector("x", Output, real("m")),
                    connector("input_delay.ux", Parameter, ConnectorType::Integer),
                ],
                parameters: vec![
                    param("mass_scale.cart", Real(1.1)),
                    param("mass_scale.payload", Real(0.9)),
                    param("input_delay.ux", Integer(2)),
                ],
                step_size_hint: None,
                hosting: None,
            },
            Component {
                name: "pi_x".into(),
                source: root.join("resources/pi.fmu"),
                connectors: vec![
                    connector("y", Input, real("m")),
                    connector("u", Output, real("1")),
                ],
                // The system-level binding (prefix "pi_x.") first; the component's own after it,
                // so they take priority.
                parameters: vec![
                    param("u_min", Real(-0.8)),
                    param("u_max", Real(0.8)),
                    param("Kp", Real(25.32)),
                    param("Ki", Real(31.1)),
                    param("limit", Bool(true)),
                ],
                step_size_hint: Some(0.02),
                hosting: None,
            },
        ],
        connections: vec![
            Connection {
                start: ("crane".into(), "x".into()),
                end: ("pi_x".into(), "y".into()),
                transform: None,
            },
            Connection {
                start: ("pi_x".into(), "u".into()),
                end: ("crane".into(), "ux".into()),
                transform: Some(Linear {
                    factor: 0.5,
                    offset: 0.01,
                }),
            },
        ],
        experiment: Experiment {
            start: 0.0,
            stop: Some(10.0),
            base_step: Some(0.01),
        },
    }
}

#[test]
fn reads_a_folder() {
    let opened = read::open(&valid()).unwrap();
    let root = fs::canonicalize(valid()).unwrap();
    assert_eq!(opened.root, root);
    assert_eq!(opened.ssd, root.join("SystemStructure.ssd"));
    assert_eq!(opened.archive, None);
    assert_eq!(opened.system, expected(&root));
    for c in &opened.system.components {
        assert!(c.source.is_absolute() && c.source.is_file(), "{c:?}");
    }
}

#[test]
fn reads_an_ssd_file() {
    let opened = read::open(&valid().join("SystemStructure.ssd")).unwrap();
    let root = fs::canonicalize(valid()).unwrap();
    assert_eq!(opened.root, root);
    assert_eq!(opened.system, expected(&root));
}

#[test]
fn parse_ssd_resolves_against_root() {
    let root = fs::canonicalize(valid()).unwrap();
    let file = root.join("SystemStructure.ssd");
    let text = fs::read_to_string(&file).unwrap();
    let system = read::parse_ssd(&text, &file, &root).unwrap();
    assert_eq!(system, expected(&root));
}

/// Zips the files of `dir` (names relative to it, `/`-separated) that `keep` accepts.
fn zip_dir(dir: &Path, out: &Path, keep: &dyn Fn(&str) -> bool, rename: &dyn Fn(&str) -> String) {
    fn walk(base: &Path, dir: &Path, files: &mut Vec<(String, PathBuf)>) {
        for e in fs::read_dir(dir).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                walk(base, &p, files);
            } else {
                let rel = p.strip_prefix(base).unwrap();
                let name = rel
                    .components()
                    .map(|c| c.as_os_str().to_str().unwrap())
                    .collect::<Vec<_>>()
                    .join("/");
                files.push((name, p));
            }
        }
    }
    let mut files = Vec::new();
    walk(dir, dir, &mut files);
    files.sort();
    let mut zip = zip::ZipWriter::new(fs::File::create(out).unwrap());
    let options = zip::write::SimpleFileOptions::default();
    for (name, path) in files {
        if keep(&name) {
            zip.start_file(rename(&name), options).unwrap();
            zip.write_all(&fs::read(path).unwrap()).unwrap();
        }
    }
    zip.finish().unwrap();
}

#[test]
fn reads_an_archive_and_deletes_the_extraction() {
    let tmp = tempfile::tempdir().unwrap();
    let ssp = tmp.path().join("crane_pi.ssp");
    zip_dir(&valid(), &ssp, &|_| true, &|n| n.to_string());
    let opened = read::open(&ssp).unwrap();
    let root = opened.root.clone();
    assert!(root.is_absolute() && root.is_dir());
    assert!(!root.starts_with(fs::canonicalize(valid()).unwrap()));
    assert_eq!(opened.archive.as_deref(), Some(ssp.as_path()));
    assert_eq!(opened.system, expected(&root));
    for c in &opened.system.components {
        assert!(c.source.is_file() && c.source.starts_with(&root), "{c:?}");
    }
    drop(opened);
    assert!(!root.exists(), "the extracted archive outlives Opened");

    // Any file name works when it is a zip.
    let other = tmp.path().join("crane_pi.zip");
    fs::copy(&ssp, &other).unwrap();
    let opened = read::open(&other).unwrap();
    assert_eq!(opened.system.components.len(), 2);
}

/// Asserts the error is one line, starts with `file:line:`, names `element` and has a fix
/// containing `fix`.
fn check_message(e: &SspError, file: &Path, line: u32, element: &str, fix: &str) {
    let msg = e.to_string();
    assert!(!msg.contains('\n'), "not one line: {msg}");
    let head = format!("{}:{line}:", file.display());
    assert!(msg.starts_with(&head), "expected {head} in: {msg}");
    assert!(
        msg.contains(element),
        "expected element {element:?} in: {msg}"
    );
    let (_, after) = msg
        .split_once("; fix: ")
        .unwrap_or_else(|| panic!("no fix in: {msg}"));
    assert!(after.contains(fix), "expected fix {fix:?} in: {msg}");
}

/// The 1-based line of the first line of `file` containing `needle`.
fn line_of(file: &Path, needle: &str) -> u32 {
    let text = fs::read_to_string(file).unwrap();
    let i = text
        .lines()
        .position(|l| l.contains(needle))
        .unwrap_or_else(|| panic!("{needle:?} not in {}", file.display()));
    u32::try_from(i + 1).unwrap()
}

fn kind(e: &SspError) -> &'static str {
    match e {
        SspError::Path { .. } => "Path",
        SspError::Io { .. } => "Io",
        SspError::Archive { .. } => "Archive",
        SspError::Xml { .. } => "Xml",
        SspError::Unsupported { .. } => "Unsupported",
        SspError::UnknownElement { .. } => "UnknownElement",
        SspError::Invalid { .. } => "Invalid",
        SspError::UnknownReference { .. } => "UnknownReference",
        SspError::MissingFile { .. } => "MissingFile",
    }
}

struct Case {
    /// The file under `bad/`.
    file: &'static str,
    kind: &'static str,
    /// Text on the line the error must name.
    needle: &'static str,
    /// The element as the message must name it.
    element: &'static str,
    /// A piece of the fix.
    fix: &'static str,
    /// The file the error is in, if not `file` (under `bad/`).
    in_file: Option<&'static str>,
}

const fn case(
    file: &'static str,
    kind: &'static str,
    needle: &'static str,
    element: &'static str,
    fix: &'static str,
) -> Case {
    Case {
        file,
        kind,
        needle,
        element,
        fix,
        in_file: None,
    }
}

const CASES: &[Case] = &[
    // Malformed: the unclosed <ssd:Connector> is found where </ssd:Connectors> closes.
    case(
        "malformed.ssd",
        "Xml",
        "</ssd:Connectors>",
        "malformed XML",
        "correct the XML",
    ),
    case(
        "not_ssd.ssd",
        "Invalid",
        "<fmiModelDescription",
        "<fmiModelDescription>: is not an SSP system structure description",
        "<ssd:SystemStructureDescription",
    ),
    case(
        "missing_fmu.ssd",
        "MissingFile",
        "resources/missing.fmu",
        "<ssd:Component name=\"a\">: FMU \"resources/missing.fmu\" not found (no file /",
        "put the FMU there or correct source",
    ),
    case(
        "unknown_connector.ssd",
        "UnknownReference",
        "endConnector=\"uu\"",
        "<ssd:Connection>",
        "declare \"uu\" in the <ssd:Connectors> of \"b\", or use one of \"u\"",
    ),
    case(
        "unknown_component.ssd",
        "UnknownReference",
        "endElement=\"c\"",
        "<ssd:Connection>",
        "use one of the components \"a\", \"b\"",
    ),
    case(
        "nested_system.ssd",
        "Unsupported",
        "<ssd:System name=\"inner\"",
        "<ssd:System name=\"inner\">: not supported: a nested ssd:System",
        "flatten the system",
    ),
    case(
        "signal_dictionary_reference.ssd",
        "Unsupported",
        "<ssd:SignalDictionaryReference",
        "<ssd:SignalDictionaryReference name=\"bus\">",
        "direct connections",
    ),
    case(
        "signal_dictionaries.ssd",
        "Unsupported",
        "<ssd:SignalDictionaries>",
        "<ssd:SignalDictionaries>: not supported: signal dictionaries (ssb)",
        "connect the components' connectors directly",
    ),
    case(
        "system_connectors.ssd",
        "Unsupported",
        "<ssd:Connectors>",
        "<ssd:Connectors>: not supported: connectors of the system itself",
        "remove the system's <ssd:Connectors>",
    ),
    case(
        "component_type.ssd",
        "Unsupported",
        "type=\"application/x-ssp-definition\"",
        "<ssd:Component name=\"b\">: not supported: a component of type \"application/x-ssp-definition\"",
        "export the part as an FMI 2.0 co-simulation FMU",
    ),
    case(
        "model_exchange.ssd",
        "Unsupported",
        "implementation=\"ModelExchange\"",
        "<ssd:Component name=\"a\">: not supported: implementation=\"ModelExchange\"",
        "implementation=\"CoSimulation\"",
    ),
    case(
        "string_connector.ssd",
        "Unsupported",
        "<ssc:String/>",
        "<ssc:String>: not supported: connector \"label\" of type ssc:String",
        "connect only Real, Integer and Boolean variables",
    ),
    case(
        "enumeration_connector.ssd",
        "Unsupported",
        "<ssc:Enumeration",
        "<ssc:Enumeration name=\"Modes\">: not supported: connector \"mode\" of type ssc:Enumeration",
        "connect only Real, Integer and Boolean variables",
    ),
    case(
        "no_connector_type.ssd",
        "Invalid",
        "<ssd:Connector name=\"u\"",
        "<ssd:Connector name=\"u\">: declares no type",
        "<ssc:Real/>",
    ),
    case(
        "mapping_transformation.ssd",
        "Unsupported",
        "<ssc:BooleanMappingTransformation>",
        "<ssc:BooleanMappingTransformation>: not supported: the transformation",
        "only ssc:LinearTransformation is run",
    ),
    case(
        "unit_mismatch.ssd",
        "Invalid",
        "<ssd:Connection ",
        "<ssd:Connection>: a.y is in \"m\" but b.u is in \"mm\"",
        "suppressUnitConversion=\"true\"",
    ),
    case(
        "fed_twice.ssd",
        "Invalid",
        "      <ssd:Connection startElement=\"a\" startConnector=\"y\" endElement=\"b\" endConnector=\"u\"/>\n",
        "<ssd:Connection>: input b.u is fed twice",
        "remove one of the connections",
    ),
    case(
        "parameter_mapping.ssd",
        "Unsupported",
        "<ssd:ParameterMapping",
        "<ssd:ParameterMapping>: not supported: a parameter mapping",
        "remove the mapping",
    ),
    case(
        "string_parameter.ssd",
        "Unsupported",
        "<ssv:String",
        "<ssv:String>: not supported: parameter \"label\" of type ssv:String",
        "Real, Integer or Boolean parameter values only",
    ),
    case(
        "missing_ssv.ssd",
        "MissingFile",
        "parameters/missing.ssv",
        "<ssd:ParameterBinding>: parameter file \"parameters/missing.ssv\" not found",
        "add the .ssv file or correct source",
    ),
    Case {
        file: "bad_ssv.ssd",
        kind: "Invalid",
        needle: "name=\"Ki\"",
        element: "<ssv:Parameter name=\"Ki\">: has no value",
        fix: "<ssv:Real value=",
        in_file: Some("parameters/no_value.ssv"),
    },
    case(
        "unknown_element.ssd",
        "UnknownElement",
        "<ssd:Parameters/>",
        "<ssd:Parameters>: not an element of <ssd:Component>",
        "remove it",
    ),
    case(
        "osp_algorithm.ssd",
        "Unsupported",
        "<osp:EccoAlgorithm",
        "<osp:EccoAlgorithm>: not supported: the OSP algorithm osp:EccoAlgorithm",
        "<osp:FixedStepAlgorithm baseStepSize=",
    ),
    case(
        "bad_number.ssd",
        "Invalid",
        "baseStepSize=\"fast\"",
        "<osp:FixedStepAlgorithm>: baseStepSize=\"fast\" is not a finite number",
        "baseStepSize=\"0.01\"",
    ),
    case(
        "step_size_hint.ssd",
        "Invalid",
        "<osp:StepSizeHint",
        "<osp:StepSizeHint>: step size hint 0.015 s of component \"a\" is not a whole multiple \
         of the base step 0.01 s",
        "give a multiple of 0.01",
    ),
];

#[test]
fn every_bad_file_gives_a_one_line_error_naming_file_line_element_and_fix() {
    let dir = bad();
    let mut seen = Vec::new();
    for c in CASES {
        let path = dir.join(c.file);
        let e = match read::open(&path) {
            Ok(_) => panic!("{}: read without error", c.file),
            Err(e) => e,
        };
        eprintln!("{}: {e}", c.file);
        assert_eq!(kind(&e), c.kind, "{}: {e}", c.file);
        let in_file = c.in_file.map_or(path.clone(), |f| dir.join(f));
        let line = if c.needle.ends_with('\n') {
            // The second occurrence of a repeated line.
            let text = fs::read_to_string(&in_file).unwrap();
            let needle = c.needle.trim_end_matches('\n');
            let lines: Vec<usize> = text
                .lines()
                .enumerate()
                .filter(|(_, l)| *l == needle)
                .map(|(i, _)| i + 1)
                .collect();
            assert_eq!(lines.len(), 2, "{}", c.file);
            u32::try_from(lines[1]).unwrap()
        } else {
            line_of(&in_file, c.needle)
        };
        check_message(&e, &in_file, line, c.element, c.fix);
        if let Some(loc) = e.loc() {
            assert_eq!(loc.line, line, "{}", c.file);
            assert_eq!(loc.file, in_file, "{}", c.file);
        }
        seen.push(c.file);
    }
    // Every bad fixture is exercised.
    let mut files: Vec<String> = fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .filter(|n| n.ends_with(".ssd"))
        .collect();
    files.sort();
    for f in files {
        assert!(seen.contains(&f.as_str()), "bad/{f} has no case");
    }
}

#[test]
fn archive_errors() {
    let tmp = tempfile::tempdir().unwrap();

    // An FMU missing from the archive.
    let ssp = tmp.path().join("no_fmu.ssp");
    zip_dir(&valid(), &ssp, &|n| !n.ends_with("pi.fmu"), &|n| {
        n.to_string()
    });
    let e = read::open(&ssp).unwrap_err();
    let file = ssp.join("SystemStructure.ssd");
    let line = line_of(&valid().join("SystemStructure.ssd"), "name=\"pi_x\"");
    check_message(
        &e,
        &file,
        line,
        "<ssd:Component name=\"pi_x\">: FMU \"resources/pi.fmu\" is not in the archive",
        "add the FMU to the archive as resources/pi.fmu",
    );
    assert!(e.to_string().contains(&ssp.display().to_string()), "{e}");
    assert_eq!(kind(&e), "MissingFile");

    // A missing .ssv in an archive is named by the binding, in the archive.
    let ssp = tmp.path().join("no_ssv.ssp");
    zip_dir(&valid(), &ssp, &|n| !n.ends_with(".ssv"), &|n| {
        n.to_string()
    });
    let e = read::open(&ssp).unwrap_err();
    let line = line_of(&valid().join("SystemStructure.ssd"), "crane_mass.ssv");
    check_message(
        &e,
        &ssp.join("SystemStructure.ssd"),
        line,
        "<ssd:ParameterBinding>: parameter file \"parameters/crane_mass.ssv\" is not in the archive",
        "add the .ssv file",
    );

    // No SystemStructure.ssd at the root.
    let ssp = tmp.path().join("nested.ssp");
    zip_dir(&valid(), &ssp, &|_| true, &|n| format!("crane/{n}"));
    let e = read::open(&ssp).unwrap_err();
    let msg = e.to_string();
    assert_eq!(kind(&e), "Archive", "{msg}");
    assert!(!msg.contains('\n'));
    assert!(msg.starts_with(&ssp.display().to_string()), "{msg}");
    assert!(
        msg.contains(
            "no SystemStructure.ssd at the archive root (it holds crane/SystemStructure.ssd)"
        ),
        "{msg}"
    );
    assert!(
        msg.contains("fix: put the system description at SystemStructure.ssd"),
        "{msg}"
    );

    // Not a zip file.
    let ssp = tmp.path().join("text.ssp");
    fs::write(&ssp, "not a zip").unwrap();
    let e = read::open(&ssp).unwrap_err();
    let msg = e.to_string();
    assert_eq!(kind(&e), "Archive", "{msg}");
    assert!(
        msg.starts_with(&format!("{}: not a readable zip archive", ssp.display())),
        "{msg}"
    );
    assert!(msg.contains("fix: an .ssp must be a zip archive"), "{msg}");
}

#[test]
fn path_errors() {
    // A folder without SystemStructure.ssd names the .ssd files it holds.
    let e = read::open(&bad()).unwrap_err();
    let msg = e.to_string();
    assert_eq!(kind(&e), "Path", "{msg}");
    assert!(msg.starts_with(&format!(
        "{}: folder holds no SystemStructure.ssd",
        bad().display()
    )));
    assert!(
        msg.contains("fix: pass the .ssd file itself (bad_number.ssd, "),
        "{msg}"
    );

    let missing = fixtures().join("nowhere.ssp");
    let msg = read::open(&missing).unwrap_err().to_string();
    assert!(msg.starts_with(&format!(
        "{}: no such file or folder; fix: ",
        missing.display()
    )));

    let msg = read::open(&valid().join("resources/pi.fmu"))
        .unwrap_err()
        .to_string();
    assert!(
        msg.contains("neither an .ssp archive, an .ssd file nor a folder"),
        "{msg}"
    );
}

#[test]
fn valid_fixture_is_schema_valid_ssp() {
    let repo = fs::canonicalize(Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")).unwrap();
    let Some(schemas) = required_tools::ssp_schemas(&repo) else {
        return;
    };
    for (file, schema) in [
        ("SystemStructure.ssd", "SystemStructureDescription.xsd"),
        (
            "parameters/crane_mass.ssv",
            "SystemStructureParameterValues.xsd",
        ),
    ] {
        schemas.validate(&valid().join(file), schema);
    }
}

//! `cosim export-ssp`: the crane_pi archive (entries, wiring, determinism, FMPy's SSP 1.0 XSD)
//! and one-line errors for what cannot be exported. Running the archive in libcosim and FMPy
//! is tests/python/test_ssp_export.py.
#![allow(clippy::unwrap_used)]

use std::io::Read as _;
use std::path::{Path, PathBuf};
use std::process::Command;

#[path = "../../../../tests/support/required_tools.rs"]
mod required_tools;

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .and_then(Path::parent)
        .unwrap()
        .to_path_buf()
}

fn need_fmus() {
    for id in ["crane3d", "pi", "waveform", "sum"] {
        let fmu = repo().join("target/fmu").join(format!("{id}.fmu"));
        assert!(fmu.is_file(), "{} missing: run `cargo fmu`", fmu.display());
    }
}

/// Runs `cosim export-ssp` and returns (success, stdout, stderr).
fn export(args: &[&std::ffi::OsStr]) -> (bool, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_cosim"))
        .arg("export-ssp")
        .args(args)
        .output()
        .unwrap();
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn entries(ssp: &Path) -> Vec<(String, Vec<u8>)> {
    let mut zip = zip::ZipArchive::new(std::fs::File::open(ssp).unwrap()).unwrap();
    (0..zip.len())
        .map(|i| {
            let mut e = zip.by_index(i).unwrap();
            let mut bytes = Vec::new();
            e.read_to_end(&mut bytes).unwrap();
            (e.name().to_string(), bytes)
        })
        .collect()
}

#[test]
fn crane_pi_archive() {
    need_fmus();
    let dir = tempfile::tempdir().unwrap();
    let ssp = dir.path().join("crane_pi.ssp");
    let scenario = repo().join("scenarios/crane_pi.toml");
    let (ok, stdout, stderr) = export(&[scenario.as_os_str(), "-o".as_ref(), ssp.as_os_str()]);
    assert!(ok, "{stderr}");
    assert!(stdout.contains("5 components"), "{stdout}");

    let files = entries(&ssp);
    let names: Vec<&str> = files.iter().map(|(n, _)| n.as_str()).collect();
    assert_eq!(
        names,
        [
            "SystemStructure.ssd",
            "resources/waveform.fmu",
            "resources/pi.fmu",
            "resources/sum.fmu",
            "resources/crane3d.fmu"
        ]
    );
    for (name, bytes) in &files[1..] {
        let id = name.trim_start_matches("resources/");
        let built = std::fs::read(repo().join("target/fmu").join(id)).unwrap();
        assert!(*bytes == built, "{name} is not a copy of target/fmu/{id}");
    }

    let ssd = String::from_utf8(files[0].1.clone()).unwrap();
    let doc = roxmltree::Document::parse(&ssd).unwrap();
    let components: Vec<(&str, &str)> = doc
        .descendants()
        .filter(|n| n.has_tag_name("Component"))
        .map(|n| (n.attribute("name").unwrap(), n.attribute("source").unwrap()))
        .collect();
    assert_eq!(
        components,
        [
            ("ref_x", "resources/waveform.fmu"),
            ("pi_x", "resources/pi.fmu"),
            ("dist_ux", "resources/waveform.fmu"),
            ("sum_ux", "resources/sum.fmu"),
            ("plant", "resources/crane3d.fmu"),
        ]
    );
    let mut connections: Vec<String> = doc
        .descendants()
        .filter(|n| n.has_tag_name("Connection"))
        .map(|n| {
            let a = |k| n.attribute(k).unwrap();
            format!(
                "{}.{} -> {}.{}",
                a("startElement"),
                a("startConnector"),
                a("endElement"),
                a("endConnector")
            )
        })
        .collect();
    connections.sort();
    assert_eq!(
        connections,
        [
            "dist_ux.y -> sum_ux.b",
            "pi_x.u -> sum_ux.a",
            "plant.x -> pi_x.y",
            "ref_x.y -> pi_x.r",
            "sum_ux.y -> plant.ux",
        ]
    );
    for want in [
        r#"<ssv:Parameter name="final"><ssv:Real value="0.27"/></ssv:Parameter>"#,
        r#"<ssv:Parameter name="kind"><ssv:Integer value="1"/></ssv:Parameter>"#,
        r#"<ssv:Parameter name="limit"><ssv:Boolean value="true"/></ssv:Parameter>"#,
        r#"<ssv:Parameter name="Kp"><ssv:Real value="25.32"/></ssv:Parameter>"#,
        r#"<ssd:Connector name="x" kind="output"><ssc:Real unit="m"/></ssd:Connector>"#,
        r#"<osp:FixedStepAlgorithm baseStepSize="0.01"/>"#,
        r#"stopTime="10.0""#,
    ] {
        assert!(ssd.contains(want), "{want} missing in\n{ssd}");
    }

    // Deterministic: the same scenario gives the same bytes.
    let again = dir.path().join("again.ssp");
    let (ok, _, stderr) = export(&[scenario.as_os_str(), "-o".as_ref(), again.as_os_str()]);
    assert!(ok, "{stderr}");
    assert!(std::fs::read(&ssp).unwrap() == std::fs::read(&again).unwrap());

    // The .ssd validates against the SSP 1.0 XSD that FMPy ships.
    let Some(schemas) = required_tools::ssp_schemas(&repo()) else {
        return;
    };
    let ssd_path = dir.path().join("SystemStructure.ssd");
    std::fs::write(&ssd_path, &ssd).unwrap();
    schemas.validate(&ssd_path, "SystemStructureDescription.xsd");
}

/// Writes a crane scenario (absolute paths) with `extra` appended to its [plant] section.
fn crane_scenario(dir: &Path, model: &Path, extra: &str) -> PathBuf {
    let text = format!(
        r#"name = "t"
[run]
stop_time = 1.0
step = 0.01
[plant]
model = "{}"
{extra}
[[controller]]
name = "pi_x"
fmu = "{}"
inputs = {{ r = "ref.x", y = "plant.x" }}
outputs = {{ u = "plant.ux" }}
[[reference]]
name = "x"
signal = {{ kind = "step", time = 0.5, final = 0.27 }}
"#,
        model.display(),
        repo().join("target/fmu/pi.fmu").display()
    );
    let path = dir.join("s.toml");
    std::fs::write(&path, text).unwrap();
    path
}

fn assert_one_line_error(ok: bool, stderr: &str, must_contain: &[&str]) {
    assert!(!ok, "export should fail");
    let lines: Vec<&str> = stderr.lines().filter(|l| !l.trim().is_empty()).collect();
    assert_eq!(lines.len(), 1, "expected a one-line error, got:\n{stderr}");
    assert!(lines[0].starts_with("cosim: error: "), "{stderr}");
    for s in must_contain {
        assert!(lines[0].contains(s), "error should mention {s:?}: {stderr}");
    }
}

#[test]
fn what_cannot_be_exported_is_a_one_line_error_naming_it() {
    need_fmus();
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("x.ssp");
    let model = repo().join("models/crane3d.xml");
    let o = |p: &Path| p.as_os_str().to_owned();

    let s = crane_scenario(
        dir.path(),
        &model,
        "[[plant.point_mass]]\nbody = \"payload\"\nmass = 0.1",
    );
    let (ok, _, stderr) = export(&[&o(&s), "-o".as_ref(), &o(&out)]);
    assert_one_line_error(ok, &stderr, &["plant.point_mass[0]", "payload"]);

    let s = crane_scenario(
        dir.path(),
        &model,
        "[[plant.load]]\nkind = \"joint_impulse\"\njoint = \"x\"\ntime = 1\nimpulse = 1",
    );
    let (ok, _, stderr) = export(&[&o(&s), "-o".as_ref(), &o(&out)]);
    assert_one_line_error(ok, &stderr, &["plant.load[0]", "joint_impulse"]);

    let s = crane_scenario(dir.path(), &model, "mass_scale = { nobody = 2.0 }");
    let (ok, _, stderr) = export(&[&o(&s), "-o".as_ref(), &o(&out)]);
    assert_one_line_error(
        ok,
        &stderr,
        &["plant.mass_scale.nobody", "mass_scale.payload"],
    );

    // A model without a plant FMU: the error names the FMU and how to build it.
    let other = dir.path().join("mycrane.xml");
    std::fs::copy(&model, &other).unwrap();
    let s = crane_scenario(dir.path(), &other, "");
    let (ok, _, stderr) = export(&[&o(&s), "-o".as_ref(), &o(&out)]);
    assert_one_line_error(ok, &stderr, &["mycrane.fmu", "cargo fmu mycrane"]);

    let s = crane_scenario(dir.path(), &model, "");
    let (ok, _, stderr) = export(&[&o(&s), "-o".as_ref(), &o(&dir.path().join("x.zip"))]);
    assert_one_line_error(ok, &stderr, &["x.zip", ".ssp"]);

    assert!(!out.exists(), "a failed export leaves no archive");
    // The same scenario without the bad keys exports.
    let (ok, _, stderr) = export(&[&o(&s), "-o".as_ref(), &o(&out)]);
    assert!(ok, "{stderr}");
}

#[test]
fn what_is_written_reads_back_the_same() {
    need_fmus();
    let scenario = cosim_scenario::Scenario::load(repo().join("scenarios/crane_pi.toml")).unwrap();
    let exported = cosim_ssp::export::export(&scenario).unwrap();
    let text = cosim_ssp::write::write_ssd(&exported.system);
    let root = tempfile::tempdir().unwrap();
    let ssd = root.path().join("SystemStructure.ssd");
    let back = cosim_ssp::read::parse_ssd(&text, &ssd, root.path()).unwrap();
    // The reader resolves each source against the archive's root.
    let mut want = exported.system.clone();
    for c in &mut want.components {
        c.source = root.path().join(&c.source);
    }
    assert_eq!(back, want);
}

//! The `cosim` command line as a user meets it: help texts and one-line errors for bad input.
#![allow(clippy::unwrap_used)]

use std::path::{Path, PathBuf};
use std::process::Command;

fn cosim() -> Command {
    Command::new(env!("CARGO_BIN_EXE_cosim"))
}

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .and_then(Path::parent)
        .unwrap()
        .to_path_buf()
}

/// Runs cosim and returns (exit success, stderr).
fn run(args: &[&str]) -> (bool, String) {
    let out = cosim().args(args).output().unwrap();
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn assert_one_line_error(stderr: &str, must_contain: &[&str]) {
    let lines: Vec<&str> = stderr.lines().filter(|l| !l.trim().is_empty()).collect();
    assert_eq!(lines.len(), 1, "expected a one-line error, got:\n{stderr}");
    assert!(lines[0].starts_with("cosim: error: "), "{stderr}");
    for s in must_contain {
        assert!(lines[0].contains(s), "error should mention {s:?}: {stderr}");
    }
}

/// Writes a scenario next to the repo's models so relative paths resolve.
fn scenario(dir: &Path, body: &str) -> PathBuf {
    let path = dir.join("s.toml");
    let model = repo().join("models/crane3d.xml");
    std::fs::write(&path, body.replace("MODEL", &model.display().to_string())).unwrap();
    path
}

const GOOD: &str = r#"
name = "t"
[run]
stop_time = 0.1
step = 0.01
[plant]
model = "MODEL"
"#;

#[test]
fn help_explains_commands_and_scenario_format() {
    let out = cosim().arg("--help").output().unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success());
    assert!(text.contains("run") && text.contains("Examples"), "{text}");
    let out = cosim().args(["run", "--help"]).output().unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    for s in [
        "SCENARIO FORMAT",
        "[[controller]]",
        "cosim/<name>/frame",
        "--no-telemetry",
        "signals.csv",
    ] {
        assert!(text.contains(s), "run --help lacks {s:?}:\n{text}");
    }
}

#[test]
fn missing_scenario_file_is_a_one_line_error() {
    let (ok, err) = run(&["run", "no/such/scenario.toml", "--no-telemetry"]);
    assert!(!ok);
    assert_one_line_error(&err, &["no/such/scenario.toml", "not found"]);
}

#[test]
fn malformed_scenario_names_file_and_problem() {
    let dir = tempfile::tempdir().unwrap();
    let path = scenario(dir.path(), "name = \"t\"\n[run\nstop_time = 1");
    let (ok, err) = run(&["run", path.to_str().unwrap(), "--no-telemetry"]);
    assert!(!ok);
    assert_one_line_error(&err, &["s.toml", "malformed"]);
}

#[test]
fn unknown_key_is_named() {
    let dir = tempfile::tempdir().unwrap();
    let path = scenario(
        dir.path(),
        &GOOD.replace("step = 0.01", "step = 0.01\nstop_tim = 3"),
    );
    let (ok, err) = run(&["run", path.to_str().unwrap(), "--no-telemetry"]);
    assert!(!ok);
    assert_one_line_error(&err, &["s.toml", "stop_tim"]);
}

#[test]
fn invalid_value_names_key_and_fix() {
    let dir = tempfile::tempdir().unwrap();
    let path = scenario(dir.path(), &GOOD.replace("step = 0.01", "step = 0"));
    let (ok, err) = run(&["run", path.to_str().unwrap(), "--no-telemetry"]);
    assert!(!ok);
    assert_one_line_error(&err, &["s.toml", "run.step", "positive"]);
}

#[test]
fn missing_fmu_is_a_one_line_error_with_the_fix() {
    let dir = tempfile::tempdir().unwrap();
    let body = format!(
        "{GOOD}\n[[controller]]\nname = \"c\"\nfmu = \"{}\"\n",
        dir.path().join("absent.fmu").display()
    );
    let path = scenario(dir.path(), &body);
    let (ok, err) = run(&["run", path.to_str().unwrap(), "--no-telemetry"]);
    assert!(!ok);
    assert_one_line_error(&err, &["absent.fmu", "not found", "cargo fmu"]);
}

#[test]
fn unknown_plant_signal_lists_the_valid_ones() {
    let dir = tempfile::tempdir().unwrap();
    let body = format!(
        "{GOOD}\n[[disturbance]]\ntarget = \"plant.nope\"\nsignal = {{ kind = \"constant\", value = 1.0 }}\n"
    );
    let path = scenario(dir.path(), &body);
    let (ok, err) = run(&["run", path.to_str().unwrap(), "--no-telemetry"]);
    assert!(!ok);
    assert_one_line_error(&err, &["nope", "ux"]);
}

#[test]
fn plant_only_run_writes_results() {
    let dir = tempfile::tempdir().unwrap();
    let path = scenario(dir.path(), GOOD);
    let out = dir.path().join("out");
    let (ok, err) = run(&[
        "run",
        path.to_str().unwrap(),
        "--no-telemetry",
        "--quiet",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(ok, "{err}");
    let csv = std::fs::read_to_string(out.join("signals.csv")).unwrap();
    assert!(csv.starts_with("time [s],"), "{csv}");
    assert_eq!(
        csv.lines().count(),
        1 + 11,
        "header + t = 0 … 0.1 s at 10 ms"
    );
}

/// `cosim design --fmu` packages through the `package-controllers` executable (a release build
/// of controller-fmu, found from `target/debug/cosim` in `../release/`): the FMU carries the
/// designed parameters.
#[test]
fn design_fmu_packages_the_designed_parameters() {
    let dir = tempfile::tempdir().unwrap();
    let fmu_dir = dir.path().join("fmu");
    let out = cosim()
        .args([
            "design", "fopi", "--plant", "crane-y", "--pm", "43", "--json",
        ])
        .arg("--out-dir")
        .arg(dir.path())
        .arg("--fmu")
        .arg(&fmu_dir)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        out.status.success(),
        "{stderr}(the packager: `cargo build --release -p controller-fmu`)"
    );
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let fmu = PathBuf::from(json["fmu"].as_str().unwrap());
    assert_eq!(fmu, fmu_dir.join("fopi.fmu"));
    let mut z = zip::ZipArchive::new(std::fs::File::open(&fmu).unwrap()).unwrap();
    let mut read = |name: &str| {
        let mut s = String::new();
        std::io::Read::read_to_string(&mut z.by_name(name).unwrap(), &mut s).unwrap();
        s
    };
    assert!(read("modelDescription.xml").contains("modelIdentifier=\"fopi\""));
    let starts = read("resources/start_values.txt");
    for (name, value) in json["parameters"].as_object().unwrap() {
        let value = value.as_f64().unwrap();
        let line = starts
            .lines()
            .find_map(|l| l.strip_prefix(&format!("{name} = ")))
            .unwrap_or_else(|| panic!("{name} missing from:\n{starts}"));
        // serde_json's default float parsing may be an ulp off; the packager's is exact.
        let packaged = line.trim().parse::<f64>().unwrap();
        assert!(
            (packaged - value).abs() <= f64::EPSILON * value.abs(),
            "{name}: {packaged} packaged, {value} designed"
        );
    }
}

/// The plant-FMU example runs from the command line under both algorithms, and says once which
/// inputs are left unconnected.
#[test]
fn general_form_runs_and_names_unconnected_inputs_once() {
    for id in ["pi", "crane3d"] {
        assert!(
            repo().join(format!("target/fmu/{id}.fmu")).is_file(),
            "run `cargo fmu` first"
        );
    }
    let dir = tempfile::tempdir().unwrap();
    let scenario = repo().join("scenarios/crane_pi_plant_fmu.toml");
    for algorithm in ["gauss-seidel", "jacobi"] {
        let out = dir.path().join(algorithm);
        let o = cosim()
            .args([
                "run",
                scenario.to_str().unwrap(),
                "--no-telemetry",
                "--stop-time",
                "0.5",
            ])
            .args(["--algorithm", algorithm, "--out", out.to_str().unwrap()])
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(o.status.success(), "{err}");
        assert_eq!(err.matches("unconnected").count(), 1, "{err}");
        assert!(err.contains("crane.uy, crane.uz"), "{err}");
        let csv = std::fs::read_to_string(out.join("signals.csv")).unwrap();
        assert!(
            csv.starts_with("time [s],ref.x [m],pi_x.u [1],crane.x [m]"),
            "{csv}"
        );
        let run: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("run.json")).unwrap()).unwrap();
        assert_eq!(run["algorithm"], algorithm);
        assert_eq!(run["stepping_order"], serde_json::json!(["pi_x", "crane"]));
    }
    let out = cosim().args(["run", "--help"]).output().unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("[[connection]]")
            && text.contains("crane_pi_plant_fmu.toml")
            && text.contains("fmu_chain.toml"),
        "{text}"
    );
}

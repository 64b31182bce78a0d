//! `cosim run system.ssp`: the exported crane_pi runs with Gauss–Seidel (as an archive, into
//! `results/<system name>` by default, and extracted, as a folder and as an `.ssd` file); a bad
//! SSP is the reader's one-line error with a non-zero exit. Step-for-step agreement of
//! `--algorithm jacobi` with libcosim is tests/python/test_ssp_parity.py.
#![allow(clippy::unwrap_used)]

use std::path::{Path, PathBuf};
use std::process::Command;

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .and_then(Path::parent)
        .unwrap()
        .to_path_buf()
}

/// Runs `cosim` in `dir`; returns (success, stderr).
fn cosim(dir: &Path, args: &[&str]) -> (bool, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_cosim"))
        .current_dir(dir)
        .args(args)
        .output()
        .unwrap();
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// crane_pi exported to `dir/crane_pi.ssp`, and extracted into `dir/extracted`.
fn exported(dir: &Path) -> (PathBuf, PathBuf) {
    for id in ["crane3d", "pi", "waveform", "sum"] {
        let fmu = repo().join("target/fmu").join(format!("{id}.fmu"));
        assert!(fmu.is_file(), "{} missing: run `cargo fmu`", fmu.display());
    }
    let ssp = dir.join("crane_pi.ssp");
    let scenario = repo().join("scenarios/crane_pi.toml");
    let (ok, err) = cosim(
        dir,
        &[
            "export-ssp",
            scenario.to_str().unwrap(),
            "-o",
            ssp.to_str().unwrap(),
            "-q",
        ],
    );
    assert!(ok, "{err}");
    let extracted = dir.join("extracted");
    zip::ZipArchive::new(std::fs::File::open(&ssp).unwrap())
        .unwrap()
        .extract(&extracted)
        .unwrap();
    (ssp, extracted)
}

/// The CSV's header and its column `name` (`name [unit]` in the header).
fn column(csv: &Path, name: &str) -> (Vec<String>, Vec<f64>) {
    let text = std::fs::read_to_string(csv).unwrap();
    let mut lines = text.lines();
    let header: Vec<String> = lines
        .next()
        .unwrap()
        .split(',')
        .map(|h| h.split(" [").next().unwrap().to_string())
        .collect();
    let i = header.iter().position(|h| h == name).unwrap();
    let values = lines
        .map(|l| l.split(',').nth(i).unwrap().parse().unwrap())
        .collect();
    (header, values)
}

#[test]
fn exported_crane_pi_runs_with_gauss_seidel_as_archive_folder_and_ssd() {
    let dir = tempfile::tempdir().unwrap();
    let (ssp, extracted) = exported(dir.path());
    // The archive, into the default results/<system name>.
    let (ok, err) = cosim(
        dir.path(),
        &["run", ssp.to_str().unwrap(), "--no-telemetry", "-q"],
    );
    assert!(ok, "{err}");
    let results = dir.path().join("results/crane_pi");
    for f in ["signals.csv", "run.json", "plot.svg"] {
        assert!(results.join(f).is_file(), "{f} missing");
    }
    let (header, x) = column(&results.join("signals.csv"), "plant.x");
    assert_eq!(
        header[..6],
        [
            "time",
            "ref_x.y",
            "pi_x.u",
            "dist_ux.y",
            "sum_ux.y",
            "plant.x"
        ]
    );
    assert_eq!(x.len(), 1001);
    assert!((x[1000] - 0.27).abs() < 0.02 * 0.27, "x(10) = {}", x[1000]);
    let run: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(results.join("run.json")).unwrap()).unwrap();
    assert_eq!(run["name"], "crane_pi");
    assert_eq!(run["source"], "ssp");
    assert_eq!(run["algorithm"], "gauss-seidel");
    assert_eq!(run["outcome"]["state"], "finished");

    // The same system as a folder and as an .ssd file, with a shorter stop time: the same
    // signals as the archive's, up to there.
    let ssd = extracted.join("SystemStructure.ssd");
    for (what, path) in [("folder", &extracted), ("ssd", &ssd)] {
        let out = dir.path().join(what);
        let (ok, err) = cosim(
            dir.path(),
            &[
                "run",
                path.to_str().unwrap(),
                "--no-telemetry",
                "-q",
                "--stop-time",
                "2",
                "--out",
                out.to_str().unwrap(),
            ],
        );
        assert!(ok, "{what}: {err}");
        let (_, short) = column(&out.join("signals.csv"), "plant.x");
        assert_eq!(short.len(), 201, "{what}");
        assert_eq!(short[..], x[..201], "{what}");
    }
}

#[test]
fn a_bad_ssp_is_the_readers_one_line_error_and_a_failure() {
    let dir = tempfile::tempdir().unwrap();
    let (_, extracted) = exported(dir.path());
    std::fs::remove_file(extracted.join("resources/pi.fmu")).unwrap();
    let (ok, err) = cosim(
        dir.path(),
        &["run", extracted.to_str().unwrap(), "--no-telemetry", "-q"],
    );
    assert!(!ok, "a run with a missing FMU succeeded");
    let lines: Vec<&str> = err.lines().collect();
    assert_eq!(lines.len(), 1, "{err}");
    let line = lines[0];
    assert!(
        line.starts_with("cosim: error: ")
            && line.contains("SystemStructure.ssd:")
            && line.contains("pi_x")
            && line.contains("pi.fmu")
            && line.contains("fix:"),
        "{line}"
    );
    assert!(!dir.path().join("results").exists(), "results were written");

    // An SSP whose experiment has no stop time names the file and the option.
    let ssd = extracted.join("SystemStructure.ssd");
    std::fs::copy(
        repo().join("target/fmu/pi.fmu"),
        extracted.join("resources/pi.fmu"),
    )
    .unwrap();
    let text = std::fs::read_to_string(&ssd).unwrap();
    assert!(text.contains(" stopTime=\"10.0\""));
    std::fs::write(&ssd, text.replace(" stopTime=\"10.0\"", "")).unwrap();
    let (ok, err) = cosim(
        dir.path(),
        &["run", ssd.to_str().unwrap(), "--no-telemetry", "-q"],
    );
    assert!(!ok);
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(
        err.contains("SystemStructure.ssd")
            && err.contains("stopTime")
            && err.contains("--stop-time"),
        "{err}"
    );
}

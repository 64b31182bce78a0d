//! `cosim sweep` and `--set`: overrides reach the plant perturbations, runs go in parallel, and
//! the summary holds one row per combination.
#![allow(clippy::unwrap_used)]

use std::path::{Path, PathBuf};
use std::process::Command;

fn scenario(dir: &Path) -> PathBuf {
    let model = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../models/crane3d.xml");
    let path = dir.join("open_loop.toml");
    // Open loop: a constant 0.2 PWM on the x drive for 1 s, the plant alone.
    std::fs::write(
        &path,
        format!(
            "name = \"open_loop\"\n[run]\nstop_time = 1.0\nstep = 0.01\n[plant]\nmodel = \"{}\"\n\
             [[disturbance]]\ntarget = \"plant.ux\"\nsignal = {{ kind = \"constant\", value = 0.2 }}\n\
             [[reference]]\nname = \"zero\"\nsignal = {{ kind = \"constant\", value = 0.0 }}\n\
             [[metrics]]\nsignal = \"plant.x\"\nreference = \"ref.zero\"\n",
            model.display()
        ),
    )
    .unwrap();
    path
}

fn final_x(summary: &str, run: usize) -> f64 {
    let header: Vec<&str> = summary.lines().next().unwrap().split(',').collect();
    let col = header.iter().position(|h| *h == "plant.x final").unwrap();
    summary
        .lines()
        .nth(1 + run)
        .unwrap()
        .split(',')
        .nth(col)
        .unwrap()
        .parse()
        .unwrap()
}

#[test]
fn gain_sweep_scales_the_open_loop_response() {
    let dir = tempfile::tempdir().unwrap();
    let s = scenario(dir.path());
    let out = dir.path().join("sweep");
    let o = Command::new(env!("CARGO_BIN_EXE_cosim"))
        .args([
            "sweep",
            s.to_str().unwrap(),
            "--set",
            "plant.gain_scale.ux=1,2",
            "--set",
            "run.stop_time=0.5,1.0",
        ])
        .args(["--quiet", "--jobs", "2", "--out", out.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let summary = std::fs::read_to_string(out.join("sweep.csv")).unwrap();
    assert_eq!(summary.lines().count(), 1 + 4, "{summary}");
    assert!(
        summary
            .lines()
            .next()
            .unwrap()
            .starts_with("run,plant.gain_scale.ux,run.stop_time,outcome")
    );
    // Row order: gain 1 (0.5 s, 1 s), gain 2 (0.5 s, 1 s). The drive is linear in its gain, so
    // twice the gain moves the rail twice as far; the swinging payload couples back only at
    // second order in its small angle, hence the 1 % tolerance.
    let (x1, x2) = (final_x(&summary, 1), final_x(&summary, 3));
    assert!(x1 > 0.005, "the rail moved {x1} m");
    assert!(
        (x2 / x1 - 2.0).abs() < 0.02,
        "x(gain 2)/x(gain 1) = {}",
        x2 / x1
    );
    assert!(final_x(&summary, 0) < x1, "0.5 s moves less than 1 s");
    for i in 0..4 {
        assert!(out.join(format!("run-{i}/signals.csv")).is_file());
    }
    assert!(out.join("sweep.svg").is_file());
}

/// `cosim run` of the open-loop scenario with one `--set`: it must fail; returns stderr.
fn run_failing_with(set: &str) -> String {
    let dir = tempfile::tempdir().unwrap();
    let s = scenario(dir.path());
    let o = Command::new(env!("CARGO_BIN_EXE_cosim"))
        .args(["run", s.to_str().unwrap(), "--no-telemetry", "--set", set])
        .output()
        .unwrap();
    assert!(!o.status.success(), "--set {set} should fail");
    String::from_utf8_lossy(&o.stderr).into_owned()
}

#[test]
fn set_with_an_unknown_entry_names_it() {
    let err = run_failing_with("controller.nope.parameters.Kp=1");
    assert!(
        err.contains("controller.nope")
            && err.contains("no [[controller]]")
            && err.contains("open_loop.toml"),
        "{err}"
    );
}

#[test]
fn set_of_an_unknown_body_lists_the_bodies() {
    let err = run_failing_with("plant.mass_scale.wagon=1.2");
    assert!(err.contains("wagon") && err.contains("cart"), "{err}");
}

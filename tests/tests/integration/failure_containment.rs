//! A controller FMU that fails mid-run (here: it refuses a NaN input, as FMI2.md's policy
//! says) stops the run with an error naming the instance, the call and the time, and everything
//! recorded up to then is on disk.
#![allow(clippy::unwrap_used)]

use cosim_run::{RunOptions, execute};
use cosim_scenario::Scenario;
use cosim_scenario::overrides::parse_override;
use integration_tests::{built_fmu, repo_root};

#[test]
fn failing_fmu_is_contained_and_the_recording_is_kept() {
    built_fmu("pi");
    // The reference turns into NaN at t = 1 s.
    let overrides =
        ["reference.x.signal={ kind = \"step\", time = 1.0, initial = 0.27, final = nan }"]
            .map(|o| parse_override(o).unwrap());
    let mut scenario =
        Scenario::load_with(repo_root().join("scenarios/crane_pi.toml"), &overrides).unwrap();
    scenario.telemetry.enabled = false;
    let dir = tempfile::tempdir().unwrap();
    let opts = RunOptions::new(dir.path());
    let report = execute(&scenario, &opts).unwrap();
    let err = format!("{:#}", report.outcome.unwrap_err());
    assert!(
        err.contains("pi_x") && err.contains("fmi2SetReal") && err.contains("t = 1 s"),
        "{err}"
    );
    // The FMU said why, through its logger.
    assert!(
        err.to_lowercase().contains("nan") || err.contains("not finite"),
        "{err}"
    );
    // Rows t = 0 … 0.99 s were recorded and written.
    let csv = std::fs::read_to_string(dir.path().join("signals.csv")).unwrap();
    assert_eq!(
        csv.lines().count(),
        1 + 100,
        "header + 100 rows before the failure"
    );
    let run: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("run.json")).unwrap())
            .unwrap();
    assert_eq!(run["outcome"]["state"], "failed");
    assert_eq!(run["outcome"]["rows"], 100);
}

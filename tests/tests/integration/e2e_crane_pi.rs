//! The crane PI scenario through the engine as a library: it reaches the reference despite the
//! input disturbance, and the same scenario gives bit-identical results twice.
#![allow(clippy::unwrap_used)]

use cosim_core::engine::{Engine, Recording};
use cosim_scenario::Scenario;
use integration_tests::{built_fmu, repo_root};

fn run_once() -> Recording {
    built_fmu("pi");
    let mut scenario = Scenario::load(repo_root().join("scenarios/crane_pi.toml")).unwrap();
    scenario.telemetry.enabled = false;
    let mut engine = Engine::from_system(&scenario.system(), false).unwrap();
    let mut recording = Recording::default();
    engine.run(&mut [&mut recording]).unwrap();
    recording
}

#[test]
fn crane_pi_reaches_reference_and_is_deterministic() {
    let a = run_once();
    let x = a.column("plant.x").unwrap();
    let r = a.column("ref.x").unwrap();
    let t = a.column("time").unwrap();
    assert_eq!(t.len(), 1001);
    // Before the step at 0.5 s nothing moves; at the end x is at the 0.27 m reference
    // although a 0.3 input disturbance acts from 5 s on (integral action). The payload's
    // swing (≈0.7 Hz, lightly damped, not in the paper's linear model) keeps x moving by a few
    // mm, so the check is on the mean over the last 2 s (within 1 %) and the final value (3 %).
    assert!(x[..50].iter().all(|v| v.abs() < 1e-9));
    let tail = &x[x.len() - 201..];
    let mean = tail.iter().sum::<f64>() / tail.len() as f64;
    assert!(
        (mean - 0.27).abs() < 0.01 * 0.27,
        "mean x over the last 2 s = {mean} m"
    );
    let final_x = *x.last().unwrap();
    assert!(
        (final_x - 0.27).abs() < 0.03 * 0.27,
        "final x = {final_x} m"
    );
    assert_eq!(*r.last().unwrap(), 0.27);
    // The disturbance really acts: the applied input is the controller output + 0.3 after 5 s.
    let u = a.column("pi_x.u").unwrap();
    let applied = a.column("plant.ux").unwrap();
    assert_eq!(applied[400], u[400]);
    assert!((applied[800] - (u[800] + 0.3)).abs() < 1e-12);
    let b = run_once();
    assert_eq!(a.data.len(), b.data.len());
    assert!(
        a.data
            .iter()
            .zip(&b.data)
            .all(|(p, q)| p.to_bits() == q.to_bits()),
        "runs differ"
    );
}

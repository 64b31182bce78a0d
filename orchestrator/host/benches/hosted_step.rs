//! Microseconds per communication step of crane_pi with its PI controller FMU in-process,
//! hosted in a process of its own (`host = "process"`: one socket round trip per step), and
//! hosted with `on_fault = "restore"` (a serialized snapshot every simulated second and the
//! frames kept for a replay). Prints each, the ratio to in-process and the cost added per
//! step. The engine alone, no observer: what hosting adds to the loop.
//!
//! Run: `cargo bench -p cosim-host --bench hosted_step [-- STEPS]` (after `cargo fmu`; the
//! controller FMU is `$CARGO_TARGET_DIR/fmu/pi.fmu` where that exists, else the scenario's).
//! Run without `--bench` (`cargo test --benches`), it takes 20 steps: a check that it runs.

use std::path::{Path, PathBuf};
use std::time::Instant;

use cosim_core::engine::Engine;
use cosim_core::{FmuCache, Session};
use cosim_host::{HostCommand, ProcessHosts};
use cosim_scenario::{OnFault, Scenario};

/// Steps timed per variant unless the command line gives a number (10 simulated minutes).
const STEPS: u64 = 60_000;
/// Steps of a run that only checks that every variant runs.
const SMOKE_STEPS: u64 = 20;

/// The workspace, two folders above this crate.
const REPO: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../..");

fn scenario(steps: u64, host: &str, on_fault: OnFault) -> Scenario {
    let mut s = Scenario::load(Path::new(REPO).join("scenarios/crane_pi.toml"))
        .unwrap_or_else(|e| panic!("{e}"));
    s.run.stop_time = steps as f64 * s.run.step;
    s.telemetry.enabled = false;
    let built = std::env::var_os("CARGO_TARGET_DIR").map(|d| PathBuf::from(d).join("fmu/pi.fmu"));
    for c in &mut s.controllers {
        if let Some(f) = built.as_ref().filter(|f| f.is_file()) {
            c.fmu = f.clone();
        }
        c.host = Some(host.to_string());
        c.on_fault = Some(on_fault);
    }
    s
}

/// Seconds of wall time per step of `steps` steps, from the first to the last.
fn time_steps(s: &Scenario, steps: u64, hosts: &ProcessHosts, cache: &FmuCache) -> f64 {
    let system = cosim_scenario::system::from_scenario(s);
    let engine = Engine::from_system_hosted(&system, false, cache, Some(hosts))
        .unwrap_or_else(|e| panic!("{e}"));
    let mut session = Session::new(engine);
    session.start().unwrap_or_else(|e| panic!("{e}"));
    let started = Instant::now();
    let done = session.step(steps).unwrap_or_else(|e| panic!("{e}"));
    let wall = started.elapsed().as_secs_f64();
    assert_eq!(done, steps, "the run ended early");
    wall / steps as f64
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    // A test runner listing the binary's tests: it has none.
    if args.iter().any(|a| a == "--list") {
        return;
    }
    // `cargo bench` passes --bench; run as a test (`cargo test --benches`), it is a smoke run.
    let default = if args.iter().any(|a| a == "--bench") {
        STEPS
    } else {
        SMOKE_STEPS
    };
    let steps = args
        .iter()
        .find_map(|a| a.parse::<u64>().ok())
        .unwrap_or(default)
        .max(1);
    let hosts = ProcessHosts::new(HostCommand::new(env!("CARGO_BIN_EXE_cosim-host"), &[]));
    let cache = FmuCache::new();
    let variants = [
        ("in-process", "local", OnFault::Fail),
        ("in a process", "process", OnFault::Fail),
        (
            "in a process, on_fault = restore",
            "process",
            OnFault::Restore,
        ),
    ];
    let us: Vec<f64> = variants
        .iter()
        .map(|(_, host, on_fault)| {
            1e6 * time_steps(&scenario(steps, host, *on_fault), steps, &hosts, &cache)
        })
        .collect();
    println!("crane_pi, {steps} communication steps, µs per step:");
    for ((name, ..), t) in variants.iter().zip(&us) {
        println!(
            "  {name:<34} {t:>9.2} µs   ratio {:>6.2}   added {:>8.2} µs",
            t / us[0],
            t - us[0]
        );
    }
}

//! Runs a scenario file as `cosim run` does, with all its outputs, into a folder of your
//! choice, and prints where they are and the step-response metrics.
//!
//! `cargo run -p cosim-examples --example run_scenario [SCENARIO] [OUT_DIR]`

use cosim_run::{RunOptions, execute};
use cosim_scenario::Scenario;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let file = args.next().map_or_else(
        || cosim_examples::path("scenarios/crane_pi.toml"),
        Into::into,
    );
    let out = args.next().unwrap_or_else(|| "results/example_run".into());
    let mut scenario = Scenario::load(&file)?;
    scenario.telemetry.enabled = false; // no Zenoh session for an example
    let report = execute(&scenario, &RunOptions::new(&out))?;
    println!("{} rows written to {}", report.rows, report.csv.display());
    for m in &report.metrics {
        println!("{m:?}");
    }
    Ok(())
}

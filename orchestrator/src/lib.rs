//! Co-simulation engine: loads FMI 2.0 controller FMUs, steps them against a MuJoCo plant,
//! records every signal, measures the response and publishes it over Zenoh.

pub mod cli;
pub mod engine;
pub mod fmi;
pub mod metrics;
pub mod overrides;
pub mod plot;
pub mod runner;
pub mod scenario;
pub mod telemetry;

//! Co-simulation engine: loads FMI 2.0 controller FMUs, steps them against a MuJoCo plant,
//! streams every signal to disk, measures the response and publishes it over Zenoh.

pub mod allocator;
pub mod channels;
pub mod cli;
pub mod csv;
pub mod engine;
pub mod fmi;
pub mod foxglove;
pub mod interrupt;
pub mod mcap;
pub mod metrics;
pub mod observer;
pub mod overrides;
pub mod plot;
pub mod reproduce;
pub mod rows;
pub mod runner;
pub mod scenario;
mod spill;
pub mod ssp;
pub mod study;
pub mod system;
pub mod telemetry;

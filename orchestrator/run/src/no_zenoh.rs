//! A run built without Zenoh (cosim-run's `zenoh` feature off): the telemetry functions the run
//! calls, with nothing to publish to.

use std::time::Instant;

use cosim_core::engine::Engine;
use cosim_core::observer::{Observer, RecordingError};
use cosim_outputs::metrics::StepMetrics;

use crate::{Job, RunError, RunOptions};

/// Built without Zenoh (cosim-run's `zenoh` feature off), a job that asks for telemetry runs
/// without it, and says so once: its results are the same either way.
pub(crate) fn start_telemetry(
    job: &Job,
    _opts: &RunOptions,
    _engine: &Engine,
    _meta: &serde_json::Value,
    _deadline: Instant,
) -> Result<Option<NoTelemetry>, RunError> {
    if job.telemetry.enabled {
        eprintln!(
            "cosim: note: telemetry is off: this cosim was built without Zenoh (scripts/demo.sh \
             builds it so, to build faster); `cargo build --release -p cosim` builds it with \
             Zenoh, for `cosim watch` and other subscribers"
        );
    }
    Ok(None)
}

/// The telemetry of a build without Zenoh: there is none, and a value of this type cannot be
/// made, so the code that would finish it is never reached.
pub(crate) enum NoTelemetry {}

pub(crate) type Telemetry = NoTelemetry;

impl Observer for NoTelemetry {
    fn step(&mut self, _step: u64, _values: &[f64]) -> Result<(), RecordingError> {
        match *self {}
    }
}

pub(crate) fn close_telemetry(
    t: NoTelemetry,
    _state: &str,
    _metrics: &[StepMetrics],
    _rows: u64,
) -> Result<(), RunError> {
    match t {}
}

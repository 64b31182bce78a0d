//! Live outputs of a running system: [`telemetry`] publishes every row over Zenoh (and answers
//! the run's metadata queries), [`foxglove`] serves the run's channels to Foxglove over a
//! WebSocket; [`watch`] follows a run from another process. The only crate of the orchestrator, with `cosim-host`, that links zenoh and tokio.

//!
//! Zenoh comes with the `zenoh` feature (the default): without it, [`telemetry`] and [`watch`]
//! are left out and the crate links tokio alone.

pub mod foxglove;
#[cfg(feature = "zenoh")]
pub mod telemetry;
#[cfg(feature = "zenoh")]
pub mod watch;

/// Encoding schema of the telemetry's frame payload (`run.json` names it, with or without
/// Zenoh built in); bump when the layout changes.
pub const FRAME_SCHEMA: &str = "cosim-frame-v1";

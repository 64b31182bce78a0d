//! Live outputs of a running system: [`telemetry`] publishes every row over Zenoh (and answers
//! the run's metadata queries), [`foxglove`] serves the run's channels to Foxglove over a
//! WebSocket; [`watch`] follows a run from another process. The only crate of the orchestrator, with `cosim-host`, that links zenoh and tokio.

pub mod foxglove;
pub mod telemetry;
pub mod watch;

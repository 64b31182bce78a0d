//! The co-simulation core: a typed [`system`] (components, typed ports, connections,
//! disturbances, the experiment), its pure [`system::wiring`], the [`engine`] that steps it
//! (Gauss–Seidel, Jacobi, step multiples) through one [`engine::Component`] trait, the
//! [`observer`] trait every output implements, the [`session`] that drives a run step by step
//! (get and set by name, input overrides, whole-system snapshots, rows in memory), the
//! [`cache`] of loaded FMUs, and the stop flag of [`interrupt`].
//!
//! It knows no file format, no network and no command line: scenarios and SSP files are read
//! into a [`system::model::System`] by `cosim-scenario` and `cosim-ssp`, outputs are observers
//! of `cosim-outputs` and `cosim-live`.

pub mod cache;
pub mod engine;
pub mod interrupt;
pub mod observer;
pub mod session;
pub mod system;

pub use cache::{FmuCache, InstancePool};
pub use engine::{Engine, EngineError};
pub use session::Session;

//! The co-simulation core: a typed [`system`] (components, typed ports, connections,
//! disturbances, the experiment), its pure [`system::wiring`], the [`engine`] that steps it
//! (Gauss–Seidel, Jacobi, step multiples), the [`observer`] trait every output implements, and
//! the stop flag of [`interrupt`].
//!
//! It knows no file format, no network and no command line: scenarios and SSP files are read
//! into a [`system::model::System`] by `cosim-scenario` and `cosim-ssp`, outputs are observers
//! of `cosim-outputs` and `cosim-live`.

pub mod engine;
pub mod interrupt;
pub mod observer;
pub mod system;

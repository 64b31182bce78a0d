//! The FMI 2.0 C ABI and the modelDescription vocabulary, written once for both sides of the
//! interface: the exporter (`controller-fmu`, which implements the `fmi2*` functions) and the
//! importer (the orchestrator, which loads them with libloading).
//!
//! Two hand-written copies of a C ABI drift apart silently: a mismatched argument type is not a
//! compile error but undefined behaviour in someone else's process. With one copy, the exporter
//! proves its signatures against the same types the importer calls through
//! ([`assert_exports!`]), and both read and write the same XML spellings.
//!
//! Written by hand rather than taken from `fmi-sys` because that crate runs bindgen at build
//! time and therefore needs libclang; the few typedefs below are all either side uses. Names
//! follow `fmi2TypesPlatform.h` and `fmi2FunctionTypes.h` so the code reads like the standard.

#![deny(clippy::unwrap_used, clippy::expect_used, clippy::panic, clippy::todo)]

mod functions;
mod types;
mod vocabulary;

pub use functions::*;
pub use types::*;
pub use vocabulary::{Causality, Initial, Variability, XmlName};

//! The FMI 3.0 C ABI, written once for both sides of the interface, as `fmi2-abi` is for
//! FMI 2.0: the exporter proves its `fmi3*` definitions against these types
//! ([`assert_exports!`]) and an importer resolves the symbols as the same types.
//!
//! Written by hand (no bindgen, so no libclang at build time); names follow
//! `fmi3PlatformTypes.h` and `fmi3FunctionTypes.h`.

#![deny(clippy::unwrap_used, clippy::expect_used, clippy::panic, clippy::todo)]

mod functions;
mod types;

pub use functions::*;
pub use types::*;

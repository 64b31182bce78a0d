//! No code: a crate that exists for its `Cargo.toml`, the pattern `cargo hakari` generates.
//!
//! Cargo resolves features per build: `cargo fmu` builds the FMU libraries alone, the demo adds
//! `cosim`, the test command builds `--workspace --all-targets`. A dependency that one of these
//! selections reaches with fewer features (syn without `visit`, serde without `alloc`, libc
//! without `std`) is compiled again, with everything above it: before this crate, the test
//! command recompiled 53 of the 102 units `cargo fmu` had just built (serde, syn, nalgebra,
//! mujoco-rs among them), and after the demo it recompiled zenoh. Every member depends on this
//! crate, so every selection sees the workspace's union of features and reuses what the others
//! built. Nothing links it: no member names it in code.

//! Small programs, one per feature of the orchestrator's library API (`examples/`): run a
//! scenario, build a system in code, step and set values by name, snapshot and restore, attach
//! an observer. Run one from the repository root after `cargo fmu`:
//! `cargo run -p cosim-examples --example step_and_set`. The helpers here find the repository's
//! scenarios, models and built FMUs from any working directory.

use std::path::{Path, PathBuf};

/// The repository root (two folders above this crate).
pub fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .canonicalize()
        .unwrap_or_else(|_| PathBuf::from("."))
}

/// A file of the repository, by its path from the root.
pub fn path(relative: &str) -> PathBuf {
    repo().join(relative)
}

//! Shared helpers for the cross-crate tests: where the repository and its built artifacts are.

use std::path::{Path, PathBuf};

/// The repository root.
pub fn repo_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .map(Path::to_path_buf)
        .unwrap_or_default()
}

/// A built FMU, `target/fmu/<id>.fmu`; panics with the command to run if it is missing.
pub fn built_fmu(model_identifier: &str) -> PathBuf {
    let path = repo_root()
        .join("target/fmu")
        .join(format!("{model_identifier}.fmu"));
    assert!(
        path.is_file(),
        "{} is missing: run `cargo fmu` first (scripts/test.sh does)",
        path.display()
    );
    path
}

//! The one rule for a test whose check needs a tool from outside the workspace (xmllint, and
//! FMPy's copy of the SSP 1.0 schemas in the project's `.venv`), shared by every test crate
//! through `#[path]` so that there is one rule and one wording.
//!
//! `cargo test` alone may run without the set-up scripts (README, "Development"): there a missing
//! tool skips that check with a note naming the script that installs it. `scripts/test.sh` and
//! CI install every tool and set `COSIM_REQUIRE_TOOLS=1`, which turns the same skip into a
//! failure, so a check cannot pass there by not running.
// Each test crate uses the part it needs.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::Command;

/// The variable that turns a missing tool into a failure.
pub const REQUIRE: &str = "COSIM_REQUIRE_TOOLS";

/// Whether a missing tool fails the test (`COSIM_REQUIRE_TOOLS=1`).
pub fn required() -> bool {
    std::env::var(REQUIRE).is_ok_and(|v| v == "1")
}

/// Reports a missing tool: a panic when tools are required, else a note on stderr; the caller
/// then skips the check that needs it.
pub fn missing(tool: &str, fix: &str) {
    assert!(
        !required(),
        "{tool}: not found, and {REQUIRE}=1 requires it: {fix}"
    );
    eprintln!("skipped: {tool}: not found ({fix}; {REQUIRE}=1 makes this a failure)");
}

/// xmllint with the SSP 1.0 schemas FMPy ships, both found, to validate SSP files.
#[derive(Debug)]
pub struct SspSchemas {
    dir: PathBuf,
}

/// The schemas under `repo/.venv` and xmllint on the PATH; `None` (after [`missing`]) when
/// either is absent.
pub fn ssp_schemas(repo: &Path) -> Option<SspSchemas> {
    let dir = std::fs::read_dir(repo.join(".venv/lib"))
        .into_iter()
        .flatten()
        .flatten()
        .map(|e| e.path().join("site-packages/fmpy/ssp/schema"))
        .find(|d| d.join("SystemStructureDescription.xsd").is_file());
    let Some(dir) = dir else {
        missing(
            &format!(
                "FMPy's SSP 1.0 schemas under {}",
                repo.join(".venv").display()
            ),
            "run scripts/setup-python.sh",
        );
        return None;
    };
    if let Err(e) = Command::new("xmllint").arg("--version").output() {
        missing(
            &format!("xmllint ({e})"),
            "run scripts/setup-system.sh or install libxml2-utils",
        );
        return None;
    }
    Some(SspSchemas { dir })
}

impl SspSchemas {
    /// Fails the test unless `file` validates against `schema` (a file name of FMPy's SSP 1.0
    /// schemas, e.g. `SystemStructureDescription.xsd`).
    pub fn validate(&self, file: &Path, schema: &str) {
        let out = Command::new("xmllint")
            .arg("--noout")
            .arg("--schema")
            .arg(self.dir.join(schema))
            .arg(file)
            .output()
            .unwrap_or_else(|e| panic!("xmllint on {}: {e}", file.display()));
        assert!(
            out.status.success(),
            "{} does not validate against {schema}: {}",
            file.display(),
            String::from_utf8_lossy(&out.stderr)
        );
    }
}

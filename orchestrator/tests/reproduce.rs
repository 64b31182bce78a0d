//! `cosim reproduce --design` and the committed `docs/reproduction.md`: the test regenerates the
//! report with the `cosim` binary into a temporary file and fails if the committed one differs,
//! so the report can never go stale unnoticed. control-math is optimised in the dev profile (root
//! Cargo.toml), which keeps the full recomputation to seconds in a debug build.
#![allow(clippy::unwrap_used)]

use std::path::Path;
use std::process::Command;

const STALE: &str = "docs/reproduction.md is stale: run `cosim reproduce --design`";

#[test]
fn committed_reproduction_report_is_current() {
    let repo = Path::new(env!("CARGO_MANIFEST_DIR")).parent().unwrap();
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("reproduction.md");
    let run = Command::new(env!("CARGO_BIN_EXE_cosim"))
        .args(["reproduce", "--design", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(
        run.status.success(),
        "cosim reproduce --design failed:\n{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let stdout = String::from_utf8_lossy(&run.stdout);
    assert!(
        stdout.contains("wrote ") && stdout.contains("mismatches"),
        "{stdout}"
    );

    let fresh = std::fs::read_to_string(&out).unwrap();
    assert!(
        fresh.starts_with("# Reproduction of the papers' design figures")
            && fresh.contains("| match |"),
        "the regenerated report is not a reproduction report:\n{fresh}"
    );
    let committed = std::fs::read_to_string(repo.join("docs/reproduction.md"))
        .unwrap_or_else(|e| panic!("{STALE} (cannot read it: {e})"));
    if committed != fresh {
        let (a, b): (Vec<&str>, Vec<&str>) = (committed.lines().collect(), fresh.lines().collect());
        let line = (0..a.len().max(b.len()))
            .find(|&i| a.get(i) != b.get(i))
            .unwrap_or(a.len());
        let show = |v: &[&str]| {
            v.get(line)
                .map_or("<end of file>".to_owned(), |l| l.to_string())
        };
        panic!(
            "{STALE}\nfirst difference at line {}:\n  committed:   {}\n  regenerated: {}",
            line + 1,
            show(&a),
            show(&b)
        );
    }
}

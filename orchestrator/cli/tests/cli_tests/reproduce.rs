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
    let repo = Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .and_then(Path::parent)
        .unwrap();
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

const SIM_STALE: &str = "docs/reproduction-sim.md or docs/figures/ is stale: run `cosim reproduce --sim` from the repository root";

/// `cosim reproduce --sim` in-process (the engine, not a child `cosim`; the four papers in
/// parallel threads): the regenerated report and every figure must equal the committed ones.
/// Needs the FMUs of `cargo fmu`.
#[test]
fn committed_simulation_report_and_figures_are_current() {
    let repo = Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .and_then(Path::parent)
        .unwrap();
    let dir = tempfile::tempdir().unwrap();
    let (report, figures) = (
        dir.path().join("reproduction-sim.md"),
        dir.path().join("figures"),
    );
    let claims = cosim_papers::reproduce::reproduce(repo, &report, &figures)
        .unwrap_or_else(|e| panic!("cosim reproduce --sim failed: {e}"));
    // Every paper has its claims, and the verdicts are not all one way.
    for paper in ["000", "001", "002", "003"] {
        assert!(
            claims.iter().any(|c| c.paper == paper),
            "no claim of paper {paper}"
        );
    }
    let holds = claims
        .iter()
        .filter(|c| c.verdict.outcome() == cosim_papers::reproduce::Outcome::Holds)
        .count();
    assert!(
        holds > 0 && holds < claims.len(),
        "{holds} of {} hold",
        claims.len()
    );

    let committed = std::fs::read_to_string(repo.join("docs/reproduction-sim.md"))
        .unwrap_or_else(|e| panic!("{SIM_STALE} (cannot read it: {e})"));
    let fresh = std::fs::read_to_string(&report).unwrap();
    if committed != fresh {
        let line = committed
            .lines()
            .zip(fresh.lines())
            .position(|(a, b)| a != b)
            .unwrap_or(committed.lines().count().min(fresh.lines().count()));
        panic!(
            "{SIM_STALE}\nfirst difference at line {}:\n  committed:   {}\n  regenerated: {}",
            line + 1,
            committed.lines().nth(line).unwrap_or("<end of file>"),
            fresh.lines().nth(line).unwrap_or("<end of file>")
        );
    }
    let list = |d: &Path| {
        let mut v: Vec<String> = std::fs::read_dir(d)
            .unwrap()
            .map(|e| e.unwrap().file_name().into_string().unwrap())
            .collect();
        v.sort();
        v
    };
    let names = list(&figures);
    assert_eq!(
        list(&repo.join("docs/figures")),
        names,
        "{SIM_STALE}: the figures differ"
    );
    for name in names {
        let a = std::fs::read(repo.join("docs/figures").join(&name)).unwrap();
        let b = std::fs::read(figures.join(&name)).unwrap();
        assert!(a == b, "{SIM_STALE}: docs/figures/{name} differs");
    }
}

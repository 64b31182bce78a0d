//! Rules for the tests themselves: a check cannot pass by not running. A test skips a check only
//! through `tests/support/required_tools.rs` (where the README allows a tool to be absent, and
//! never under `COSIM_REQUIRE_TOOLS=1`): no Rust test prints a skip of its own or is
//! `#[ignore]`d, and no Python test calls `pytest.skip`, `importorskip` or a skip mark.

#![allow(clippy::expect_used)]
use std::path::{Path, PathBuf};

use super::architecture::{relative, rust_files, workspace};

/// The one place a Rust test may skip a check.
const SKIP_RULE: &str = "tests/support/required_tools.rs";

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("repository root")
        .to_path_buf()
}

/// Every `tests/` and `benches/` file of every workspace crate, and the shared support files.
fn test_sources() -> Vec<PathBuf> {
    let mut files: Vec<PathBuf> = workspace()
        .iter()
        .flat_map(|m| [m.dir.join("tests"), m.dir.join("benches")])
        .flat_map(|d| rust_files(&d))
        .collect();
    files.extend(rust_files(&repo().join("tests/support")));
    files.sort();
    files.dedup();
    files
}

/// The text of each `eprintln!(…)` in `text`, with its line.
fn eprintlns(text: &str) -> Vec<(usize, &str)> {
    text.match_indices("eprintln!(")
        .map(|(at, _)| {
            let rest = &text[at..];
            let end = rest.find(");").map_or(rest.len(), |e| e + 2);
            (text[..at].lines().count().max(1), &rest[..end])
        })
        .collect()
}

/// The offences of one Rust test file: its own skip notes and `#[ignore]`s.
fn rust_offences(file: &Path, text: &str) -> Vec<String> {
    let name = relative(file);
    if name == SKIP_RULE {
        return Vec::new();
    }
    let mut out: Vec<String> = eprintlns(text)
        .into_iter()
        .filter(|(_, call)| call.to_lowercase().contains("skip"))
        .map(|(line, _)| format!("{name}:{line}: prints a skip of its own"))
        .collect();
    for (i, l) in text.lines().enumerate() {
        if l.trim_start().starts_with("#[ignore") {
            out.push(format!("{name}:{}: #[ignore]", i + 1));
        }
    }
    out
}

/// The offences of one Python test file.
fn python_offences(name: &str, text: &str) -> Vec<String> {
    let patterns = ["pytest.skip(", "importorskip(", "mark.skip", "skipif"];
    text.lines()
        .enumerate()
        .filter(|(_, l)| patterns.iter().any(|p| l.contains(p)))
        .map(|(i, _)| format!("{name}:{}: skips with pytest", i + 1))
        .collect()
}

#[test]
fn tests_skip_a_check_only_through_the_required_tools_rule() {
    let mut offences = Vec::new();
    for file in test_sources() {
        let text = std::fs::read_to_string(&file).expect("a test source");
        offences.extend(rust_offences(&file, &text));
    }
    let python = repo().join("tests/python");
    let mut py: Vec<PathBuf> = std::fs::read_dir(&python)
        .expect("tests/python")
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|x| x == "py"))
        .collect();
    py.sort();
    assert!(!py.is_empty(), "no Python tests under {}", python.display());
    for file in py {
        let text = std::fs::read_to_string(&file).expect("a Python test");
        offences.extend(python_offences(&relative(&file), &text));
    }
    assert!(
        offences.is_empty(),
        "a check that skips passes without running; skip only through {SKIP_RULE} (a tool the \
         README allows to be absent) or fail naming the fix:\n{}",
        offences.join("\n")
    );
}

#[test]
fn the_skip_scanner_finds_a_skip() {
    let f = Path::new("x/tests/a.rs");
    // Spelled in pieces so that this file does not hold what it looks for.
    let print = concat!("eprint", "ln!(");
    let rust = format!(
        "fn t() {{\n    {print}\n        \"note: xmllint missing, check skipped\"\n    );\n    \
         return;\n}}\n#[ig{}]\nfn u() {{}}\n",
        "nore"
    );
    assert_eq!(
        rust_offences(f, &rust).len(),
        2,
        "{:?}",
        rust_offences(f, &rust)
    );
    assert!(rust_offences(f, &format!("{print}\"{{id}}: leaves the limit\");")).is_empty());
    assert_eq!(
        python_offences(
            "t.py",
            "import pytest\npytest.skip('no tool')\n@pytest.mark.skipif(True, reason='')\n"
        )
        .len(),
        2
    );
}

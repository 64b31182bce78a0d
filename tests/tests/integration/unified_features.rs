//! Every build selection compiles each dependency with the features the workspace's test build
//! gives it, so no selection recompiles what another has built (`workspace-hack/src/lib.rs`).
//!
//! Cargo resolves features per selection of packages, and a dependency reached with fewer
//! features in one selection is compiled again, with everything built on it. The selections
//! checked are the ones the README's commands make, each against the test command's
//! `--workspace --all-targets`: every (package, features) node of its graph must be a node of
//! the workspace's.

#![allow(clippy::expect_used)]
use std::collections::BTreeSet;

use super::architecture::{cargo_stdout, workspace};

/// The `(package, features)` nodes of `cargo tree` with these selection arguments.
fn nodes(selection: &[&str], edges: &str) -> BTreeSet<String> {
    let mut args = vec!["tree", "--offline", "--prefix", "none", "-e", edges];
    args.extend(["-f", "{p} [{f}]"]);
    args.extend(selection);
    String::from_utf8_lossy(&cargo_stdout(&args))
        .lines()
        .map(|l| l.trim_end_matches(" (*)").to_owned())
        // Workspace members are compiled per selection anyway; only dependencies are shared.
        .filter(|l| !l.is_empty() && !l.contains(" (/"))
        .collect()
}

/// The selections the README's commands build, with the command that builds each.
const SELECTIONS: &[(&str, &[&str])] = &[
    (
        "`cargo fmu` (the alias runs fmu-build)",
        &["-p", "fmu-build"],
    ),
    (
        "`cargo fmu` (fmu-build's build of the FMU libraries)",
        &["-p", "controller-fmu", "-p", "plant-fmu"],
    ),
    (
        "scripts/demo.sh (its first build: `cosim` without Zenoh)",
        &[
            "-p",
            "fmu-build",
            "-p",
            "controller-fmu",
            "-p",
            "plant-fmu",
            "-p",
            "cosim",
            "--no-default-features",
        ],
    ),
    (
        "scripts/demo.sh's last build",
        &["-p", "cosim", "--no-default-features"],
    ),
    (
        "`cargo cosim`, `cargo build --release -p cosim`",
        &["-p", "cosim"],
    ),
    (
        "scripts/setup-python.sh (maturin builds the Python package alone)",
        &["-p", "cosim-py"],
    ),
];

#[test]
fn every_selection_builds_its_dependencies_with_the_workspaces_features() {
    let whole = nodes(&["--workspace"], "normal,build,dev");
    let missing: Vec<String> = std::thread::scope(|s| {
        let handles: Vec<_> = SELECTIONS
            .iter()
            .map(|(what, selection)| {
                let whole = &whole;
                s.spawn(move || {
                    nodes(selection, "normal,build")
                        .into_iter()
                        .filter(|n| !whole.contains(n))
                        .map(|n| format!("{what} builds {n}"))
                        .collect::<Vec<_>>()
                })
            })
            .collect();
        handles
            .into_iter()
            .flat_map(|h| h.join().expect("cargo tree thread"))
            .collect()
    });
    assert!(
        missing.is_empty(),
        "dependencies built with other features than the test command gives them, so compiled \
         twice:\n  {}\nFix: list the package in workspace-hack/Cargo.toml with the workspace's \
         features (`cargo tree --workspace -e features -i PACKAGE` shows who enables which), as \
         a build-dependency if it is compiled for proc macros or build scripts",
        missing.join("\n  ")
    );
}

#[test]
fn every_member_depends_on_the_workspace_hack() {
    let lacking: Vec<String> = workspace()
        .iter()
        .filter(|m| m.name != "workspace-hack" && !m.has_normal_dependency("workspace-hack"))
        .map(|m| m.name.clone())
        .collect();
    assert!(
        lacking.is_empty(),
        "{lacking:?} do not depend on workspace-hack; add `workspace-hack.workspace = true` to \
         their [dependencies]"
    );
}

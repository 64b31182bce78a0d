//! The workspace's crate graph keeps the FMU libraries at the edge: no crate depends on a crate
//! that builds a cdylib (an FMU binary). Linking one would put its exported `fmi2*` symbols into
//! the dependent binary (`cosim` loads FMUs itself) and tie the dependent to one FMU family; the
//! FMU families are reached through their packagers and the export layer instead.

#![allow(clippy::expect_used)]
use std::collections::HashSet;
use std::process::Command;

#[test]
fn no_crate_depends_on_a_cdylib_crate() {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let out = Command::new(cargo)
        .args([
            "metadata",
            "--format-version",
            "1",
            "--no-deps",
            "--offline",
        ])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("cargo metadata runs");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let meta: serde_json::Value = serde_json::from_slice(&out.stdout).expect("metadata is JSON");
    let packages = meta["packages"].as_array().expect("packages");
    let cdylibs: HashSet<&str> = packages
        .iter()
        .filter(|p| {
            p["targets"].as_array().into_iter().flatten().any(|t| {
                t["crate_types"]
                    .as_array()
                    .into_iter()
                    .flatten()
                    .any(|c| c == "cdylib")
            })
        })
        .filter_map(|p| p["name"].as_str())
        .collect();
    // The two FMU families; if this changes, the architecture changed: update the docs too.
    assert_eq!(cdylibs, HashSet::from(["controller-fmu", "plant-fmu"]));
    for p in packages {
        for d in p["dependencies"].as_array().into_iter().flatten() {
            let (from, to) = (
                p["name"].as_str().unwrap_or(""),
                d["name"].as_str().unwrap_or(""),
            );
            assert!(
                !cdylibs.contains(to),
                "`{from}` depends on the cdylib crate `{to}`: reach an FMU family through its \
                 packager or the fmi2-export layer instead"
            );
        }
    }
}

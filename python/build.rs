//! The extension finds the libmujoco shipped beside it in the package (`cosim/`) through an
//! `$ORIGIN` run path, as the plant FMUs do (plant-fmu/build.rs): the workspace's linker
//! wrapper sees the `$ORIGIN` run path and adds no build-tree path. The build copies the
//! library it links against into the package's source folder (git-ignored), so that maturin
//! puts it in every wheel and a plain `pip install ./python` is complete.
use std::path::{Path, PathBuf};

fn main() {
    println!("cargo::rustc-cdylib-link-arg=-Wl,-rpath,$ORIGIN");
    println!("cargo::rerun-if-env-changed=MUJOCO_DYNAMIC_LINK_DIR");
    let Some(dir) = std::env::var_os("MUJOCO_DYNAMIC_LINK_DIR").map(PathBuf::from) else {
        println!(
            "cargo::error=MUJOCO_DYNAMIC_LINK_DIR is not set; fix: build from the workspace \
             (its .cargo/config.toml sets it) after scripts/setup-mujoco.sh"
        );
        return;
    };
    let Some(library) = versioned_library(&dir) else {
        println!(
            "cargo::error=no libmujoco.so.<version> in {}; fix: run scripts/setup-mujoco.sh",
            dir.display()
        );
        return;
    };
    println!("cargo::rerun-if-changed={}", library.display());
    let package = Path::new(env!("CARGO_MANIFEST_DIR")).join("pysrc/cosim");
    let Some(name) = library.file_name() else {
        return;
    };
    let target = package.join(name);
    let same = |a: &Path, b: &Path| match (std::fs::metadata(a), std::fs::metadata(b)) {
        (Ok(a), Ok(b)) => a.len() == b.len(),
        _ => false,
    };
    if !same(&library, &target)
        && let Err(e) = std::fs::copy(&library, &target)
    {
        println!(
            "cargo::error=cannot copy {} to {}: {e}",
            library.display(),
            target.display()
        );
    }
}

/// `libmujoco.so.X.Y.Z` in `dir` (the name the extension's `DT_NEEDED` holds).
fn versioned_library(dir: &Path) -> Option<PathBuf> {
    std::fs::read_dir(dir)
        .ok()?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .find(|p| {
            p.file_name()
                .and_then(|n| n.to_str())
                .is_some_and(|n| n.starts_with("libmujoco.so.") && n.len() > "libmujoco.so.".len())
        })
}

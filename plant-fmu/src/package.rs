//! Packaging plants: the export layer's archive writer, plus the model files under
//! `resources/` and MuJoCo's shared library beside the FMU binary.

use std::path::{Path, PathBuf};

use fmi2_export::model::FmiVersion;
pub use fmi2_export::package::PackageError;
use fmi2_export::package::{self as export, Archive};

use crate::registry::{self, PlantSpec};

/// File name of the shared library cargo builds for this crate.
pub const CDYLIB_NAME: &str = "libplant_fmu.so";

/// MuJoCo's library as the FMU binary links it (its soname), bundled beside it (in
/// `binaries/linux64/` or, FMI 3, `binaries/x86_64-linux/`).
pub const MUJOCO_LIBRARY: &str = "libmujoco.so.3.17.0";

/// The release build of this crate's shared library.
pub fn locate_cdylib() -> Result<PathBuf, PackageError> {
    export::locate_cdylib(CDYLIB_NAME, "plant-fmu")
}

/// The MuJoCo library to bundle: `MUJOCO_DYNAMIC_LINK_DIR` (what the build linked against,
/// set by `.cargo/config.toml`), else `.deps/mujoco/lib` of the current directory.
pub fn locate_mujoco() -> Result<PathBuf, PackageError> {
    let dirs: Vec<PathBuf> = std::env::var_os("MUJOCO_DYNAMIC_LINK_DIR")
        .map(PathBuf::from)
        .into_iter()
        .chain([PathBuf::from(".deps/mujoco/lib")])
        .collect();
    dirs.iter()
        .map(|d| d.join(MUJOCO_LIBRARY))
        .find(|p| p.is_file())
        .ok_or_else(|| {
            let list: Vec<String> = dirs.iter().map(|d| d.display().to_string()).collect();
            PackageError(format!(
                "{MUJOCO_LIBRARY} not found in {}; run scripts/setup-mujoco.sh",
                list.join(", ")
            ))
        })
}

/// Writes `<out_dir>/<id>.fmu` for `spec` with the model files of `models_dir`, the plant
/// library `library` and the MuJoCo library `mujoco`, as an archive of FMI version `fmi`.
/// Returns the archive's path.
pub fn package_plant(
    fmi: FmiVersion,
    spec: &PlantSpec,
    overrides: &[(String, f64)],
    models_dir: &Path,
    library: &Path,
    mujoco: &Path,
    out_dir: &Path,
) -> Result<PathBuf, PackageError> {
    let info = registry::describe(spec, models_dir)?;
    let starts = info.apply_overrides(overrides)?;
    export::verify_library(library, &info, Some(models_dir), fmi)?;
    let read =
        |p: &Path| std::fs::read(p).map_err(|e| PackageError(format!("{}: {e}", p.display())));
    let mut extra = Vec::new();
    for file in spec.files {
        extra.push((
            format!("resources/{file}"),
            read(&models_dir.join(file))?,
            0o644,
        ));
    }
    extra.extend(export::start_values_entry(overrides));
    extra.push((
        format!("{}/{MUJOCO_LIBRARY}", fmi.binaries_dir()),
        read(mujoco)?,
        0o755,
    ));
    export::write_fmu(
        Archive {
            info: &info,
            starts: &starts,
            library,
            extra,
            fmi,
        },
        out_dir,
    )
}

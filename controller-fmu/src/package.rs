//! Packaging controllers: the export layer's archive writer with this family's library and its
//! start-value overrides.

use std::path::{Path, PathBuf};

pub use fmi2_export::package::{PackageError, verify_library};

use fmi2_export::model::FmiVersion;

use crate::registry;

/// File name of the shared library cargo builds for this crate.
pub const CDYLIB_NAME: &str = "libcontroller_fmu.so";

/// The release build of this crate's shared library (see
/// [`fmi2_export::package::locate_cdylib`]).
pub fn locate_cdylib() -> Result<PathBuf, PackageError> {
    fmi2_export::package::locate_cdylib(CDYLIB_NAME, "controller-fmu")
}

/// Packages one registered controller with overridden parameter start values (the entry point
/// design tools use to ship tuned controllers, through `cargo fmu NAME --set K=V`). `library`
/// defaults to [`locate_cdylib`]. Returns the archive's path.
pub fn package_controller(
    model_identifier: &str,
    overrides: &[(String, f64)],
    library: Option<&Path>,
    out_dir: &Path,
) -> Result<PathBuf, PackageError> {
    package_controller_as(
        FmiVersion::Fmi2,
        model_identifier,
        overrides,
        library,
        out_dir,
    )
}

/// [`package_controller`] as an FMI 2 or FMI 3 archive (the same library serves both).
pub fn package_controller_as(
    fmi: FmiVersion,
    model_identifier: &str,
    overrides: &[(String, f64)],
    library: Option<&Path>,
    out_dir: &Path,
) -> Result<PathBuf, PackageError> {
    let info = registry::find(model_identifier).ok_or_else(|| {
        let known: Vec<&str> = registry::CONTROLLERS
            .iter()
            .map(|c| c.model_identifier.as_ref())
            .collect();
        PackageError(format!(
            "unknown controller `{model_identifier}` (available: {})",
            known.join(", ")
        ))
    })?;
    let starts = info.apply_overrides(overrides)?;
    let library = match library {
        Some(p) => p.to_path_buf(),
        None => locate_cdylib()?,
    };
    verify_library(&library, info, None, fmi)?;
    fmi2_export::package::write_fmu(
        fmi2_export::package::Archive {
            info,
            starts: &starts,
            library: &library,
            extra: fmi2_export::package::start_values_entry(overrides),
            fmi,
        },
        out_dir,
    )
}

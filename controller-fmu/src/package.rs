//! Writing `<modelIdentifier>.fmu` archives.
//!
//! An archive holds `modelDescription.xml`, the shared library as
//! `binaries/linux64/<modelIdentifier>.so` (the same library for every controller: it selects the
//! controller by GUID), `documentation/index.html` generated from the variable table, and, when
//! parameters were overridden, `resources/start_values.txt` (see [`crate::resources`]). Entries use
//! forward slashes and a fixed timestamp, so the same inputs give the same bytes.

use std::io::Write as _;
use std::path::{Path, PathBuf};

use zip::CompressionMethod;
use zip::write::SimpleFileOptions;

use crate::controller::ControllerInfo;
use crate::description;
use crate::reference;
use crate::registry;
use crate::resources::{self, START_VALUES_FILE};

/// Why packaging failed.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct PackageError(pub String);

impl std::fmt::Display for PackageError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for PackageError {}

fn err(message: impl Into<String>) -> PackageError {
    PackageError(message.into())
}

/// File name of the shared library cargo builds for this crate.
pub const CDYLIB_NAME: &str = "libcontroller_fmu.so";

/// Finds the release shared library: next to the running executable (cargo puts binaries and the
/// cdylib in the same profile directory, wherever the target directory is), else under
/// `$CARGO_TARGET_DIR/release`. In each place both `<profile>/` and `<profile>/deps/` are looked
/// at and the newest file wins: `cargo run --bin` refreshes only the `deps/` copy, so the top-level
/// one can be stale. [`verify_library`] then proves the choice.
pub fn locate_cdylib() -> Result<PathBuf, PackageError> {
    let mut dirs = Vec::new();
    if let Ok(exe) = std::env::current_exe()
        && let Some(dir) = exe.parent()
    {
        dirs.push(dir.to_path_buf());
        // Test and bench executables live one level deeper, in <profile>/deps.
        if let Some(up) = dir.parent() {
            dirs.push(up.to_path_buf());
        }
    }
    if let Some(t) = std::env::var_os("CARGO_TARGET_DIR") {
        dirs.push(Path::new(&t).join("release"));
    }
    let tried: Vec<PathBuf> = dirs
        .iter()
        .flat_map(|d| [d.join(CDYLIB_NAME), d.join("deps").join(CDYLIB_NAME)])
        .collect();
    let modified = |p: &PathBuf| std::fs::metadata(p).and_then(|m| m.modified()).ok();
    tried
        .iter()
        .filter(|p| p.is_file())
        .max_by_key(|p| modified(p))
        .cloned()
        .ok_or_else(|| {
            let list: Vec<String> = tried.iter().map(|p| p.display().to_string()).collect();
            err(format!(
                "{CDYLIB_NAME} not found (looked at {}); build it with `cargo build --release -p controller-fmu`",
                list.join(", ")
            ))
        })
}

/// Loads `library` and checks that its `fmi2Instantiate` accepts the GUID of `info`'s
/// description, i.e. that the binary was built from the same interface as this packager.
/// A stale library is the classic way to ship an FMU that every importer rejects.
pub fn verify_library(library: &Path, info: &ControllerInfo) -> Result<(), PackageError> {
    use crate::fmi2::{
        FMI2_CO_SIMULATION, fmi2CallbackFunctions, fmi2FreeInstanceTYPE, fmi2InstantiateTYPE,
    };
    let fail = |what: String| err(format!("{}: {what}", library.display()));
    // SAFETY: the library is our own cdylib; loading it runs no initializers besides Rust's.
    let lib = unsafe { libloading::Library::new(library) }.map_err(|e| fail(e.to_string()))?;
    // SAFETY: the symbol types match the definitions in `capi`.
    let (instantiate, free) = unsafe {
        (
            lib.get::<fmi2InstantiateTYPE>(b"fmi2Instantiate\0")
                .map_err(|e| fail(e.to_string()))?,
            lib.get::<fmi2FreeInstanceTYPE>(b"fmi2FreeInstance\0")
                .map_err(|e| fail(e.to_string()))?,
        )
    };
    let guid =
        std::ffi::CString::new(description::default_guid(info)).map_err(|e| fail(e.to_string()))?;
    let callbacks = fmi2CallbackFunctions {
        logger: None,
        allocate_memory: None,
        free_memory: None,
        step_finished: None,
        component_environment: std::ptr::null_mut(),
    };
    // SAFETY: valid NUL-terminated strings and callbacks that outlive the instance.
    let c = unsafe {
        instantiate(
            c"packager-check".as_ptr(),
            FMI2_CO_SIMULATION,
            guid.as_ptr(),
            std::ptr::null(),
            &callbacks,
            0,
            0,
        )
    };
    if c.is_null() {
        return Err(fail(format!(
            "it does not accept the GUID of `{}`: it is stale; rebuild with `cargo build --release -p controller-fmu`",
            info.model_identifier
        )));
    }
    // SAFETY: `c` was just returned by this library's fmi2Instantiate.
    unsafe { free(c) };
    Ok(())
}

/// Writes `<out_dir>/<modelIdentifier>.fmu` for `info` with parameter `overrides` (name, value),
/// using the shared library at `library`. Returns the archive's path.
pub fn write_fmu(
    info: &ControllerInfo,
    overrides: &[(String, f64)],
    library: &Path,
    out_dir: &Path,
) -> Result<PathBuf, PackageError> {
    let starts = registry::apply_overrides(info, overrides).map_err(err)?;
    verify_library(library, info)?;
    let id = info.model_identifier;
    let so = std::fs::read(library).map_err(|e| err(format!("{}: {e}", library.display())))?;
    std::fs::create_dir_all(out_dir).map_err(|e| err(format!("{}: {e}", out_dir.display())))?;
    let path = out_dir.join(format!("{id}.fmu"));
    let tmp = out_dir.join(format!(".{id}.fmu.tmp"));

    let mut entries: Vec<(String, Vec<u8>, u32)> = vec![
        (
            "modelDescription.xml".into(),
            description::model_description(info, &starts).into_bytes(),
            0o644,
        ),
        (format!("binaries/linux64/{id}.so"), so, 0o755),
        (
            "documentation/index.html".into(),
            reference::html(info, &starts).into_bytes(),
            0o644,
        ),
    ];
    if !overrides.is_empty() {
        entries.push((
            format!("resources/{START_VALUES_FILE}"),
            resources::render_start_values(overrides).into_bytes(),
            0o644,
        ));
    }

    let write = || -> Result<(), PackageError> {
        let file =
            std::fs::File::create(&tmp).map_err(|e| err(format!("{}: {e}", tmp.display())))?;
        let mut zip = zip::ZipWriter::new(file);
        for (name, data, mode) in &entries {
            let options = SimpleFileOptions::default()
                .compression_method(CompressionMethod::Deflated)
                .unix_permissions(*mode);
            zip.start_file(name.as_str(), options)
                .map_err(|e| err(format!("{name}: {e}")))?;
            zip.write_all(data)
                .map_err(|e| err(format!("{name}: {e}")))?;
        }
        zip.finish()
            .map_err(|e| err(format!("{}: {e}", tmp.display())))?;
        Ok(())
    };
    write()?;
    std::fs::rename(&tmp, &path).map_err(|e| err(format!("{}: {e}", path.display())))?;
    Ok(path)
}

/// Packages one registered controller with overridden parameter start values (the entry point
/// design tools use to ship tuned controllers). `library` defaults to [`locate_cdylib`].
pub fn package_controller(
    model_identifier: &str,
    overrides: &[(String, f64)],
    library: Option<&Path>,
    out_dir: &Path,
) -> Result<PathBuf, PackageError> {
    let info = registry::find(model_identifier).ok_or_else(|| {
        let known: Vec<&str> = registry::CONTROLLERS
            .iter()
            .map(|c| c.model_identifier)
            .collect();
        err(format!(
            "unknown controller `{model_identifier}` (available: {})",
            known.join(", ")
        ))
    })?;
    let library = match library {
        Some(p) => p.to_path_buf(),
        None => locate_cdylib()?,
    };
    write_fmu(info, overrides, &library, out_dir)
}

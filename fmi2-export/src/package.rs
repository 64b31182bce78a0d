//! Writing `<modelIdentifier>.fmu` archives.
//!
//! An archive holds `modelDescription.xml`, the family's shared library as
//! `binaries/linux64/<modelIdentifier>.so` (FMI 2) or `binaries/x86_64-linux/…` (FMI 3): the
//! same library for every model of the family and both versions (it selects the model by GUID or
//! token), `documentation/index.html` generated from the variable table, and
//! whatever else the family adds: `resources/start_values.txt` for tuned parameters (see
//! [`crate::resources`]), model files, bundled libraries. Entries use forward slashes and a fixed
//! timestamp, so the same inputs give the same bytes.

use std::io::Write as _;
use std::path::{Path, PathBuf};

use zip::CompressionMethod;
use zip::write::SimpleFileOptions;

use crate::description;
use crate::error::ModelError;
use crate::fmi3;
use crate::model::{FmiVersion, ModelInfo};
use crate::reference;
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

impl From<ModelError> for PackageError {
    /// A description or an override the model rejects: its message.
    fn from(e: ModelError) -> Self {
        PackageError(e.to_string())
    }
}

fn err(message: impl Into<String>) -> PackageError {
    PackageError(message.into())
}

/// Finds the release shared library `file_name` of cargo package `package`: next to the running executable (cargo puts binaries and the
/// cdylib in the same profile directory, wherever the target directory is), else under
/// `$CARGO_TARGET_DIR/release`. In each place both `<profile>/` and `<profile>/deps/` are looked
/// at and the newest file wins: `cargo run --bin` refreshes only the `deps/` copy, so the top-level
/// one can be stale. [`verify_library`] then proves the choice.
pub fn locate_cdylib(file_name: &str, package: &str) -> Result<PathBuf, PackageError> {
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
        .flat_map(|d| [d.join(file_name), d.join("deps").join(file_name)])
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
                "{file_name} not found (looked at {}); build it with `cargo build --release -p {package}`",
                list.join(", ")
            ))
        })
}

/// Loads `library` and checks that its `fmi2Instantiate` (or `fmi3InstantiateCoSimulation`)
/// accepts the GUID (token) of `info`'s description (given the `resources` folder the FMU will carry, if the family needs one), i.e.
/// that the binary was built from the same interface as this packager. A stale library is the
/// classic way to ship an FMU that every importer rejects.
pub fn verify_library(
    library: &Path,
    info: &ModelInfo,
    resources: Option<&Path>,
    fmi: FmiVersion,
) -> Result<(), PackageError> {
    match fmi {
        FmiVersion::Fmi2 => verify_fmi2(library, info, resources),
        FmiVersion::Fmi3 => verify_fmi3(library, info, resources),
    }
}

/// The error of a library that rejects the key of `info`.
fn stale(library: &Path, info: &ModelInfo, key: &str) -> PackageError {
    err(format!(
        "{}: it does not accept the {key} of `{}`: it is stale; rebuild it (`cargo fmu` does)",
        library.display(),
        info.model_identifier
    ))
}

/// [`verify_library`] through `fmi3InstantiateCoSimulation`, with the token and the plain
/// resource path an FMI 3 master passes.
fn verify_fmi3(
    library: &Path,
    info: &ModelInfo,
    resources: Option<&Path>,
) -> Result<(), PackageError> {
    use fmi3_abi::{fmi3FreeInstanceTYPE, fmi3InstantiateCoSimulationTYPE};
    let fail = |what: String| err(format!("{}: {what}", library.display()));
    // SAFETY: the library is our own cdylib; loading it runs no initializers besides Rust's.
    let lib = unsafe { libloading::Library::new(library) }.map_err(|e| fail(e.to_string()))?;
    // SAFETY: the symbol types match the definitions in `fmi3::capi`.
    let (instantiate, free) = unsafe {
        (
            lib.get::<fmi3InstantiateCoSimulationTYPE>(b"fmi3InstantiateCoSimulation\0")
                .map_err(|e| fail(e.to_string()))?,
            lib.get::<fmi3FreeInstanceTYPE>(b"fmi3FreeInstance\0")
                .map_err(|e| fail(e.to_string()))?,
        )
    };
    let token = std::ffi::CString::new(fmi3::description::default_token(info))
        .map_err(|e| fail(e.to_string()))?;
    let location = resources
        .map(|dir| std::ffi::CString::new(format!("{}/", dir.display())))
        .transpose()
        .map_err(|e| fail(e.to_string()))?;
    // SAFETY: valid NUL-terminated strings; no callbacks.
    let c = unsafe {
        instantiate(
            c"packager-check".as_ptr(),
            token.as_ptr(),
            location.as_ref().map_or(std::ptr::null(), |l| l.as_ptr()),
            false,
            false,
            false,
            false,
            std::ptr::null(),
            0,
            std::ptr::null_mut(),
            None,
            None,
        )
    };
    if c.is_null() {
        return Err(stale(library, info, "instantiationToken"));
    }
    // SAFETY: `c` was just returned by this library's fmi3InstantiateCoSimulation.
    unsafe { free(c) };
    Ok(())
}

/// [`verify_library`] through `fmi2Instantiate`.
fn verify_fmi2(
    library: &Path,
    info: &ModelInfo,
    resources: Option<&Path>,
) -> Result<(), PackageError> {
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
    let location = resources
        .map(|dir| std::ffi::CString::new(resources::file_uri(dir)))
        .transpose()
        .map_err(|e| fail(e.to_string()))?;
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
            location.as_ref().map_or(std::ptr::null(), |l| l.as_ptr()),
            &callbacks,
            0,
            0,
        )
    };
    if c.is_null() {
        return Err(stale(library, info, "GUID"));
    }
    // SAFETY: `c` was just returned by this library's fmi2Instantiate.
    unsafe { free(c) };
    Ok(())
}

/// What goes into one `.fmu`.
#[derive(Debug)]
pub struct Archive<'a> {
    /// The model.
    pub info: &'a ModelInfo,
    /// Its start values (declared or overridden), indexed by value reference.
    pub starts: &'a [f64],
    /// The family's shared library, already checked with [`verify_library`].
    pub library: &'a Path,
    /// Further entries after the description, the binary and the documentation:
    /// (path in the archive, bytes, unix mode).
    pub extra: Vec<(String, Vec<u8>, u32)>,
    /// The FMI version of the description and the binary folder.
    pub fmi: FmiVersion,
}

/// The `resources/start_values.txt` entry for `overrides` (none when there are none).
pub fn start_values_entry(overrides: &[(String, f64)]) -> Vec<(String, Vec<u8>, u32)> {
    if overrides.is_empty() {
        return Vec::new();
    }
    vec![(
        format!("resources/{START_VALUES_FILE}"),
        resources::render_start_values(overrides).into_bytes(),
        0o644,
    )]
}

/// Writes `<out_dir>/<modelIdentifier>.fmu` (atomically: a temporary file renamed into place).
/// Returns the archive's path.
pub fn write_fmu(archive: Archive<'_>, out_dir: &Path) -> Result<PathBuf, PackageError> {
    let Archive {
        info,
        starts,
        library,
        extra,
        fmi,
    } = archive;
    let id = &info.model_identifier;
    let so = std::fs::read(library).map_err(|e| err(format!("{}: {e}", library.display())))?;
    std::fs::create_dir_all(out_dir).map_err(|e| err(format!("{}: {e}", out_dir.display())))?;
    let path = out_dir.join(format!("{id}.fmu"));
    let tmp = out_dir.join(format!(".{id}.fmu.tmp"));

    let description = match fmi {
        FmiVersion::Fmi2 => description::model_description(info, starts),
        FmiVersion::Fmi3 => fmi3::description::model_description(info, starts),
    };
    let mut entries: Vec<(String, Vec<u8>, u32)> = vec![
        (
            "modelDescription.xml".into(),
            description.into_bytes(),
            0o644,
        ),
        (format!("{}/{id}.so", fmi.binaries_dir()), so, 0o755),
        (
            "documentation/index.html".into(),
            reference::html(info, starts).into_bytes(),
            0o644,
        ),
    ];
    entries.extend(extra);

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

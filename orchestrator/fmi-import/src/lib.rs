//! FMI 2.0 and FMI 3.0 Co-Simulation importer: unpacks an `.fmu`, reads its
//! modelDescription.xml, loads the binary with libloading and drives instances through the
//! full FMI state machine. `fmiVersion` decides the version; [`Instance`] hides which.
//!
//! Layering: the C ABI and the XML vocabulary come from `fmi2_abi` (shared with the exporter in
//! `controller-fmu`), [`library`] resolves every symbol once, [`call`] is the checked call and
//! the state machine both versions share, [`state`] their FMU states, [`instance`] wraps one
//! `fmi2Component`, [`logger`] turns the FMU's variadic
//! log calls into Rust strings, [`model_description`] is the XML view. [`fmi3`] holds the
//! FMI 3.0 counterparts, [`dispatch`] the instance of either version.

pub mod call;
pub mod dispatch;
pub mod fmi3;
pub mod instance;
pub mod library;
pub mod logger;
pub mod model_description;
pub mod state;
pub mod step;

use std::path::{Path, PathBuf};
use std::sync::Arc;

pub use dispatch::Instance;
pub use instance::Instance2;
pub use library::Library;
pub use model_description::{
    Causality, ModelDescription, ModelDescriptionError, ScalarVariable, Variability,
};
pub use state::SavedState;
pub use step::{StepStatus, Termination};

/// The C name of a status an FMU returned, for messages; a value outside the enum is possible
/// from a broken FMU and is named as such.
pub(crate) fn status_name(status: fmi2_abi::fmi2Status) -> &'static str {
    fmi2_abi::status_name(status).unwrap_or("an unknown fmi2Status")
}

/// The name of an `fmi3Status` (FMI 3 keeps FMI 2's values, OK = 0 … Fatal = 4).
pub(crate) fn fmi3_status_name(status: i32) -> &'static str {
    match status {
        0 => "fmi3OK",
        1 => "fmi3Warning",
        2 => "fmi3Discard",
        3 => "fmi3Error",
        4 => "fmi3Fatal",
        _ => "an unknown fmi3Status",
    }
}

/// Errors of the FMI importer. Each names the FMU file and what to do about it.
#[derive(Debug, thiserror::Error)]
pub enum FmiError {
    #[error("FMU '{path}' not found (build the controller FMUs with `cargo fmu`)")]
    NotFound { path: PathBuf },
    #[error("FMU '{path}' is not a readable zip archive: {source}")]
    Zip {
        path: PathBuf,
        source: zip::result::ZipError,
    },
    #[error("FMU '{path}': {message}")]
    Invalid { path: PathBuf, message: String },
    #[error("FMU '{path}': cannot load '{binary}': {source}")]
    Load {
        path: PathBuf,
        binary: PathBuf,
        source: libloading::Error,
    },
    #[error("{function} on instance '{instance}' returned {status}{log}")]
    Call {
        function: &'static str,
        instance: String,
        status: &'static str,
        log: String,
    },
    /// A step returned fmi2Discard (fmi3Discard) and the FMU did not end the simulation: a
    /// fixed-step master cannot retry a shorter step, so the run cannot go on. Boxed: the
    /// details are many and the error travels in every `Result` of the engine.
    #[error("{0}")]
    Discarded(Box<Discarded>),
    /// `fmi3DoStep` returned early or asked for event handling, neither of which cosim allows
    /// (`earlyReturnAllowed` and `eventModeUsed` are false).
    #[error(
        "fmi3DoStep on instance '{instance}' from t = {time} s {what}, which cosim did not allow \
         (it instantiates FMI 3 FMUs with eventModeUsed = false and earlyReturnAllowed = false, \
         so the FMU must complete each step and handle its events inside it): the run stops \
         here{log}"
    )]
    Unrequested {
        instance: String,
        time: f64,
        what: String,
        log: String,
    },
    #[error("{0}")]
    Usage(String),
    #[error("I/O error on '{path}': {source}")]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
}

/// The loaded binary of either version (with, for FMI 3, each variable's C type).
#[derive(Debug)]
enum Binary {
    Fmi2(Arc<Library>),
    Fmi3(Arc<fmi3::Library3>, Arc<fmi3::description::Kinds>),
}

/// What [`FmiError::Discarded`] says.
#[derive(Debug, thiserror::Error)]
#[error(
    "{function} on instance '{instance}' returned {status} for the step from t = {time} s by \
     {step} s, and {why}; cosim steps at a fixed communication step and does not retry a \
     shorter one, so the run stops here (a smaller step, `run.step`, may let the FMU complete \
     it){log}"
)]
pub struct Discarded {
    pub function: &'static str,
    pub status: &'static str,
    pub instance: String,
    pub time: f64,
    pub step: f64,
    pub why: String,
    pub log: String,
}

/// An unpacked FMU: its model description and its loaded binary. Instances keep an `Arc` to
/// the library, so the shared object stays loaded while any instance lives.
#[derive(Debug)]
pub struct Fmu {
    path: PathBuf,
    model_description: ModelDescription,
    binary: Binary,
    resource_uri: String,
    // Dropped last: the unpacked files must outlive the library mapping.
    _unpacked: tempfile::TempDir,
}

impl Fmu {
    /// Unpacks `path` into a temporary folder and loads `binaries/<platform>/<modelIdentifier>.so`
    /// (`linux64` for FMI 2, `x86_64-linux` for FMI 3).
    pub fn load(path: impl AsRef<Path>) -> Result<Self, FmiError> {
        let path = path.as_ref().to_path_buf();
        if !path.is_file() {
            return Err(FmiError::NotFound { path });
        }
        let unpacked = tempfile::Builder::new()
            .prefix("cosim-fmu-")
            .tempdir()
            .map_err(|source| FmiError::Io {
                path: std::env::temp_dir(),
                source,
            })?;
        let file = std::fs::File::open(&path).map_err(|source| FmiError::Io {
            path: path.clone(),
            source,
        })?;
        let mut archive = zip::ZipArchive::new(file).map_err(|source| FmiError::Zip {
            path: path.clone(),
            source,
        })?;
        archive
            .extract(unpacked.path())
            .map_err(|source| FmiError::Zip {
                path: path.clone(),
                source,
            })?;

        let md_path = unpacked.path().join("modelDescription.xml");
        let xml = std::fs::read_to_string(&md_path).map_err(|_| FmiError::Invalid {
            path: path.clone(),
            message: "has no modelDescription.xml at its root".into(),
        })?;
        let invalid = |e: ModelDescriptionError| FmiError::Invalid {
            path: path.clone(),
            message: e.to_string(),
        };
        let (model_description, kinds) = if model_description::is_fmi3(&xml) {
            let (md, kinds) = fmi3::description::parse(&xml).map_err(invalid)?;
            (md, Some(kinds))
        } else {
            (ModelDescription::parse(&xml).map_err(invalid)?, None)
        };
        // Tolerated deviations from FMI 2.0 (see `model_description`): one line each, once per
        // load, to stderr as cosim's other warnings.
        for w in &model_description.warnings {
            eprintln!("cosim: warning: FMU '{}': {w}", path.display());
        }
        let binary = unpacked
            .path()
            .join("binaries")
            .join(platform_folder(kinds.is_some()))
            .join(format!("{}.so", model_description.model_identifier));
        if !binary.is_file() {
            return Err(FmiError::Invalid {
                path,
                message: format!(
                    "has no binary for this platform (expected binaries/{}/{}.so)",
                    platform_folder(kinds.is_some()),
                    model_description.model_identifier
                ),
            });
        }
        let load_error = |source| FmiError::Load {
            path: path.clone(),
            binary: binary.clone(),
            source,
        };
        let resources = unpacked.path().join("resources");
        let (binary, resource_uri) = match kinds {
            None => (
                Binary::Fmi2(Arc::new(Library::load(&binary).map_err(load_error)?)),
                file_uri(&resources),
            ),
            // FMI 3: a plain path with a trailing separator, none without resources/.
            Some(kinds) => (
                Binary::Fmi3(
                    Arc::new(fmi3::Library3::load(&binary).map_err(load_error)?),
                    Arc::new(kinds),
                ),
                if resources.is_dir() {
                    format!("{}/", resources.display())
                } else {
                    String::new()
                },
            ),
        };
        Ok(Self {
            path,
            model_description,
            binary,
            resource_uri,
            _unpacked: unpacked,
        })
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    pub fn model_description(&self) -> &ModelDescription {
        &self.model_description
    }

    /// Creates a Co-Simulation instance (state: Instantiated).
    pub fn instantiate(
        &self,
        instance_name: &str,
        debug_logging: bool,
    ) -> Result<Instance, FmiError> {
        Ok(match &self.binary {
            Binary::Fmi2(library) => Instance::Fmi2(Instance2::new(
                Arc::clone(library),
                &self.model_description,
                instance_name,
                &self.resource_uri,
                debug_logging,
            )?),
            Binary::Fmi3(library, kinds) => Instance::Fmi3(fmi3::Instance3::new(
                Arc::clone(library),
                &self.model_description,
                Arc::clone(kinds),
                instance_name,
                (!self.resource_uri.is_empty()).then_some(self.resource_uri.as_str()),
                debug_logging,
            )?),
        })
    }
}

/// `binaries/<folder>`: FMI 2 names the platform `linux64`, FMI 3 `x86_64-linux`.
fn platform_folder(fmi3: bool) -> &'static str {
    let linux64 = cfg!(all(target_os = "linux", target_pointer_width = "64"));
    match (fmi3, linux64) {
        (false, true) => "linux64",
        (true, true) if cfg!(target_arch = "x86_64") => "x86_64-linux",
        (true, true) if cfg!(target_arch = "aarch64") => "aarch64-linux",
        _ => "unsupported",
    }
}

/// `file:///abs/path` with the characters RFC 3986 does not allow in a path percent-encoded.
fn file_uri(path: &Path) -> String {
    let mut uri = String::from("file://");
    for byte in path.to_string_lossy().bytes() {
        match byte {
            b'A'..=b'Z' | b'a'..=b'z' | b'0'..=b'9' | b'/' | b'-' | b'.' | b'_' | b'~' => {
                uri.push(byte as char)
            }
            _ => uri.push_str(&format!("%{byte:02X}")),
        }
    }
    uri
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn file_uri_percent_encodes() {
        assert_eq!(file_uri(Path::new("/tmp/a b/c")), "file:///tmp/a%20b/c");
    }

    #[test]
    fn missing_fmu_names_path_and_fix() {
        let err = Fmu::load("no/such.fmu").unwrap_err().to_string();
        assert!(
            err.contains("no/such.fmu") && err.contains("cargo fmu"),
            "{err}"
        );
    }
}

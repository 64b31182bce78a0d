//! FMI 2.0 Co-Simulation importer: unpacks an `.fmu`, reads its modelDescription.xml, loads
//! the binary with libloading and drives instances through the full FMI state machine.
//!
//! Layering: the C ABI and the XML vocabulary come from `fmi2_abi` (shared with the exporter in
//! `controller-fmu`), [`library`] resolves every symbol once, [`instance`] wraps one
//! `fmi2Component` with checked calls and the state machine, [`logger`] turns the FMU's variadic
//! log calls into Rust strings, [`model_description`] is the XML view.

pub mod instance;
pub mod library;
pub mod logger;
pub mod model_description;
pub mod state;
pub mod step;

use std::path::{Path, PathBuf};
use std::sync::Arc;

pub use instance::Instance;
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
    /// `fmi2DoStep` returned fmi2Discard and the FMU did not end the simulation: a fixed-step
    /// master cannot retry a shorter step, so the run cannot go on.
    #[error(
        "fmi2DoStep on instance '{instance}' returned fmi2Discard for the step from t = {time} s \
         by {step} s, and {why}; cosim steps at a fixed communication step and does not retry a \
         shorter one, so the run stops here (a smaller step, `run.step`, may let the FMU \
         complete it){log}"
    )]
    Discarded {
        instance: String,
        time: f64,
        step: f64,
        why: String,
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

/// An unpacked FMU: its model description and its loaded binary. Instances keep an `Arc` to
/// the library, so the shared object stays loaded while any instance lives.
#[derive(Debug)]
pub struct Fmu {
    path: PathBuf,
    model_description: ModelDescription,
    library: Arc<Library>,
    resource_uri: String,
    // Dropped last: the unpacked files must outlive the library mapping.
    _unpacked: tempfile::TempDir,
}

impl Fmu {
    /// Unpacks `path` into a temporary folder and loads `binaries/linux64/<modelIdentifier>.so`.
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
        let model_description = ModelDescription::parse(&xml).map_err(|e| FmiError::Invalid {
            path: path.clone(),
            message: e.to_string(),
        })?;
        // Tolerated deviations from FMI 2.0 (see `model_description`): one line each, once per
        // load, to stderr as cosim's other warnings.
        for w in &model_description.warnings {
            eprintln!("cosim: warning: FMU '{}': {w}", path.display());
        }
        let binary = unpacked
            .path()
            .join("binaries")
            .join(platform_folder())
            .join(format!("{}.so", model_description.model_identifier));
        if !binary.is_file() {
            return Err(FmiError::Invalid {
                path,
                message: format!(
                    "has no binary for this platform (expected binaries/{}/{}.so)",
                    platform_folder(),
                    model_description.model_identifier
                ),
            });
        }
        let library = Library::load(&binary).map_err(|source| FmiError::Load {
            path: path.clone(),
            binary: binary.clone(),
            source,
        })?;
        let resource_uri = file_uri(&unpacked.path().join("resources"));
        Ok(Self {
            path,
            model_description,
            library: Arc::new(library),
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
        Instance::new(
            Arc::clone(&self.library),
            &self.model_description,
            instance_name,
            &self.resource_uri,
            debug_logging,
        )
    }
}

fn platform_folder() -> &'static str {
    if cfg!(all(target_os = "linux", target_pointer_width = "64")) {
        "linux64"
    } else {
        "unsupported"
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

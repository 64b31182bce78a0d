//! `package-controllers`: writes `<id>.fmu` for every registered controller (or the ones
//! named) into `target/fmu/`, with tuned parameter start values when `--set` is given (how
//! `cosim design --fmu` ships a designed controller); `--markdown PATH` writes the variable
//! reference instead. `cargo fmu` runs it together with the plants' packager; the command line
//! is the export layer's ([`fmi2_export::packager`]).
//!
//! The shared library is the release cdylib that cargo built alongside this binary, so the
//! archives always carry a binary from the same sources as their modelDescription.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use controller_fmu::package::{self, PackageError};
use controller_fmu::registry;
use fmi2_export::model::{FmiVersion, Info};
use fmi2_export::packager::{self, Options, Packager};

struct Controllers;

impl Packager for Controllers {
    const NAME: &'static str = "package-controllers";
    const WHAT: &'static str = "controllers";
    const DOCUMENT: fmi2_export::reference::Document<'static> = registry::DOCUMENT;

    fn ids() -> Vec<&'static str> {
        registry::CONTROLLERS
            .iter()
            .map(|c| c.model_identifier.as_ref())
            .collect()
    }

    fn describe(id: &str, _: &Options) -> Result<Info, PackageError> {
        registry::find(id)
            .map(Info::Static)
            .ok_or_else(|| PackageError(format!("no controller `{id}`")))
    }

    fn locate_cdylib() -> Result<PathBuf, PackageError> {
        package::locate_cdylib()
    }

    fn package(
        id: &str,
        overrides: &[(String, f64)],
        lib: &Path,
        _: &Options,
        out: &Path,
        fmi: FmiVersion,
    ) -> Result<PathBuf, PackageError> {
        package::package_controller_as(fmi, id, overrides, Some(lib), out)
    }
}

fn main() -> ExitCode {
    packager::main::<Controllers>()
}

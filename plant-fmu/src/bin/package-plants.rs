//! `package-plants`: writes `<id>.fmu` for every registered plant (or the ones named) into
//! `target/fmu/`, from the model files of `models/` (or `--models DIR`); `--markdown PATH`
//! writes the variable reference instead. `cargo fmu` runs it together with the controllers'
//! packager; the command line is the export layer's ([`fmi2_export::packager`]).

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::Arc;

use fmi2_export::model::{FmiVersion, Info};
use fmi2_export::packager::{self, Options, Packager};
use plant_fmu::package::{self, PackageError};
use plant_fmu::registry::{self, PlantSpec};

/// The workspace's `models/` folder, the default of `--models`.
const MODELS: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../models");

struct Plants;

fn spec(id: &str) -> Result<&'static PlantSpec, PackageError> {
    registry::find(id).ok_or_else(|| PackageError(format!("no plant `{id}`")))
}

fn models(options: &Options) -> &Path {
    options.get("--models").unwrap_or(Path::new(MODELS))
}

impl Packager for Plants {
    const NAME: &'static str = "package-plants";
    const WHAT: &'static str = "plants";
    const PATH_OPTIONS: &'static [(&'static str, &'static str)] = &[(
        "--models",
        "the folder of the model files (default: models/ of the workspace)",
    )];
    const DOCUMENT: fmi2_export::reference::Document<'static> = registry::DOCUMENT;

    fn ids() -> Vec<&'static str> {
        registry::PLANTS
            .iter()
            .map(|p| p.model_identifier)
            .collect()
    }

    fn describe(id: &str, options: &Options) -> Result<Info, PackageError> {
        let info = registry::describe(spec(id)?, models(options))?;
        Ok(Info::Shared(Arc::new(info)))
    }

    fn locate_cdylib() -> Result<PathBuf, PackageError> {
        package::locate_cdylib()
    }

    fn package(
        id: &str,
        overrides: &[(String, f64)],
        lib: &Path,
        options: &Options,
        out: &Path,
        fmi: FmiVersion,
    ) -> Result<PathBuf, PackageError> {
        let mujoco = package::locate_mujoco()?;
        package::package_plant(
            fmi,
            spec(id)?,
            overrides,
            models(options),
            lib,
            &mujoco,
            out,
        )
    }
}

fn main() -> ExitCode {
    packager::main::<Plants>()
}

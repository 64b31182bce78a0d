//! A system from any file `cosim run` takes: a TOML scenario, or an SSP (an `.ssp` archive, an
//! `.ssd` file or a folder holding `SystemStructure.ssd`), with the run's overrides applied the
//! one way both the command and the Python package apply them.

use std::path::{Path, PathBuf};

use cosim_core::system::model::{Algorithm, System};
use cosim_scenario::overrides::Override;
use cosim_scenario::{Scenario, ScenarioError};

use crate::read::{Opened, SspError};
use crate::system::SystemError;

/// What the caller overrides: `--set` (scenarios only), the stop time, the step, the algorithm.
#[derive(Debug, Clone, Default)]
pub struct Options {
    pub set: Vec<Override>,
    pub stop_time: Option<f64>,
    pub step: Option<f64>,
    pub algorithm: Option<Algorithm>,
}

/// A loaded file: a scenario, or an SSP with its system (and its extracted archive, which
/// must outlive every run of it).
#[derive(Debug)]
pub enum Loaded {
    Scenario(Box<Scenario>),
    Ssp {
        opened: Box<Opened>,
        system: System,
        /// The system's name (the `.ssd`'s `name`, else its system's).
        name: String,
    },
}

impl Loaded {
    /// The system it describes.
    pub fn system(&self) -> System {
        match self {
            Self::Scenario(s) => s.system(),
            Self::Ssp { system, .. } => system.clone(),
        }
    }
}

/// Why a file could not be loaded; each message names the file and the fix.
#[derive(Debug, thiserror::Error)]
pub enum LoadError {
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    #[error(transparent)]
    Ssp(#[from] SspError),
    #[error(transparent)]
    System(#[from] SystemError),
    #[error(
        "{}: --set applies to scenario files only; fix: change the SSP's parameter \
         bindings, or export the scenario again with `cosim export-ssp --set`",
        .0.display()
    )]
    SetOnSsp(PathBuf),
}

/// Loads `path` (an SSP when [`crate::system::is_ssp`] says so, else a scenario) with `options`.
pub fn load(path: &Path, options: &Options) -> Result<Loaded, LoadError> {
    if crate::system::is_ssp(path) {
        if !options.set.is_empty() {
            return Err(LoadError::SetOnSsp(path.to_path_buf()));
        }
        let opened = crate::read::open(path)?;
        let system = crate::system::to_system(
            &opened.system,
            path,
            crate::system::Overrides {
                stop: options.stop_time,
                step: options.step,
                algorithm: options.algorithm.unwrap_or_default(),
            },
        )?;
        let name = if opened.system.name.is_empty() {
            opened.system.system.clone()
        } else {
            opened.system.name.clone()
        };
        return Ok(Loaded::Ssp {
            opened: Box::new(opened),
            system,
            name,
        });
    }
    let mut scenario = Scenario::load_with(path, &options.set)?;
    if let Some(t) = options.stop_time {
        scenario.run.stop_time = t;
    }
    if let Some(h) = options.step {
        scenario.run.step = h;
    }
    if options.stop_time.is_some() || options.step.is_some() {
        scenario.validate(path)?;
    }
    if let Some(a) = options.algorithm {
        scenario.run.algorithm = a;
    }
    Ok(Loaded::Scenario(Box::new(scenario)))
}

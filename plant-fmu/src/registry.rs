//! The plants this binary provides (one line each) and how `fmi2Instantiate` finds them.
//!
//! A plant's interface is read from its model file, so its description is built at run time:
//! the packager builds it from `models/`, the binary from the copy in the FMU's `resources/`,
//! with the same code ([`describe`]). The GUID covers the whole description, so a binary, a
//! description and a model file that do not belong together are rejected at instantiation.

use std::borrow::Cow;
use std::path::{Path, PathBuf};
use std::sync::{Arc, OnceLock};

use fmi2_export::ModelError;
use fmi2_export::model::{Factory, Family, Info, Instantiation, Key, ModelInfo};
use fmi2_export::package::PackageError;
use fmi2_export::reference;
use fmi2_export::resources;

use crate::layout::{self, Layout, UnknownUnit};
use crate::model::{self, PlantModel};

/// `generationTool` of every plant FMU's `modelDescription.xml`.
pub const GENERATION_TOOL: &str = "plant-fmu";

/// One plant FMU: which model file it wraps.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlantSpec {
    /// FMI modelIdentifier (`<id>.fmu`, `<id>.so`).
    pub model_identifier: &'static str,
    /// The main MJCF file, in `models/` and in the FMU's `resources/`.
    pub file: &'static str,
    /// Every file the model needs (the main file and its `<include>`s), copied into
    /// `resources/`.
    pub files: &'static [&'static str],
    /// One line for `modelDescription.xml`.
    pub description: &'static str,
    /// `<DefaultExperiment>` stop time (the paper's scenario length).
    pub default_stop: f64,
}

/// Every exported plant, in packaging order.
pub static PLANTS: &[PlantSpec] = &[
    PlantSpec {
        model_identifier: "crane3d",
        file: "crane3d.xml",
        files: &["crane3d.xml"],
        description: "Inteco 3D crane in MuJoCo: rail x, cart y, lift line and two swing angles, DC drives with normalized PWM inputs (paper 002)",
        default_stop: 10.0,
    },
    PlantSpec {
        model_identifier: "neuroarm",
        file: "neuroarm.xml",
        files: &["neuroarm.xml", "neuroarm_links.xml"],
        description: "NeuroArm, first three joints, voltage-driven Maxon RE 36 motors with gear 230 (paper 000)",
        default_stop: 5.0,
    },
    PlantSpec {
        model_identifier: "neuroarm_torque",
        file: "neuroarm_torque.xml",
        files: &["neuroarm_torque.xml", "neuroarm_links.xml"],
        description: "NeuroArm, first three joints, joint-torque inputs (paper 001)",
        default_stop: 20.0,
    },
    PlantSpec {
        model_identifier: "beam",
        file: "beam.xml",
        files: &["beam.xml"],
        description: "Cantilever smart beam: rigid-segment chain with two attracting coils and a Hall sensor (paper 003)",
        default_stop: 2.0,
    },
];

/// Why a plant's description cannot be built from its model file.
#[derive(Debug, Clone, thiserror::Error)]
#[non_exhaustive]
pub enum DescribeError {
    /// The plant API cannot build the model.
    #[error(transparent)]
    Plant(#[from] mujoco_plant::PlantError),
    /// A signal has a unit the export layer does not define.
    #[error(transparent)]
    Unit(#[from] UnknownUnit),
}

impl From<DescribeError> for PackageError {
    fn from(e: DescribeError) -> Self {
        PackageError(e.to_string())
    }
}

/// Why `fmi2Instantiate` finds no plant for the GUID and resources it is given.
#[derive(Debug, Clone, thiserror::Error)]
#[non_exhaustive]
pub enum InstantiateError {
    /// No usable `fmuResourceLocation`.
    #[error(
        "a plant FMU needs its resources/ folder (the MuJoCo model), but \
         the resource location is missing or unusable (FMI 2: a file: URI, FMI 3: a path)"
    )]
    NoResources,
    /// `resources/start_values.txt` cannot be read.
    #[error(transparent)]
    StartValues(#[from] resources::StartValuesError),
    /// A model file in `resources/` does not make a description.
    #[error(transparent)]
    Describe(#[from] DescribeError),
    /// The packaged start values do not fit the description.
    #[error(transparent)]
    Overrides(#[from] ModelError),
    /// `resources/` holds no model file of [`PLANTS`].
    #[error("{} holds none of the model files this binary knows ({})", dir.display(), known.join(", "))]
    NoModelFile {
        /// The resources folder.
        dir: PathBuf,
        /// The main model files of [`PLANTS`].
        known: Vec<&'static str>,
    },
    /// No model file of `resources/` has a description with this GUID.
    #[error(
        "{key_name} {guid} matches no plant: {} holds {}. The modelDescription, binary and \
         resources come from different builds: rebuild the FMU with `cargo fmu`.",
        dir.display(),
        seen.join(", ")
    )]
    UnknownGuid {
        /// What the master passed (`fmuGUID`, `instantiationToken`).
        key_name: &'static str,
        /// The GUID or token the master passed.
        guid: String,
        /// The resources folder.
        dir: PathBuf,
        /// Each model file found, with its description's GUID.
        seen: Vec<String>,
    },
}

/// Looks a plant up by modelIdentifier.
pub fn find(model_identifier: &str) -> Option<&'static PlantSpec> {
    PLANTS
        .iter()
        .find(|p| p.model_identifier == model_identifier)
}

/// The description of `spec` with the model files in `dir`: the nominal plant's inputs,
/// outputs and perturbation parameters.
///
/// # Errors
/// The model does not load, or names a unit the export layer does not define.
pub fn describe(spec: &PlantSpec, dir: &Path) -> Result<ModelInfo, DescribeError> {
    let path = dir.join(spec.file);
    let plant = model::build(&path, |b| b)?;
    let layout = Arc::new(Layout::of(&plant));
    let variables = layout::variables(&plant, &layout, &path.display().to_string())?;
    let factory_layout = Arc::clone(&layout);
    Ok(ModelInfo {
        model_identifier: Cow::Borrowed(spec.model_identifier),
        description: Cow::Borrowed(spec.description),
        generation_tool: GENERATION_TOOL,
        variables: Cow::Owned(variables),
        // Outputs describe the state at the end of a step: no input feeds through.
        feedthrough: &[],
        default_step: plant.comm_step(),
        default_stop: spec.default_stop,
        variable_step: true,
        new: Factory::Shared(Arc::new(move || {
            Box::new(PlantModel::new(path.clone(), Arc::clone(&factory_layout)))
        })),
        guid_cache: OnceLock::new(),
        token_cache: OnceLock::new(),
        fixed_internal_step: Some(plant.timestep()),
    })
}

/// This family, as `fmi2Instantiate` sees it: the plant whose model file is in `resources/` and
/// whose description (with the start values of `resources/start_values.txt`, if any) has the
/// GUID the master passed.
#[derive(Debug)]
pub struct Plants;

impl Family for Plants {
    type Error = InstantiateError;

    fn instantiate(
        key: Key<'_>,
        resources: Option<&Path>,
    ) -> Result<Instantiation, InstantiateError> {
        let Some(dir) = resources else {
            return Err(InstantiateError::NoResources);
        };
        let overrides = resources::read_start_values(Some(dir))?;
        let mut seen = Vec::new();
        for spec in PLANTS.iter().filter(|s| dir.join(s.file).is_file()) {
            let info = describe(spec, dir)?;
            let starts = info.apply_overrides(&overrides)?;
            let own = if overrides.is_empty() {
                key.default_of(&info).to_owned()
            } else {
                key.of(&info, &starts)
            };
            if own == key.value {
                return Ok(Instantiation {
                    info: Info::Shared(Arc::new(info)),
                    starts,
                    warnings: Vec::new(),
                });
            }
            seen.push(format!("{} {own}", spec.file));
        }
        if seen.is_empty() {
            return Err(InstantiateError::NoModelFile {
                dir: dir.to_owned(),
                known: PLANTS.iter().map(|s| s.file).collect(),
            });
        }
        Err(InstantiateError::UnknownGuid {
            key_name: key.fmi.key_name(),
            guid: key.value.to_owned(),
            dir: dir.to_owned(),
            seen,
        })
    }
}

/// The committed variable reference, `plant-fmu/VARIABLES.md`.
pub const DOCUMENT: reference::Document<'static> = reference::Document {
    title: "Plant FMU variables",
    regenerate: "cargo fmu --docs",
    defaults: "the model files as they are: every perturbation neutral",
};

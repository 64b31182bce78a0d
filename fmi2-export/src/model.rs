//! What a model implements to become an FMU, and the description the export layer derives
//! everything else from.
//!
//! A model is a value array (one `f64` per declared variable, indexed by value reference) plus
//! whatever internal state it keeps. The export layer owns the array, enforces the FMI rules on
//! it (phases, settability, bounds, NaN) and calls the methods of [`Model`] at the right moments;
//! a model therefore never sees an illegal call or a bad value.
//!
//! The description ([`ModelInfo`]) is either a `static` (a controller, whose interface is fixed at
//! compile time) or built at run time (a MuJoCo plant, whose interface is read from its model
//! file): [`Info`] holds either, so one instance type and one C API serve both.

use std::borrow::Cow;
use std::path::Path;
use std::sync::{Arc, OnceLock};

pub use crate::error::ModelError;
use crate::variables::{Causality, Variable};

/// Behaviour of one model instance. `values` is indexed by value reference.
pub trait Model: Send {
    /// Derives internal coefficients from the parameters in `values` and writes the calculated
    /// parameters back into it. Called before the first output is needed, at the end of
    /// initialization, and again after a tunable parameter changed. It must keep the dynamic state
    /// (a changed gain must not reset an integrator) and be deterministic: a state restored from a
    /// snapshot is reconfigured and must then step bit-identically.
    fn configure(&mut self, values: &mut [f64]) -> Result<(), ModelError>;

    /// Puts the dynamic state at its initial value, given the inputs at the start time.
    fn initialize(&mut self, values: &[f64]);

    /// Whether the state [`Model::initialize`] produced is usable: a physics engine may reject
    /// an initial condition (a plant's MuJoCo flags a huge initial velocity). An error fails the
    /// call that needed the initial state (typically `fmi2ExitInitializationMode`) with the
    /// reason. The default accepts every state.
    fn check_initial_state(&self) -> Result<(), ModelError> {
        Ok(())
    }

    /// Writes the outputs for the current state and inputs (direct feedthrough included).
    fn outputs(&self, values: &mut [f64]);

    /// The instance time the next [`Model::outputs`] describes, given just before each
    /// evaluation of the outputs: the start time (`fmi2SetupExperiment`'s `startTime`) until the
    /// first step, `t + h` after `fmi2DoStep(t, h)` (with the master's
    /// `currentCommunicationPoint` t). For models whose outputs depend on time explicitly (a
    /// signal source); the default ignores it.
    fn set_time(&mut self, _time: f64) {}

    /// Advances the state from t to t + h with the inputs held constant over the step
    /// (the zero-order hold every FMI 2.0 CS master applies when `canInterpolateInputs="false"`).
    fn step(&mut self, values: &[f64], h: f64) -> Result<(), ModelError>;

    /// The dynamic state, for FMU snapshots. Coefficients are not part of it: they are re-derived.
    fn state(&self) -> Vec<f64>;

    /// Restores what [`Model::state`] returned; rejects a vector of the wrong length.
    fn set_state(&mut self, state: &[f64]) -> Result<(), ModelError>;
}

/// [`Model::set_state`] of a model without dynamic state (a static law, a signal source): only
/// the empty state fits.
pub fn restore_no_state(model: &'static str, state: &[f64]) -> Result<(), ModelError> {
    if state.is_empty() {
        Ok(())
    } else {
        Err(ModelError::NoState {
            model,
            got: state.len(),
        })
    }
}

/// How instances of a model are created.
pub enum Factory {
    /// A plain constructor (the model needs nothing but its parameters).
    Fn(fn() -> Box<dyn Model>),
    /// A constructor that captured something, such as the model file of a plant.
    Shared(Arc<dyn Fn() -> Box<dyn Model> + Send + Sync>),
}

impl Factory {
    /// A new, unconfigured instance.
    pub fn make(&self) -> Box<dyn Model> {
        match self {
            Factory::Fn(f) => f(),
            Factory::Shared(f) => f(),
        }
    }
}

impl std::fmt::Debug for Factory {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Factory::Fn(_) => "Factory::Fn",
            Factory::Shared(_) => "Factory::Shared",
        })
    }
}

/// The description of a model: its interface and a constructor. Everything an importer sees
/// (`modelDescription.xml`, the GUID, the documentation) is rendered from it.
#[derive(Debug)]
pub struct ModelInfo {
    /// FMI modelIdentifier: the file names `<id>.fmu` and `<id>.so`. A C identifier.
    pub model_identifier: Cow<'static, str>,
    /// One line for `modelDescription.xml`.
    pub description: Cow<'static, str>,
    /// `generationTool` in `modelDescription.xml`: the FMU family that exports the model.
    pub generation_tool: &'static str,
    /// The variable table; position = value reference.
    pub variables: Cow<'static, [Variable]>,
    /// For each output, in table order, the value references of the inputs it depends on
    /// directly (feedthrough). Written into `<ModelStructure><Outputs>`; an output past the end
    /// of the list depends on no input.
    pub feedthrough: &'static [&'static [u32]],
    /// `<DefaultExperiment>` step size.
    pub default_step: f64,
    /// `<DefaultExperiment>` stop time.
    pub default_stop: f64,
    /// Whether DoStep is exact for any h (`canHandleVariableCommunicationStepSize`).
    pub variable_step: bool,
    /// Creates an unconfigured instance.
    pub new: Factory,
    /// Cache of the GUID for the declared start values (computed once, immutable afterwards).
    /// Inline bytes rather than a `String`: Rust never drops statics, so heap memory owned by a
    /// static of this library would leak each time a master unloads it (dlclose), which
    /// valgrind reports as definitely lost.
    pub guid_cache: OnceLock<[u8; GUID_LEN]>,
    /// Cache of the FMI 3 `instantiationToken` for the declared start values, as
    /// [`ModelInfo::guid_cache`] is of the GUID.
    pub token_cache: OnceLock<[u8; GUID_LEN]>,
    /// The model's own fixed integration step, if it has one (a plant's MuJoCo timestep): the
    /// FMI 3 description declares it as `fixedInternalStepSize`.
    pub fixed_internal_step: Option<f64>,
}

/// Length of a GUID as [`crate::description::guid_for`] writes it, `{8-4-4-4-12}`: the size of
/// [`ModelInfo::guid_cache`].
pub const GUID_LEN: usize = 38;

impl ModelInfo {
    /// The start value of every variable (0 where none is declared), indexed by value reference.
    pub fn start_values(&self) -> Vec<f64> {
        self.variables
            .iter()
            .map(|v| v.start.unwrap_or(0.0))
            .collect()
    }

    /// Looks a variable up by name.
    pub fn variable(&self, name: &str) -> Option<&Variable> {
        self.variables.iter().find(|v| v.name == name)
    }

    /// The outputs, in table order.
    pub fn outputs(&self) -> impl Iterator<Item = &Variable> {
        self.variables
            .iter()
            .filter(|v| v.causality == Causality::Output)
    }

    /// Start values with `overrides` (name, value) applied, or why an override does not fit:
    /// only parameters can be overridden, with values that pass their declared checks.
    pub fn apply_overrides(&self, overrides: &[(String, f64)]) -> Result<Vec<f64>, ModelError> {
        let mut starts = self.start_values();
        for (name, value) in overrides {
            let v = self
                .variable(name)
                .ok_or_else(|| ModelError::UnknownVariable {
                    model: self.model_identifier.to_string(),
                    name: name.clone(),
                })?;
            if v.causality != Causality::Parameter {
                return Err(ModelError::NotAParameter { name: name.clone() });
            }
            v.check(*value)
                .map_err(|violation| ModelError::OutOfBounds {
                    name: name.clone(),
                    violation,
                })?;
            if !v.kind.holds(*value) {
                return Err(ModelError::WrongKind {
                    name: name.clone(),
                    value: *value,
                    kind: v.kind.xml(),
                });
            }
            starts[v.vr as usize] = *value;
        }
        Ok(starts)
    }
}

/// A model description, either `static` or shared: what an instance refers to.
#[derive(Debug, Clone)]
pub enum Info {
    /// A description compiled into the binary.
    Static(&'static ModelInfo),
    /// A description built at run time (from the FMU's resources).
    Shared(Arc<ModelInfo>),
}

impl std::ops::Deref for Info {
    type Target = ModelInfo;
    fn deref(&self) -> &ModelInfo {
        match self {
            Info::Static(i) => i,
            Info::Shared(i) => i,
        }
    }
}

/// The FMI version an archive, a description or an instance follows.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FmiVersion {
    /// FMI 2.0: `guid`, `binaries/linux64`, the `fmi2*` functions.
    Fmi2,
    /// FMI 3.0: `instantiationToken`, `binaries/x86_64-linux`, the `fmi3*` functions.
    Fmi3,
}

impl FmiVersion {
    /// The archive folder of the x86-64 Linux binary.
    pub fn binaries_dir(self) -> &'static str {
        match self {
            FmiVersion::Fmi2 => "binaries/linux64",
            FmiVersion::Fmi3 => "binaries/x86_64-linux",
        }
    }

    /// What the master passes to instantiate, for messages.
    pub fn key_name(self) -> &'static str {
        match self {
            FmiVersion::Fmi2 => "fmuGUID",
            FmiVersion::Fmi3 => "instantiationToken",
        }
    }
}

/// What a master identifies the model by when it instantiates: the FMI 2 GUID or the FMI 3
/// instantiation token of the description it read. Both are hashes of that version's
/// description, so a GUID never matches as a token and the reverse.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Key<'a> {
    /// Which version's description the value comes from.
    pub fmi: FmiVersion,
    /// The GUID or token as the master passed it.
    pub value: &'a str,
}

/// What a family hands `fmi2Instantiate`: the model, its start values, and anything the master
/// should be warned about.
#[derive(Debug)]
pub struct Instantiation {
    /// The model whose description has the requested GUID.
    pub info: Info,
    /// Its start values (declared, or overridden by the FMU's resources).
    pub starts: Vec<f64>,
    /// Warnings to log (e.g. a resource file that was ignored).
    pub warnings: Vec<String>,
}

/// One FMU family: the set of models one shared library serves. `fmi2Instantiate` and
/// `fmi3InstantiateCoSimulation` ask it for the model whose description has the GUID or
/// instantiation token the master passes.
pub trait Family {
    /// Why no model fits; `fmi2Instantiate` logs its message.
    type Error: std::error::Error;

    /// The model whose description has `key` (see [`Key::matches`]), given the unpacked
    /// `resources/` folder (`None` when the master passed no usable resource location). The
    /// error says what the binary provides and how to fix the mismatch.
    fn instantiate(key: Key<'_>, resources: Option<&Path>) -> Result<Instantiation, Self::Error>;
}

//! What a controller implements to become an FMU.
//!
//! A controller is a value array (one `f64` per declared variable, indexed by value reference)
//! plus whatever internal state it keeps. The export layer owns the array, enforces the FMI rules
//! on it (phases, settability, bounds, NaN) and calls the four methods below at the right moments;
//! a controller therefore never sees an illegal call or a bad value.

use std::sync::OnceLock;

use crate::variables::{Causality, Variable};

/// Behaviour of one controller instance. `values` is indexed by value reference.
pub trait Controller: Send {
    /// Derives internal coefficients from the parameters in `values` and writes the calculated
    /// parameters back into it. Called before the first output is needed, at the end of
    /// initialization, and again after a tunable parameter changed. It must keep the dynamic state
    /// (a changed gain must not reset an integrator) and be deterministic: a state restored from a
    /// snapshot is reconfigured and must then step bit-identically.
    fn configure(&mut self, values: &mut [f64]) -> Result<(), String>;

    /// Puts the dynamic state at its initial value, given the inputs at the start time.
    fn initialize(&mut self, values: &[f64]);

    /// Writes the outputs for the current state and inputs (direct feedthrough included).
    fn outputs(&self, values: &mut [f64]);

    /// Advances the state from t to t + h with the inputs held constant over the step
    /// (the zero-order hold every FMI 2.0 CS master applies when `canInterpolateInputs="false"`).
    fn step(&mut self, values: &[f64], h: f64) -> Result<(), String>;

    /// The dynamic state, for FMU snapshots. Coefficients are not part of it: they are re-derived.
    fn state(&self) -> Vec<f64>;

    /// Restores what [`Controller::state`] returned; rejects a vector of the wrong length.
    fn set_state(&mut self, state: &[f64]) -> Result<(), String>;
}

/// The static description of a controller: its interface and a constructor.
#[derive(Debug)]
pub struct ControllerInfo {
    /// FMI modelIdentifier: the file names `<id>.fmu` and `<id>.so`. A C identifier.
    pub model_identifier: &'static str,
    /// One line for `modelDescription.xml`.
    pub description: &'static str,
    /// The variable table; position = value reference.
    pub variables: &'static [Variable],
    /// For each output, in table order, the value references of the inputs it depends on
    /// directly (feedthrough). Written into `<ModelStructure><Outputs>` and checked by a test
    /// that perturbs the inputs.
    pub feedthrough: &'static [&'static [u32]],
    /// `<DefaultExperiment>` step size (the paper's sampling time).
    pub default_step: f64,
    /// `<DefaultExperiment>` stop time (the paper's scenario length).
    pub default_stop: f64,
    /// Whether DoStep is exact for any h (the discretization is recomputed for a new h).
    pub variable_step: bool,
    /// Creates an unconfigured instance.
    pub new: fn() -> Box<dyn Controller>,
    /// Cache of the GUID for the declared start values (computed once, immutable afterwards).
    /// Inline bytes rather than a `String`: Rust never drops statics, so heap memory owned by a
    /// static of this library would leak each time a master unloads it (dlclose), which
    /// valgrind reports as definitely lost.
    pub guid_cache: OnceLock<[u8; crate::description::GUID_LEN]>,
}

impl ControllerInfo {
    /// The start value of every variable (0 where none is declared), indexed by value reference.
    pub fn start_values(&self) -> Vec<f64> {
        self.variables
            .iter()
            .map(|v| v.start.unwrap_or(0.0))
            .collect()
    }

    /// Looks a variable up by name.
    pub fn variable(&self, name: &str) -> Option<&'static Variable> {
        self.variables.iter().find(|v| v.name == name)
    }

    /// The outputs, in table order.
    pub fn outputs(&self) -> impl Iterator<Item = &'static Variable> {
        self.variables
            .iter()
            .filter(|v| v.causality == Causality::Output)
    }
}

//! The one trait the engine steps every component through, as libcosim's `slave`: an FMI 2.0
//! instance and a native MuJoCo plant implement it here, and an FMI 3.0 instance or an FMU
//! hosted in another process plugs in the same way, without touching the loop.
//!
//! The engine owns the bus and the wiring; a component sees only values in the order of its
//! bound ports: the connected inputs ([`Component::set_inputs`]) and two groups of outputs
//! ([`Group`]), those with direct feedthrough (published as soon as it has stepped) and the
//! others (published when its step ends, after the row).

pub use fmi_import::StepStatus;
use std::sync::Arc;

use fmi_import::{FmiError, Fmu, Instance, SavedState};
use mujoco_plant::{Plant, PlantError};

/// What a component's call failed with. The engine adds where (component, time) and keeps the
/// kind, which a study reads to classify a run (`unstable` for the plant, `fmu-failed`).
#[derive(Debug, thiserror::Error)]
pub enum ComponentError {
    #[error(transparent)]
    Fmi(#[from] FmiError),
    #[error(transparent)]
    Plant(#[from] PlantError),
    /// A request the component cannot serve (a variable it does not have, a state it cannot
    /// save); the message names the variable or the capability and the fix.
    #[error("{0}")]
    Unsupported(String),
    /// A name the component does not have; the message names it and what it has.
    #[error("{0}")]
    UnknownVariable(String),
    /// The component is gone: whatever ran it (another process, another machine) crashed or
    /// stopped answering. The message names the component, the call and the time.
    #[error("{message}")]
    Lost { fault: Fault, message: String },
}

/// How a hosted component was lost.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Fault {
    /// It died (a signal, an exit) or its connection was lost.
    Crashed,
    /// A call did not return within its timeout.
    Hung,
}

impl Fault {
    /// `fmu-crashed` or `fmu-hung`: the `state` of `run.json` and a sweep's outcome.
    pub fn state(self) -> &'static str {
        match self {
            Self::Crashed => "fmu-crashed",
            Self::Hung => "fmu-hung",
        }
    }
}

/// The two groups of a component's outputs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Group {
    /// Outputs with direct feedthrough: they depend on the inputs of the same instant.
    Feedthrough,
    /// Outputs without: the state at the end of the step (a plant's sensors).
    Delayed,
}

/// A component's saved state, as [`Component::save_state`] returns it.
#[derive(Debug, Clone, PartialEq)]
pub enum ComponentState {
    /// An FMU's state (bytes where it serializes states, else a handle its instance keeps).
    Fmu(SavedState),
    /// A native plant's flat state ([`mujoco_plant::PlantState::to_f64s`]).
    Plant(Vec<f64>),
}

/// One stepping component, driven by the engine in the order the wiring resolved.
///
/// Call sequence: (initialization: [`set_inputs`](Self::set_inputs) and
/// [`get_outputs`](Self::get_outputs) as the algorithm's passes ask,
/// [`exit_initialization_mode`](Self::exit_initialization_mode)); then per step
/// `set_inputs`, [`do_step`](Self::do_step), `get_outputs`; at the end
/// [`terminate`](Self::terminate). Values are `f64` on the bus; a component converts to its
/// own types (an FMU's Integer and Boolean variables) the way FMI masters do.
pub trait Component: Send {
    /// Whether it has FMI's initialization mode, in which the engine's initialization passes
    /// exchange values before the first step. A native plant has none: its outputs at the
    /// start are published once, before those passes.
    fn has_initialization_mode(&self) -> bool {
        true
    }

    /// Whether it steps after the row is recorded instead of in its turn. A native plant does:
    /// its inputs are set in its turn, and the row at t still shows its state at t.
    fn steps_after_row(&self) -> bool {
        false
    }

    /// Sets its connected inputs, in binding order.
    fn set_inputs(&mut self, values: &[f64]) -> Result<(), ComponentError>;

    /// Reads one group of its outputs into `out`, in binding order.
    fn get_outputs(&mut self, group: Group, out: &mut [f64]) -> Result<(), ComponentError>;

    /// Leaves initialization mode (components that have one).
    fn exit_initialization_mode(&mut self) -> Result<(), ComponentError> {
        Ok(())
    }

    /// Advances from communication point `t` by `h`, or says that it ended the simulation
    /// ([`StepStatus::Terminated`]: the run ends at `t`).
    fn do_step(&mut self, t: f64, h: f64) -> Result<StepStatus, ComponentError>;

    /// Ends the simulation (after the last row).
    fn terminate(&mut self) -> Result<(), ComponentError> {
        Ok(())
    }

    /// The current value of one of its variables (a parameter, an input, an output), by name.
    fn get_variable(&mut self, name: &str) -> Result<f64, ComponentError>;

    /// Sets one of its variables between steps: an unconnected input, which then holds, or a
    /// tunable parameter. Anything else is refused with the reason.
    fn set_variable(&mut self, name: &str, value: f64) -> Result<(), ComponentError>;

    /// Saves its complete state; `serialize` asks for a state that outlives the instance.
    fn save_state(&mut self, serialize: bool) -> Result<ComponentState, ComponentError>;

    /// Returns to a state [`save_state`](Self::save_state) gave.
    fn restore_state(&mut self, state: &ComponentState) -> Result<(), ComponentError>;

    /// The native plant behind it, for observers that draw the scene.
    fn plant(&self) -> Option<&Plant> {
        None
    }

    /// How often whatever hosts it restored it after a fault (`on_fault = "restore"`).
    fn recoveries(&self) -> u32 {
        0
    }

    /// The FMU instance behind it and its FMU, for a sweep that resets instances instead of
    /// instantiating them again ([`crate::cache::InstancePool`]).
    fn into_fmu_instance(self: Box<Self>) -> Option<(Arc<Fmu>, Instance)> {
        None
    }
}

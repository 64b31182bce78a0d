//! Errors of the plant API.
//!
//! Every message names the model file, signal or value involved and says how to fix it, because
//! these errors reach users of the command line through the orchestrator unchanged.

use std::path::PathBuf;

/// Everything that can go wrong when building or stepping a [`Plant`](crate::Plant).
#[derive(Debug, Clone, thiserror::Error)]
#[non_exhaustive]
pub enum PlantError {
    /// MuJoCo could not parse or compile the model file.
    #[error(
        "cannot load MuJoCo model `{path}`: {message} (check the path; <include> files resolve \
         relative to the model file)"
    )]
    Load {
        /// The model file as given to the builder.
        path: PathBuf,
        /// MuJoCo's own message.
        message: String,
    },

    /// An actuator or sensor has no name, so it cannot be a signal.
    #[error("model `{path}`: {kind} number {index} has no name; give it a name=\"...\" attribute")]
    UnnamedSignal {
        /// The model file.
        path: PathBuf,
        /// "actuator" or "sensor".
        kind: &'static str,
        /// Its index in the model.
        index: usize,
    },

    /// A signal lacks its declared unit.
    #[error(
        "model `{path}`: signal `{signal}` has no unit; add <text name=\"unit:{signal}\" \
         data=\"...\"/> inside <custom> (use data=\"1\" for a dimensionless signal)"
    )]
    MissingUnit {
        /// The model file.
        path: PathBuf,
        /// The signal's name.
        signal: String,
    },

    /// A name that is not one of the plant's inputs.
    #[error("`{name}` is not an input of this plant; valid inputs: {}", valid.join(", "))]
    UnknownInput {
        /// The name asked for.
        name: String,
        /// The names that exist.
        valid: Vec<String>,
    },

    /// A name that is not one of the plant's outputs.
    #[error("`{name}` is not an output of this plant; valid outputs: {}", valid.join(", "))]
    UnknownOutput {
        /// The name asked for.
        name: String,
        /// The names that exist.
        valid: Vec<String>,
    },

    /// An input index outside `0..inputs().len()` was given to `set_input`.
    #[error("input index {index} is out of range: the plant has {count} inputs (0..{count})")]
    InputIndex {
        /// The index given.
        index: usize,
        /// The number of inputs.
        count: usize,
    },

    /// A NaN or infinite input value; MuJoCo would silently replace it by zero.
    #[error("input `{name}` was set to {value} at t = {time} s; inputs must be finite")]
    NonFiniteInput {
        /// The input's name.
        name: String,
        /// The value given.
        value: f64,
        /// Simulation time of the step that would have used it.
        time: f64,
    },

    /// The communication step is not a whole number of model timesteps.
    #[error(
        "model `{path}`: communication step {comm_step} s is not an integer multiple of the \
         model timestep {timestep} s; choose a multiple or change <option timestep=...>"
    )]
    CommStep {
        /// The model file.
        path: PathBuf,
        /// The step asked for.
        comm_step: f64,
        /// The model's `option.timestep`.
        timestep: f64,
    },

    /// MuJoCo reported a warning during a step (instability, bad state, full buffers).
    #[error(
        "simulation of `{path}` failed at t = {time} s: MuJoCo warning {warning} (info {info}); \
         the state is no longer trustworthy: reduce the timestep, the gains or the inputs"
    )]
    Simulation {
        /// The model file.
        path: PathBuf,
        /// Simulation time of the state MuJoCo flagged (taken before MuJoCo's reset of the
        /// data, which also resets the time).
        time: f64,
        /// MuJoCo's warning name, e.g. `mjWARN_BADQACC`.
        warning: &'static str,
        /// MuJoCo's info integer (usually the offending dof).
        info: i32,
    },

    /// The state became NaN or infinite without MuJoCo noticing.
    #[error(
        "simulation of `{path}` diverged at t = {time} s: {what} is not finite; reduce the \
         timestep, the gains or the inputs"
    )]
    Diverged {
        /// The model file.
        path: PathBuf,
        /// Simulation time.
        time: f64,
        /// Which quantity, e.g. `qvel[3]` or output `x`.
        what: String,
    },

    /// A perturbation, disturbance or state names an object the model does not have.
    #[error("model `{path}` has no {kind} named `{name}`; valid {kind} names: {}", valid.join(", "))]
    UnknownObject {
        /// The model file.
        path: PathBuf,
        /// "body", "joint", "actuator" ...
        kind: &'static str,
        /// The name asked for.
        name: String,
        /// The names that exist.
        valid: Vec<String>,
    },

    /// A parameter value that makes no physical sense.
    #[error("invalid {what}: {value} ({fix})")]
    InvalidParameter {
        /// What the value is.
        what: String,
        /// The value given.
        value: f64,
        /// How to fix it.
        fix: &'static str,
    },

    /// A saved state does not belong to this plant.
    #[error(
        "state snapshot does not fit this plant: {reason}; restore only snapshots taken from a \
         plant built from the same model"
    )]
    StateMismatch {
        /// What differs.
        reason: String,
    },
}

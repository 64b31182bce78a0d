//! Rust errors as the exceptions of `cosim._errors` (one `CosimError` tree), each with the
//! one-line message the `cosim` command prints; panics caught before they reach Python.

use std::panic::{AssertUnwindSafe, catch_unwind};

use cosim_core::EngineError;
use fmi_import::FmiError;
use mujoco_plant::PlantError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// The exception classes, by their name in `cosim._errors`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    Cosim,
    Scenario,
    Wiring,
    Fmu,
    Plant,
    Unstable,
    State,
    UnknownVariable,
    Busy,
}

impl Kind {
    fn class(self) -> &'static str {
        match self {
            Self::Cosim => "CosimError",
            Self::Scenario => "ScenarioError",
            Self::Wiring => "WiringError",
            Self::Fmu => "FmuError",
            Self::Plant => "PlantError",
            Self::Unstable => "UnstableError",
            Self::State => "StateError",
            Self::UnknownVariable => "UnknownVariableError",
            Self::Busy => "BusyError",
        }
    }
}

/// An error on its way to Python: its class, its message and the attributes it carries.
#[derive(Debug)]
pub struct Error {
    kind: Kind,
    message: String,
    /// `FmuError`'s component, function and status.
    fmu: Option<FmuCall>,
}

#[derive(Debug, Default)]
struct FmuCall {
    component: Option<String>,
    function: Option<String>,
    status: Option<String>,
}

impl Error {
    pub fn new(kind: Kind, message: impl Into<String>) -> Self {
        Self {
            kind,
            message: message.into(),
            fmu: None,
        }
    }

    /// An engine error classified by its kind; `misuse` is the class of the engine's refusals
    /// (a call the run's state does not allow).
    pub fn engine(error: &EngineError, misuse: Kind) -> Self {
        let message = error.to_string();
        match error {
            EngineError::Wiring(_) => Self::new(Kind::Wiring, message),
            EngineError::Fmi { context, error } => Self::fmi(context, error, message),
            EngineError::Plant { error, .. } => Self::new(plant_kind(error), message),
            EngineError::UnknownName { .. } => Self::new(Kind::UnknownVariable, message),
            EngineError::Parameter { .. } => Self::new(Kind::Scenario, message),
            EngineError::Invalid { .. } => Self::new(misuse, message),
            EngineError::Recording { .. } | EngineError::Lost { .. } => {
                Self::new(Kind::Cosim, message)
            }
        }
    }

    fn fmi(context: &str, error: &FmiError, message: String) -> Self {
        let mut call = FmuCall {
            component: component_in(context),
            ..FmuCall::default()
        };
        if let FmiError::Call {
            function,
            instance,
            status,
            ..
        } = error
        {
            call.component = Some(instance.clone());
            call.function = Some((*function).to_string());
            call.status = Some((*status).to_string());
        }
        Self {
            kind: Kind::Fmu,
            message,
            fmu: Some(call),
        }
    }

    /// The Python exception.
    pub fn into_err(self, py: Python<'_>) -> PyErr {
        match self.build(py) {
            Ok(e) => e,
            Err(e) => e,
        }
    }

    fn build(self, py: Python<'_>) -> PyResult<PyErr> {
        let class = py.import("cosim._errors")?.getattr(self.kind.class())?;
        let kwargs = PyDict::new(py);
        if let Some(call) = self.fmu {
            kwargs.set_item("component", call.component)?;
            kwargs.set_item("function", call.function)?;
            kwargs.set_item("status", call.status)?;
        }
        let exception = class.call((self.message,), Some(&kwargs))?;
        Ok(PyErr::from_value(exception))
    }
}

/// A plant that diverged or that MuJoCo flagged as unstable, or any other plant error.
fn plant_kind(error: &PlantError) -> Kind {
    match error {
        PlantError::Diverged { .. } | PlantError::Simulation { .. } => Kind::Unstable,
        _ => Kind::Plant,
    }
}

/// The component an engine context names (`component 'pi_x'`, `snapshot of component 'x'`).
fn component_in(context: &str) -> Option<String> {
    let rest = &context[context.find("component '")? + "component '".len()..];
    Some(rest[..rest.find('\'')?].to_string())
}

pub type Result<T> = std::result::Result<T, Error>;

/// Runs `f`, turning its error into its Python exception and a panic into a `CosimError`
/// (never a `PanicException`).
pub fn guard<T>(py: Python<'_>, f: impl FnOnce() -> Result<T>) -> PyResult<T> {
    let outcome = catch_unwind(AssertUnwindSafe(f));
    // What the FMUs logged in the call, to `logging` before its result or its exception.
    crate::fmu_log::emit(py);
    match outcome {
        Ok(Ok(v)) => Ok(v),
        Ok(Err(e)) => Err(e.into_err(py)),
        Err(panic) => {
            let what = panic
                .downcast_ref::<&str>()
                .map(|s| (*s).to_string())
                .or_else(|| panic.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown".into());
            Err(Error::new(
                Kind::Cosim,
                format!("internal error (a bug, please report it): {what}"),
            )
            .into_err(py))
        }
    }
}

/// Like [`guard`], for closures that may also end with a Python exception of their own.
pub fn guard_py<T>(
    py: Python<'_>,
    f: impl FnOnce() -> std::result::Result<T, Either>,
) -> PyResult<T> {
    let mut raised = None;
    let result = guard(py, || match f() {
        Ok(v) => Ok(Some(v)),
        Err(Either::Cosim(e)) => Err(e),
        Err(Either::Python(e)) => {
            raised = Some(e);
            Ok(None)
        }
    })?;
    match (result, raised) {
        (Some(v), _) => Ok(v),
        (None, Some(e)) => Err(e),
        (None, None) => Err(Error::new(Kind::Cosim, "internal error: no result").into_err(py)),
    }
}

/// A cosim error or a Python exception.
#[derive(Debug)]
pub enum Either {
    Cosim(Error),
    Python(PyErr),
}

impl From<Error> for Either {
    fn from(e: Error) -> Self {
        Self::Cosim(e)
    }
}

impl From<PyErr> for Either {
    fn from(e: PyErr) -> Self {
        Self::Python(e)
    }
}

impl Error {
    /// A snapshot or restore that failed: a `StateError`, unless a name was unknown.
    pub fn state(error: &EngineError) -> Self {
        let mut e = Self::engine(error, Kind::State);
        if e.kind != Kind::UnknownVariable {
            e.kind = Kind::State;
        }
        e
    }
}

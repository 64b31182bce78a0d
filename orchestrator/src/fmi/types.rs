//! The FMI 2.0 C ABI as the importer sees it (fmi2TypesPlatform.h / fmi2FunctionTypes.h).

use std::ffi::{c_char, c_int, c_uint, c_void};

pub type Component = *mut c_void;
pub type ComponentEnvironment = *mut c_void;
pub type ValueReference = c_uint;
pub type Real = f64;
pub type Integer = c_int;
pub type Boolean = c_int;
pub type FmiString = *const c_char;
pub type Status = c_int;

pub const OK: Status = 0;
pub const WARNING: Status = 1;
pub const DISCARD: Status = 2;
pub const ERROR: Status = 3;
pub const FATAL: Status = 4;
pub const PENDING: Status = 5;

pub const TRUE: Boolean = 1;
pub const FALSE: Boolean = 0;

/// fmi2Type: only Co-Simulation is imported.
pub const CO_SIMULATION: c_int = 1;

/// The logger's real C type is variadic; [`super::logger`] passes a C shim of this signature.
pub type CallbackLogger =
    unsafe extern "C" fn(ComponentEnvironment, FmiString, Status, FmiString, FmiString, ...);
pub type CallbackAllocateMemory = unsafe extern "C" fn(usize, usize) -> *mut c_void;
pub type CallbackFreeMemory = unsafe extern "C" fn(*mut c_void);
pub type StepFinished = unsafe extern "C" fn(ComponentEnvironment, Status);

#[repr(C)]
#[derive(Debug)]
pub struct CallbackFunctions {
    pub logger: Option<CallbackLogger>,
    pub allocate_memory: Option<CallbackAllocateMemory>,
    pub free_memory: Option<CallbackFreeMemory>,
    pub step_finished: Option<StepFinished>,
    pub component_environment: ComponentEnvironment,
}

pub type InstantiateFn = unsafe extern "C" fn(
    FmiString,
    c_int,
    FmiString,
    FmiString,
    *const CallbackFunctions,
    Boolean,
    Boolean,
) -> Component;
pub type FreeInstanceFn = unsafe extern "C" fn(Component);
pub type SetupExperimentFn =
    unsafe extern "C" fn(Component, Boolean, Real, Real, Boolean, Real) -> Status;
pub type ComponentFn = unsafe extern "C" fn(Component) -> Status;
pub type GetRealFn =
    unsafe extern "C" fn(Component, *const ValueReference, usize, *mut Real) -> Status;
pub type SetRealFn =
    unsafe extern "C" fn(Component, *const ValueReference, usize, *const Real) -> Status;
pub type SetIntegerFn =
    unsafe extern "C" fn(Component, *const ValueReference, usize, *const Integer) -> Status;
pub type SetBooleanFn =
    unsafe extern "C" fn(Component, *const ValueReference, usize, *const Boolean) -> Status;
pub type DoStepFn = unsafe extern "C" fn(Component, Real, Real, Boolean) -> Status;
pub type SetDebugLoggingFn =
    unsafe extern "C" fn(Component, Boolean, usize, *const FmiString) -> Status;
pub type GetVersionFn = unsafe extern "C" fn() -> FmiString;

/// Human-readable name of an fmi2Status.
pub fn status_name(status: Status) -> &'static str {
    match status {
        OK => "fmi2OK",
        WARNING => "fmi2Warning",
        DISCARD => "fmi2Discard",
        ERROR => "fmi2Error",
        FATAL => "fmi2Fatal",
        PENDING => "fmi2Pending",
        _ => "an unknown fmi2Status",
    }
}

//! `fmi2TypesPlatform.h` and the data types of `fmi2FunctionTypes.h`.

#![allow(non_camel_case_types)]

use std::ffi::{c_char, c_double, c_int, c_uint, c_void};

/// `fmi2Component`: the opaque instance pointer handed back by `fmi2Instantiate`.
pub type fmi2Component = *mut c_void;
/// `fmi2ComponentEnvironment`: the master's opaque pointer, passed back to the logger.
pub type fmi2ComponentEnvironment = *mut c_void;
/// `fmi2FMUstate`: opaque pointer to a saved FMU state.
pub type fmi2FMUstate = *mut c_void;
/// `fmi2ValueReference`.
pub type fmi2ValueReference = c_uint;
/// `fmi2Real`.
pub type fmi2Real = c_double;
/// `fmi2Integer`.
pub type fmi2Integer = c_int;
/// `fmi2Boolean` (0 = false, 1 = true).
pub type fmi2Boolean = c_int;
/// `fmi2Char`.
pub type fmi2Char = c_char;
/// `fmi2String`: NUL-terminated, owned by whoever allocated it.
pub type fmi2String = *const fmi2Char;
/// `fmi2Byte`.
pub type fmi2Byte = c_char;

/// `fmi2True`.
pub const FMI2_TRUE: fmi2Boolean = 1;
/// `fmi2False`.
pub const FMI2_FALSE: fmi2Boolean = 0;

/// `fmi2Status`. The C enums are plain integers here, not Rust enums, because a value that
/// crosses the C boundary may be anything: reading an out-of-range integer as a Rust enum would
/// be undefined behaviour, while an integer is merely a value to reject.
pub type fmi2Status = c_int;
/// `fmi2OK`.
pub const FMI2_OK: fmi2Status = 0;
/// `fmi2Warning`.
pub const FMI2_WARNING: fmi2Status = 1;
/// `fmi2Discard`.
pub const FMI2_DISCARD: fmi2Status = 2;
/// `fmi2Error`.
pub const FMI2_ERROR: fmi2Status = 3;
/// `fmi2Fatal`.
pub const FMI2_FATAL: fmi2Status = 4;
/// `fmi2Pending`.
pub const FMI2_PENDING: fmi2Status = 5;

/// The C name of a status (`"fmi2OK"` …), `None` for a value outside the enum, which only a
/// broken peer produces; each side words that case for its own messages.
pub fn status_name(status: fmi2Status) -> Option<&'static str> {
    Some(match status {
        FMI2_OK => "fmi2OK",
        FMI2_WARNING => "fmi2Warning",
        FMI2_DISCARD => "fmi2Discard",
        FMI2_ERROR => "fmi2Error",
        FMI2_FATAL => "fmi2Fatal",
        FMI2_PENDING => "fmi2Pending",
        _ => return None,
    })
}

/// `fmi2Type`, as a plain integer (see [`fmi2Status`] for why).
pub type fmi2Type = c_int;
/// `fmi2ModelExchange`.
pub const FMI2_MODEL_EXCHANGE: fmi2Type = 0;
/// `fmi2CoSimulation`.
pub const FMI2_CO_SIMULATION: fmi2Type = 1;

/// `fmi2StatusKind`, as a plain integer.
pub type fmi2StatusKind = c_int;
/// `fmi2DoStepStatus`.
pub const FMI2_DO_STEP_STATUS: fmi2StatusKind = 0;
/// `fmi2PendingStatus`.
pub const FMI2_PENDING_STATUS: fmi2StatusKind = 1;
/// `fmi2LastSuccessfulTime`.
pub const FMI2_LAST_SUCCESSFUL_TIME: fmi2StatusKind = 2;
/// `fmi2Terminated`.
pub const FMI2_TERMINATED: fmi2StatusKind = 3;

// The callback types are non-null function pointers, like the `fmi2*TYPE` function types;
// where C allows NULL (the members of `fmi2CallbackFunctions`) the type is `Option<_>`, which
// has the same layout as the C pointer with NULL as `None`.

/// `fmi2CallbackLogger`. The C function is variadic and interprets its `message` as a printf
/// format, so a caller passes `"%s"` and the text as the one variadic argument.
pub type fmi2CallbackLogger = unsafe extern "C" fn(
    fmi2ComponentEnvironment,
    fmi2String,
    fmi2Status,
    fmi2String,
    fmi2String,
    ...
);
/// `fmi2CallbackAllocateMemory` (calloc semantics: zeroed memory for `n` objects of `size`).
pub type fmi2CallbackAllocateMemory = unsafe extern "C" fn(usize, usize) -> *mut c_void;
/// `fmi2CallbackFreeMemory`.
pub type fmi2CallbackFreeMemory = unsafe extern "C" fn(*mut c_void);
/// `fmi2StepFinished`: completion callback of an asynchronous `fmi2DoStep`.
pub type fmi2StepFinished = unsafe extern "C" fn(fmi2ComponentEnvironment, fmi2Status);

/// `fmi2CallbackFunctions`: what the master hands to `fmi2Instantiate`. The FMU may keep a
/// pointer to it for the instance's lifetime, so the master must keep it alive that long.
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct fmi2CallbackFunctions {
    /// Message sink; may be null (then nothing can be logged).
    pub logger: Option<fmi2CallbackLogger>,
    /// Memory for the FMU; may be null for an FMU declaring
    /// `canNotUseMemoryManagementFunctions="true"`.
    pub allocate_memory: Option<fmi2CallbackAllocateMemory>,
    /// Frees what `allocate_memory` gave.
    pub free_memory: Option<fmi2CallbackFreeMemory>,
    /// Only for asynchronous DoStep.
    pub step_finished: Option<fmi2StepFinished>,
    /// Handed back to the logger unchanged.
    pub component_environment: fmi2ComponentEnvironment,
}

/// `fmi2EventInfo`, filled by the Model Exchange function `fmi2NewDiscreteStates`.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct fmi2EventInfo {
    /// Another event iteration is needed.
    pub new_discrete_states_needed: fmi2Boolean,
    /// The FMU requests the end of the simulation.
    pub terminate_simulation: fmi2Boolean,
    /// The nominal values of the continuous states changed.
    pub nominals_of_continuous_states_changed: fmi2Boolean,
    /// The continuous states changed.
    pub values_of_continuous_states_changed: fmi2Boolean,
    /// `next_event_time` holds a time event.
    pub next_event_time_defined: fmi2Boolean,
    /// Time of the next time event.
    pub next_event_time: fmi2Real,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn layouts_match_the_c_headers_on_lp64() {
        // Five pointer-sized members.
        assert_eq!(std::mem::size_of::<fmi2CallbackFunctions>(), 40);
        // Five ints, padding to 8, one double.
        assert_eq!(std::mem::size_of::<fmi2EventInfo>(), 32);
        assert_eq!(std::mem::offset_of!(fmi2EventInfo, next_event_time), 24);
        // A nullable callback is one pointer, NULL = None.
        assert_eq!(
            std::mem::size_of::<Option<fmi2CallbackLogger>>(),
            std::mem::size_of::<*const c_void>()
        );
    }

    #[test]
    fn status_names_cover_the_enum_only() {
        let names: Vec<_> = (FMI2_OK..=FMI2_PENDING).map(status_name).collect();
        assert!(names.iter().all(Option::is_some));
        assert_eq!(status_name(FMI2_ERROR), Some("fmi2Error"));
        assert_eq!(status_name(6), None);
        assert_eq!(status_name(-1), None);
    }
}

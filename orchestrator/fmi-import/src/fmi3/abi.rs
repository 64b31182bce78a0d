//! The parts of `fmi3PlatformTypes.h` and `fmi3FunctionTypes.h` the importer calls, written by
//! hand as `fmi2_abi` is (no bindgen, so no libclang at build time). Enums are plain integers,
//! for the reason `fmi2_abi::fmi2Status` gives: a value from a broken FMU must be rejectable,
//! not undefined behaviour.

#![allow(non_camel_case_types)]

use std::ffi::{c_char, c_int, c_void};

/// `fmi3Instance`.
pub type fmi3Instance = *mut c_void;
/// `fmi3InstanceEnvironment`: the master's pointer, handed back to the logger.
pub type fmi3InstanceEnvironment = *mut c_void;
/// `fmi3ValueReference`: unique across all variables of an FMU (FMI 2: per base type).
pub type fmi3ValueReference = u32;
/// `fmi3Boolean`: C `bool`, one byte (`fmi2Boolean` was an `int`).
pub type fmi3Boolean = bool;
/// `fmi3String`.
pub type fmi3String = *const c_char;

/// `fmi3Status`, with the values of `fmi2Status` (so the FMI 2 names and the log sink apply).
pub type fmi3Status = c_int;
pub const FMI3_OK: fmi3Status = 0;
pub const FMI3_WARNING: fmi3Status = 1;
pub const FMI3_DISCARD: fmi3Status = 2;
// fmi3Error = 3 and fmi3Fatal = 4 are named by `crate::fmi3_status_name`.

/// `fmi3LogMessageCallback`: not variadic, unlike FMI 2's logger.
pub type fmi3LogMessageCallback =
    unsafe extern "C" fn(fmi3InstanceEnvironment, fmi3Status, fmi3String, fmi3String);

/// `fmi3IntermediateUpdateCallback`, only ever passed as NULL (no intermediate update).
pub type fmi3IntermediateUpdateCallback = unsafe extern "C" fn(
    fmi3InstanceEnvironment,
    f64,
    fmi3Boolean,
    fmi3Boolean,
    fmi3Boolean,
    fmi3Boolean,
    *mut fmi3Boolean,
    *mut f64,
);

pub type fmi3GetVersionTYPE = unsafe extern "C" fn() -> *const c_char;
pub type fmi3InstantiateCoSimulationTYPE = unsafe extern "C" fn(
    fmi3String,
    fmi3String,
    fmi3String,
    fmi3Boolean,
    fmi3Boolean,
    fmi3Boolean,
    fmi3Boolean,
    *const fmi3ValueReference,
    usize,
    fmi3InstanceEnvironment,
    Option<fmi3LogMessageCallback>,
    Option<fmi3IntermediateUpdateCallback>,
) -> fmi3Instance;
pub type fmi3FreeInstanceTYPE = unsafe extern "C" fn(fmi3Instance);
pub type fmi3EnterInitializationModeTYPE =
    unsafe extern "C" fn(fmi3Instance, fmi3Boolean, f64, f64, fmi3Boolean, f64) -> fmi3Status;
pub type fmi3InstanceTYPE = unsafe extern "C" fn(fmi3Instance) -> fmi3Status;
pub type fmi3DoStepTYPE = unsafe extern "C" fn(
    fmi3Instance,
    f64,
    f64,
    fmi3Boolean,
    *mut fmi3Boolean,
    *mut fmi3Boolean,
    *mut fmi3Boolean,
    *mut f64,
) -> fmi3Status;
/// `fmi3Get<Type>TYPE`: `nValues` counts elements (arrays flattened).
pub type fmi3GetTYPE<T> = unsafe extern "C" fn(
    fmi3Instance,
    *const fmi3ValueReference,
    usize,
    *mut T,
    usize,
) -> fmi3Status;
/// `fmi3Set<Type>TYPE`.
pub type fmi3SetTYPE<T> = unsafe extern "C" fn(
    fmi3Instance,
    *const fmi3ValueReference,
    usize,
    *const T,
    usize,
) -> fmi3Status;

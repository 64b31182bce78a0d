//! `fmi3PlatformTypes.h` and the data and callback types of `fmi3FunctionTypes.h`.

#![allow(non_camel_case_types)]

use std::ffi::{c_char, c_int, c_void};

/// `fmi3Instance`: the opaque instance pointer an `fmi3Instantiate*` returns.
pub type fmi3Instance = *mut c_void;
/// `fmi3InstanceEnvironment`: the importer's pointer, handed back to its callbacks.
pub type fmi3InstanceEnvironment = *mut c_void;
/// `fmi3FMUState`: opaque pointer to a saved FMU state.
pub type fmi3FMUState = *mut c_void;
/// `fmi3ValueReference`: unique across all variables of an FMU (FMI 2: per base type).
pub type fmi3ValueReference = u32;
/// `fmi3Float32`.
pub type fmi3Float32 = f32;
/// `fmi3Float64`.
pub type fmi3Float64 = f64;
/// `fmi3Int8`.
pub type fmi3Int8 = i8;
/// `fmi3UInt8`.
pub type fmi3UInt8 = u8;
/// `fmi3Int16`.
pub type fmi3Int16 = i16;
/// `fmi3UInt16`.
pub type fmi3UInt16 = u16;
/// `fmi3Int32`.
pub type fmi3Int32 = i32;
/// `fmi3UInt32`.
pub type fmi3UInt32 = u32;
/// `fmi3Int64`.
pub type fmi3Int64 = i64;
/// `fmi3UInt64`.
pub type fmi3UInt64 = u64;
/// `fmi3Boolean`: C `bool`, one byte (`fmi2Boolean` was an `int`). A Rust `bool` must be 0 or
/// 1; code reading values a peer wrote reads the bytes as `u8` instead.
pub type fmi3Boolean = bool;
/// `fmi3Char`.
pub type fmi3Char = c_char;
/// `fmi3String`: NUL-terminated.
pub type fmi3String = *const fmi3Char;
/// `fmi3Byte`.
pub type fmi3Byte = u8;
/// `fmi3Binary`: a pointer to bytes whose length travels in a separate `valueSizes` array.
pub type fmi3Binary = *const fmi3Byte;
/// `fmi3Clock`: whether a clock ticks (a `bool`).
pub type fmi3Clock = bool;

/// `fmi3Status`. C enums are plain integers here for the reason `fmi2-abi` gives: a value from a
/// broken peer must be rejectable, not undefined behaviour. The values equal `fmi2Status`'s.
pub type fmi3Status = c_int;
/// `fmi3OK`.
pub const FMI3_OK: fmi3Status = 0;
/// `fmi3Warning`.
pub const FMI3_WARNING: fmi3Status = 1;
/// `fmi3Discard`.
pub const FMI3_DISCARD: fmi3Status = 2;
/// `fmi3Error`.
pub const FMI3_ERROR: fmi3Status = 3;
/// `fmi3Fatal`.
pub const FMI3_FATAL: fmi3Status = 4;

/// The C name of a status (`"fmi3OK"` …), `None` for a value outside the enum.
pub fn status_name(status: fmi3Status) -> Option<&'static str> {
    Some(match status {
        FMI3_OK => "fmi3OK",
        FMI3_WARNING => "fmi3Warning",
        FMI3_DISCARD => "fmi3Discard",
        FMI3_ERROR => "fmi3Error",
        FMI3_FATAL => "fmi3Fatal",
        _ => return None,
    })
}

/// `fmi3DependencyKind` (an enum in C).
pub type fmi3DependencyKind = c_int;
/// `fmi3IntervalQualifier` (an enum in C).
pub type fmi3IntervalQualifier = c_int;

/// `fmi3LogMessageCallback(instanceEnvironment, status, category, message)`: not variadic,
/// unlike FMI 2's logger; `category` may be NULL.
pub type fmi3LogMessageCallback =
    unsafe extern "C" fn(fmi3InstanceEnvironment, fmi3Status, fmi3String, fmi3String);

/// `fmi3IntermediateUpdateCallback(instanceEnvironment, intermediateUpdateTime,
/// intermediateVariableSetRequested, intermediateVariableGetAllowed,
/// intermediateStepFinished, canReturnEarly, *earlyReturnRequested, *earlyReturnTime)`.
pub type fmi3IntermediateUpdateCallback = unsafe extern "C" fn(
    fmi3InstanceEnvironment,
    fmi3Float64,
    fmi3Boolean,
    fmi3Boolean,
    fmi3Boolean,
    fmi3Boolean,
    *mut fmi3Boolean,
    *mut fmi3Float64,
);

/// `fmi3ClockUpdateCallback(instanceEnvironment)` (Scheduled Execution).
pub type fmi3ClockUpdateCallback = unsafe extern "C" fn(fmi3InstanceEnvironment);
/// `fmi3LockPreemptionCallback()` (Scheduled Execution).
pub type fmi3LockPreemptionCallback = unsafe extern "C" fn();
/// `fmi3UnlockPreemptionCallback()` (Scheduled Execution).
pub type fmi3UnlockPreemptionCallback = unsafe extern "C" fn();

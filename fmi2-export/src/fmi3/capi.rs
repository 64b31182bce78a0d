#![allow(non_snake_case)] // The functions carry their C names from the standard.

//! The `fmi3*` functions over the same [`Instance`] as the FMI 2 layer ([`crate::capi`]):
//! pointer checks, panic containment and logging through the shared guard, the FMI 3
//! legal-call table ([`super::legality::check`]), dispatch.
//!
//! A family's cdylib exports them under their C names with [`crate::export_fmi3!`], beside the
//! `fmi2*` set (no name is shared), so one library serves both archives. Differences from FMI 2
//! that live here: the logger is not variadic; the resource location is a plain path; a
//! contained panic poisons the instance and returns fmi3Error, not fmi3Fatal (which would
//! forbid calls to every instance of the process); `fmi3Boolean` is a 1-byte `bool`, read as a
//! byte so that any non-zero value is true; `nValues` must equal `nvr` (all our variables are
//! scalars). Every function the FMU does not provide (event mode, clocks, derivatives,
//! configuration mode, Model Exchange, Scheduled Execution, the types our tables do not use)
//! returns fmi3Error with the reason.

use std::ffi::{CString, c_char};
use std::panic::catch_unwind;
use std::path::PathBuf;

use fmi3_abi::*;

use crate::capi::{Api, get_converted, guarded, set_debug_logging};
use crate::instance::{Instance, Outcome, fail};
use crate::logging::{self, Logger, Sink};
use crate::model::{Family, FmiVersion, Key};
use crate::pointers::{slice, slice_mut, text};
use crate::state_calls;
use crate::variables::Kind;

use super::description::{element, independent_name, independent_vr};
use super::legality::{Call, check};

/// The FMI 3 choices of the shared guard.
const FMI3: Api = Api {
    free_instance: "fmi3FreeInstance",
    poisoned: FMI3_ERROR,
    panic_category: logging::ERROR,
    status_name: fmi3_abi::status_name,
};

/// Runs `body` on the instance behind `inst` under the FMI 3 table.
///
/// # Safety
/// `inst` is null or a live instance of this library, not used concurrently.
unsafe fn with3(
    inst: fmi3Instance,
    call: Call,
    function: &str,
    body: impl FnOnce(&mut Instance) -> Outcome,
) -> fmi3Status {
    // SAFETY: forwarded.
    unsafe { guarded(inst, function, &FMI3, |i| check(call, i), body) }
}

/// `fmi3GetVersion`.
pub extern "C" fn fmi3GetVersion() -> *const c_char {
    c"3.0".as_ptr()
}

/// `fmi3SetDebugLogging`.
///
/// # Safety
/// Standard FMI pointer contract.
pub unsafe extern "C" fn fmi3SetDebugLogging(
    instance: fmi3Instance,
    logging_on: fmi3Boolean,
    n: usize,
    categories: *const fmi3String,
) -> fmi3Status {
    // SAFETY: forwarded.
    unsafe {
        with3(
            instance,
            Call::SetDebugLogging,
            "fmi3SetDebugLogging",
            |i| set_debug_logging(i, logging_on, n, categories),
        )
    }
}

/// Logs a message of `fmi3Instantiate*` before an instance exists.
fn instantiation_log(
    environment: fmi3InstanceEnvironment,
    log_message: Option<fmi3LogMessageCallback>,
    function: &str,
    status: fmi3Status,
    message: &str,
) {
    let category = if status == FMI3_WARNING {
        "logStatusWarning"
    } else {
        "logStatusError"
    };
    logging::emit3(
        environment,
        log_message,
        status,
        category,
        &format!("{function}: {message}"),
    );
}

/// `fmi3InstantiateCoSimulation`: asks the family `F` for the model with this token; NULL
/// (after logging) on any mismatch, or when the master asks for event mode. Exported under its
/// C name by [`crate::export_fmi3!`].
///
/// # Safety
/// String arguments null or NUL-terminated; `log_message` valid for the instance's lifetime.
#[allow(clippy::too_many_arguments)] // The standard's signature.
pub unsafe fn instantiate_co_simulation<F: Family>(
    instance_name: fmi3String,
    instantiation_token: fmi3String,
    resource_path: fmi3String,
    _visible: fmi3Boolean,
    logging_on: fmi3Boolean,
    event_mode_used: fmi3Boolean,
    _early_return_allowed: fmi3Boolean,
    _required_intermediate_variables: *const fmi3ValueReference,
    _n_required_intermediate_variables: usize,
    instance_environment: fmi3InstanceEnvironment,
    log_message: Option<fmi3LogMessageCallback>,
    _intermediate_update: Option<fmi3IntermediateUpdateCallback>,
) -> fmi3Instance {
    const FUNCTION: &str = "fmi3InstantiateCoSimulation";
    let log = |status, message: &str| {
        instantiation_log(instance_environment, log_message, FUNCTION, status, message);
    };
    catch_unwind(|| {
        let error = |message: &str| {
            log(FMI3_ERROR, message);
            std::ptr::null_mut()
        };
        // SAFETY: null or NUL-terminated per the contract.
        let name = unsafe { text(instance_name) }.unwrap_or("");
        if name.is_empty() {
            return error("instanceName must be a non-empty UTF-8 string");
        }
        if event_mode_used {
            return error(
                "eventModeUsed = true, but this FMU has no event mode (hasEventMode=\"false\"): \
                 instantiate it with eventModeUsed = false; it handles everything inside fmi3DoStep",
            );
        }
        // SAFETY: as above.
        let Some(token) = (unsafe { text(instantiation_token) }) else {
            return error("instantiationToken is NULL or not UTF-8");
        };
        // A plain path with a trailing separator (FMI 3.0 §2.3.1). Masters such as FMPy pass
        // one even when the archive has no resources/ folder, so a missing folder is simply
        // no resources (a family that needs them says so).
        // SAFETY: as above.
        let resources = unsafe { text(resource_path) }
            .map(PathBuf::from)
            .filter(|dir| dir.is_dir());
        let key = Key {
            fmi: FmiVersion::Fmi3,
            value: token,
        };
        let found = match F::instantiate(key, resources.as_deref()) {
            Ok(found) => found,
            Err(e) => return error(&e.to_string()),
        };
        for w in &found.warnings {
            log(FMI3_WARNING, w);
        }
        let sink = Sink::Fmi3 {
            environment: instance_environment,
            log_message,
        };
        let c_name = CString::new(name).unwrap_or_default();
        let logger = Logger::to(Some(sink), c_name, logging_on);
        let id = found.info.model_identifier.to_string();
        let inst = Instance::keyed(found.info, logger, found.starts, token.to_owned());
        inst.logger.log(
            logging::EVENTS,
            &format!("instantiated `{id}` (instantiationToken {token})"),
        );
        Box::into_raw(Box::new(inst)).cast()
    })
    .unwrap_or(std::ptr::null_mut())
}

/// `fmi3InstantiateModelExchange`: this FMU is Co-Simulation only (NULL, logged).
///
/// # Safety
/// `log_message` null or valid.
pub unsafe extern "C" fn fmi3InstantiateModelExchange(
    _instance_name: fmi3String,
    _instantiation_token: fmi3String,
    _resource_path: fmi3String,
    _visible: fmi3Boolean,
    _logging_on: fmi3Boolean,
    instance_environment: fmi3InstanceEnvironment,
    log_message: Option<fmi3LogMessageCallback>,
) -> fmi3Instance {
    instantiation_log(
        instance_environment,
        log_message,
        "fmi3InstantiateModelExchange",
        FMI3_ERROR,
        "this FMU implements Co-Simulation only (no <ModelExchange> element)",
    );
    std::ptr::null_mut()
}

/// `fmi3InstantiateScheduledExecution`: this FMU is Co-Simulation only (NULL, logged).
///
/// # Safety
/// `log_message` null or valid.
#[allow(clippy::too_many_arguments)] // The standard's signature.
pub unsafe extern "C" fn fmi3InstantiateScheduledExecution(
    _instance_name: fmi3String,
    _instantiation_token: fmi3String,
    _resource_path: fmi3String,
    _visible: fmi3Boolean,
    _logging_on: fmi3Boolean,
    instance_environment: fmi3InstanceEnvironment,
    log_message: Option<fmi3LogMessageCallback>,
    _clock_update: Option<fmi3ClockUpdateCallback>,
    _lock_preemption: Option<fmi3LockPreemptionCallback>,
    _unlock_preemption: Option<fmi3UnlockPreemptionCallback>,
) -> fmi3Instance {
    instantiation_log(
        instance_environment,
        log_message,
        "fmi3InstantiateScheduledExecution",
        FMI3_ERROR,
        "this FMU implements Co-Simulation only (no <ScheduledExecution> element)",
    );
    std::ptr::null_mut()
}

/// `fmi3FreeInstance`: the same instance type as FMI 2's, freed the same way.
///
/// # Safety
/// `instance` null or from `fmi3InstantiateCoSimulation`, not freed before.
pub unsafe extern "C" fn fmi3FreeInstance(instance: fmi3Instance) {
    // SAFETY: forwarded; both versions box the same `Instance`.
    unsafe { crate::capi::fmi2FreeInstance(instance) }
}

/// `fmi3EnterInitializationMode`: takes the experiment (FMI 2's SetupExperiment).
///
/// # Safety
/// Standard FMI pointer contract.
pub unsafe extern "C" fn fmi3EnterInitializationMode(
    instance: fmi3Instance,
    _tolerance_defined: fmi3Boolean,
    _tolerance: fmi3Float64,
    start_time: fmi3Float64,
    stop_time_defined: fmi3Boolean,
    stop_time: fmi3Float64,
) -> fmi3Status {
    // SAFETY: forwarded.
    unsafe {
        with3(
            instance,
            Call::EnterInitializationMode,
            "fmi3EnterInitializationMode",
            |i| {
                i.setup_experiment(start_time, stop_time_defined.then_some(stop_time))?;
                i.enter_initialization()
            },
        )
    }
}

/// Functions of one argument that map to an [`Instance`] method.
macro_rules! simple {
    ($($(#[$doc:meta])* $name:ident: $call:ident => $method:ident;)*) => {$(
        $(#[$doc])*
        ///
        /// # Safety
        /// Standard FMI pointer contract.
        pub unsafe extern "C" fn $name(instance: fmi3Instance) -> fmi3Status {
            // SAFETY: forwarded.
            unsafe { with3(instance, Call::$call, stringify!($name), |i| i.$method()) }
        }
    )*};
}

simple! {
    /// `fmi3ExitInitializationMode`: to Step Mode (no event mode).
    fmi3ExitInitializationMode: ExitInitializationMode => exit_initialization;
    /// `fmi3Terminate`.
    fmi3Terminate: Terminate => terminate;
    /// `fmi3Reset`: start values back, phase Instantiated.
    fmi3Reset: Reset => reset;
}

/// Fails unless `n_values` equals `nvr` (every variable of ours is a scalar).
fn scalars(nvr: usize, n_values: usize) -> Result<(), crate::instance::Failure> {
    if n_values == nvr {
        Ok(())
    } else {
        fail(format!(
            "nValues = {n_values}, but the {nvr} value references name scalars, so nValues must be {nvr}"
        ))
    }
}

/// Fails unless every value reference names a variable of the FMI 3 type `ty`, naming the
/// variable and its type otherwise.
fn typed(inst: &Instance, ty: &str, vrs: &[u32]) -> Result<(), crate::instance::Failure> {
    for &vr in vrs {
        match inst.info.variables.get(vr as usize) {
            Some(v) if element(v.kind) == ty => {}
            Some(v) => {
                return fail(format!(
                    "value reference {vr} is the {} variable `{}`, not a {ty} variable",
                    element(v.kind),
                    v.name
                ));
            }
            None if vr == independent_vr(&inst.info) => {
                return fail(format!(
                    "value reference {vr} is the independent variable `{}`: its value is the \
                     communication point, which the master passes to fmi3DoStep",
                    independent_name(&inst.info)
                ));
            }
            None => {
                return fail(format!(
                    "value reference {vr} is not a variable of `{}`",
                    inst.info.model_identifier
                ));
            }
        }
    }
    Ok(())
}

/// The checks every getter and setter makes before touching values: the value count, the
/// value references and their type.
///
/// # Safety
/// `vr` null or holding `nvr` elements.
unsafe fn prepare<'a>(
    inst: &Instance,
    ty: &str,
    vr: *const fmi3ValueReference,
    nvr: usize,
    n_values: usize,
) -> Result<&'a [u32], crate::instance::Failure> {
    scalars(nvr, n_values)?;
    // SAFETY: forwarded.
    let vrs = unsafe { slice(vr, nvr, "valueReferences") }?;
    typed(inst, ty, vrs)?;
    Ok(vrs)
}

/// Getters and setters of the types our tables use (Float64, Int32, Boolean).
///
/// # Safety
/// Standard FMI pointer contract.
pub unsafe extern "C" fn fmi3GetFloat64(
    instance: fmi3Instance,
    vr: *const fmi3ValueReference,
    nvr: usize,
    values: *mut fmi3Float64,
    n_values: usize,
) -> fmi3Status {
    // SAFETY: forwarded.
    unsafe {
        with3(instance, Call::Get, "fmi3GetFloat64", |i| {
            let vrs = prepare(i, "Float64", vr, nvr, n_values)?;
            let out = slice_mut(values, n_values, "values")?;
            i.get(Kind::Real, vrs, out)
        })
    }
}

/// `fmi3GetInt32`.
///
/// # Safety
/// Standard FMI pointer contract.
pub unsafe extern "C" fn fmi3GetInt32(
    instance: fmi3Instance,
    vr: *const fmi3ValueReference,
    nvr: usize,
    values: *mut fmi3Int32,
    n_values: usize,
) -> fmi3Status {
    // SAFETY: forwarded.
    unsafe {
        with3(instance, Call::Get, "fmi3GetInt32", |i| {
            let vrs = prepare(i, "Int32", vr, nvr, n_values)?;
            let out = slice_mut(values, n_values, "values")?;
            get_converted(i, Kind::Integer, vrs, out, |x| x as fmi3Int32)
        })
    }
}

/// `fmi3GetBoolean`: writes 0 or 1 into each byte.
///
/// # Safety
/// Standard FMI pointer contract.
pub unsafe extern "C" fn fmi3GetBoolean(
    instance: fmi3Instance,
    vr: *const fmi3ValueReference,
    nvr: usize,
    values: *mut fmi3Boolean,
    n_values: usize,
) -> fmi3Status {
    // SAFETY: forwarded.
    unsafe {
        with3(instance, Call::Get, "fmi3GetBoolean", |i| {
            let vrs = prepare(i, "Boolean", vr, nvr, n_values)?;
            let out = slice_mut(values.cast::<u8>(), n_values, "values")?;
            get_converted(i, Kind::Boolean, vrs, out, |x| u8::from(x != 0.0))
        })
    }
}

/// `fmi3SetFloat64`.
///
/// # Safety
/// Standard FMI pointer contract.
pub unsafe extern "C" fn fmi3SetFloat64(
    instance: fmi3Instance,
    vr: *const fmi3ValueReference,
    nvr: usize,
    values: *const fmi3Float64,
    n_values: usize,
) -> fmi3Status {
    // SAFETY: forwarded.
    unsafe {
        with3(instance, Call::Set, "fmi3SetFloat64", |i| {
            let vrs = prepare(i, "Float64", vr, nvr, n_values)?;
            let vals = slice(values, n_values, "values")?;
            i.set(Kind::Real, vrs, vals)
        })
    }
}

/// `fmi3SetInt32`.
///
/// # Safety
/// Standard FMI pointer contract.
pub unsafe extern "C" fn fmi3SetInt32(
    instance: fmi3Instance,
    vr: *const fmi3ValueReference,
    nvr: usize,
    values: *const fmi3Int32,
    n_values: usize,
) -> fmi3Status {
    // SAFETY: forwarded.
    unsafe {
        with3(instance, Call::Set, "fmi3SetInt32", |i| {
            let vrs = prepare(i, "Int32", vr, nvr, n_values)?;
            let vals: Vec<f64> = slice(values, n_values, "values")?
                .iter()
                .map(|&x| f64::from(x))
                .collect();
            i.set(Kind::Integer, vrs, &vals)
        })
    }
}

/// `fmi3SetBoolean`: each byte read as is, any non-zero value true.
///
/// # Safety
/// Standard FMI pointer contract.
pub unsafe extern "C" fn fmi3SetBoolean(
    instance: fmi3Instance,
    vr: *const fmi3ValueReference,
    nvr: usize,
    values: *const fmi3Boolean,
    n_values: usize,
) -> fmi3Status {
    // SAFETY: forwarded.
    unsafe {
        with3(instance, Call::Set, "fmi3SetBoolean", |i| {
            let vrs = prepare(i, "Boolean", vr, nvr, n_values)?;
            let vals: Vec<f64> = slice(values.cast::<u8>(), n_values, "values")?
                .iter()
                .map(|&x| if x != 0 { 1.0 } else { 0.0 })
                .collect();
            i.set(Kind::Boolean, vrs, &vals)
        })
    }
}

/// Getters and setters of the types no table of ours has: any value reference is an error
/// naming the variable's actual type; an empty call succeeds.
macro_rules! absent_type {
    ($($name:ident($call:ident, $ty:literal, $values:ty);)*) => {$(
        #[doc = concat!("`", stringify!($name), "`: no ", $ty, " variables exist here.")]
        ///
        /// # Safety
        /// Standard FMI pointer contract.
        pub unsafe extern "C" fn $name(
            instance: fmi3Instance,
            vr: *const fmi3ValueReference,
            nvr: usize,
            _values: $values,
            n_values: usize,
        ) -> fmi3Status {
            // SAFETY: forwarded.
            unsafe {
                with3(instance, Call::$call, stringify!($name), |i| {
                    prepare(i, $ty, vr, nvr, n_values)?;
                    Ok(FMI3_OK)
                })
            }
        }
    )*};
}

absent_type! {
    fmi3GetFloat32(Get, "Float32", *mut fmi3Float32);
    fmi3GetInt8(Get, "Int8", *mut fmi3Int8);
    fmi3GetUInt8(Get, "UInt8", *mut fmi3UInt8);
    fmi3GetInt16(Get, "Int16", *mut fmi3Int16);
    fmi3GetUInt16(Get, "UInt16", *mut fmi3UInt16);
    fmi3GetUInt32(Get, "UInt32", *mut fmi3UInt32);
    fmi3GetInt64(Get, "Int64", *mut fmi3Int64);
    fmi3GetUInt64(Get, "UInt64", *mut fmi3UInt64);
    fmi3GetString(Get, "String", *mut fmi3String);
    fmi3SetFloat32(Set, "Float32", *const fmi3Float32);
    fmi3SetInt8(Set, "Int8", *const fmi3Int8);
    fmi3SetUInt8(Set, "UInt8", *const fmi3UInt8);
    fmi3SetInt16(Set, "Int16", *const fmi3Int16);
    fmi3SetUInt16(Set, "UInt16", *const fmi3UInt16);
    fmi3SetUInt32(Set, "UInt32", *const fmi3UInt32);
    fmi3SetInt64(Set, "Int64", *const fmi3Int64);
    fmi3SetUInt64(Set, "UInt64", *const fmi3UInt64);
    fmi3SetString(Set, "String", *const fmi3String);
}

/// `fmi3GetBinary`: no Binary variables exist here.
///
/// # Safety
/// Standard FMI pointer contract.
pub unsafe extern "C" fn fmi3GetBinary(
    instance: fmi3Instance,
    vr: *const fmi3ValueReference,
    nvr: usize,
    _value_sizes: *mut usize,
    _values: *mut fmi3Binary,
    n_values: usize,
) -> fmi3Status {
    // SAFETY: forwarded.
    unsafe {
        with3(instance, Call::Get, "fmi3GetBinary", |i| {
            prepare(i, "Binary", vr, nvr, n_values)?;
            Ok(FMI3_OK)
        })
    }
}

/// `fmi3SetBinary`: no Binary variables exist here.
///
/// # Safety
/// Standard FMI pointer contract.
pub unsafe extern "C" fn fmi3SetBinary(
    instance: fmi3Instance,
    vr: *const fmi3ValueReference,
    nvr: usize,
    _value_sizes: *const usize,
    _values: *const fmi3Binary,
    n_values: usize,
) -> fmi3Status {
    // SAFETY: forwarded.
    unsafe {
        with3(instance, Call::Set, "fmi3SetBinary", |i| {
            prepare(i, "Binary", vr, nvr, n_values)?;
            Ok(FMI3_OK)
        })
    }
}

/// The FMU-state functions: the FMI 2 bodies ([`crate::state_calls`]) under the FMI 3 table.
///
/// # Safety
/// Standard FMI pointer contract.
pub unsafe extern "C" fn fmi3GetFMUState(
    instance: fmi3Instance,
    state: *mut fmi3FMUState,
) -> fmi3Status {
    // SAFETY: forwarded.
    unsafe {
        with3(instance, Call::FmuState, "fmi3GetFMUState", |i| {
            state_calls::get(i, state)
        })
    }
}

/// `fmi3SetFMUState`.
///
/// # Safety
/// Standard FMI pointer contract.
pub unsafe extern "C" fn fmi3SetFMUState(
    instance: fmi3Instance,
    state: fmi3FMUState,
) -> fmi3Status {
    // SAFETY: forwarded.
    unsafe {
        with3(instance, Call::FmuState, "fmi3SetFMUState", |i| {
            state_calls::set(i, state)
        })
    }
}

/// `fmi3FreeFMUState`: sets `*state` to NULL.
///
/// # Safety
/// Standard FMI pointer contract.
pub unsafe extern "C" fn fmi3FreeFMUState(
    instance: fmi3Instance,
    state: *mut fmi3FMUState,
) -> fmi3Status {
    // SAFETY: forwarded.
    unsafe {
        with3(instance, Call::FmuState, "fmi3FreeFMUState", |i| {
            state_calls::free(i, state)
        })
    }
}

/// `fmi3SerializedFMUStateSize`.
///
/// # Safety
/// Standard FMI pointer contract.
pub unsafe extern "C" fn fmi3SerializedFMUStateSize(
    instance: fmi3Instance,
    state: fmi3FMUState,
    size: *mut usize,
) -> fmi3Status {
    // SAFETY: forwarded.
    unsafe {
        with3(
            instance,
            Call::FmuState,
            "fmi3SerializedFMUStateSize",
            |i| state_calls::size(i, state, size),
        )
    }
}

/// `fmi3SerializeFMUState`: `size` must be what SerializedFMUStateSize reported.
///
/// # Safety
/// Standard FMI pointer contract.
pub unsafe extern "C" fn fmi3SerializeFMUState(
    instance: fmi3Instance,
    state: fmi3FMUState,
    bytes: *mut fmi3Byte,
    size: usize,
) -> fmi3Status {
    // SAFETY: forwarded.
    unsafe {
        with3(instance, Call::FmuState, "fmi3SerializeFMUState", |i| {
            state_calls::serialize(i, state, bytes, size)
        })
    }
}

/// `fmi3DeserializeFMUState`: rejects foreign (FMI 2 ones included), corrupt and truncated
/// bytes.
///
/// # Safety
/// Standard FMI pointer contract.
pub unsafe extern "C" fn fmi3DeserializeFMUState(
    instance: fmi3Instance,
    bytes: *const fmi3Byte,
    size: usize,
    state: *mut fmi3FMUState,
) -> fmi3Status {
    // SAFETY: forwarded.
    unsafe {
        with3(instance, Call::FmuState, "fmi3DeserializeFMUState", |i| {
            state_calls::deserialize(i, bytes, size, state)
        })
    }
}

/// `fmi3DoStep`: synchronous, never returns early, never asks for event handling or
/// termination; `lastSuccessfulTime` is where the instance is afterwards (t + h on success).
///
/// # Safety
/// Standard FMI pointer contract: the four output pointers are writable.
#[allow(clippy::too_many_arguments)] // The standard's signature.
pub unsafe extern "C" fn fmi3DoStep(
    instance: fmi3Instance,
    current_communication_point: fmi3Float64,
    communication_step_size: fmi3Float64,
    _no_set_fmu_state_prior_to_current_point: fmi3Boolean,
    event_handling_needed: *mut fmi3Boolean,
    terminate_simulation: *mut fmi3Boolean,
    early_return: *mut fmi3Boolean,
    last_successful_time: *mut fmi3Float64,
) -> fmi3Status {
    // SAFETY: forwarded.
    unsafe {
        with3(instance, Call::DoStep, "fmi3DoStep", |i| {
            if event_handling_needed.is_null()
                || terminate_simulation.is_null()
                || early_return.is_null()
                || last_successful_time.is_null()
            {
                return fail(
                    "eventHandlingNeeded, terminateSimulation, earlyReturn and \
                     lastSuccessfulTime must all be non-NULL",
                );
            }
            *event_handling_needed = false;
            *terminate_simulation = false;
            *early_return = false;
            let result = i.do_step(current_communication_point, communication_step_size);
            *last_successful_time = i.time();
            result
        })
    }
}

/// Functions of features this FMU does not provide: fmi3Error with the reason, in every live
/// phase (FMI 3.0 §2.5 requires the symbols even so).
macro_rules! unsupported {
    ($($name:ident($($arg:ident: $ty:ty),*) => $why:literal;)*) => {$(
        #[doc = concat!("`", stringify!($name), "`: ", $why, ".")]
        ///
        /// # Safety
        /// Standard FMI pointer contract.
        pub unsafe extern "C" fn $name(instance: fmi3Instance $(, $arg: $ty)*) -> fmi3Status {
            $(let _ = $arg;)*
            // SAFETY: forwarded.
            unsafe {
                with3(instance, Call::Unsupported, stringify!($name), |_| fail($why))
            }
        }
    )*};
}

unsupported! {
    fmi3EnterEventMode() => "this FMU has no event mode (hasEventMode=\"false\"); it is instantiated with eventModeUsed = false and handles everything inside fmi3DoStep";
    fmi3EnterStepMode() => "this FMU has no event mode (hasEventMode=\"false\"): it is in Step Mode from fmi3ExitInitializationMode on";
    fmi3UpdateDiscreteStates(
        discrete_states_need_update: *mut fmi3Boolean,
        terminate_simulation: *mut fmi3Boolean,
        nominals_changed: *mut fmi3Boolean,
        values_changed: *mut fmi3Boolean,
        next_event_time_defined: *mut fmi3Boolean,
        next_event_time: *mut fmi3Float64
    ) => "this FMU has no event mode (hasEventMode=\"false\"), so no discrete-state updates";
    fmi3EvaluateDiscreteStates() => "not provided (providesEvaluateDiscreteStates=\"false\")";
    fmi3GetClock(vr: *const fmi3ValueReference, nvr: usize, values: *mut fmi3Clock) => "this FMU has no clocks";
    fmi3SetClock(vr: *const fmi3ValueReference, nvr: usize, values: *const fmi3Clock) => "this FMU has no clocks";
    fmi3GetIntervalDecimal(vr: *const fmi3ValueReference, nvr: usize, intervals: *mut fmi3Float64, qualifiers: *mut fmi3IntervalQualifier) => "this FMU has no clocks";
    fmi3GetIntervalFraction(vr: *const fmi3ValueReference, nvr: usize, counters: *mut fmi3UInt64, resolutions: *mut fmi3UInt64, qualifiers: *mut fmi3IntervalQualifier) => "this FMU has no clocks";
    fmi3GetShiftDecimal(vr: *const fmi3ValueReference, nvr: usize, shifts: *mut fmi3Float64) => "this FMU has no clocks";
    fmi3GetShiftFraction(vr: *const fmi3ValueReference, nvr: usize, counters: *mut fmi3UInt64, resolutions: *mut fmi3UInt64) => "this FMU has no clocks";
    fmi3SetIntervalDecimal(vr: *const fmi3ValueReference, nvr: usize, intervals: *const fmi3Float64) => "this FMU has no clocks";
    fmi3SetIntervalFraction(vr: *const fmi3ValueReference, nvr: usize, counters: *const fmi3UInt64, resolutions: *const fmi3UInt64) => "this FMU has no clocks";
    fmi3SetShiftDecimal(vr: *const fmi3ValueReference, nvr: usize, shifts: *const fmi3Float64) => "this FMU has no clocks";
    fmi3SetShiftFraction(vr: *const fmi3ValueReference, nvr: usize, counters: *const fmi3UInt64, resolutions: *const fmi3UInt64) => "this FMU has no clocks";
    fmi3ActivateModelPartition(clock_reference: fmi3ValueReference, activation_time: fmi3Float64) => "this FMU implements Co-Simulation only (no Scheduled Execution)";
    fmi3GetNumberOfVariableDependencies(vr: fmi3ValueReference, n: *mut usize) => "per-element dependencies are not provided (providesPerElementDependencies=\"false\"); <ModelStructure> lists them";
    fmi3GetVariableDependencies(dependent: fmi3ValueReference, element_indices_of_dependent: *mut usize, independents: *mut fmi3ValueReference, element_indices_of_independents: *mut usize, kinds: *mut fmi3DependencyKind, n: usize) => "per-element dependencies are not provided (providesPerElementDependencies=\"false\"); <ModelStructure> lists them";
    fmi3GetDirectionalDerivative(unknowns: *const fmi3ValueReference, n_unknowns: usize, knowns: *const fmi3ValueReference, n_knowns: usize, seed: *const fmi3Float64, n_seed: usize, sensitivity: *mut fmi3Float64, n_sensitivity: usize) => "directional derivatives are not provided (providesDirectionalDerivatives=\"false\")";
    fmi3GetAdjointDerivative(unknowns: *const fmi3ValueReference, n_unknowns: usize, knowns: *const fmi3ValueReference, n_knowns: usize, seed: *const fmi3Float64, n_seed: usize, sensitivity: *mut fmi3Float64, n_sensitivity: usize) => "adjoint derivatives are not provided (providesAdjointDerivatives=\"false\")";
    fmi3GetOutputDerivatives(vr: *const fmi3ValueReference, nvr: usize, orders: *const fmi3Int32, values: *mut fmi3Float64, n_values: usize) => "output derivatives are not provided (maxOutputDerivativeOrder=\"0\")";
    fmi3EnterConfigurationMode() => "this FMU has no structural parameters, so no Configuration Mode";
    fmi3ExitConfigurationMode() => "this FMU has no structural parameters, so no Configuration Mode";
    fmi3EnterContinuousTimeMode() => "this FMU implements Co-Simulation only; Model Exchange functions are not available";
    fmi3CompletedIntegratorStep(no_set_prior: fmi3Boolean, enter_event_mode: *mut fmi3Boolean, terminate_simulation: *mut fmi3Boolean) => "this FMU implements Co-Simulation only; Model Exchange functions are not available";
    fmi3SetTime(time: fmi3Float64) => "this FMU implements Co-Simulation only; Model Exchange functions are not available";
    fmi3SetContinuousStates(x: *const fmi3Float64, n: usize) => "this FMU implements Co-Simulation only; Model Exchange functions are not available";
    fmi3GetContinuousStateDerivatives(dx: *mut fmi3Float64, n: usize) => "this FMU implements Co-Simulation only; Model Exchange functions are not available";
    fmi3GetEventIndicators(indicators: *mut fmi3Float64, n: usize) => "this FMU implements Co-Simulation only; Model Exchange functions are not available";
    fmi3GetContinuousStates(x: *mut fmi3Float64, n: usize) => "this FMU implements Co-Simulation only; Model Exchange functions are not available";
    fmi3GetNominalsOfContinuousStates(nominals: *mut fmi3Float64, n: usize) => "this FMU implements Co-Simulation only; Model Exchange functions are not available";
    fmi3GetNumberOfEventIndicators(n: *mut usize) => "this FMU implements Co-Simulation only; Model Exchange functions are not available";
    fmi3GetNumberOfContinuousStates(n: *mut usize) => "this FMU implements Co-Simulation only; Model Exchange functions are not available";
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::capi::tests::{ECHO, Family};

    fn echo(log: &crate::capture::Log) -> fmi3Instance {
        let (env, logger) = crate::capture::fmi3_logger(log);
        let token = CString::new(super::super::description::default_token(&ECHO)).unwrap();
        unsafe {
            instantiate_co_simulation::<Family>(
                c"p".as_ptr(),
                token.as_ptr(),
                std::ptr::null(),
                false,
                false,
                false,
                false,
                std::ptr::null(),
                0,
                env,
                logger,
                None,
            )
        }
    }

    fn step(c: fmi3Instance, t: f64) -> fmi3Status {
        let (mut a, mut b, mut e, mut last) = (false, false, false, 0.0);
        unsafe { fmi3DoStep(c, t, 0.5, true, &mut a, &mut b, &mut e, &mut last) }
    }

    #[test]
    fn a_panic_poisons_only_its_instance_and_returns_fmi3_error() {
        let (log, other_log) = (
            crate::capture::Log::default(),
            crate::capture::Log::default(),
        );
        let (c, other) = (echo(&log), echo(&other_log));
        assert!(!c.is_null() && !other.is_null());
        for i in [c, other] {
            let ok = unsafe { fmi3EnterInitializationMode(i, false, 0.0, 0.0, false, 0.0) };
            assert_eq!(ok, FMI3_OK);
            assert_eq!(unsafe { fmi3ExitInitializationMode(i) }, FMI3_OK);
        }
        let status = unsafe {
            with3(c, Call::Set, "fmi3SetFloat64", |_| -> Outcome {
                let v: Vec<u32> = Vec::new();
                Ok(v[3] as fmi3Status) // index out of bounds: a stand-in for any bug
            })
        };
        assert_eq!(status, FMI3_ERROR);
        assert_eq!(step(c, 0.0), FMI3_ERROR);
        let seen = log.all();
        assert!(seen.iter().any(|(s, cat, m)| *s == FMI3_ERROR
            && cat == "logStatusError"
            && m.starts_with("fmi3SetFloat64: internal error (panic contained)")));
        assert!(
            seen.iter()
                .any(|(_, _, m)| m.contains("only fmi3FreeInstance is allowed"))
        );
        // The other instance goes on: y follows x.
        let (vr_x, vr_y, x) = (0u32, 1u32, 4.0);
        assert_eq!(unsafe { fmi3SetFloat64(other, &vr_x, 1, &x, 1) }, FMI3_OK);
        assert_eq!(step(other, 0.0), FMI3_OK);
        let mut y = 0.0;
        assert_eq!(
            unsafe { fmi3GetFloat64(other, &vr_y, 1, &mut y, 1) },
            FMI3_OK
        );
        assert_eq!(y, x);
        assert!(other_log.all().is_empty(), "{:?}", other_log.all());
        unsafe {
            fmi3FreeInstance(c);
            fmi3FreeInstance(other);
        }
    }
}

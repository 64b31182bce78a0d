#![allow(non_snake_case)] // The functions carry their C names from the standard.

//! The `fmi2*` functions: pointer checks, panic containment, the legal-call table, logging,
//! dispatch.
//!
//! The functions here are the implementations; a family's cdylib exports them under their C
//! names with [`crate::export_fmi2!`], which also proves every signature against `fmi2-abi`.
//! One shared library serves every model of its family: `fmi2Instantiate` asks the
//! [`Family`] for the model whose GUID equals `fmuGUID`. Before any function touches an
//! instance, its phase is checked against [`Call::allowed`]. Each function body runs inside `catch_unwind`; a panic is logged
//! under `logStatusFatal`, the instance is poisoned (phase Fatal: only `fmi2FreeInstance` is
//! accepted afterwards) and fmi2Fatal is returned, so the importing process never unwinds through
//! C. Pointers from the master are checked for null before any dereference; `n == 0` with null
//! arrays is accepted.

use std::ffi::{CString, c_char};
use std::panic::{AssertUnwindSafe, catch_unwind};

use crate::fmi2::*;
use crate::instance::{Failure, Instance, Outcome, Phase, fail};
use crate::legality::Call;
use crate::logging::{self, Logger};
use crate::model::Family;
use crate::pointers::{slice, slice_mut, text};
use crate::resources;
use crate::state_calls;
use crate::variables::Kind;

/// `(Call::X, "fmi2X")`: the table entry and the C name of a function.
macro_rules! call {
    ($call:ident) => {
        (Call::$call, concat!("fmi2", stringify!($call)))
    };
}

/// Text of a panic payload.
pub(crate) fn panic_text(payload: &(dyn std::any::Any + Send)) -> String {
    if let Some(s) = payload.downcast_ref::<&str>() {
        (*s).to_string()
    } else if let Some(s) = payload.downcast_ref::<String>() {
        s.clone()
    } else {
        "unknown panic payload".to_string()
    }
}

/// What differs between the FMI 2 and FMI 3 C layers around an instance call ([`guarded`]).
#[doc(hidden)]
#[derive(Debug)]
pub struct Api {
    /// The one function a poisoned instance still accepts.
    pub free_instance: &'static str,
    /// The status of a contained panic and of every later call on that instance: fmi2Fatal in
    /// FMI 2; fmi3Error in FMI 3, whose fmi3Fatal would forbid calls to every instance.
    pub poisoned: fmi2Status,
    /// The log category of a contained panic.
    pub panic_category: usize,
    /// The C name of a status.
    pub status_name: fn(fmi2Status) -> Option<&'static str>,
}

/// The FMI 2 choices of [`Api`].
const FMI2: Api = Api {
    free_instance: "fmi2FreeInstance",
    poisoned: FMI2_FATAL,
    panic_category: logging::FATAL,
    status_name: fmi2_abi::status_name,
};

/// Runs `body` on the instance behind `c` with every FMI guarantee applied.
///
/// # Safety
/// `c` must be null or a pointer returned by `fmi2Instantiate` and not yet freed, not used
/// concurrently from another thread (FMI 2.0 forbids that).
#[doc(hidden)]
pub unsafe fn with_instance(
    c: fmi2Component,
    (call, function): (Call, &str),
    body: impl FnOnce(&mut Instance) -> Outcome,
) -> fmi2Status {
    // SAFETY: the caller's contract, forwarded.
    unsafe {
        guarded(
            c,
            function,
            &FMI2,
            |inst| inst.require(call.allowed()),
            body,
        )
    }
}

/// The guard of every instance call of either version: a null check, the poisoned-instance
/// check, `legal` (the version's legal-call table) and `body` inside `catch_unwind`, failures
/// logged and turned into the error phase, a contained panic logged and poisoning the instance.
///
/// # Safety
/// `c` must be null or a live instance of this library, not used concurrently from another
/// thread.
#[doc(hidden)]
pub unsafe fn guarded(
    c: *mut std::ffi::c_void,
    function: &str,
    api: &Api,
    legal: impl FnOnce(&Instance) -> Result<(), Failure>,
    body: impl FnOnce(&mut Instance) -> Outcome,
) -> fmi2Status {
    if c.is_null() {
        return FMI2_ERROR;
    }
    let p = c.cast::<Instance>();
    // SAFETY: per the contract above, `p` points to a live Instance used by this thread only.
    let phase = unsafe { (*p).phase() };
    if phase == Phase::Fatal {
        // SAFETY: as above.
        let inst = unsafe { &*p };
        inst.logger.log(
            api.panic_category,
            &format!(
                "{function}: the instance is unusable after an internal error; only {} is allowed.",
                api.free_instance
            ),
        );
        return api.poisoned;
    }
    let result = catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: as above; the reference does not outlive this closure.
        let inst = unsafe { &mut *p };
        legal(inst)?;
        body(inst)
    }));
    // SAFETY: as above; the closure's borrow has ended.
    let inst = unsafe { &mut *p };
    let status = match result {
        Ok(Ok(status)) => status,
        Ok(Err(Failure { status, message })) => {
            let category = if status == FMI2_FATAL {
                logging::FATAL
            } else {
                logging::ERROR
            };
            inst.logger.log(category, &format!("{function}: {message}"));
            inst.set_phase(if status == FMI2_FATAL {
                Phase::Fatal
            } else {
                Phase::Error
            });
            status
        }
        Err(payload) => {
            inst.set_phase(Phase::Fatal);
            inst.logger.log(
                api.panic_category,
                &format!(
                    "{function}: internal error (panic contained): {}",
                    panic_text(&*payload)
                ),
            );
            api.poisoned
        }
    };
    if inst.logger.enabled(logging::CALLS) {
        inst.logger.log(
            logging::CALLS,
            &format!(
                "{function} -> {}",
                (api.status_name)(status).unwrap_or("invalid status")
            ),
        );
    }
    status
}

/// `fmi2GetTypesPlatform`.
pub extern "C" fn fmi2GetTypesPlatform() -> *const c_char {
    c"default".as_ptr()
}

/// `fmi2GetVersion`.
pub extern "C" fn fmi2GetVersion() -> *const c_char {
    c"2.0".as_ptr()
}

/// `fmi2Instantiate`: asks the family `F` for the model with this GUID; NULL (after logging)
/// on any mismatch. Exported as `fmi2Instantiate` by [`crate::export_fmi2!`].
///
/// # Safety
/// String arguments must be null or NUL-terminated; `functions` null or valid for the instance's
/// lifetime.
pub unsafe fn instantiate<F: Family>(
    instance_name: fmi2String,
    fmu_type: fmi2Type,
    fmu_guid: fmi2String,
    fmu_resource_location: fmi2String,
    functions: *const fmi2CallbackFunctions,
    _visible: fmi2Boolean,
    logging_on: fmi2Boolean,
) -> fmi2Component {
    catch_unwind(|| {
        if functions.is_null() {
            return std::ptr::null_mut();
        }
        // SAFETY: non-null, and the master keeps it valid (we copy it anyway).
        let callbacks = unsafe { *functions };
        // SAFETY: null or NUL-terminated per the contract.
        let name = unsafe { text(instance_name) }.unwrap_or("");
        let c_name = CString::new(name).unwrap_or_default();
        let emit = |status: fmi2Status, category: &str, msg: &str| {
            logging::emit(
                Some(&callbacks),
                &c_name,
                status,
                category,
                &format!("fmi2Instantiate: {msg}"),
            );
        };
        let error = |msg: &str| {
            emit(FMI2_ERROR, "logStatusError", msg);
            std::ptr::null_mut()
        };
        if name.is_empty() {
            return error("instanceName must be a non-empty UTF-8 string");
        }
        if fmu_type != FMI2_CO_SIMULATION {
            let kind = if fmu_type == FMI2_MODEL_EXCHANGE {
                "fmi2ModelExchange".to_string()
            } else {
                format!("{fmu_type}")
            };
            return error(&format!(
                "fmuType = {kind}: this FMU implements Co-Simulation only"
            ));
        }
        // SAFETY: as above.
        let Some(guid) = (unsafe { text(fmu_guid) }) else {
            return error("fmuGUID is NULL or not UTF-8");
        };
        // SAFETY: as above.
        let resources = match unsafe { text(fmu_resource_location) } {
            None => None,
            Some(uri) => match resources::parse_file_uri(uri) {
                Some(dir) => Some(dir),
                None => {
                    emit(
                        FMI2_WARNING,
                        "logStatusWarning",
                        &format!(
                            "ignoring resources: fmuResourceLocation `{uri}` is not a file: URI"
                        ),
                    );
                    None
                }
            },
        };
        let key = crate::model::Key {
            fmi: crate::model::FmiVersion::Fmi2,
            value: guid,
        };
        let found = match F::instantiate(key, resources.as_deref()) {
            Ok(found) => found,
            Err(e) => return error(&e.to_string()),
        };
        for w in &found.warnings {
            emit(FMI2_WARNING, "logStatusWarning", w);
        }
        let logger = Logger::new(Some(callbacks), c_name.clone(), logging_on != 0);
        let id = found.info.model_identifier.to_string();
        let inst = Instance::new(found.info, logger, found.starts);
        inst.logger.log(
            logging::EVENTS,
            &format!("instantiated `{id}` (GUID {guid})"),
        );
        Box::into_raw(Box::new(inst)).cast()
    })
    .unwrap_or(std::ptr::null_mut())
}

/// `fmi2FreeInstance`: also frees the instance's FMU states.
///
/// # Safety
/// `c` null or from `fmi2Instantiate`, not freed before.
pub unsafe extern "C" fn fmi2FreeInstance(c: fmi2Component) {
    if c.is_null() {
        return;
    }
    // SAFETY: `c` came from Box::into_raw in fmi2Instantiate and is freed exactly once.
    let inst = unsafe { Box::from_raw(c.cast::<Instance>()) };
    let _ = catch_unwind(AssertUnwindSafe(move || drop(inst)));
}

/// `fmi2SetDebugLogging`: n = 0 switches every category; an unknown category is an error.
///
/// # Safety
/// Standard FMI pointer contract.
pub unsafe extern "C" fn fmi2SetDebugLogging(
    c: fmi2Component,
    logging_on: fmi2Boolean,
    n: usize,
    categories: *const fmi2String,
) -> fmi2Status {
    // SAFETY: pointer contract forwarded.
    unsafe {
        with_instance(c, call!(SetDebugLogging), |inst| {
            set_debug_logging(inst, logging_on != 0, n, categories)
        })
    }
}

/// The body of `fmi2SetDebugLogging` and `fmi3SetDebugLogging`: n = 0 switches every
/// category; an unknown category is an error.
///
/// # Safety
/// `categories` is NULL or holds `n` NULL or NUL-terminated strings.
pub(crate) unsafe fn set_debug_logging(
    inst: &mut Instance,
    on: bool,
    n: usize,
    categories: *const *const c_char,
) -> Outcome {
    // SAFETY: per the contract.
    let names = unsafe { slice(categories, n, "categories") }?;
    let mut indices = Vec::with_capacity(n);
    for &p in names {
        // SAFETY: per the contract.
        let Some(name) = (unsafe { text(p) }) else {
            return fail("a category name is NULL");
        };
        let Some(i) = logging::category_index(name) else {
            let known: Vec<&str> = logging::CATEGORIES.iter().map(|c| c.name).collect();
            return fail(format!(
                "unknown log category `{name}` (declared: {})",
                known.join(", ")
            ));
        };
        indices.push(i);
    }
    if indices.is_empty() {
        inst.logger.set(None, on);
    }
    for i in indices {
        inst.logger.set(Some(i), on);
    }
    Ok(FMI2_OK)
}

/// `fmi2SetupExperiment`: stores start and stop time; the tolerance is not used.
///
/// # Safety
/// Standard FMI pointer contract.
pub unsafe extern "C" fn fmi2SetupExperiment(
    c: fmi2Component,
    _tolerance_defined: fmi2Boolean,
    _tolerance: fmi2Real,
    start_time: fmi2Real,
    stop_time_defined: fmi2Boolean,
    stop_time: fmi2Real,
) -> fmi2Status {
    // SAFETY: pointer contract forwarded.
    unsafe {
        with_instance(c, call!(SetupExperiment), |inst| {
            inst.setup_experiment(start_time, (stop_time_defined != 0).then_some(stop_time))
        })
    }
}

macro_rules! simple {
    ($(#[$doc:meta])* $name:ident, $call:ident, $method:ident) => {
        $(#[$doc])*
        ///
        /// # Safety
        /// Standard FMI pointer contract.
                pub unsafe extern "C" fn $name(c: fmi2Component) -> fmi2Status {
            // SAFETY: pointer contract forwarded.
            unsafe { with_instance(c, call!($call), |inst| inst.$method()) }
        }
    };
}

simple!(
    /// `fmi2EnterInitializationMode`.
    fmi2EnterInitializationMode,
    EnterInitializationMode,
    enter_initialization
);
simple!(
    /// `fmi2ExitInitializationMode`.
    fmi2ExitInitializationMode,
    ExitInitializationMode,
    exit_initialization
);
simple!(
    /// `fmi2Terminate`.
    fmi2Terminate,
    Terminate,
    terminate
);
simple!(
    /// `fmi2Reset`: start values back, phase Instantiated.
    fmi2Reset,
    Reset,
    reset
);

/// `fmi2GetReal`.
///
/// # Safety
/// Standard FMI pointer contract: `vr` and `value` hold `nvr` elements.
pub unsafe extern "C" fn fmi2GetReal(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Real,
) -> fmi2Status {
    // SAFETY: pointer contract forwarded.
    unsafe {
        with_instance(c, call!(GetReal), |inst| {
            let vrs = slice(vr, nvr, "vr")?;
            let out = slice_mut(value, nvr, "value")?;
            inst.get(Kind::Real, vrs, out)
        })
    }
}

/// Gets non-Real values through an f64 buffer and converts them.
pub(crate) fn get_converted<T>(
    inst: &mut Instance,
    kind: Kind,
    vrs: &[u32],
    out: &mut [T],
    conv: fn(f64) -> T,
) -> Outcome {
    let mut buf = vec![0.0; vrs.len()];
    let status = inst.get(kind, vrs, &mut buf)?;
    for (o, x) in out.iter_mut().zip(buf) {
        *o = conv(x);
    }
    Ok(status)
}

/// `fmi2GetInteger`.
///
/// # Safety
/// Standard FMI pointer contract.
pub unsafe extern "C" fn fmi2GetInteger(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Integer,
) -> fmi2Status {
    // SAFETY: pointer contract forwarded.
    unsafe {
        with_instance(c, call!(GetInteger), |inst| {
            let vrs = slice(vr, nvr, "vr")?;
            let out = slice_mut(value, nvr, "value")?;
            get_converted(inst, Kind::Integer, vrs, out, |x| x as fmi2Integer)
        })
    }
}

/// `fmi2GetBoolean`: always 0 or 1.
///
/// # Safety
/// Standard FMI pointer contract.
pub unsafe extern "C" fn fmi2GetBoolean(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Boolean,
) -> fmi2Status {
    // SAFETY: pointer contract forwarded.
    unsafe {
        with_instance(c, call!(GetBoolean), |inst| {
            let vrs = slice(vr, nvr, "vr")?;
            let out = slice_mut(value, nvr, "value")?;
            get_converted(inst, Kind::Boolean, vrs, out, |x| {
                if x != 0.0 { FMI2_TRUE } else { FMI2_FALSE }
            })
        })
    }
}

/// `fmi2GetString`: the controllers have no String variables, so any VR is unknown.
///
/// # Safety
/// Standard FMI pointer contract.
pub unsafe extern "C" fn fmi2GetString(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2String,
) -> fmi2Status {
    // SAFETY: pointer contract forwarded.
    unsafe {
        with_instance(c, call!(GetString), |_| {
            let vrs = slice(vr, nvr, "vr")?;
            slice_mut(value, nvr, "value")?;
            match vrs.first() {
                Some(vr) => fail(format!(
                    "value reference {vr} is not a String variable (there are none)"
                )),
                None => Ok(FMI2_OK),
            }
        })
    }
}

/// `fmi2SetReal`.
///
/// # Safety
/// Standard FMI pointer contract.
pub unsafe extern "C" fn fmi2SetReal(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Real,
) -> fmi2Status {
    // SAFETY: pointer contract forwarded.
    unsafe {
        with_instance(c, call!(SetReal), |inst| {
            let vrs = slice(vr, nvr, "vr")?;
            let vals = slice(value, nvr, "value")?;
            inst.set(Kind::Real, vrs, vals)
        })
    }
}

/// `fmi2SetInteger`.
///
/// # Safety
/// Standard FMI pointer contract.
pub unsafe extern "C" fn fmi2SetInteger(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Integer,
) -> fmi2Status {
    // SAFETY: pointer contract forwarded.
    unsafe {
        with_instance(c, call!(SetInteger), |inst| {
            let vrs = slice(vr, nvr, "vr")?;
            let vals: Vec<f64> = slice(value, nvr, "value")?
                .iter()
                .map(|&x| f64::from(x))
                .collect();
            inst.set(Kind::Integer, vrs, &vals)
        })
    }
}

/// `fmi2SetBoolean`: any non-zero value is true.
///
/// # Safety
/// Standard FMI pointer contract.
pub unsafe extern "C" fn fmi2SetBoolean(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Boolean,
) -> fmi2Status {
    // SAFETY: pointer contract forwarded.
    unsafe {
        with_instance(c, call!(SetBoolean), |inst| {
            let vrs = slice(vr, nvr, "vr")?;
            let vals: Vec<f64> = slice(value, nvr, "value")?
                .iter()
                .map(|&x| if x != 0 { 1.0 } else { 0.0 })
                .collect();
            inst.set(Kind::Boolean, vrs, &vals)
        })
    }
}

/// `fmi2SetString`: no String variables.
///
/// # Safety
/// Standard FMI pointer contract.
pub unsafe extern "C" fn fmi2SetString(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2String,
) -> fmi2Status {
    // SAFETY: pointer contract forwarded.
    unsafe {
        with_instance(c, call!(SetString), |_| {
            let vrs = slice(vr, nvr, "vr")?;
            slice(value, nvr, "value")?;
            match vrs.first() {
                Some(vr) => fail(format!(
                    "value reference {vr} is not a String variable (there are none)"
                )),
                None => Ok(FMI2_OK),
            }
        })
    }
}

/// `fmi2GetFMUstate`: a new snapshot, or an update of `*state` if it is one of ours.
///
/// # Safety
/// Standard FMI pointer contract; `state` points to a writable handle.
pub unsafe extern "C" fn fmi2GetFMUstate(c: fmi2Component, state: *mut fmi2FMUstate) -> fmi2Status {
    // SAFETY: pointer contract forwarded.
    unsafe { with_instance(c, call!(GetFMUstate), |inst| state_calls::get(inst, state)) }
}

/// `fmi2SetFMUstate`.
///
/// # Safety
/// Standard FMI pointer contract.
pub unsafe extern "C" fn fmi2SetFMUstate(c: fmi2Component, state: fmi2FMUstate) -> fmi2Status {
    // SAFETY: pointer contract forwarded.
    unsafe { with_instance(c, call!(SetFMUstate), |inst| state_calls::set(inst, state)) }
}

/// `fmi2FreeFMUstate`: sets `*state` to NULL.
///
/// # Safety
/// Standard FMI pointer contract.
pub unsafe extern "C" fn fmi2FreeFMUstate(
    c: fmi2Component,
    state: *mut fmi2FMUstate,
) -> fmi2Status {
    // SAFETY: pointer contract forwarded.
    unsafe {
        with_instance(c, call!(FreeFMUstate), |inst| {
            state_calls::free(inst, state)
        })
    }
}

/// `fmi2SerializedFMUstateSize`.
///
/// # Safety
/// Standard FMI pointer contract.
pub unsafe extern "C" fn fmi2SerializedFMUstateSize(
    c: fmi2Component,
    state: fmi2FMUstate,
    size: *mut usize,
) -> fmi2Status {
    // SAFETY: pointer contract forwarded.
    unsafe {
        with_instance(c, call!(SerializedFMUstateSize), |inst| {
            state_calls::size(inst, state, size)
        })
    }
}

/// `fmi2SerializeFMUstate`: `size` must be exactly what SerializedFMUstateSize reported.
///
/// # Safety
/// Standard FMI pointer contract; `bytes` holds `size` writable bytes.
pub unsafe extern "C" fn fmi2SerializeFMUstate(
    c: fmi2Component,
    state: fmi2FMUstate,
    bytes: *mut fmi2Byte,
    size: usize,
) -> fmi2Status {
    // SAFETY: pointer contract forwarded.
    unsafe {
        with_instance(c, call!(SerializeFMUstate), |inst| {
            state_calls::serialize(inst, state, bytes.cast::<u8>(), size)
        })
    }
}

/// `fmi2DeSerializeFMUstate`: rejects foreign, corrupt and truncated bytes.
///
/// # Safety
/// Standard FMI pointer contract; `bytes` holds `size` bytes.
pub unsafe extern "C" fn fmi2DeSerializeFMUstate(
    c: fmi2Component,
    bytes: *const fmi2Byte,
    size: usize,
    state: *mut fmi2FMUstate,
) -> fmi2Status {
    // SAFETY: pointer contract forwarded.
    unsafe {
        with_instance(c, call!(DeSerializeFMUstate), |inst| {
            state_calls::deserialize(inst, bytes.cast::<u8>(), size, state)
        })
    }
}

/// `fmi2GetDirectionalDerivative`: not provided (`providesDirectionalDerivative="false"`).
///
/// # Safety
/// Standard FMI pointer contract.
pub unsafe extern "C" fn fmi2GetDirectionalDerivative(
    c: fmi2Component,
    _unknown: *const fmi2ValueReference,
    _n_unknown: usize,
    _known: *const fmi2ValueReference,
    _n_known: usize,
    _dv_known: *const fmi2Real,
    _dv_unknown: *mut fmi2Real,
) -> fmi2Status {
    // SAFETY: pointer contract forwarded.
    unsafe {
        with_instance(c, call!(GetDirectionalDerivative), |_| {
            fail(
                "directional derivatives are not provided (providesDirectionalDerivative=\"false\")",
            )
        })
    }
}

/// `fmi2SetRealInputDerivatives`: not supported (`canInterpolateInputs="false"`).
///
/// # Safety
/// Standard FMI pointer contract.
pub unsafe extern "C" fn fmi2SetRealInputDerivatives(
    c: fmi2Component,
    _vr: *const fmi2ValueReference,
    _nvr: usize,
    _order: *const fmi2Integer,
    _value: *const fmi2Real,
) -> fmi2Status {
    // SAFETY: pointer contract forwarded.
    unsafe {
        with_instance(c, call!(SetRealInputDerivatives), |_| {
            fail("input derivatives are not supported (canInterpolateInputs=\"false\")")
        })
    }
}

/// `fmi2GetRealOutputDerivatives`: not supported (`maxOutputDerivativeOrder="0"`).
///
/// # Safety
/// Standard FMI pointer contract.
pub unsafe extern "C" fn fmi2GetRealOutputDerivatives(
    c: fmi2Component,
    _vr: *const fmi2ValueReference,
    _nvr: usize,
    _order: *const fmi2Integer,
    _value: *mut fmi2Real,
) -> fmi2Status {
    // SAFETY: pointer contract forwarded.
    unsafe {
        with_instance(c, call!(GetRealOutputDerivatives), |_| {
            fail("output derivatives are not provided (maxOutputDerivativeOrder=\"0\")")
        })
    }
}

/// `fmi2DoStep`: synchronous; exact for inputs held over the step.
///
/// # Safety
/// Standard FMI pointer contract.
pub unsafe extern "C" fn fmi2DoStep(
    c: fmi2Component,
    current_communication_point: fmi2Real,
    communication_step_size: fmi2Real,
    _no_set_fmu_state_prior_to_current_point: fmi2Boolean,
) -> fmi2Status {
    // SAFETY: pointer contract forwarded.
    unsafe {
        with_instance(c, call!(DoStep), |inst| {
            inst.do_step(current_communication_point, communication_step_size)
        })
    }
}

/// `fmi2CancelStep`: steps are synchronous, so there is never one to cancel.
///
/// # Safety
/// Standard FMI pointer contract.
pub unsafe extern "C" fn fmi2CancelStep(c: fmi2Component) -> fmi2Status {
    // SAFETY: pointer contract forwarded.
    unsafe {
        with_instance(c, call!(CancelStep), |_| {
            // Unreachable: the table allows CancelStep in no phase (steps are synchronous).
            Ok(FMI2_OK)
        })
    }
}

/// `fmi2GetStatus`: fmi2DoStepStatus only (always fmi2OK after a completed step).
///
/// # Safety
/// Standard FMI pointer contract.
pub unsafe extern "C" fn fmi2GetStatus(
    c: fmi2Component,
    kind: fmi2StatusKind,
    value: *mut fmi2Status,
) -> fmi2Status {
    // SAFETY: pointer contract forwarded.
    unsafe {
        with_instance(c, call!(GetStatus), |_| {
            if value.is_null() {
                return fail("value is NULL");
            }
            match kind {
                FMI2_DO_STEP_STATUS => {
                    *value = FMI2_OK;
                    Ok(FMI2_OK)
                }
                _ => fail(format!(
                    "status kind {kind} is not available as fmi2Status (no asynchronous steps)"
                )),
            }
        })
    }
}

/// `fmi2GetRealStatus`: fmi2LastSuccessfulTime.
///
/// # Safety
/// Standard FMI pointer contract.
pub unsafe extern "C" fn fmi2GetRealStatus(
    c: fmi2Component,
    kind: fmi2StatusKind,
    value: *mut fmi2Real,
) -> fmi2Status {
    // SAFETY: pointer contract forwarded.
    unsafe {
        with_instance(c, call!(GetRealStatus), |inst| {
            if value.is_null() {
                return fail("value is NULL");
            }
            match kind {
                FMI2_LAST_SUCCESSFUL_TIME => {
                    *value = inst.time();
                    Ok(FMI2_OK)
                }
                _ => fail(format!("status kind {kind} is not available as fmi2Real")),
            }
        })
    }
}

/// `fmi2GetIntegerStatus`: no Integer status exists in FMI 2.0 CS.
///
/// # Safety
/// Standard FMI pointer contract.
pub unsafe extern "C" fn fmi2GetIntegerStatus(
    c: fmi2Component,
    kind: fmi2StatusKind,
    _value: *mut fmi2Integer,
) -> fmi2Status {
    // SAFETY: pointer contract forwarded.
    unsafe {
        with_instance(c, call!(GetIntegerStatus), |_| {
            fail(format!(
                "status kind {kind} is not available as fmi2Integer"
            ))
        })
    }
}

/// `fmi2GetBooleanStatus`: fmi2Terminated (the FMU never asks to stop: always false).
///
/// # Safety
/// Standard FMI pointer contract.
pub unsafe extern "C" fn fmi2GetBooleanStatus(
    c: fmi2Component,
    kind: fmi2StatusKind,
    value: *mut fmi2Boolean,
) -> fmi2Status {
    // SAFETY: pointer contract forwarded.
    unsafe {
        with_instance(c, call!(GetBooleanStatus), |_| {
            if value.is_null() {
                return fail("value is NULL");
            }
            match kind {
                FMI2_TERMINATED => {
                    *value = FMI2_FALSE;
                    Ok(FMI2_OK)
                }
                _ => fail(format!(
                    "status kind {kind} is not available as fmi2Boolean"
                )),
            }
        })
    }
}

/// `fmi2GetStringStatus`: fmi2PendingStatus has no meaning without asynchronous steps.
///
/// # Safety
/// Standard FMI pointer contract.
pub unsafe extern "C" fn fmi2GetStringStatus(
    c: fmi2Component,
    kind: fmi2StatusKind,
    _value: *mut fmi2String,
) -> fmi2Status {
    // SAFETY: pointer contract forwarded.
    unsafe {
        with_instance(c, call!(GetStringStatus), |_| {
            fail(format!(
                "status kind {kind} is not available as fmi2String (no asynchronous steps)"
            ))
        })
    }
}

macro_rules! model_exchange_only {
    ($name:ident ( $($arg:ident : $ty:ty),* )) => {
        /// Model Exchange function: this FMU is Co-Simulation only, so it always fails with a
        /// logged reason (FMPy requires the symbol to exist).
        ///
        /// # Safety
        /// Standard FMI pointer contract.
                pub unsafe extern "C" fn $name(c: fmi2Component $(, $arg: $ty)*) -> fmi2Status {
            $(let _ = $arg;)*
            // SAFETY: pointer contract forwarded.
            unsafe {
                with_instance(c, (Call::ModelExchange, stringify!($name)), |_| {
                    fail("this FMU implements Co-Simulation only; Model Exchange functions are not available")
                })
            }
        }
    };
}

model_exchange_only!(fmi2EnterEventMode());
model_exchange_only!(fmi2NewDiscreteStates(event_info: *mut fmi2EventInfo));
model_exchange_only!(fmi2EnterContinuousTimeMode());
model_exchange_only!(fmi2CompletedIntegratorStep(
    no_set_prior: fmi2Boolean,
    enter_event_mode: *mut fmi2Boolean,
    terminate_simulation: *mut fmi2Boolean
));
model_exchange_only!(fmi2SetTime(time: fmi2Real));
model_exchange_only!(fmi2SetContinuousStates(x: *const fmi2Real, nx: usize));
model_exchange_only!(fmi2GetDerivatives(dx: *mut fmi2Real, nx: usize));
model_exchange_only!(fmi2GetEventIndicators(indicators: *mut fmi2Real, ni: usize));
model_exchange_only!(fmi2GetContinuousStates(x: *mut fmi2Real, nx: usize));
model_exchange_only!(fmi2GetNominalsOfContinuousStates(x_nominal: *mut fmi2Real, nx: usize));

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// A one-variable model: the smallest family the C layer can be driven with.
    pub(crate) struct Echo;
    impl crate::model::Model for Echo {
        fn configure(&mut self, _: &mut [f64]) -> Result<(), crate::error::ModelError> {
            Ok(())
        }
        fn initialize(&mut self, _: &[f64]) {}
        fn outputs(&self, values: &mut [f64]) {
            values[1] = values[0];
        }
        fn step(&mut self, _: &[f64], _: f64) -> Result<(), crate::error::ModelError> {
            Ok(())
        }
        fn state(&self) -> Vec<f64> {
            Vec::new()
        }
        fn set_state(&mut self, _: &[f64]) -> Result<(), crate::error::ModelError> {
            Ok(())
        }
    }
    pub(crate) static VARIABLES: [crate::variables::Variable; 2] = [
        crate::variables::Variable::input("x", 0, "1", "in"),
        crate::variables::Variable::output("y", 1, "1", "out"),
    ];
    pub(crate) static ECHO: crate::model::ModelInfo = crate::model::ModelInfo {
        model_identifier: std::borrow::Cow::Borrowed("echo"),
        description: std::borrow::Cow::Borrowed("y = x"),
        generation_tool: "fmi2-export tests",
        variables: std::borrow::Cow::Borrowed(&VARIABLES),
        feedthrough: &[&[0]],
        default_step: 1.0,
        default_stop: 1.0,
        variable_step: true,
        new: crate::model::Factory::Fn(|| Box::new(Echo)),
        guid_cache: std::sync::OnceLock::new(),
        token_cache: std::sync::OnceLock::new(),
        fixed_internal_step: None,
    };
    pub(crate) struct Family;
    /// The one thing the test family can get wrong.
    #[derive(Debug, thiserror::Error)]
    #[error("unknown GUID")]
    pub(crate) struct UnknownGuid;

    impl crate::model::Family for Family {
        type Error = UnknownGuid;

        fn instantiate(
            key: crate::model::Key<'_>,
            _: Option<&std::path::Path>,
        ) -> Result<crate::model::Instantiation, UnknownGuid> {
            key.matches(&ECHO, &ECHO.start_values(), false)
                .then(|| crate::model::Instantiation {
                    info: crate::model::Info::Static(&ECHO),
                    starts: ECHO.start_values(),
                    warnings: Vec::new(),
                })
                .ok_or(UnknownGuid)
        }
    }

    #[test]
    fn a_panic_is_contained_logged_and_poisons_the_instance() {
        let log = crate::capture::Log::default();
        let cb = crate::capture::callbacks(&log);
        let guid = CString::new(crate::description::default_guid(&ECHO)).unwrap();
        let c = unsafe {
            instantiate::<Family>(
                c"p".as_ptr(),
                FMI2_CO_SIMULATION,
                guid.as_ptr(),
                std::ptr::null(),
                &cb,
                0,
                0,
            )
        };
        assert!(!c.is_null());
        let status = unsafe {
            with_instance(c, call!(SetReal), |_| -> Outcome {
                let v: Vec<u32> = Vec::new();
                Ok(v[3] as fmi2Status) // index out of bounds: a stand-in for any bug
            })
        };
        assert_eq!(status, FMI2_FATAL);
        assert_eq!(unsafe { fmi2EnterInitializationMode(c) }, FMI2_FATAL);
        let seen = log.all();
        assert!(seen.iter().any(|(s, _, m)| *s == FMI2_FATAL
            && m.starts_with("fmi2SetReal: internal error (panic contained)")));
        assert!(
            seen.iter()
                .any(|(_, _, m)| m.contains("only fmi2FreeInstance is allowed"))
        );
        unsafe { fmi2FreeInstance(c) };
    }
}

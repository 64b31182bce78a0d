//! The master's side of the logger, for Rust code that drives an FMU's C API in-process (the
//! families' tests, benchmarks, tools): a [`Log`] that records every message, and the
//! [`callbacks`] that route an instance's logger into it.

use std::ffi::{CStr, c_char, c_void};
use std::sync::{Mutex, MutexGuard};

use crate::fmi2::{
    fmi2CallbackFunctions, fmi2CallbackLogger, fmi2ComponentEnvironment, fmi2Status, fmi2String,
};

/// One logged message: (status, category, text).
pub type Message = (fmi2Status, String, String);

/// Messages received by one instance's logger, in order.
#[derive(Debug, Default)]
pub struct Log(Mutex<Vec<Message>>);

impl Log {
    fn lock(&self) -> MutexGuard<'_, Vec<Message>> {
        self.0
            .lock()
            .unwrap_or_else(|poisoned| poisoned.into_inner())
    }

    /// The messages so far, emptying the log.
    pub fn take(&self) -> Vec<Message> {
        std::mem::take(&mut *self.lock())
    }

    /// The messages so far.
    pub fn all(&self) -> Vec<Message> {
        self.lock().clone()
    }

    /// Whether some message contains `needle`.
    pub fn contains(&self, needle: &str) -> bool {
        self.lock().iter().any(|(_, _, m)| m.contains(needle))
    }
}

/// A C string as text (empty for NULL).
///
/// # Safety
/// `s` is NULL or NUL-terminated.
unsafe fn text(s: *const c_char) -> String {
    if s.is_null() {
        String::new()
    } else {
        // SAFETY: non-null and NUL-terminated per the contract.
        unsafe { CStr::from_ptr(s) }.to_string_lossy().into_owned()
    }
}

/// The logger, written with the message as a fixed sixth argument. The FMUs of this workspace
/// always call the variadic logger as (env, name, status, category, "%s", message); on x86-64
/// System V (the only platform they are built for) variadic and fixed arguments travel in the
/// same registers, so this non-variadic function receives exactly that call. It never panics
/// (it is called from C): a call with another format is recorded as such.
unsafe extern "C" fn record(
    env: fmi2ComponentEnvironment,
    _name: fmi2String,
    status: fmi2Status,
    category: fmi2String,
    format: fmi2String,
    message: *const c_char,
) {
    if env.is_null() {
        return;
    }
    // SAFETY: env is the &Log given to `callbacks`, alive while the instance is; the strings
    // are NUL-terminated by the FMU.
    unsafe {
        let log = &*(env as *const Log);
        let format = text(format);
        let message = if format == "%s" {
            text(message)
        } else {
            format!("(logger called with format {format:?})")
        };
        log.lock().push((status, text(category), message));
    }
}

/// Callbacks whose logger records into `log`, which must outlive every instance given them.
pub fn callbacks(log: &Log) -> fmi2CallbackFunctions {
    type Fixed = unsafe extern "C" fn(
        fmi2ComponentEnvironment,
        fmi2String,
        fmi2Status,
        fmi2String,
        fmi2String,
        *const c_char,
    );
    // SAFETY: see `record`: the variadic logger type, called with exactly these arguments.
    let logger = unsafe { std::mem::transmute::<Fixed, fmi2CallbackLogger>(record) };
    fmi2CallbackFunctions {
        logger: Some(logger),
        allocate_memory: None,
        free_memory: None,
        step_finished: None,
        component_environment: log as *const Log as *mut c_void,
    }
}

/// The FMI 3 logger: `logMessage(instanceEnvironment, status, category, message)`, recording
/// into the [`Log`] that `instanceEnvironment` points to (see [`fmi3_logger`]).
unsafe extern "C" fn record3(
    env: fmi3_abi::fmi3InstanceEnvironment,
    status: fmi3_abi::fmi3Status,
    category: fmi3_abi::fmi3String,
    message: fmi3_abi::fmi3String,
) {
    if env.is_null() {
        return;
    }
    // SAFETY: env is the &Log given to `fmi3_logger`, alive while the instance is; the strings
    // are NULL or NUL-terminated.
    unsafe {
        let log = &*(env as *const Log);
        log.lock().push((status, text(category), text(message)));
    }
}

/// The `instanceEnvironment` and `logMessage` to instantiate an FMI 3 instance with, so that
/// its messages land in `log` (which must outlive the instance).
pub fn fmi3_logger(
    log: &Log,
) -> (
    fmi3_abi::fmi3InstanceEnvironment,
    Option<fmi3_abi::fmi3LogMessageCallback>,
) {
    (log as *const Log as *mut c_void, Some(record3))
}

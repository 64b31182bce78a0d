//! Receives the FMU's log messages. The C shim (csrc/fmi2_logger.c) formats the variadic call;
//! [`cosim_fmi2_log_sink`] stores the message on the instance's [`LogSink`], so that a failing
//! call can be reported together with what the FMU said about it.
//!
//! A host with a logging system of its own (the Python package, whose messages go to Python's
//! `logging`) asks for every message with [`forward_messages`] and takes them with
//! [`take_forwarded`]; nothing is printed to stderr then.

use std::ffi::{CStr, c_char, c_int};
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, Ordering};

use fmi2_abi::{fmi2ComponentEnvironment, fmi2Status, fmi2String};

use super::status_name;

/// One logged message.
#[derive(Debug, Clone, PartialEq)]
pub struct LogMessage {
    pub status: fmi2Status,
    pub category: String,
    pub message: String,
}

/// A message with the instance that logged it, queued for the host ([`forward_messages`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Forwarded {
    pub instance: String,
    pub message: LogMessage,
}

/// The forwarded messages not taken yet; `None` while nothing is forwarded.
static FORWARDED: Mutex<Option<Vec<Forwarded>>> = Mutex::new(None);
/// At most this many forwarded messages wait: a chatty FMU that nobody drains must not grow
/// memory without limit (the oldest are dropped).
const FORWARD_LIMIT: usize = 10_000;

fn forwarded() -> std::sync::MutexGuard<'static, Option<Vec<Forwarded>>> {
    FORWARDED
        .lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner)
}

/// From now on (`true`), every message of every FMU of this process is also queued for
/// [`take_forwarded`], and none is printed to stderr (not with debug logging, not a warning's);
/// `false` stops that and drops what is queued.
pub fn forward_messages(on: bool) {
    *forwarded() = on.then(Vec::new);
}

/// Whether messages are forwarded.
pub fn forwarding() -> bool {
    forwarded().is_some()
}

/// Takes the messages forwarded since the last call, in the order they were logged.
pub fn take_forwarded() -> Vec<Forwarded> {
    forwarded().as_mut().map(std::mem::take).unwrap_or_default()
}

/// Queues a message when forwarding; whether it did.
fn forward(instance: &str, message: &LogMessage) -> bool {
    let mut queue = forwarded();
    let Some(queue) = queue.as_mut() else {
        return false;
    };
    if queue.len() >= FORWARD_LIMIT {
        queue.remove(0);
    }
    queue.push(Forwarded {
        instance: instance.to_owned(),
        message: message.clone(),
    });
    true
}

/// Per-instance message store, pointed to by `componentEnvironment`.
#[derive(Debug, Default)]
pub struct LogSink {
    messages: Mutex<Vec<LogMessage>>,
    /// Print every message to stderr as it arrives (debug logging of `cosim run -v`).
    echo: AtomicBool,
    /// The instance's name (FMI 3.0's callback does not pass it).
    name: String,
}

impl LogSink {
    pub fn new(name: &str, echo: bool) -> Self {
        Self {
            messages: Mutex::default(),
            echo: AtomicBool::new(echo),
            name: name.to_owned(),
        }
    }

    pub fn set_echo(&self, echo: bool) {
        self.echo.store(echo, Ordering::Relaxed);
    }

    /// Takes the messages logged since the last call.
    pub fn drain(&self) -> Vec<LogMessage> {
        match self.messages.lock() {
            Ok(mut m) => std::mem::take(&mut *m),
            Err(poisoned) => std::mem::take(&mut *poisoned.into_inner()),
        }
    }

    fn push(&self, message: LogMessage) {
        let mut guard = match self.messages.lock() {
            Ok(g) => g,
            Err(poisoned) => poisoned.into_inner(),
        };
        // Bounded: a chatty FMU must not grow memory without limit over a long run.
        if guard.len() >= 1000 {
            guard.remove(0);
        }
        guard.push(message);
    }
}

unsafe extern "C" {
    /// The variadic logger, implemented in C.
    pub fn cosim_fmi2_logger(
        env: fmi2ComponentEnvironment,
        instance_name: fmi2String,
        status: fmi2Status,
        category: fmi2String,
        message: fmi2String,
        ...
    );
}

fn lossy(ptr: *const c_char) -> String {
    if ptr.is_null() {
        String::new()
    } else {
        // SAFETY: the FMU passes NUL-terminated strings; null was excluded above.
        unsafe { CStr::from_ptr(ptr) }
            .to_string_lossy()
            .into_owned()
    }
}

/// Called by the C shim with the formatted message.
///
/// # Safety
/// `env` is null or the `LogSink` this crate registered as componentEnvironment.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn cosim_fmi2_log_sink(
    env: fmi2ComponentEnvironment,
    instance_name: fmi2String,
    status: fmi2Status,
    category: fmi2String,
    message: *const c_char,
) {
    // SAFETY: the caller's contract is this function's.
    unsafe { record(env, instance_name, status, category, message) }
}

/// FMI 3.0's `fmi3LogMessageCallback`: not variadic, so no C shim; `category` may be NULL
/// (an FMU without LogCategories), as may `message` from a careless FMU.
///
/// # Safety
/// `env` is null or the `LogSink` this crate registered as instanceEnvironment.
pub(crate) unsafe extern "C" fn cosim_fmi3_log(
    env: *mut std::ffi::c_void,
    status: c_int,
    category: *const c_char,
    message: *const c_char,
) {
    // SAFETY: the caller's contract is this function's.
    unsafe { record(env, std::ptr::null(), status, category, message) }
}

/// Stores (and with echo prints) one message; never unwinds into the FMU.
///
/// # Safety
/// `env` is null or a live `LogSink`; the strings are null or NUL-terminated.
unsafe fn record(
    env: *mut std::ffi::c_void,
    instance_name: *const c_char,
    status: c_int,
    category: *const c_char,
    message: *const c_char,
) {
    let _ = std::panic::catch_unwind(|| {
        let entry = LogMessage {
            status,
            category: lossy(category),
            message: lossy(message),
        };
        // SAFETY: see the function's contract.
        let sink = unsafe { (env as *const LogSink).as_ref() };
        let named = lossy(instance_name);
        let instance = match (&named, sink) {
            (n, Some(sink)) if n.is_empty() => sink.name.as_str(),
            (n, _) => n.as_str(),
        };
        let forwarded = forward(instance, &entry);
        match sink {
            Some(sink) => {
                if sink.echo.load(Ordering::Relaxed) && !forwarded {
                    eprintln!(
                        "[{}] {} {}: {}",
                        lossy(instance_name),
                        status_name(status),
                        entry.category,
                        entry.message
                    );
                }
                sink.push(entry);
            }
            None if !forwarded => eprintln!(
                "[{}] {}: {}",
                lossy(instance_name),
                entry.category,
                entry.message
            ),
            None => {}
        }
    });
}

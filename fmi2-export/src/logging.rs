//! Log categories and the call into the master's logger.
//!
//! The FMI 2 logger is a C variadic function that interprets its format string: a message is
//! always passed as the argument of `"%s"`, so a `%` or `#` in a variable name or path can never
//! be read as a conversion. The FMI 3 logger takes the message as it is ([`Sink::Fmi3`]). Errors, warnings and fatal messages are always reported (a master must learn
//! why a call failed even if it never enabled debug logging); the other categories only after
//! `fmi2SetDebugLogging` or `loggingOn` at instantiation.

use std::ffi::{CString, c_char};

use crate::fmi2::{
    FMI2_ERROR, FMI2_FATAL, FMI2_OK, FMI2_WARNING, fmi2CallbackFunctions, fmi2Status,
};
use fmi3_abi::{fmi3InstanceEnvironment, fmi3LogMessageCallback};

/// Where an instance's messages go: the master's logger of the FMI version it was instantiated
/// through.
#[derive(Debug, Clone, Copy)]
pub enum Sink {
    /// The FMI 2 callbacks (the variadic logger and its component environment).
    Fmi2(fmi2CallbackFunctions),
    /// The FMI 3 `logMessage` callback and its `instanceEnvironment` (a NULL callback logs
    /// nothing).
    Fmi3 {
        /// `instanceEnvironment`, handed back to every call.
        environment: fmi3InstanceEnvironment,
        /// `logMessage`.
        log_message: Option<fmi3LogMessageCallback>,
    },
}

/// A declared log category.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Category {
    /// Name as in `<LogCategories>` and `fmi2SetDebugLogging`.
    pub name: &'static str,
    /// What is reported under it.
    pub description: &'static str,
}

/// Index of `logStatusWarning` in [`CATEGORIES`].
pub const WARNING: usize = 0;
/// Index of `logStatusError`.
pub const ERROR: usize = 1;
/// Index of `logStatusFatal`.
pub const FATAL: usize = 2;
/// Index of `logEvents`.
pub const EVENTS: usize = 3;
/// Index of `logCalls`.
pub const CALLS: usize = 4;

/// The categories, in `<LogCategories>` order.
pub const CATEGORIES: [Category; 5] = [
    Category {
        name: "logStatusWarning",
        description: "Calls that returned fmi2Warning (always reported).",
    },
    Category {
        name: "logStatusError",
        description: "Calls that returned fmi2Error, with the reason (always reported).",
    },
    Category {
        name: "logStatusFatal",
        description: "Contained panics; the instance accepts only fmi2FreeInstance afterwards (always reported).",
    },
    Category {
        name: "logEvents",
        description: "State-machine transitions, (re)discretizations, parameter changes.",
    },
    Category {
        name: "logCalls",
        description: "Every fmi2 call on an instance with the status it returned (verbose).",
    },
];

/// Finds a category by name.
pub fn category_index(name: &str) -> Option<usize> {
    CATEGORIES.iter().position(|c| c.name == name)
}

/// The master's logger plus the per-category switches of one instance.
#[derive(Debug)]
pub struct Logger {
    sink: Option<Sink>,
    instance_name: CString,
    enabled: [bool; CATEGORIES.len()],
}

impl Logger {
    /// An FMI 2 logger for `instance_name`; `callbacks` may be absent (nothing is then logged).
    pub fn new(callbacks: Option<fmi2CallbackFunctions>, instance_name: CString, on: bool) -> Self {
        Self::to(callbacks.map(Sink::Fmi2), instance_name, on)
    }

    /// A logger for `instance_name` into `sink` (none: nothing is logged).
    pub fn to(sink: Option<Sink>, instance_name: CString, on: bool) -> Self {
        Logger {
            sink,
            instance_name,
            enabled: [on; CATEGORIES.len()],
        }
    }

    /// The instance name as given to `fmi2Instantiate`.
    pub fn instance_name(&self) -> &CString {
        &self.instance_name
    }

    /// Switches one category (or all, with `None`).
    pub fn set(&mut self, category: Option<usize>, on: bool) {
        match category {
            Some(i) => {
                if let Some(slot) = self.enabled.get_mut(i) {
                    *slot = on;
                }
            }
            None => self.enabled = [on; CATEGORIES.len()],
        }
    }

    /// Whether a message of this category would be passed on.
    pub fn enabled(&self, category: usize) -> bool {
        matches!(category, WARNING | ERROR | FATAL)
            || self.enabled.get(category).copied().unwrap_or(false)
    }

    /// Logs `message` under `category` with the status matching it.
    pub fn log(&self, category: usize, message: &str) {
        if !self.enabled(category) {
            return;
        }
        let status = match category {
            WARNING => FMI2_WARNING,
            ERROR => FMI2_ERROR,
            FATAL => FMI2_FATAL,
            _ => FMI2_OK,
        };
        let name = CATEGORIES
            .get(category)
            .map(|c| c.name)
            .unwrap_or("logEvents");
        match self.sink {
            Some(Sink::Fmi2(callbacks)) => {
                emit(Some(&callbacks), &self.instance_name, status, name, message);
            }
            Some(Sink::Fmi3 {
                environment,
                log_message,
            }) => emit3(environment, log_message, status, name, message),
            None => {}
        }
    }
}

/// Passes one message to an FMI 3 master's `logMessage`, if there is one. The status values of
/// FMI 2 and FMI 3 are the same integers.
pub(crate) fn emit3(
    environment: fmi3InstanceEnvironment,
    log_message: Option<fmi3LogMessageCallback>,
    status: fmi2Status,
    category: &str,
    message: &str,
) {
    let Some(log_message) = log_message else {
        return;
    };
    let message = CString::new(message.replace('\0', "\\0")).unwrap_or_default();
    let category = CString::new(category).unwrap_or_default();
    // SAFETY: the master promised a valid callback; both strings are NUL-terminated and outlive
    // the call.
    unsafe { log_message(environment, status, category.as_ptr(), message.as_ptr()) };
}

/// Passes one message to the master's logger, if there is one.
pub fn emit(
    callbacks: Option<&fmi2CallbackFunctions>,
    instance_name: &CString,
    status: fmi2Status,
    category: &str,
    message: &str,
) {
    let Some(cb) = callbacks else { return };
    let Some(logger) = cb.logger else { return };
    let message = CString::new(message.replace('\0', "\\0")).unwrap_or_default();
    let category = CString::new(category).unwrap_or_default();
    const FORMAT: &[u8] = b"%s\0";
    // SAFETY: the master promised a valid logger; every pointer is a NUL-terminated string that
    // outlives the call, and the format consumes exactly the one `char*` argument passed.
    unsafe {
        logger(
            cb.component_environment,
            instance_name.as_ptr(),
            status,
            category.as_ptr(),
            FORMAT.as_ptr().cast::<c_char>(),
            message.as_ptr(),
        );
    }
}

//! The checked call, shared by the FMI 2.0 and the FMI 3.0 instance: refuse a call in a state
//! the standard does not allow it in (so a wrong call order in the orchestrator is our error
//! message, not undefined behaviour in someone else's binary), make it, and map the returned
//! status to the importer's state and a `Result` whose error carries what the FMU logged.
//!
//! The two versions share the status values (OK = 0 … Fatal = 4), the importer-side states and
//! the log sink; what differs, the C names, is a [`Version`]. Each instance keeps only its ABI:
//! which function pointer it calls with which arguments.

use crate::FmiError;
use crate::logger::{LogMessage, LogSink};

/// The importer-side view of the Co-Simulation state machine (FMI 2.0 §4.2.4; FMI 3.0 §4.2
/// without event mode, whose Step Mode is `StepComplete`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum State {
    Instantiated,
    InitializationMode,
    StepComplete,
    /// A step returned Discard (FMI 2.0 §4.2.3 "slaveStepFailed"): the status inquiries,
    /// getters, Terminate and Reset remain.
    StepFailed,
    Terminated,
    /// A call returned Error: only getters, Reset and FreeInstance remain meaningful.
    Error,
    /// A call returned Fatal: only FreeInstance.
    Fatal,
}

/// What differs between the versions in a checked call: the C names.
#[derive(Debug)]
pub(crate) struct Version {
    /// `fmi2Status` or `fmi3Status` value → its C name.
    pub(crate) status_name: fn(i32) -> &'static str,
    /// The FMU-state functions in the order of [`crate::state::StateFunctions`]: get, set,
    /// free, serialized size, serialize, deserialize.
    pub(crate) state_functions: [&'static str; 6],
    /// The capability flags `canGetAndSetFMU[Ss]tate` and `canSerializeFMU[Ss]tate`.
    pub(crate) state_flags: [&'static str; 2],
}

pub(crate) static FMI2: Version = Version {
    status_name: crate::status_name,
    state_functions: [
        "fmi2GetFMUstate",
        "fmi2SetFMUstate",
        "fmi2FreeFMUstate",
        "fmi2SerializedFMUstateSize",
        "fmi2SerializeFMUstate",
        "fmi2DeSerializeFMUstate",
    ],
    state_flags: ["canGetAndSetFMUstate", "canSerializeFMUstate"],
};

pub(crate) static FMI3: Version = Version {
    status_name: crate::fmi3_status_name,
    state_functions: [
        "fmi3GetFMUState",
        "fmi3SetFMUState",
        "fmi3FreeFMUState",
        "fmi3SerializedFMUStateSize",
        "fmi3SerializeFMUState",
        "fmi3DeserializeFMUState",
    ],
    state_flags: ["canGetAndSetFMUState", "canSerializeFMUState"],
};

/// One instance's name, state and log sink: everything a checked call needs besides the call.
pub(crate) struct Calls {
    pub(crate) name: String,
    pub(crate) state: State,
    pub(crate) version: &'static Version,
    /// Boxed: the FMU keeps a pointer to it, which must stay valid while the instance moves.
    pub(crate) sink: Box<LogSink>,
}

impl Calls {
    pub(crate) fn new(name: &str, version: &'static Version, debug_logging: bool) -> Self {
        Self {
            name: name.to_string(),
            state: State::Instantiated,
            version,
            sink: Box::new(LogSink::new(name, debug_logging)),
        }
    }

    /// The sink as the FMU's environment pointer (componentEnvironment, instanceEnvironment).
    pub(crate) fn environment(&self) -> *mut std::ffi::c_void {
        (&*self.sink as *const LogSink).cast_mut().cast()
    }

    /// Refuses `function` unless the instance is in one of the `allowed` states.
    pub(crate) fn expect(&self, function: &'static str, allowed: &[State]) -> Result<(), FmiError> {
        if allowed.contains(&self.state) {
            Ok(())
        } else {
            Err(FmiError::Usage(format!(
                "{function} on instance '{}' is not allowed in state {:?} (allowed: {allowed:?})",
                self.name, self.state
            )))
        }
    }

    /// Maps a returned status to the new state and a Result: a warning's messages go to
    /// stderr, an error carries the FMU's log.
    pub(crate) fn check(&mut self, function: &'static str, status: i32) -> Result<(), FmiError> {
        match status {
            0 => Ok(()),
            1 => {
                let messages = self.sink.drain();
                // A host that takes the messages has had them already.
                if !crate::logger::forwarding() {
                    for m in messages {
                        eprintln!("cosim: warning: {} ({function}): {}", self.name, m.message);
                    }
                }
                Ok(())
            }
            _ => {
                self.state = if status == 4 {
                    State::Fatal
                } else {
                    State::Error
                };
                Err(self.failed(function, (self.version.status_name)(status)))
            }
        }
    }

    /// `expect`, then `call`, then `check`.
    pub(crate) fn call(
        &mut self,
        function: &'static str,
        allowed: &[State],
        call: impl FnOnce() -> i32,
    ) -> Result<(), FmiError> {
        self.expect(function, allowed)?;
        let status = call();
        self.check(function, status)
    }

    /// The error of a call that failed with `status` (a status name, or "NULL" for an
    /// instantiation), with what the FMU logged.
    pub(crate) fn failed(&self, function: &'static str, status: &'static str) -> FmiError {
        FmiError::Call {
            function,
            instance: self.name.clone(),
            status,
            log: self.log(),
        }
    }

    /// `: [category] message; …` of the messages since the last drain, or "".
    pub(crate) fn log(&self) -> String {
        join_log(&log_text(self.sink.drain()))
    }
}

/// As many values as value references, or the error naming the call.
pub(crate) fn same_length(function: &str, vrs: usize, values: usize) -> Result<(), FmiError> {
    if vrs == values {
        Ok(())
    } else {
        Err(FmiError::Usage(format!(
            "{function}: {vrs} value references but {values} values"
        )))
    }
}

/// `[category] message`, one per logged message.
pub(crate) fn log_text(messages: Vec<LogMessage>) -> Vec<String> {
    messages
        .into_iter()
        .map(|m| format!("[{}] {}", m.category, m.message))
        .collect()
}

/// `: a; b` after an error message, or nothing when the FMU logged nothing.
pub(crate) fn join_log(text: &[String]) -> String {
    if text.is_empty() {
        String::new()
    } else {
        format!(": {}", text.join("; "))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_call_in_a_wrong_state_is_refused_before_it_is_made() {
        let mut calls = Calls::new("pi", &FMI3, false);
        let mut made = false;
        let err = calls
            .call("fmi3DoStep", &[State::StepComplete], || {
                made = true;
                0
            })
            .unwrap_err()
            .to_string();
        assert!(!made);
        assert!(
            err.contains("fmi3DoStep on instance 'pi'") && err.contains("Instantiated"),
            "{err}"
        );
    }

    #[test]
    fn statuses_map_to_states_with_the_version_s_names() {
        let mut calls = Calls::new("pi", &FMI2, false);
        assert!(calls.check("fmi2DoStep", 1).is_ok());
        assert_eq!(calls.state, State::Instantiated);
        let err = calls.check("fmi2DoStep", 3).unwrap_err().to_string();
        assert!(err.contains("fmi2Error"), "{err}");
        assert_eq!(calls.state, State::Error);
        let mut calls = Calls::new("pi", &FMI3, false);
        let err = calls.check("fmi3DoStep", 4).unwrap_err().to_string();
        assert!(err.contains("fmi3Fatal"), "{err}");
        assert_eq!(calls.state, State::Fatal);
    }
}

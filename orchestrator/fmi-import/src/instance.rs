//! One FMI 2.0 Co-Simulation instance driven through the standard's state machine.
//!
//! Every call checks the state it is legal in before touching the FMU (so a wrong call order in
//! the orchestrator is our error message, not undefined behaviour in someone else's binary) and
//! checks the returned status; an error carries what the FMU logged about it. Both are
//! [`crate::call::Calls`], shared with the FMI 3 instance; FMU states are [`crate::state::States`].

use std::ffi::CString;
use std::sync::Arc;

use super::FmiError;
use super::library::Library;
use super::logger::cosim_fmi2_logger;
use super::model_description::ModelDescription;
use super::state::{SavedState, States};
use super::status_name;
pub use crate::call::State;
use crate::call::{Calls, FMI2, join_log, log_text, same_length};
use crate::step::{StepStatus, Termination};
use fmi2_abi::{
    FMI2_CO_SIMULATION, FMI2_DISCARD, FMI2_FALSE, FMI2_LAST_SUCCESSFUL_TIME, FMI2_OK,
    FMI2_TERMINATED, FMI2_TRUE, FMI2_WARNING, fmi2Boolean, fmi2CallbackFunctions, fmi2Component,
    fmi2Status, fmi2ValueReference,
};

/// An instantiated FMU. Dropping it calls fmi2Terminate (when legal) and fmi2FreeInstance.
pub struct Instance2 {
    library: Arc<Library>,
    component: fmi2Component,
    calls: Calls,
    time: f64,
    /// Boxed, as the rarely used parts are: the engine keeps instances in enums.
    states: Box<States>,
    // Must outlive the component (as the sink in `calls`): the FMU keeps a pointer to it.
    _callbacks: Box<fmi2CallbackFunctions>,
}

impl std::fmt::Debug for Instance2 {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Instance2")
            .field("name", &self.calls.name)
            .field("state", &self.calls.state)
            .finish_non_exhaustive()
    }
}

// SAFETY: an FMI 2.0 component may be used from any thread as long as calls on one instance are
// not concurrent (FMI 2.0 §2.1.5); `&mut self` on every call guarantees that.
unsafe impl Send for Instance2 {}

unsafe extern "C" fn allocate(n: usize, size: usize) -> *mut std::ffi::c_void {
    // SAFETY: calloc has no preconditions; FMI requires zeroed memory as calloc gives.
    unsafe { libc_calloc(n, size) }
}

unsafe extern "C" fn free(ptr: *mut std::ffi::c_void) {
    // SAFETY: the FMU frees only what `allocate` gave it.
    unsafe { libc_free(ptr) }
}

unsafe extern "C" {
    #[link_name = "calloc"]
    fn libc_calloc(n: usize, size: usize) -> *mut std::ffi::c_void;
    #[link_name = "free"]
    fn libc_free(ptr: *mut std::ffi::c_void);
}

impl Instance2 {
    pub(super) fn new(
        library: Arc<Library>,
        md: &ModelDescription,
        name: &str,
        resource_uri: &str,
        debug_logging: bool,
    ) -> Result<Self, FmiError> {
        let c_name = CString::new(name)
            .map_err(|_| FmiError::Usage(format!("instance name '{name}' contains a NUL byte")))?;
        let c_guid = CString::new(md.guid.as_str())
            .map_err(|_| FmiError::Usage("GUID contains a NUL byte".into()))?;
        let c_uri = CString::new(resource_uri)
            .map_err(|_| FmiError::Usage("resource URI contains a NUL byte".into()))?;
        let calls = Calls::new(name, &FMI2, debug_logging);
        let callbacks = Box::new(fmi2CallbackFunctions {
            logger: Some(cosim_fmi2_logger),
            allocate_memory: Some(allocate),
            free_memory: Some(free),
            step_finished: None,
            component_environment: calls.environment(),
        });
        // SAFETY: every pointer is valid for the call; callbacks and sink outlive the component.
        let component = unsafe {
            (library.instantiate)(
                c_name.as_ptr(),
                FMI2_CO_SIMULATION,
                c_guid.as_ptr(),
                c_uri.as_ptr(),
                &*callbacks,
                FMI2_FALSE,
                if debug_logging { FMI2_TRUE } else { FMI2_FALSE },
            )
        };
        if component.is_null() {
            return Err(calls.failed("fmi2Instantiate", "NULL"));
        }
        Ok(Self {
            states: Box::new(States::new(
                library.state,
                md.can_get_and_set_state,
                md.can_serialize_state,
            )),
            library,
            component,
            calls,
            time: 0.0,
            _callbacks: callbacks,
        })
    }

    pub fn name(&self) -> &str {
        &self.calls.name
    }

    pub fn state(&self) -> State {
        self.calls.state
    }

    /// The communication point the next DoStep starts from.
    pub fn time(&self) -> f64 {
        self.time
    }

    pub fn set_debug_logging(&mut self, on: bool) -> Result<(), FmiError> {
        self.calls.sink.set_echo(on);
        let on = if on { FMI2_TRUE } else { FMI2_FALSE };
        let (f, c) = (self.library.set_debug_logging, self.component);
        // SAFETY: component is live; no categories array (n = 0 means all).
        let status = unsafe { f(c, on, 0, std::ptr::null()) };
        self.calls.check("fmi2SetDebugLogging", status)
    }

    pub fn setup_experiment(
        &mut self,
        start_time: f64,
        stop_time: Option<f64>,
    ) -> Result<(), FmiError> {
        let (defined, stop) = match stop_time {
            Some(t) => (FMI2_TRUE, t),
            None => (FMI2_FALSE, 0.0),
        };
        let (f, c) = (self.library.setup_experiment, self.component);
        self.time = start_time;
        // SAFETY: component is live.
        self.calls
            .call("fmi2SetupExperiment", &[State::Instantiated], || unsafe {
                f(c, FMI2_FALSE, 0.0, start_time, defined, stop)
            })
    }

    pub fn enter_initialization_mode(&mut self) -> Result<(), FmiError> {
        let (f, c) = (self.library.enter_initialization_mode, self.component);
        // SAFETY: component is live.
        self.calls.call(
            "fmi2EnterInitializationMode",
            &[State::Instantiated],
            || unsafe { f(c) },
        )?;
        self.calls.state = State::InitializationMode;
        Ok(())
    }

    pub fn exit_initialization_mode(&mut self) -> Result<(), FmiError> {
        let (f, c) = (self.library.exit_initialization_mode, self.component);
        // SAFETY: component is live.
        self.calls.call(
            "fmi2ExitInitializationMode",
            &[State::InitializationMode],
            || unsafe { f(c) },
        )?;
        self.calls.state = State::StepComplete;
        Ok(())
    }

    /// States in which inputs and parameters may be set.
    const SETTABLE: [State; 3] = [
        State::Instantiated,
        State::InitializationMode,
        State::StepComplete,
    ];

    /// States in which values may be read.
    const READABLE: [State; 5] = [
        State::InitializationMode,
        State::StepComplete,
        State::StepFailed,
        State::Terminated,
        State::Error,
    ];

    /// One checked `fmi2SetXxx` call: the state, equal lengths, the status.
    fn set_values<T>(
        &mut self,
        function: &'static str,
        setter: unsafe extern "C" fn(
            fmi2Component,
            *const fmi2ValueReference,
            usize,
            *const T,
        ) -> fmi2Status,
        vrs: &[u32],
        values: &[T],
    ) -> Result<(), FmiError> {
        same_length(function, vrs.len(), values.len())?;
        let c = self.component;
        // SAFETY: both slices have vrs.len() elements; the component is live.
        self.calls.call(function, &Self::SETTABLE, || unsafe {
            setter(c, vrs.as_ptr(), vrs.len(), values.as_ptr())
        })
    }

    pub fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Result<(), FmiError> {
        self.set_values("fmi2SetReal", self.library.set_real, vrs, values)
    }

    pub fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> Result<(), FmiError> {
        self.set_values("fmi2SetInteger", self.library.set_integer, vrs, values)
    }

    pub fn set_boolean(&mut self, vrs: &[u32], values: &[bool]) -> Result<(), FmiError> {
        let ints: Vec<fmi2Boolean> = values
            .iter()
            .map(|&b| if b { FMI2_TRUE } else { FMI2_FALSE })
            .collect();
        self.set_values("fmi2SetBoolean", self.library.set_boolean, vrs, &ints)
    }

    pub fn get_real(&mut self, vrs: &[u32], values: &mut [f64]) -> Result<(), FmiError> {
        self.get_values("fmi2GetReal", self.library.get_real, vrs, values)
    }

    /// One checked `fmi2GetXxx` call.
    fn get_values<T>(
        &mut self,
        function: &'static str,
        getter: unsafe extern "C" fn(
            fmi2Component,
            *const fmi2ValueReference,
            usize,
            *mut T,
        ) -> fmi2Status,
        vrs: &[u32],
        values: &mut [T],
    ) -> Result<(), FmiError> {
        same_length(function, vrs.len(), values.len())?;
        let c = self.component;
        // SAFETY: both slices have vrs.len() elements; the component is live.
        self.calls.call(function, &Self::READABLE, || unsafe {
            getter(c, vrs.as_ptr(), vrs.len(), values.as_mut_ptr())
        })
    }

    pub fn get_integer(&mut self, vrs: &[u32], values: &mut [i32]) -> Result<(), FmiError> {
        self.get_values("fmi2GetInteger", self.library.get_integer, vrs, values)
    }

    /// fmi2Boolean values (0 = false).
    pub fn get_boolean(&mut self, vrs: &[u32], values: &mut [fmi2Boolean]) -> Result<(), FmiError> {
        self.get_values("fmi2GetBoolean", self.library.get_boolean, vrs, values)
    }

    /// Advances from the current communication point by `h`. An FMU that ends the simulation
    /// as FMI 2.0 lets it (fmi2Discard, then `fmi2GetBooleanStatus(fmi2Terminated)` true) gives
    /// [`StepStatus::Terminated`]; any other Discard is an error that says why the master cannot
    /// go on.
    pub fn do_step(&mut self, h: f64) -> Result<StepStatus, FmiError> {
        self.calls.expect("fmi2DoStep", &[State::StepComplete])?;
        // SAFETY: component is live.
        let status = unsafe { (self.library.do_step)(self.component, self.time, h, FMI2_TRUE) };
        if status == FMI2_DISCARD {
            self.calls.state = State::StepFailed;
            return self.discarded(h);
        }
        self.calls.check("fmi2DoStep", status)?;
        self.time += h;
        Ok(StepStatus::Completed)
    }

    /// Sets the communication point explicitly (to avoid drift of `time += h` over long runs,
    /// the engine passes `k·h`).
    pub fn do_step_at(&mut self, current_point: f64, h: f64) -> Result<StepStatus, FmiError> {
        self.time = current_point;
        self.do_step(h)
    }

    /// After a Discarded step: the FMU's end of the simulation, or the error naming why it is
    /// none (the FMU says it did not end it, or cannot say).
    fn discarded(&mut self, h: f64) -> Result<StepStatus, FmiError> {
        // What the FMU logged about the step, before the inquiries add their own messages.
        let messages = self.calls.sink.drain();
        let why = match self.terminated() {
            None => {
                return Ok(StepStatus::Terminated(Termination {
                    reason: Termination::reason_of(&messages),
                    last_successful_time: self.last_successful_time(),
                }));
            }
            Some(why) => why,
        };
        let mut log = log_text(messages);
        log.extend(log_text(self.calls.sink.drain()));
        Err(FmiError::Discarded(Box::new(crate::Discarded {
            function: "fmi2DoStep",
            status: "fmi2Discard",
            instance: self.calls.name.clone(),
            time: self.time,
            step: h,
            why,
            log: join_log(&log),
        })))
    }

    /// Asks `fmi2GetBooleanStatus(fmi2Terminated)`: `None` when the FMU ended the simulation,
    /// else why the Discard is not an end (the FMU says it is not, or cannot say).
    fn terminated(&mut self) -> Option<String> {
        let Some(inquire) = self.library.get_boolean_status else {
            return Some(
                "the FMU does not export fmi2GetBooleanStatus, so it cannot say that it ended \
                 the simulation (fmi2Terminated)"
                    .into(),
            );
        };
        let mut value: fmi2Boolean = FMI2_FALSE;
        // SAFETY: component is live; `value` is written by the call.
        let status = unsafe { inquire(self.component, FMI2_TERMINATED, &mut value) };
        match status {
            FMI2_OK | FMI2_WARNING if value != FMI2_FALSE => None,
            FMI2_OK | FMI2_WARNING => Some(
                "fmi2GetBooleanStatus(fmi2Terminated) is fmi2False: the FMU could not complete \
                 the step and does not end the simulation"
                    .into(),
            ),
            other => Some(format!(
                "fmi2GetBooleanStatus(fmi2Terminated) returned {}, so the FMU does not say that \
                 it ended the simulation",
                status_name(other)
            )),
        }
    }

    /// `fmi2GetRealStatus(fmi2LastSuccessfulTime)`, when the FMU answers it.
    fn last_successful_time(&mut self) -> Option<f64> {
        let inquire = self.library.get_real_status?;
        let mut value = f64::NAN;
        // SAFETY: component is live; `value` is written by the call.
        let status = unsafe { inquire(self.component, FMI2_LAST_SUCCESSFUL_TIME, &mut value) };
        // Its messages (an FMU that does not support the inquiry says so) are not the reason.
        let _ = self.calls.sink.drain();
        (matches!(status, FMI2_OK | FMI2_WARNING) && value.is_finite()).then_some(value)
    }

    pub fn terminate(&mut self) -> Result<(), FmiError> {
        let (f, c) = (self.library.terminate, self.component);
        // SAFETY: component is live.
        self.calls.call(
            "fmi2Terminate",
            &[State::StepComplete, State::StepFailed],
            || unsafe { f(c) },
        )?;
        self.calls.state = State::Terminated;
        Ok(())
    }

    /// Back to Instantiated with start values restored.
    pub fn reset(&mut self) -> Result<(), FmiError> {
        let (f, c) = (self.library.reset, self.component);
        // SAFETY: component is live.
        self.calls.call(
            "fmi2Reset",
            &[
                State::Instantiated,
                State::InitializationMode,
                State::StepComplete,
                State::StepFailed,
                State::Terminated,
                State::Error,
            ],
            || unsafe { f(c) },
        )?;
        self.calls.state = State::Instantiated;
        Ok(())
    }

    /// Whether a saved state can be serialized to bytes (`canSerializeFMUstate`).
    pub fn can_serialize_state(&self) -> bool {
        self.states.can_serialize()
    }

    /// Saves the complete state: as bytes when the FMU can serialize it (`serialize` and
    /// `canSerializeFMUstate`), else as a handle the instance keeps.
    pub fn save_state(&mut self, serialize: bool) -> Result<SavedState, FmiError> {
        self.states.save(&mut self.calls, self.component, serialize)
    }

    /// Puts the instance back into a saved state.
    pub fn restore_state(&mut self, saved: &SavedState) -> Result<(), FmiError> {
        self.states.restore(&mut self.calls, self.component, saved)
    }
}

impl Drop for Instance2 {
    fn drop(&mut self) {
        if matches!(self.calls.state, State::StepComplete | State::StepFailed) {
            let _ = self.terminate();
        }
        self.states.free_all(self.component);
        // SAFETY: component came from fmi2Instantiate and is freed exactly once.
        unsafe { (self.library.free_instance)(self.component) };
    }
}

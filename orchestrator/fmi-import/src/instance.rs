//! One FMI 2.0 Co-Simulation instance driven through the standard's state machine.
//!
//! Every call checks the state it is legal in before touching the FMU (so a wrong call order in
//! the orchestrator is our error message, not undefined behaviour in someone else's binary) and
//! checks the returned status; an error carries what the FMU logged about it.

use std::ffi::CString;
use std::sync::Arc;

use super::FmiError;
use super::library::Library;
use super::logger::{LogSink, cosim_fmi2_logger};
use super::model_description::ModelDescription;
use super::state::SavedState;
use super::status_name;
use crate::step::{StepStatus, Termination};
use fmi2_abi::{
    FMI2_CO_SIMULATION, FMI2_DISCARD, FMI2_FALSE, FMI2_FATAL, FMI2_LAST_SUCCESSFUL_TIME, FMI2_OK,
    FMI2_TERMINATED, FMI2_TRUE, FMI2_WARNING, fmi2Boolean, fmi2CallbackFunctions, fmi2Component,
    fmi2FMUstate, fmi2Status, fmi2ValueReference,
};

/// Gives every instance of the process its own number, so a state handle is never restored
/// into an instance that did not save it.
static NEXT_ID: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(1);

/// The importer-side view of the FMI 2.0 CS state machine.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum State {
    Instantiated,
    InitializationMode,
    StepComplete,
    /// fmi2DoStep returned fmi2Discard (FMI 2.0 §4.2.3 "slaveStepFailed"): the status
    /// inquiries, getters, fmi2Terminate and fmi2Reset remain.
    StepFailed,
    Terminated,
    /// A call returned fmi2Error: only getters, Reset and FreeInstance remain meaningful.
    Error,
    /// A call returned fmi2Fatal: only FreeInstance.
    Fatal,
}

/// An instantiated FMU. Dropping it calls fmi2Terminate (when legal) and fmi2FreeInstance.
pub struct Instance2 {
    library: Arc<Library>,
    component: fmi2Component,
    name: String,
    state: State,
    time: f64,
    id: u64,
    /// `canGetAndSetFMUstate` and `canSerializeFMUstate` as the description declares them.
    can_save: bool,
    can_serialize: bool,
    /// States saved as handles (the FMU cannot serialize), freed with the instance.
    saved: Vec<fmi2FMUstate>,
    // Both must outlive the component: the FMU keeps pointers to them.
    _callbacks: Box<fmi2CallbackFunctions>,
    sink: Box<LogSink>,
}

impl std::fmt::Debug for Instance2 {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Instance2")
            .field("name", &self.name)
            .field("state", &self.state)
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
        let sink = Box::new(LogSink::new(name, debug_logging));
        let callbacks = Box::new(fmi2CallbackFunctions {
            logger: Some(cosim_fmi2_logger),
            allocate_memory: Some(allocate),
            free_memory: Some(free),
            step_finished: None,
            component_environment: (&*sink as *const LogSink).cast_mut().cast(),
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
            return Err(FmiError::Call {
                function: "fmi2Instantiate",
                instance: name.to_string(),
                status: "NULL",
                log: log_suffix(&sink),
            });
        }
        Ok(Self {
            library,
            component,
            name: name.to_string(),
            state: State::Instantiated,
            time: 0.0,
            id: NEXT_ID.fetch_add(1, std::sync::atomic::Ordering::Relaxed),
            can_save: md.can_get_and_set_state,
            can_serialize: md.can_serialize_state,
            saved: Vec::new(),
            _callbacks: callbacks,
            sink,
        })
    }

    pub fn name(&self) -> &str {
        &self.name
    }

    pub fn state(&self) -> State {
        self.state
    }

    /// The communication point the next DoStep starts from.
    pub fn time(&self) -> f64 {
        self.time
    }

    fn expect_state(&self, function: &'static str, allowed: &[State]) -> Result<(), FmiError> {
        expect_state(&self.name, self.state, function, allowed)
    }

    /// Maps a returned status to the new state and a Result.
    fn check(&mut self, function: &'static str, status: fmi2Status) -> Result<(), FmiError> {
        let name = status_name(status);
        checked(
            &self.name,
            &mut self.state,
            &self.sink,
            (function, status, name),
        )
    }

    pub fn set_debug_logging(&mut self, on: bool) -> Result<(), FmiError> {
        self.sink.set_echo(on);
        // SAFETY: component is live; no categories array (n = 0 means all).
        let status = unsafe {
            (self.library.set_debug_logging)(
                self.component,
                if on { FMI2_TRUE } else { FMI2_FALSE },
                0,
                std::ptr::null(),
            )
        };
        self.check("fmi2SetDebugLogging", status)
    }

    pub fn setup_experiment(
        &mut self,
        start_time: f64,
        stop_time: Option<f64>,
    ) -> Result<(), FmiError> {
        self.expect_state("fmi2SetupExperiment", &[State::Instantiated])?;
        let (defined, stop) = match stop_time {
            Some(t) => (FMI2_TRUE, t),
            None => (FMI2_FALSE, 0.0),
        };
        // SAFETY: component is live.
        let status = unsafe {
            (self.library.setup_experiment)(
                self.component,
                FMI2_FALSE,
                0.0,
                start_time,
                defined,
                stop,
            )
        };
        self.time = start_time;
        self.check("fmi2SetupExperiment", status)
    }

    pub fn enter_initialization_mode(&mut self) -> Result<(), FmiError> {
        self.expect_state("fmi2EnterInitializationMode", &[State::Instantiated])?;
        // SAFETY: component is live.
        let status = unsafe { (self.library.enter_initialization_mode)(self.component) };
        self.check("fmi2EnterInitializationMode", status)?;
        self.state = State::InitializationMode;
        Ok(())
    }

    pub fn exit_initialization_mode(&mut self) -> Result<(), FmiError> {
        self.expect_state("fmi2ExitInitializationMode", &[State::InitializationMode])?;
        // SAFETY: component is live.
        let status = unsafe { (self.library.exit_initialization_mode)(self.component) };
        self.check("fmi2ExitInitializationMode", status)?;
        self.state = State::StepComplete;
        Ok(())
    }

    /// States in which inputs and parameters may be set.
    const SETTABLE: [State; 3] = [
        State::Instantiated,
        State::InitializationMode,
        State::StepComplete,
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
        self.expect_state(function, &Self::SETTABLE)?;
        same_length(function, vrs.len(), values.len())?;
        // SAFETY: both slices have vrs.len() elements; the component is live.
        let status = unsafe { setter(self.component, vrs.as_ptr(), vrs.len(), values.as_ptr()) };
        self.check(function, status)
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
        self.expect_state(
            function,
            &[
                State::InitializationMode,
                State::StepComplete,
                State::StepFailed,
                State::Terminated,
                State::Error,
            ],
        )?;
        same_length(function, vrs.len(), values.len())?;
        // SAFETY: both slices have vrs.len() elements; the component is live.
        let status =
            unsafe { getter(self.component, vrs.as_ptr(), vrs.len(), values.as_mut_ptr()) };
        self.check(function, status)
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
        self.expect_state("fmi2DoStep", &[State::StepComplete])?;
        // SAFETY: component is live.
        let status = unsafe { (self.library.do_step)(self.component, self.time, h, FMI2_TRUE) };
        if status == FMI2_DISCARD {
            self.state = State::StepFailed;
            return self.discarded(h);
        }
        self.check("fmi2DoStep", status)?;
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
        let messages = self.sink.drain();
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
        log.extend(log_text(self.sink.drain()));
        Err(FmiError::Discarded(Box::new(crate::Discarded {
            function: "fmi2DoStep",
            status: "fmi2Discard",
            instance: self.name.clone(),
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
        let _ = self.sink.drain();
        (matches!(status, FMI2_OK | FMI2_WARNING) && value.is_finite()).then_some(value)
    }

    pub fn terminate(&mut self) -> Result<(), FmiError> {
        self.expect_state("fmi2Terminate", &[State::StepComplete, State::StepFailed])?;
        // SAFETY: component is live.
        let status = unsafe { (self.library.terminate)(self.component) };
        self.check("fmi2Terminate", status)?;
        self.state = State::Terminated;
        Ok(())
    }

    /// Back to Instantiated with start values restored.
    pub fn reset(&mut self) -> Result<(), FmiError> {
        self.expect_state(
            "fmi2Reset",
            &[
                State::Instantiated,
                State::InitializationMode,
                State::StepComplete,
                State::StepFailed,
                State::Terminated,
                State::Error,
            ],
        )?;
        // SAFETY: component is live.
        let status = unsafe { (self.library.reset)(self.component) };
        self.check("fmi2Reset", status)?;
        self.state = State::Instantiated;
        Ok(())
    }
}

/// FMU states (FMI 2.0 §2.1.8).
impl Instance2 {
    /// States in which a state may be saved or restored.
    const STATEFUL: [State; 4] = [
        State::Instantiated,
        State::InitializationMode,
        State::StepComplete,
        State::Terminated,
    ];

    /// Whether a saved state can be serialized to bytes (`canSerializeFMUstate`).
    pub fn can_serialize_state(&self) -> bool {
        self.can_serialize && self.library.state.is_some()
    }

    fn state_functions(
        &self,
        function: &'static str,
    ) -> Result<crate::state::StateFunctions, FmiError> {
        match self.library.state {
            Some(f) if self.can_save => Ok(f),
            _ => Err(FmiError::Usage(format!(
                "{function}: instance '{}' cannot save its state: its FMU does not declare \
                 canGetAndSetFMUstate=\"true\" (or lacks the FMU-state functions)",
                self.name
            ))),
        }
    }

    /// Saves the complete state: as bytes when the FMU can serialize it (`serialize` and
    /// `canSerializeFMUstate`), else as a handle the instance keeps.
    pub fn save_state(&mut self, serialize: bool) -> Result<SavedState, FmiError> {
        self.expect_state("fmi2GetFMUstate", &Self::STATEFUL)?;
        let f = self.state_functions("fmi2GetFMUstate")?;
        let mut handle: fmi2FMUstate = std::ptr::null_mut();
        // SAFETY: the component is live; a null handle asks the FMU for a new state.
        let status = unsafe { (f.get)(self.component, &mut handle) };
        self.check("fmi2GetFMUstate", status)?;
        if !(serialize && self.can_serialize) {
            self.saved.push(handle);
            return Ok(SavedState::Handle {
                instance: self.id,
                slot: self.saved.len() - 1,
            });
        }
        let bytes = self.serialize(handle);
        // SAFETY: the handle came from fmi2GetFMUstate above and is freed once.
        let status = unsafe { (f.free)(self.component, &mut handle) };
        let bytes = bytes?;
        self.check("fmi2FreeFMUstate", status)?;
        Ok(SavedState::Bytes(bytes))
    }

    fn serialize(&mut self, handle: fmi2FMUstate) -> Result<Vec<u8>, FmiError> {
        let f = self.state_functions("fmi2SerializeFMUstate")?;
        let mut size = 0usize;
        // SAFETY: the component and the handle are live.
        let status = unsafe { (f.size)(self.component, handle, &mut size) };
        self.check("fmi2SerializedFMUstateSize", status)?;
        let mut bytes = vec![0u8; size];
        // SAFETY: `bytes` has the `size` bytes the FMU asked for.
        let status =
            unsafe { (f.serialize)(self.component, handle, bytes.as_mut_ptr().cast(), size) };
        self.check("fmi2SerializeFMUstate", status)?;
        Ok(bytes)
    }

    /// Puts the instance back into a saved state.
    pub fn restore_state(&mut self, saved: &SavedState) -> Result<(), FmiError> {
        self.expect_state("fmi2SetFMUstate", &Self::STATEFUL)?;
        let f = self.state_functions("fmi2SetFMUstate")?;
        match saved {
            SavedState::Handle { instance, slot } => {
                let handle = match self.saved.get(*slot) {
                    Some(h) if *instance == self.id => *h,
                    _ => {
                        return Err(FmiError::Usage(format!(
                            "fmi2SetFMUstate: the state was saved by another instance than \
                             '{}', and its FMU cannot serialize states (canSerializeFMUstate)",
                            self.name
                        )));
                    }
                };
                // SAFETY: the handle is one this component saved and has not freed.
                let status = unsafe { (f.set)(self.component, handle) };
                self.check("fmi2SetFMUstate", status)
            }
            SavedState::Bytes(bytes) => {
                let mut handle: fmi2FMUstate = std::ptr::null_mut();
                // SAFETY: `bytes` is a live slice of its length; a null handle asks for a new
                // state.
                let status = unsafe {
                    (f.deserialize)(
                        self.component,
                        bytes.as_ptr().cast(),
                        bytes.len(),
                        &mut handle,
                    )
                };
                self.check("fmi2DeSerializeFMUstate", status)?;
                // SAFETY: the handle came from fmi2DeSerializeFMUstate above.
                let status = unsafe { (f.set)(self.component, handle) };
                // SAFETY: freed once, whatever fmi2SetFMUstate returned.
                let freed = unsafe { (f.free)(self.component, &mut handle) };
                self.check("fmi2SetFMUstate", status)?;
                self.check("fmi2FreeFMUstate", freed)
            }
        }
    }
}

impl Drop for Instance2 {
    fn drop(&mut self) {
        if matches!(self.state, State::StepComplete | State::StepFailed) {
            let _ = self.terminate();
        }
        if let Some(f) = self.library.state {
            for mut s in self.saved.drain(..) {
                // SAFETY: each handle came from this component's fmi2GetFMUstate, freed once.
                unsafe { (f.free)(self.component, &mut s) };
            }
        }
        // SAFETY: component came from fmi2Instantiate and is freed exactly once.
        unsafe { (self.library.free_instance)(self.component) };
    }
}

/// Refuses a call in a state the standard does not allow it in (the same rule text for FMI 2
/// and FMI 3, whose importer states are the same).
pub(crate) fn expect_state(
    instance: &str,
    state: State,
    function: &'static str,
    allowed: &[State],
) -> Result<(), FmiError> {
    if allowed.contains(&state) {
        Ok(())
    } else {
        Err(FmiError::Usage(format!(
            "{function} on instance '{instance}' is not allowed in state {state:?} (allowed: \
             {allowed:?})"
        )))
    }
}

/// Maps a returned status (FMI 2 and FMI 3 share the values OK = 0 … Fatal = 4) to the new
/// state and a Result: a warning's messages go to stderr, an error carries the FMU's log.
pub(crate) fn checked(
    instance: &str,
    state: &mut State,
    sink: &LogSink,
    (function, status, name): (&'static str, i32, &'static str),
) -> Result<(), FmiError> {
    match status {
        FMI2_OK => Ok(()),
        FMI2_WARNING => {
            let messages = sink.drain();
            // A host that takes the messages has had them already.
            if !crate::logger::forwarding() {
                for m in messages {
                    eprintln!("cosim: warning: {instance} ({function}): {}", m.message);
                }
            }
            Ok(())
        }
        _ => {
            *state = if status == FMI2_FATAL {
                State::Fatal
            } else {
                State::Error
            };
            Err(FmiError::Call {
                function,
                instance: instance.to_string(),
                status: name,
                log: log_suffix(sink),
            })
        }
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

fn log_suffix(sink: &LogSink) -> String {
    join_log(&log_text(sink.drain()))
}

/// `[category] message`, one per logged message.
pub(crate) fn log_text(messages: Vec<crate::logger::LogMessage>) -> Vec<String> {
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

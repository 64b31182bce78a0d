//! One FMI 3.0 Co-Simulation instance, with the methods of the FMI 2 [`crate::Instance2`] so
//! that the engine drives both alike (f64 values for Real ports, i32 for Integer and
//! Enumeration ones, booleans), converting to and from each variable's own C type here.
//!
//! Instantiated with `eventModeUsed = false` and `earlyReturnAllowed = false` and no
//! intermediate update (FMI 3.0 §4.2: legal for every CS FMU, which then handles its events
//! inside `fmi3DoStep`). An FMU that nevertheless asks for event handling or returns early
//! fails the run naming it; one that sets `terminateSimulation` ends it, as an FMI 2 FMU's
//! Discard with fmi2Terminated does. The Step Mode rule "no Get after Set without a DoStep in
//! between" is checked here, so a wrong call order is our error and not the FMU's undefined
//! behaviour.

use std::collections::HashMap;
use std::ffi::CString;
use std::sync::Arc;

use super::abi::{
    FMI3_DISCARD, FMI3_OK, FMI3_WARNING, fmi3GetTYPE, fmi3Instance, fmi3SetTYPE, fmi3Status,
    status_name,
};
use super::description::{Kind, Kinds};
use super::library::Library3;
use crate::FmiError;
use crate::instance::{State, checked, expect_state, join_log, log_text, same_length};
use crate::logger::{LogSink, cosim_fmi3_log};
use crate::model_description::ModelDescription;
use crate::state::SavedState;
use crate::step::{StepStatus, Termination};

/// A value as it crosses the boundary, before it is fitted to the port's or the variable's type.
#[derive(Debug, Clone, Copy)]
enum Number {
    Float(f64),
    Int(i64),
    UInt(u64),
    Bool(bool),
}

/// An instantiated FMI 3 FMU. Dropping it calls fmi3Terminate (when legal) and
/// fmi3FreeInstance.
pub struct Instance3 {
    library: Arc<Library3>,
    instance: fmi3Instance,
    name: String,
    state: State,
    time: f64,
    stop: Option<f64>,
    kinds: Arc<Kinds>,
    names: HashMap<u32, String>,
    /// An input was set in Step Mode since the last DoStep: a Get now would break §4.2.
    set_since_step: bool,
    // Must outlive the instance: the FMU keeps a pointer to it.
    sink: Box<LogSink>,
}

impl std::fmt::Debug for Instance3 {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Instance3")
            .field("name", &self.name)
            .field("state", &self.state)
            .finish_non_exhaustive()
    }
}

// SAFETY: as for FMI 2 (FMI 3.0 §2.2.1: calls on one instance are not concurrent, which
// `&mut self` on every call guarantees).
unsafe impl Send for Instance3 {}

impl Instance3 {
    pub(crate) fn new(
        library: Arc<Library3>,
        md: &ModelDescription,
        kinds: Arc<Kinds>,
        name: &str,
        resources: Option<&str>,
        debug_logging: bool,
    ) -> Result<Self, FmiError> {
        let nul = |what: &str| FmiError::Usage(format!("{what} contains a NUL byte"));
        let c_name = CString::new(name).map_err(|_| nul("the instance name"))?;
        let c_token = CString::new(md.guid.as_str()).map_err(|_| nul("instantiationToken"))?;
        let c_resources = resources
            .map(CString::new)
            .transpose()
            .map_err(|_| nul("the resource path"))?;
        let sink = Box::new(LogSink::new(name, debug_logging));
        // SAFETY: every pointer is valid for the call; the sink outlives the instance.
        let instance = unsafe {
            (library.instantiate)(
                c_name.as_ptr(),
                c_token.as_ptr(),
                c_resources
                    .as_ref()
                    .map_or(std::ptr::null(), |r| r.as_ptr()),
                false,
                debug_logging,
                false,
                false,
                std::ptr::null(),
                0,
                (&*sink as *const LogSink).cast_mut().cast(),
                Some(cosim_fmi3_log),
                None,
            )
        };
        if instance.is_null() {
            return Err(FmiError::Call {
                function: "fmi3InstantiateCoSimulation",
                instance: name.to_string(),
                status: "NULL",
                log: join_log(&log_text(sink.drain())),
            });
        }
        Ok(Self {
            library,
            instance,
            name: name.to_string(),
            state: State::Instantiated,
            time: 0.0,
            stop: None,
            kinds,
            names: md
                .variables
                .iter()
                .map(|v| (v.value_reference, v.name.clone()))
                .collect(),
            set_since_step: false,
            sink,
        })
    }

    pub fn name(&self) -> &str {
        &self.name
    }

    fn expect_state(&self, function: &'static str, allowed: &[State]) -> Result<(), FmiError> {
        expect_state(&self.name, self.state, function, allowed)
    }

    fn check(&mut self, function: &'static str, status: fmi3Status) -> Result<(), FmiError> {
        let name = status_name(status);
        checked(
            &self.name,
            &mut self.state,
            &self.sink,
            (function, status, name),
        )
    }

    /// Kept for `fmi3EnterInitializationMode`, which takes the experiment in FMI 3.
    pub fn setup_experiment(
        &mut self,
        start_time: f64,
        stop_time: Option<f64>,
    ) -> Result<(), FmiError> {
        self.expect_state("fmi3EnterInitializationMode", &[State::Instantiated])?;
        self.time = start_time;
        self.stop = stop_time;
        Ok(())
    }

    pub fn enter_initialization_mode(&mut self) -> Result<(), FmiError> {
        self.expect_state("fmi3EnterInitializationMode", &[State::Instantiated])?;
        let (defined, stop) = match self.stop {
            Some(t) => (true, t),
            None => (false, 0.0),
        };
        // SAFETY: the instance is live.
        let status = unsafe {
            (self.library.enter_initialization_mode)(
                self.instance,
                false,
                0.0,
                self.time,
                defined,
                stop,
            )
        };
        self.check("fmi3EnterInitializationMode", status)?;
        self.state = State::InitializationMode;
        Ok(())
    }

    pub fn exit_initialization_mode(&mut self) -> Result<(), FmiError> {
        self.expect_state("fmi3ExitInitializationMode", &[State::InitializationMode])?;
        // SAFETY: the instance is live.
        let status = unsafe { (self.library.exit_initialization_mode)(self.instance) };
        self.check("fmi3ExitInitializationMode", status)?;
        // eventModeUsed = false: straight to Step Mode.
        self.state = State::StepComplete;
        self.set_since_step = false;
        Ok(())
    }

    fn kind(&self, vr: u32) -> Result<Kind, FmiError> {
        self.kinds.get(&vr).copied().ok_or_else(|| {
            FmiError::Usage(format!(
                "instance '{}' has no variable with valueReference {vr}",
                self.name
            ))
        })
    }

    fn variable(&self, vr: u32) -> &str {
        self.names.get(&vr).map_or("?", String::as_str)
    }

    /// One checked `fmi3Get<T>` call on `vrs` (scalars: one value each).
    fn get_many<T>(
        &mut self,
        function: &'static str,
        getter: fmi3GetTYPE<T>,
        vrs: &[u32],
        values: &mut [T],
    ) -> Result<(), FmiError> {
        // Get is legal in Instantiated in FMI 3 (the start values).
        self.expect_state(
            function,
            &[
                State::Instantiated,
                State::InitializationMode,
                State::StepComplete,
                State::Terminated,
                State::Error,
            ],
        )?;
        if self.state == State::StepComplete && self.set_since_step {
            return Err(FmiError::Usage(format!(
                "{function} on instance '{}' after an fmi3Set without fmi3DoStep in between: \
                 FMI 3.0 §4.2 does not allow it in Step Mode",
                self.name
            )));
        }
        same_length(function, vrs.len(), values.len())?;
        // SAFETY: both slices have vrs.len() elements; the instance is live.
        let status = unsafe {
            getter(
                self.instance,
                vrs.as_ptr(),
                vrs.len(),
                values.as_mut_ptr(),
                values.len(),
            )
        };
        self.check(function, status)
    }

    /// One checked `fmi3Set<T>` call.
    fn set_many<T>(
        &mut self,
        function: &'static str,
        setter: fmi3SetTYPE<T>,
        vrs: &[u32],
        values: &[T],
    ) -> Result<(), FmiError> {
        self.expect_state(
            function,
            &[
                State::Instantiated,
                State::InitializationMode,
                State::StepComplete,
            ],
        )?;
        same_length(function, vrs.len(), values.len())?;
        // SAFETY: both slices have vrs.len() elements; the instance is live.
        let status = unsafe {
            setter(
                self.instance,
                vrs.as_ptr(),
                vrs.len(),
                values.as_ptr(),
                values.len(),
            )
        };
        self.check(function, status)?;
        if self.state == State::StepComplete {
            self.set_since_step = true;
        }
        Ok(())
    }

    fn get_one<T: Copy + Default>(
        &mut self,
        function: &'static str,
        getter: fmi3GetTYPE<T>,
        vr: u32,
    ) -> Result<T, FmiError> {
        let mut x = [T::default()];
        self.get_many(function, getter, &[vr], &mut x)?;
        Ok(x[0])
    }

    /// A variable's value through the Get of its own type.
    fn get_number(&mut self, vr: u32) -> Result<Number, FmiError> {
        let l = Arc::clone(&self.library);
        Ok(match self.kind(vr)? {
            Kind::Float64 => Number::Float(self.get_one("fmi3GetFloat64", l.float64.get, vr)?),
            Kind::Float32 => Number::Float(f64::from(self.get_one(
                "fmi3GetFloat32",
                l.float32.get,
                vr,
            )?)),
            Kind::Int8 => Number::Int(i64::from(self.get_one("fmi3GetInt8", l.int8.get, vr)?)),
            Kind::UInt8 => Number::Int(i64::from(self.get_one("fmi3GetUInt8", l.uint8.get, vr)?)),
            Kind::Int16 => Number::Int(i64::from(self.get_one("fmi3GetInt16", l.int16.get, vr)?)),
            Kind::UInt16 => Number::Int(i64::from(self.get_one(
                "fmi3GetUInt16",
                l.uint16.get,
                vr,
            )?)),
            Kind::Int32 => Number::Int(i64::from(self.get_one("fmi3GetInt32", l.int32.get, vr)?)),
            Kind::UInt32 => Number::Int(i64::from(self.get_one(
                "fmi3GetUInt32",
                l.uint32.get,
                vr,
            )?)),
            Kind::Int64 | Kind::Enumeration => {
                Number::Int(self.get_one("fmi3GetInt64", l.int64.get, vr)?)
            }
            Kind::UInt64 => Number::UInt(self.get_one("fmi3GetUInt64", l.uint64.get, vr)?),
            Kind::Boolean => Number::Bool(self.get_one("fmi3GetBoolean", l.boolean.get, vr)?),
            Kind::String => return Err(self.not_a_number(vr)),
        })
    }

    /// Sets a variable through the Set of its own type; a value outside the type's range is
    /// an error naming the variable, not a wrapped integer.
    fn set_number(&mut self, vr: u32, value: Number) -> Result<(), FmiError> {
        let l = Arc::clone(&self.library);
        macro_rules! int {
            ($t:ty, $f:literal, $access:ident) => {{
                let x: $t = match value {
                    Number::Int(i) => <$t>::try_from(i).map_err(|_| self.range(vr, i))?,
                    _ => return Err(self.mismatch(vr, value)),
                };
                self.set_many($f, l.$access.set, &[vr], &[x])
            }};
        }
        match (self.kind(vr)?, value) {
            (Kind::Float64, Number::Float(x)) => {
                self.set_many("fmi3SetFloat64", l.float64.set, &[vr], &[x])
            }
            // The nearest Float32, as a Float32 input of any master gets.
            (Kind::Float32, Number::Float(x)) => {
                self.set_many("fmi3SetFloat32", l.float32.set, &[vr], &[x as f32])
            }
            (Kind::Boolean, Number::Bool(b)) => {
                self.set_many("fmi3SetBoolean", l.boolean.set, &[vr], &[b])
            }
            (Kind::Int8, _) => int!(i8, "fmi3SetInt8", int8),
            (Kind::UInt8, _) => int!(u8, "fmi3SetUInt8", uint8),
            (Kind::Int16, _) => int!(i16, "fmi3SetInt16", int16),
            (Kind::UInt16, _) => int!(u16, "fmi3SetUInt16", uint16),
            (Kind::Int32, _) => int!(i32, "fmi3SetInt32", int32),
            (Kind::UInt32, _) => int!(u32, "fmi3SetUInt32", uint32),
            (Kind::Int64 | Kind::Enumeration, Number::Int(i)) => {
                self.set_many("fmi3SetInt64", l.int64.set, &[vr], &[i])
            }
            (Kind::UInt64, _) => int!(u64, "fmi3SetUInt64", uint64),
            _ => Err(self.mismatch(vr, value)),
        }
    }

    fn not_a_number(&self, vr: u32) -> FmiError {
        FmiError::Usage(format!(
            "'{}' of instance '{}' is a String: only numbers and booleans cross a connection",
            self.variable(vr),
            self.name
        ))
    }

    fn mismatch(&self, vr: u32, value: Number) -> FmiError {
        FmiError::Usage(format!(
            "'{}' of instance '{}' is {} and cannot take {value:?}",
            self.variable(vr),
            self.name,
            self.type_name(vr)
        ))
    }

    fn range(&self, vr: u32, value: impl std::fmt::Display) -> FmiError {
        FmiError::Usage(format!(
            "{value} does not fit '{}' of instance '{}' ({}); Integer ports carry 32-bit values",
            self.variable(vr),
            self.name,
            self.type_name(vr)
        ))
    }

    fn type_name(&self, vr: u32) -> String {
        self.kinds
            .get(&vr)
            .map_or_else(|| "of no known type".into(), |k| format!("an FMI 3 {k:?}"))
    }

    pub fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Result<(), FmiError> {
        if vrs
            .iter()
            .all(|vr| self.kinds.get(vr) == Some(&Kind::Float64))
        {
            let set = self.library.float64.set;
            return self.set_many("fmi3SetFloat64", set, vrs, values);
        }
        for (&vr, &x) in vrs.iter().zip(values) {
            self.set_number(vr, Number::Float(x))?;
        }
        Ok(())
    }

    pub fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> Result<(), FmiError> {
        for (&vr, &x) in vrs.iter().zip(values) {
            self.set_number(vr, Number::Int(i64::from(x)))?;
        }
        Ok(())
    }

    pub fn set_boolean(&mut self, vrs: &[u32], values: &[bool]) -> Result<(), FmiError> {
        for (&vr, &b) in vrs.iter().zip(values) {
            self.set_number(vr, Number::Bool(b))?;
        }
        Ok(())
    }

    pub fn get_real(&mut self, vrs: &[u32], values: &mut [f64]) -> Result<(), FmiError> {
        if vrs
            .iter()
            .all(|vr| self.kinds.get(vr) == Some(&Kind::Float64))
        {
            let get = self.library.float64.get;
            return self.get_many("fmi3GetFloat64", get, vrs, values);
        }
        for (&vr, x) in vrs.iter().zip(values) {
            *x = match self.get_number(vr)? {
                Number::Float(f) => f,
                other => return Err(self.mismatch(vr, other)),
            };
        }
        Ok(())
    }

    /// Integer ports travel as i32 (the FMI 2 Integer): a wider value that does not fit is
    /// an error naming the variable, never a silently changed number.
    pub fn get_integer(&mut self, vrs: &[u32], values: &mut [i32]) -> Result<(), FmiError> {
        for (&vr, x) in vrs.iter().zip(values) {
            *x = match self.get_number(vr)? {
                Number::Int(i) => i32::try_from(i).map_err(|_| self.range(vr, i))?,
                Number::UInt(u) => i32::try_from(u).map_err(|_| self.range(vr, u))?,
                other => return Err(self.mismatch(vr, other)),
            };
        }
        Ok(())
    }

    pub fn get_boolean(&mut self, vrs: &[u32], values: &mut [i32]) -> Result<(), FmiError> {
        for (&vr, x) in vrs.iter().zip(values) {
            *x = match self.get_number(vr)? {
                Number::Bool(b) => i32::from(b),
                other => return Err(self.mismatch(vr, other)),
            };
        }
        Ok(())
    }

    /// `fmi3DoStep` from `current_point` by `h`.
    pub fn do_step_at(&mut self, current_point: f64, h: f64) -> Result<StepStatus, FmiError> {
        self.expect_state("fmi3DoStep", &[State::StepComplete])?;
        self.time = current_point;
        let (mut event, mut terminate, mut early) = (false, false, false);
        let mut last = current_point;
        // SAFETY: the instance is live; the out-pointers are valid for the call.
        let status = unsafe {
            (self.library.do_step)(
                self.instance,
                current_point,
                h,
                true,
                &mut event,
                &mut terminate,
                &mut early,
                &mut last,
            )
        };
        self.set_since_step = false;
        if terminate && matches!(status, FMI3_OK | FMI3_WARNING | FMI3_DISCARD) {
            let messages = self.sink.drain();
            return Ok(StepStatus::Terminated(Termination {
                reason: Termination::reason_of(&messages),
                last_successful_time: last.is_finite().then_some(last),
            }));
        }
        if status == FMI3_DISCARD {
            self.state = State::StepFailed;
            return Err(FmiError::Discarded(Box::new(crate::Discarded {
                function: "fmi3DoStep",
                status: "fmi3Discard",
                instance: self.name.clone(),
                time: current_point,
                step: h,
                why: "terminateSimulation is false: the FMU could not complete the step and does \
                      not end the simulation"
                    .into(),
                log: join_log(&log_text(self.sink.drain())),
            })));
        }
        self.check("fmi3DoStep", status)?;
        if event || early {
            self.state = State::Error;
            return Err(FmiError::Unrequested {
                instance: self.name.clone(),
                time: current_point,
                what: if early {
                    format!("returned early at t = {last} s")
                } else {
                    "asked for event handling (eventHandlingNeeded)".into()
                },
                log: join_log(&log_text(self.sink.drain())),
            });
        }
        self.time = current_point + h;
        Ok(StepStatus::Completed)
    }

    pub fn terminate(&mut self) -> Result<(), FmiError> {
        self.expect_state("fmi3Terminate", &[State::StepComplete, State::StepFailed])?;
        // SAFETY: the instance is live.
        let status = unsafe { (self.library.terminate)(self.instance) };
        self.check("fmi3Terminate", status)?;
        self.state = State::Terminated;
        Ok(())
    }

    /// FMU states of FMI 3 FMUs are not read yet: the whole-system snapshot says so.
    pub fn save_state(&mut self, _serialize: bool) -> Result<SavedState, FmiError> {
        Err(self.no_state())
    }

    pub fn restore_state(&mut self, _saved: &SavedState) -> Result<(), FmiError> {
        Err(self.no_state())
    }

    fn no_state(&self) -> FmiError {
        FmiError::Usage(format!(
            "instance '{}' is an FMI 3.0 FMU, whose state (fmi3GetFMUState) cosim does not save \
             yet; snapshots need FMI 2.0 FMUs for now",
            self.name
        ))
    }
}

impl Drop for Instance3 {
    fn drop(&mut self) {
        if matches!(self.state, State::StepComplete | State::StepFailed) {
            let _ = self.terminate();
        }
        // SAFETY: the instance came from fmi3InstantiateCoSimulation and is freed once.
        unsafe { (self.library.free_instance)(self.instance) };
    }
}

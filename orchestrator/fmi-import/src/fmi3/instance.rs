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
//!
//! An array element is one port: reading it reads the whole array (one `fmi3Get` per array
//! and call); setting it sets the whole array from a copy kept here, filled from the FMU's
//! start values at instantiation (Get is legal in Instantiated) and again after a state is
//! restored.

use std::collections::HashMap;
use std::ffi::CString;
use std::sync::Arc;

use super::abi::{FMI3_DISCARD, FMI3_OK, FMI3_WARNING, fmi3GetTYPE, fmi3Instance, fmi3SetTYPE};
use super::description::{Kind, Kinds, Slot};
use super::library::Library3;
use crate::FmiError;
use crate::call::{Calls, FMI3, State, same_length};
use crate::logger::cosim_fmi3_log;
use crate::model_description::ModelDescription;
use crate::state::{SavedState, States};
use crate::step::{StepStatus, Termination};

/// A value as it crosses the boundary, before it is fitted to the port's or the variable's type.
#[derive(Debug, Clone, Copy)]
enum Number {
    Float(f64),
    Int(i64),
    UInt(u64),
    Bool(bool),
}

/// What the instance knows of the FMU's variables beyond their slots.
#[derive(Debug, Default)]
struct Variables {
    /// Variable names by the FMU's references (an array: its own name), for messages.
    names: HashMap<u32, String>,
    /// The values of each settable array, by the FMU's reference (see the module docs).
    arrays: HashMap<u32, Vec<Number>>,
}

/// An instantiated FMI 3 FMU. Dropping it calls fmi3Terminate (when legal) and
/// fmi3FreeInstance.
pub struct Instance3 {
    library: Arc<Library3>,
    instance: fmi3Instance,
    calls: Calls,
    time: f64,
    stop: Option<f64>,
    kinds: Arc<Kinds>,
    /// Boxed, for the size of the engine's enums.
    vars: Box<Variables>,
    /// Boxed, as the rarely used parts are: the engine keeps instances in enums.
    states: Box<States>,
    /// An input was set in Step Mode since the last DoStep: a Get now would break §4.2.
    set_since_step: bool,
}

impl std::fmt::Debug for Instance3 {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Instance3")
            .field("name", &self.calls.name)
            .field("state", &self.calls.state)
            .finish_non_exhaustive()
    }
}

// SAFETY: as for FMI 2 (FMI 3.0 §2.2.1: calls on one instance are not concurrent, which
// `&mut self` on every call guarantees).
unsafe impl Send for Instance3 {}

/// States in which values may be read: FMI 3 also allows Instantiated (the start values).
const READABLE: [State; 5] = [
    State::Instantiated,
    State::InitializationMode,
    State::StepComplete,
    State::Terminated,
    State::Error,
];

/// States in which inputs and parameters may be set.
const SETTABLE: [State; 3] = [
    State::Instantiated,
    State::InitializationMode,
    State::StepComplete,
];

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
        let calls = Calls::new(name, &FMI3, debug_logging);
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
                calls.environment(),
                Some(cosim_fmi3_log),
                None,
            )
        };
        if instance.is_null() {
            return Err(calls.failed("fmi3InstantiateCoSimulation", "NULL"));
        }
        let mut names = HashMap::new();
        for v in &md.variables {
            let vr = kinds
                .get(&v.value_reference)
                .map_or(v.value_reference, |s| s.vr);
            let base = v.name.split_once('[').filter(|_| vr != v.value_reference);
            names.insert(vr, base.map_or(v.name.clone(), |(b, _)| b.to_string()));
        }
        let mut me = Self {
            states: Box::new(States::new(
                library.state,
                md.can_get_and_set_state,
                md.can_serialize_state,
            )),
            library,
            instance,
            calls,
            time: 0.0,
            stop: None,
            kinds,
            vars: Box::new(Variables {
                names,
                arrays: HashMap::new(),
            }),
            set_since_step: false,
        };
        me.read_arrays(&settable_arrays(md, &me.kinds))?;
        Ok(me)
    }

    pub fn name(&self) -> &str {
        &self.calls.name
    }

    /// Kept for `fmi3EnterInitializationMode`, which takes the experiment in FMI 3.
    pub fn setup_experiment(
        &mut self,
        start_time: f64,
        stop_time: Option<f64>,
    ) -> Result<(), FmiError> {
        self.calls
            .expect("fmi3EnterInitializationMode", &[State::Instantiated])?;
        self.time = start_time;
        self.stop = stop_time;
        Ok(())
    }

    pub fn enter_initialization_mode(&mut self) -> Result<(), FmiError> {
        let (defined, stop) = match self.stop {
            Some(t) => (true, t),
            None => (false, 0.0),
        };
        let (f, i, start) = (
            self.library.enter_initialization_mode,
            self.instance,
            self.time,
        );
        // SAFETY: the instance is live.
        self.calls.call(
            "fmi3EnterInitializationMode",
            &[State::Instantiated],
            || unsafe { f(i, false, 0.0, start, defined, stop) },
        )?;
        self.calls.state = State::InitializationMode;
        Ok(())
    }

    pub fn exit_initialization_mode(&mut self) -> Result<(), FmiError> {
        let (f, i) = (self.library.exit_initialization_mode, self.instance);
        // SAFETY: the instance is live.
        self.calls.call(
            "fmi3ExitInitializationMode",
            &[State::InitializationMode],
            || unsafe { f(i) },
        )?;
        // eventModeUsed = false: straight to Step Mode.
        self.calls.state = State::StepComplete;
        self.set_since_step = false;
        Ok(())
    }

    fn slot(&self, port: u32) -> Result<Slot, FmiError> {
        self.kinds.get(&port).copied().ok_or_else(|| {
            FmiError::Usage(format!(
                "instance '{}' has no variable with valueReference {port}",
                self.calls.name
            ))
        })
    }

    fn variable(&self, vr: u32) -> &str {
        self.vars.names.get(&vr).map_or("?", String::as_str)
    }

    /// One checked `fmi3Get<T>` of variables `vrs` into `values` (their elements, concatenated).
    fn get_many<T>(
        &mut self,
        function: &'static str,
        getter: fmi3GetTYPE<T>,
        vrs: &[u32],
        values: &mut [T],
    ) -> Result<(), FmiError> {
        if self.calls.state == State::StepComplete && self.set_since_step {
            return Err(FmiError::Usage(format!(
                "{function} on instance '{}' after an fmi3Set without fmi3DoStep in between: \
                 FMI 3.0 §4.2 does not allow it in Step Mode",
                self.calls.name
            )));
        }
        let i = self.instance;
        // SAFETY: the slices have the lengths passed; the instance is live.
        self.calls.call(function, &READABLE, || unsafe {
            getter(
                i,
                vrs.as_ptr(),
                vrs.len(),
                values.as_mut_ptr(),
                values.len(),
            )
        })
    }

    /// One checked `fmi3Set<T>`.
    fn set_many<T>(
        &mut self,
        function: &'static str,
        setter: fmi3SetTYPE<T>,
        vrs: &[u32],
        values: &[T],
    ) -> Result<(), FmiError> {
        let i = self.instance;
        // SAFETY: the slices have the lengths passed; the instance is live.
        self.calls.call(function, &SETTABLE, || unsafe {
            setter(i, vrs.as_ptr(), vrs.len(), values.as_ptr(), values.len())
        })?;
        if self.calls.state == State::StepComplete {
            self.set_since_step = true;
        }
        Ok(())
    }

    /// All `n` values of variable `vr` (a scalar: one) through the Get of its C type.
    fn read(&mut self, vr: u32, kind: Kind, n: usize) -> Result<Vec<Number>, FmiError> {
        let l = Arc::clone(&self.library);
        macro_rules! read {
            ($f:literal, $access:ident, $t:ty, $wrap:expr) => {{
                let mut x: Vec<$t> = vec![Default::default(); n];
                self.get_many($f, l.$access.get, &[vr], &mut x)?;
                x.into_iter().map($wrap).collect()
            }};
        }
        Ok(match kind {
            Kind::Float64 => read!("fmi3GetFloat64", float64, f64, Number::Float),
            Kind::Float32 => read!("fmi3GetFloat32", float32, f32, |v| Number::Float(
                f64::from(v)
            )),
            Kind::Int8 => read!("fmi3GetInt8", int8, i8, |v| Number::Int(i64::from(v))),
            Kind::UInt8 => read!("fmi3GetUInt8", uint8, u8, |v| Number::Int(i64::from(v))),
            Kind::Int16 => read!("fmi3GetInt16", int16, i16, |v| Number::Int(i64::from(v))),
            Kind::UInt16 => read!("fmi3GetUInt16", uint16, u16, |v| Number::Int(i64::from(v))),
            Kind::Int32 => read!("fmi3GetInt32", int32, i32, |v| Number::Int(i64::from(v))),
            Kind::UInt32 => read!("fmi3GetUInt32", uint32, u32, |v| Number::Int(i64::from(v))),
            Kind::Int64 | Kind::Enumeration => read!("fmi3GetInt64", int64, i64, Number::Int),
            Kind::UInt64 => read!("fmi3GetUInt64", uint64, u64, Number::UInt),
            Kind::Boolean => read!("fmi3GetBoolean", boolean, bool, Number::Bool),
            Kind::String => return Err(self.not_a_number(vr)),
        })
    }

    /// Sets all values of variable `vr` through the Set of its C type; a value outside the
    /// type's range is an error naming the variable, not a wrapped integer.
    fn write(&mut self, vr: u32, kind: Kind, values: &[Number]) -> Result<(), FmiError> {
        let l = Arc::clone(&self.library);
        macro_rules! int {
            ($t:ty, $f:literal, $access:ident) => {{
                let x = values
                    .iter()
                    .map(|&v| match v {
                        Number::Int(i) => <$t>::try_from(i).map_err(|_| self.range(vr, i)),
                        Number::UInt(u) => <$t>::try_from(u).map_err(|_| self.range(vr, u)),
                        other => Err(self.mismatch(vr, other)),
                    })
                    .collect::<Result<Vec<$t>, FmiError>>()?;
                self.set_many($f, l.$access.set, &[vr], &x)
            }};
        }
        macro_rules! float {
            ($t:ty, $f:literal, $access:ident) => {{
                let x = values
                    .iter()
                    .map(|&v| match v {
                        // The nearest Float32, as a Float32 input of any master gets.
                        Number::Float(f) => Ok(f as $t),
                        other => Err(self.mismatch(vr, other)),
                    })
                    .collect::<Result<Vec<$t>, FmiError>>()?;
                self.set_many($f, l.$access.set, &[vr], &x)
            }};
        }
        match kind {
            Kind::Float64 => float!(f64, "fmi3SetFloat64", float64),
            Kind::Float32 => float!(f32, "fmi3SetFloat32", float32),
            Kind::Boolean => {
                let x = values
                    .iter()
                    .map(|&v| match v {
                        Number::Bool(b) => Ok(b),
                        other => Err(self.mismatch(vr, other)),
                    })
                    .collect::<Result<Vec<bool>, FmiError>>()?;
                self.set_many("fmi3SetBoolean", l.boolean.set, &[vr], &x)
            }
            Kind::Int8 => int!(i8, "fmi3SetInt8", int8),
            Kind::UInt8 => int!(u8, "fmi3SetUInt8", uint8),
            Kind::Int16 => int!(i16, "fmi3SetInt16", int16),
            Kind::UInt16 => int!(u16, "fmi3SetUInt16", uint16),
            Kind::Int32 => int!(i32, "fmi3SetInt32", int32),
            Kind::UInt32 => int!(u32, "fmi3SetUInt32", uint32),
            Kind::Int64 | Kind::Enumeration => int!(i64, "fmi3SetInt64", int64),
            Kind::UInt64 => int!(u64, "fmi3SetUInt64", uint64),
            Kind::String => Err(self.not_a_number(vr)),
        }
    }

    /// Fills the copies of the settable arrays from the FMU (its start values, or the restored
    /// state's values).
    fn read_arrays(&mut self, arrays: &[(u32, Kind, usize)]) -> Result<(), FmiError> {
        for &(vr, kind, len) in arrays {
            let values = self.read(vr, kind, len)?;
            self.vars.arrays.insert(vr, values);
        }
        Ok(())
    }

    /// The values of ports `ports`, one per port: each array read once.
    fn get_ports(&mut self, ports: &[u32]) -> Result<Vec<Number>, FmiError> {
        let mut read: HashMap<u32, Vec<Number>> = HashMap::new();
        let mut out = Vec::with_capacity(ports.len());
        for &port in ports {
            let slot = self.slot(port)?;
            let (index, len) = slot.element.map_or((0, 1), |e| (e.index, e.len));
            let values = match read.entry(slot.vr) {
                std::collections::hash_map::Entry::Occupied(e) => e.into_mut(),
                std::collections::hash_map::Entry::Vacant(e) => {
                    e.insert(self.read(slot.vr, slot.kind, len)?)
                }
            };
            out.push(values[index]);
        }
        Ok(out)
    }

    /// Sets ports `ports` to `values`: scalars one by one, each array touched once, whole.
    fn set_ports(&mut self, ports: &[u32], values: &[Number]) -> Result<(), FmiError> {
        same_length("fmi3Set", ports.len(), values.len())?;
        let mut touched: Vec<(u32, Kind)> = Vec::new();
        for (&port, &value) in ports.iter().zip(values) {
            let slot = self.slot(port)?;
            match slot.element {
                None => self.write(slot.vr, slot.kind, &[value])?,
                Some(e) => {
                    let name = self.variable(slot.vr).to_string();
                    let copy = self.vars.arrays.get_mut(&slot.vr).ok_or_else(|| {
                        FmiError::Usage(format!(
                            "array '{name}' of instance '{}' is not settable",
                            self.calls.name
                        ))
                    })?;
                    copy[e.index] = value;
                    if !touched.contains(&(slot.vr, slot.kind)) {
                        touched.push((slot.vr, slot.kind));
                    }
                }
            }
        }
        for (vr, kind) in touched {
            let values = self.vars.arrays[&vr].clone();
            self.write(vr, kind, &values)?;
        }
        Ok(())
    }

    fn not_a_number(&self, vr: u32) -> FmiError {
        FmiError::Usage(format!(
            "'{}' of instance '{}' is a String: only numbers and booleans cross a connection",
            self.variable(vr),
            self.calls.name
        ))
    }

    fn mismatch(&self, vr: u32, value: Number) -> FmiError {
        FmiError::Usage(format!(
            "'{}' of instance '{}' is {} and cannot take {value:?}",
            self.variable(vr),
            self.calls.name,
            self.type_name(vr)
        ))
    }

    fn range(&self, vr: u32, value: impl std::fmt::Display) -> FmiError {
        FmiError::Usage(format!(
            "{value} does not fit '{}' of instance '{}' ({}); Integer ports carry 32-bit values",
            self.variable(vr),
            self.calls.name,
            self.type_name(vr)
        ))
    }

    fn type_name(&self, vr: u32) -> String {
        self.kinds.values().find(|s| s.vr == vr).map_or_else(
            || "of no known type".into(),
            |s| format!("an FMI 3 {:?}", s.kind),
        )
    }

    /// Whether every port is a scalar Float64 (one `fmi3Get/SetFloat64` for all of them).
    fn all_scalar_float64(&self, ports: &[u32]) -> bool {
        ports.iter().all(|p| {
            self.kinds
                .get(p)
                .is_some_and(|s| s.kind == Kind::Float64 && s.element.is_none())
        })
    }

    pub fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Result<(), FmiError> {
        if self.all_scalar_float64(vrs) {
            same_length("fmi3SetFloat64", vrs.len(), values.len())?;
            let set = self.library.float64.set;
            return self.set_many("fmi3SetFloat64", set, vrs, values);
        }
        let numbers: Vec<Number> = values.iter().map(|&x| Number::Float(x)).collect();
        self.set_ports(vrs, &numbers)
    }

    pub fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> Result<(), FmiError> {
        let numbers: Vec<Number> = values.iter().map(|&x| Number::Int(i64::from(x))).collect();
        self.set_ports(vrs, &numbers)
    }

    pub fn set_boolean(&mut self, vrs: &[u32], values: &[bool]) -> Result<(), FmiError> {
        let numbers: Vec<Number> = values.iter().map(|&b| Number::Bool(b)).collect();
        self.set_ports(vrs, &numbers)
    }

    pub fn get_real(&mut self, vrs: &[u32], values: &mut [f64]) -> Result<(), FmiError> {
        same_length("fmi3GetFloat64", vrs.len(), values.len())?;
        if self.all_scalar_float64(vrs) {
            let get = self.library.float64.get;
            return self.get_many("fmi3GetFloat64", get, vrs, values);
        }
        for ((x, n), &vr) in values.iter_mut().zip(self.get_ports(vrs)?).zip(vrs) {
            *x = match n {
                Number::Float(f) => f,
                other => return Err(self.mismatch(self.slot(vr)?.vr, other)),
            };
        }
        Ok(())
    }

    /// Integer ports travel as i32 (the FMI 2 Integer): a wider value that does not fit is
    /// an error naming the variable, never a silently changed number.
    pub fn get_integer(&mut self, vrs: &[u32], values: &mut [i32]) -> Result<(), FmiError> {
        same_length("fmi3GetInt32", vrs.len(), values.len())?;
        for ((x, n), &port) in values.iter_mut().zip(self.get_ports(vrs)?).zip(vrs) {
            let vr = self.slot(port)?.vr;
            *x = match n {
                Number::Int(i) => i32::try_from(i).map_err(|_| self.range(vr, i))?,
                Number::UInt(u) => i32::try_from(u).map_err(|_| self.range(vr, u))?,
                other => return Err(self.mismatch(vr, other)),
            };
        }
        Ok(())
    }

    pub fn get_boolean(&mut self, vrs: &[u32], values: &mut [i32]) -> Result<(), FmiError> {
        same_length("fmi3GetBoolean", vrs.len(), values.len())?;
        for ((x, n), &port) in values.iter_mut().zip(self.get_ports(vrs)?).zip(vrs) {
            *x = match n {
                Number::Bool(b) => i32::from(b),
                other => return Err(self.mismatch(self.slot(port)?.vr, other)),
            };
        }
        Ok(())
    }

    /// `fmi3DoStep` from `current_point` by `h`.
    pub fn do_step_at(&mut self, current_point: f64, h: f64) -> Result<StepStatus, FmiError> {
        self.calls.expect("fmi3DoStep", &[State::StepComplete])?;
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
            let messages = self.calls.sink.drain();
            return Ok(StepStatus::Terminated(Termination {
                reason: Termination::reason_of(&messages),
                last_successful_time: last.is_finite().then_some(last),
            }));
        }
        if status == FMI3_DISCARD {
            self.calls.state = State::StepFailed;
            return Err(FmiError::Discarded(Box::new(crate::Discarded {
                function: "fmi3DoStep",
                status: "fmi3Discard",
                instance: self.calls.name.clone(),
                time: current_point,
                step: h,
                why: "terminateSimulation is false: the FMU could not complete the step and does \
                      not end the simulation"
                    .into(),
                log: self.calls.log(),
            })));
        }
        self.calls.check("fmi3DoStep", status)?;
        if event || early {
            self.calls.state = State::Error;
            return Err(FmiError::Unrequested {
                instance: self.calls.name.clone(),
                time: current_point,
                what: if early {
                    format!("returned early at t = {last} s")
                } else {
                    "asked for event handling (eventHandlingNeeded)".into()
                },
                log: self.calls.log(),
            });
        }
        self.time = current_point + h;
        Ok(StepStatus::Completed)
    }

    pub fn terminate(&mut self) -> Result<(), FmiError> {
        let (f, i) = (self.library.terminate, self.instance);
        // SAFETY: the instance is live.
        self.calls.call(
            "fmi3Terminate",
            &[State::StepComplete, State::StepFailed],
            || unsafe { f(i) },
        )?;
        self.calls.state = State::Terminated;
        Ok(())
    }

    /// `fmi3GetFMUState`, serialized when asked and declared (`canSerializeFMUState`).
    pub fn save_state(&mut self, serialize: bool) -> Result<SavedState, FmiError> {
        self.states.save(&mut self.calls, self.instance, serialize)
    }

    /// `fmi3SetFMUState` (after `fmi3DeserializeFMUState` for bytes); the array copies are
    /// read again, since the restored state has its own values.
    pub fn restore_state(&mut self, saved: &SavedState) -> Result<(), FmiError> {
        self.states.restore(&mut self.calls, self.instance, saved)?;
        // The values now are the restored state's, not those of a set since the last step.
        self.set_since_step = false;
        let arrays: Vec<(u32, Kind, usize)> = self
            .vars
            .arrays
            .iter()
            .map(|(&vr, v)| (vr, self.kind_of(vr), v.len()))
            .collect();
        self.read_arrays(&arrays)
    }

    fn kind_of(&self, vr: u32) -> Kind {
        self.kinds
            .values()
            .find(|s| s.vr == vr)
            .map_or(Kind::Float64, |s| s.kind)
    }
}

/// The settable (input and parameter) arrays of the FMU: reference, C type, element count.
fn settable_arrays(md: &ModelDescription, kinds: &Kinds) -> Vec<(u32, Kind, usize)> {
    let mut out: Vec<(u32, Kind, usize)> = Vec::new();
    for v in md.variables.iter().filter(|v| {
        matches!(
            v.causality,
            crate::Causality::Input | crate::Causality::Parameter
        )
    }) {
        if let Some(Slot {
            kind,
            vr,
            element: Some(e),
        }) = kinds.get(&v.value_reference).copied()
            && !out.iter().any(|a| a.0 == vr)
        {
            out.push((vr, kind, e.len));
        }
    }
    out
}

impl Drop for Instance3 {
    fn drop(&mut self) {
        if matches!(self.calls.state, State::StepComplete | State::StepFailed) {
            let _ = self.terminate();
        }
        self.states.free_all(self.instance);
        // SAFETY: the instance came from fmi3InstantiateCoSimulation and is freed once.
        unsafe { (self.library.free_instance)(self.instance) };
    }
}

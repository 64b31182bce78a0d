//! One FMU instance: the Co-Simulation state machine around a [`Model`].
//!
//! Every rule of FMI 2.0 that does not depend on the model lives here, once, for all models:
//! who may set what, bounds and NaN checks, time bookkeeping, snapshots. Which call is legal in
//! which phase is the table of [`crate::legality`], checked by the C layer before any method
//! here runs. Methods return [`Outcome`]; the C layer logs failures and moves the
//! instance to the error phase, so no method here has to remember to do either.
//!
//! Value policy (documented for users in the README): a setter validates all its values before
//! storing any; an unknown value reference, a wrong type, a variable that may not be set in the
//! current phase, a NaN or infinite value, or a value outside the declared `[min, max]` makes it
//! return fmi2Error naming the function, the variable and its value reference, and nothing is
//! stored. Booleans: any non-zero integer is true.

use crate::description;
use crate::fmi2::{FMI2_ERROR, FMI2_OK, fmi2Status};
use crate::logging::{self, Logger};
use crate::model::{Info, Model};
/// The phases, re-exported where they were first declared.
pub use crate::phase::Phase;
use crate::snapshot::Snapshot;
use crate::variables::{Causality, Kind, Variable};

/// Why a call failed.
#[derive(Debug, Clone, PartialEq)]
pub struct Failure {
    /// fmi2Error or fmi2Fatal.
    pub status: fmi2Status,
    /// The reason, without the function name (the C layer prefixes it).
    pub message: String,
}

/// Result of an instance method: Ok(fmi2OK or fmi2Warning) or a failure to log.
pub type Outcome = Result<fmi2Status, Failure>;

/// Shorthand for an fmi2Error failure.
pub fn fail<T>(message: impl Into<String>) -> Result<T, Failure> {
    Err(Failure {
        status: FMI2_ERROR,
        message: message.into(),
    })
}

use Phase::*;

/// Relative tolerance on `currentCommunicationPoint` (masters accumulate time in floating point).
const TIME_TOLERANCE: f64 = 1e-9;

/// An instance of one model.
pub struct Instance {
    /// The model's description.
    pub info: Info,
    /// Logger and category switches.
    pub logger: Logger,
    guid: String,
    phase: Phase,
    starts: Vec<f64>,
    values: Vec<f64>,
    model: Box<dyn Model>,
    configured: bool,
    state_initialized: bool,
    outputs_fresh: bool,
    /// Whether an input was set in step mode since the last DoStep (the FMI 3 rule "no Get after
    /// Set without DoStep in between" reads it; FMI 2 has no such rule).
    inputs_set_in_step: bool,
    time: f64,
    start_time: f64,
    stop_time: Option<f64>,
    /// Boxed so each handle given to the master stays at a fixed address while the list grows.
    #[allow(clippy::vec_box)]
    snapshots: Vec<Box<Snapshot>>,
}

impl std::fmt::Debug for Instance {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Instance")
            .field("model", &self.info.model_identifier)
            .field("phase", &self.phase)
            .field("time", &self.time)
            .finish_non_exhaustive()
    }
}

impl Instance {
    /// A new instance in phase Instantiated with `starts` (declared or overridden start values).
    pub fn new(info: Info, logger: Logger, starts: Vec<f64>) -> Self {
        let guid = if starts == info.start_values() {
            description::default_guid(&info).to_string()
        } else {
            description::guid_for(&info, &starts)
        };
        Self::keyed(info, logger, starts, guid)
    }

    /// [`Instance::new`] with the key its snapshots carry given: the GUID or the FMI 3
    /// instantiation token of the description the master instantiated it from.
    pub fn keyed(info: Info, logger: Logger, starts: Vec<f64>, guid: String) -> Self {
        Instance {
            inputs_set_in_step: false,
            logger,
            guid,
            phase: Instantiated,
            values: starts.clone(),
            starts,
            model: info.new.make(),
            info,
            configured: false,
            state_initialized: false,
            outputs_fresh: false,
            time: 0.0,
            start_time: 0.0,
            stop_time: None,
            snapshots: Vec::new(),
        }
    }

    /// Current phase.
    pub fn phase(&self) -> Phase {
        self.phase
    }

    /// Forces a phase (the C layer uses it for Error and Fatal).
    pub fn set_phase(&mut self, phase: Phase) {
        if phase != self.phase {
            self.logger.log(
                logging::EVENTS,
                &format!("phase {:?} -> {phase:?}", self.phase),
            );
        }
        self.phase = phase;
    }

    /// Whether an input was set in phase StepComplete since the last step (see the FMI 3
    /// legal-call table, [`crate::fmi3::legality`]).
    pub fn inputs_set_in_step(&self) -> bool {
        self.inputs_set_in_step
    }

    /// The GUID (or FMI 3 token) this instance was created for.
    pub fn guid(&self) -> &str {
        &self.guid
    }

    /// Current communication point.
    pub fn time(&self) -> f64 {
        self.time
    }

    /// Fails with "Illegal call sequence." unless the phase is one of `allowed`.
    pub fn require(&self, allowed: &[Phase]) -> Result<(), Failure> {
        if allowed.contains(&self.phase) {
            Ok(())
        } else {
            fail(format!(
                "Illegal call sequence. The instance is in phase {:?}; this call is allowed in {allowed:?}.",
                self.phase
            ))
        }
    }

    fn lookup(&self, kind: Kind, vr: u32) -> Result<&Variable, Failure> {
        match self.info.variables.get(vr as usize) {
            Some(v) if v.kind == kind => Ok(v),
            Some(v) => fail(format!(
                "value reference {vr} is the {} variable `{}`, not a {} variable",
                v.kind.xml(),
                v.name,
                kind.xml()
            )),
            None => fail(format!(
                "value reference {vr} is not a {} variable of `{}`",
                kind.xml(),
                self.info.model_identifier
            )),
        }
    }

    /// Brings coefficients, initial state and outputs up to date with the values.
    fn refresh(&mut self) -> Result<(), Failure> {
        if !self.configured {
            if let Err(e) = self.model.configure(&mut self.values) {
                return fail(format!("parameters rejected: {e}"));
            }
            self.configured = true;
            self.outputs_fresh = false;
            self.logger
                .log(logging::EVENTS, "coefficients derived from the parameters");
        }
        if !self.state_initialized {
            // Until initialization ends the initial state follows the latest inputs.
            self.model.initialize(&self.values);
            if let Err(e) = self.model.check_initial_state() {
                return fail(format!("initial state rejected: {e}"));
            }
            self.outputs_fresh = false;
        }
        if !self.outputs_fresh {
            self.model.set_time(self.time);
            self.model.outputs(&mut self.values);
            for v in self.info.outputs() {
                let x = self.values[v.vr as usize];
                if !x.is_finite() {
                    return fail(format!("output `{}` became {x}", v.name));
                }
            }
            self.outputs_fresh = true;
        }
        Ok(())
    }

    /// fmi2Set{Real,Integer,Boolean}: validates every value, then stores them all.
    pub fn set(&mut self, kind: Kind, vrs: &[u32], values: &[f64]) -> Outcome {
        let initialized = matches!(self.phase, StepComplete);
        for (&vr, &x) in vrs.iter().zip(values) {
            let v = self.lookup(kind, vr)?;
            if !v.settable(initialized) {
                let why = match v.causality {
                    Causality::Parameter => {
                        "a fixed parameter, settable only before fmi2ExitInitializationMode"
                    }
                    Causality::Output => "an output",
                    Causality::CalculatedParameter => "a calculated parameter",
                    _ => "not settable",
                };
                return fail(format!("`{}` (vr {vr}) is {why}", v.name));
            }
            if let Err(e) = v.check(x) {
                return fail(format!("`{}` (vr {vr}): {e}", v.name));
            }
        }
        for (&vr, &x) in vrs.iter().zip(values) {
            let slot = &mut self.values[vr as usize];
            if *slot != x && self.info.variables[vr as usize].causality == Causality::Parameter {
                self.configured = false;
                if initialized {
                    self.logger.log(
                        logging::EVENTS,
                        &format!(
                            "tunable `{}` = {x} at t = {}",
                            self.info.variables[vr as usize].name, self.time
                        ),
                    );
                }
            }
            *slot = x;
            if initialized && self.info.variables[vr as usize].causality == Causality::Input {
                self.inputs_set_in_step = true;
            }
        }
        self.outputs_fresh = false;
        Ok(FMI2_OK)
    }

    /// fmi2Get{Real,Integer,Boolean}. In phase Instantiated (reachable through FMI 3 only) the
    /// start values, as set so far: nothing is computed yet, so a variable without a start
    /// value cannot be read there.
    pub fn get(&mut self, kind: Kind, vrs: &[u32], out: &mut [f64]) -> Outcome {
        for &vr in vrs {
            let v = self.lookup(kind, vr)?;
            if self.phase == Instantiated && description::start_text(v, 0.0).is_none() {
                return fail(format!(
                    "`{}` (vr {vr}) has no start value; it is known after initialization",
                    v.name
                ));
            }
        }
        if !matches!(self.phase, Error | Instantiated) {
            self.refresh()?;
        }
        for (&vr, o) in vrs.iter().zip(out.iter_mut()) {
            *o = self.values[vr as usize];
        }
        Ok(FMI2_OK)
    }

    /// fmi2SetupExperiment.
    pub fn setup_experiment(&mut self, start: f64, stop: Option<f64>) -> Outcome {
        if !start.is_finite() {
            return fail(format!("startTime = {start} is not finite"));
        }
        if let Some(stop) = stop
            && !(stop.is_finite() && stop >= start)
        {
            return fail(format!(
                "stopTime = {stop} must be finite and >= startTime = {start}"
            ));
        }
        self.start_time = start;
        self.time = start;
        self.stop_time = stop;
        Ok(FMI2_OK)
    }

    /// fmi2EnterInitializationMode.
    pub fn enter_initialization(&mut self) -> Outcome {
        self.time = self.start_time;
        self.set_phase(InitializationMode);
        Ok(FMI2_OK)
    }

    /// fmi2ExitInitializationMode: coefficients, initial state and outputs at the start time.
    pub fn exit_initialization(&mut self) -> Outcome {
        self.refresh()?;
        self.state_initialized = true;
        self.set_phase(StepComplete);
        Ok(FMI2_OK)
    }

    /// fmi2DoStep.
    pub fn do_step(&mut self, t: f64, h: f64) -> Outcome {
        if !(h > 0.0 && h.is_finite()) {
            return fail(format!(
                "communicationStepSize = {h} must be finite and > 0"
            ));
        }
        let tol = TIME_TOLERANCE * self.time.abs().max(1.0);
        if !t.is_finite() || (t - self.time).abs() > tol {
            return fail(format!(
                "currentCommunicationPoint = {t}, but the instance is at t = {} (steps must be contiguous; use fmi2SetFMUstate to go back)",
                self.time
            ));
        }
        if let Some(stop) = self.stop_time
            && t + h > stop + tol
        {
            return fail(format!(
                "a step to {} would pass the stop time {stop}",
                t + h
            ));
        }
        if !self.configured {
            self.refresh()?;
        }
        if let Err(e) = self.model.step(&self.values, h) {
            return fail(format!("step from t = {t} with h = {h} failed: {e}"));
        }
        self.time = t + h;
        self.inputs_set_in_step = false;
        self.outputs_fresh = false;
        self.refresh()?;
        Ok(FMI2_OK)
    }

    /// fmi2Terminate.
    pub fn terminate(&mut self) -> Outcome {
        self.set_phase(Terminated);
        Ok(FMI2_OK)
    }

    /// fmi2Reset: back to Instantiated with the start values.
    pub fn reset(&mut self) -> Outcome {
        self.values = self.starts.clone();
        self.model = self.info.new.make();
        self.configured = false;
        self.state_initialized = false;
        self.outputs_fresh = false;
        self.time = 0.0;
        self.start_time = 0.0;
        self.stop_time = None;
        self.inputs_set_in_step = false;
        self.set_phase(Instantiated);
        Ok(FMI2_OK)
    }

    /// A snapshot of everything that determines the future.
    pub fn snapshot(&self) -> Snapshot {
        Snapshot {
            phase: self.phase,
            time: self.time,
            start_time: self.start_time,
            stop_time: self.stop_time,
            values: self.values.clone(),
            state: if self.state_initialized {
                self.model.state()
            } else {
                Vec::new()
            },
        }
    }

    /// Restores a snapshot (taken from this instance or deserialized for this GUID).
    pub fn restore(&mut self, s: &Snapshot) -> Outcome {
        if s.values.len() != self.info.variables.len() {
            return fail("the FMU state has the wrong number of values");
        }
        let initialized = !matches!(s.phase, Instantiated | InitializationMode);
        if initialized && self.configured && self.same_parameters(&s.values) {
            // The model is configured for exactly these parameters (the usual rollback of a
            // master): only its dynamic state needs restoring. For a plant this saves
            // rebuilding, i.e. recompiling its model file.
            if let Err(e) = self.model.set_state(&s.state) {
                return fail(format!("the FMU state does not fit this model: {e}"));
            }
            self.values.clone_from(&s.values);
            self.state_initialized = true;
            return self.finish_restore(s);
        }
        let mut model = self.info.new.make();
        let mut values = s.values.clone();
        if initialized {
            if let Err(e) = model.configure(&mut values) {
                return fail(format!("the FMU state's parameters are rejected: {e}"));
            }
            if let Err(e) = model.set_state(&s.state) {
                return fail(format!("the FMU state does not fit this model: {e}"));
            }
        }
        self.model = model;
        self.values = values;
        self.configured = initialized;
        self.state_initialized = initialized;
        self.finish_restore(s)
    }

    /// Whether `values` holds the same parameter values as the instance.
    fn same_parameters(&self, values: &[f64]) -> bool {
        self.info
            .variables
            .iter()
            .filter(|v| v.causality == Causality::Parameter)
            .all(|v| {
                let i = v.vr as usize;
                self.values.get(i).map(|x| x.to_bits()) == values.get(i).map(|x| x.to_bits())
            })
    }

    /// The time bookkeeping and phase of a restored snapshot.
    fn finish_restore(&mut self, s: &Snapshot) -> Outcome {
        self.outputs_fresh = false;
        self.inputs_set_in_step = false;
        self.time = s.time;
        self.start_time = s.start_time;
        self.stop_time = s.stop_time;
        self.set_phase(s.phase);
        Ok(FMI2_OK)
    }

    /// Stores a snapshot owned by this instance and returns its address as the FMUstate handle.
    pub fn keep_snapshot(&mut self, s: Snapshot) -> *mut Snapshot {
        let mut b = Box::new(s);
        let p: *mut Snapshot = &mut *b;
        self.snapshots.push(b);
        p
    }

    /// The owned snapshot behind a handle, if the handle is one of ours.
    pub fn owned_snapshot(&mut self, p: *const Snapshot) -> Option<&mut Snapshot> {
        self.snapshots
            .iter_mut()
            .find(|b| std::ptr::eq(&***b, p))
            .map(|b| &mut **b)
    }

    /// Frees an owned snapshot; false if the handle is not ours.
    pub fn drop_snapshot(&mut self, p: *const Snapshot) -> bool {
        match self.snapshots.iter().position(|b| std::ptr::eq(&**b, p)) {
            Some(i) => {
                self.snapshots.swap_remove(i);
                true
            }
            None => false,
        }
    }
}

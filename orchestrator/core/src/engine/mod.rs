//! The co-simulation loop: a resolved [`System`] stepped at a fixed communication step.
//!
//! All signals live on one bus (a `Vec<f64>`), addressed by indices resolved once before the
//! loop ([`crate::system::wiring`]), so the loop itself does no lookups and no allocation. The
//! bus layout is also the CSV column order and the telemetry frame layout: `time`, every
//! component's outputs (components in declaration order), then the applied inputs. For today's
//! scenarios: `time`, `ref.<name>`…, `plant.<output>`…, `<controller>.<output>`…,
//! `plant.<input>`….
//!
//! Within a step k (t = start + k·h), **Gauss–Seidel** (the default): sources are sampled at t; each
//! stepping component, in the wiring's order, gets its inputs from the bus (a sum of its
//! connections and disturbances where there are several), steps from t to t + h and publishes
//! its outputs *with* direct feedthrough at once, so the components after it see them; the row
//! is recorded; then the outputs *without* direct feedthrough (a plant's sensors: the state at
//! t + h) are published, for step k + 1. A native MuJoCo plant is such a component: its inputs
//! are set in its turn, it steps after the row is recorded. A controller therefore acts on the
//! measurement of the same instant, with no extra sample of delay. **Jacobi** is libcosim's
//! fixed-step master (`fixed_step_algorithm`), so that an SSP runs step for step as in libcosim
//! (tests/python/test_ssp_parity.py: identical doubles): every component gets its inputs from the
//! bus as it was at the start of the step, then all step, the row is recorded, then all publish
//! *all* their outputs (libcosim transfers every output after the step, and its observers see
//! them at t_{k+1}: the row at t_k holds what was produced in the step before, i.e. the values in
//! effect during step k). Three things differ from Gauss–Seidel beyond the order, each as
//! libcosim does it: time is counted in integer nanoseconds, `t_k = k·h_ns / 1e9` and a step
//! from t_k is `t_{k+m} − t_k` ([`Clock`]); in initialization mode, outputs are propagated to
//! inputs in as many Jacobi iterations as there are FMUs before any FMU leaves it
//! (`init_like_libcosim`; a controller feeding another, as NeuroArm's PIDs feed the computed
//! torque, starts from its partner's initial output instead of 0); and feedthrough outputs are
//! recorded after the row, as said. A component with a step multiple m steps at every m-th base
//! step by m·h; its outputs hold in between, those without feedthrough (Jacobi: all) are
//! published when its step ends (libcosim's decimation factor).
//!
//! Set-up: the plants are built and the FMUs instantiated, their experiment set up and their
//! parameters set in initialization mode; with the bus holding time 0, the sources at 0 and the
//! native plants' outputs at 0, the FMUs leave initialization mode with their inputs set from
//! the bus — Gauss–Seidel: first those whose outputs have no direct feedthrough (plant FMUs,
//! waveforms), whose outputs are then published, then the others in declaration order; Jacobi:
//! after libcosim's iterations (above).
//!
//! Recording is the observers' business ([`crate::observer`]): each row goes to every observer
//! as it is made and the engine keeps nothing, so memory does not grow with the run. A stop
//! request ([`StopFlag`]) is honoured at the next communication point, which is recorded as the
//! last row, like the row at the stop time (with the outputs of the step before).
//!
//! An FMU that ends the simulation (FMI's terminate, [`StepStatus::Terminated`]) in the step
//! from t_k ends the run at t_k: the components after it in that step do not step, t_k becomes
//! the stop time, and its row is the last one, as a stop request's. The components that stepped
//! before it show their outputs of that step in it, as in every row; the one that ended the
//! run and those after it show those of the step before, as at the stop time (in Jacobi, where
//! the row is recorded before anything of the step is published, the row is that of every
//! step). The run's end is then [`Ended::Terminated`], with the FMU's reason.

mod access;
mod build;
pub mod calls;
mod clock;
pub mod component;
mod feed;
mod fmu;
mod hosting;
mod init;
mod plant;
mod profile;
pub mod snapshot;

use control_math::waveform::Waveform;
use fmi_import::FmiError;
use mujoco_plant::{Plant, PlantError};

use crate::interrupt::StopFlag;
use crate::observer::RecordingError;
pub use crate::observer::{Ended, FmuEnd, Observer, Outcome, Pose, Recording};
pub use crate::system::model::Signal;
use crate::system::model::{Algorithm, PortRef};
use crate::system::wiring::WiringError;
use calls::{Call, CallTracker};
use clock::Clock;
pub use component::{Component, ComponentError, ComponentState, Fault, Group, StepStatus};
use feed::Feed;
pub use fmu::{FmuSetup, ParameterError, fmu_component, fmu_interface};
pub use hosting::{ComponentHosts, HostedFmu};
pub use plant::plant_interface;
use profile::Profiling;
pub use profile::{Profile, StepTime};

/// Errors of building or running a system. Each says where (component, key, time).
#[derive(Debug, thiserror::Error)]
pub enum EngineError {
    #[error(transparent)]
    Wiring(#[from] WiringError),
    #[error("{context}: {error}")]
    Fmi { context: String, error: FmiError },
    #[error("{context}: {error}")]
    Plant { context: String, error: PlantError },
    #[error("{context}: {message}")]
    Invalid { context: String, message: String },
    /// A name (`<component>.<variable>`) that is no signal and no variable of a component;
    /// the message lists what there is.
    #[error("{context}: {message}")]
    UnknownName { context: String, message: String },
    #[error("{context}: {error}")]
    Parameter {
        context: String,
        error: ParameterError,
    },
    #[error("recording{at}: {error}")]
    Recording { at: String, error: RecordingError },
    /// A hosted component crashed or hung ([`ComponentError::Lost`]).
    #[error("{context}: {message}")]
    Lost {
        context: String,
        fault: Fault,
        message: String,
    },
}

impl EngineError {
    /// The fault, when a hosted component was lost: `run.json` then says `fmu-crashed` or
    /// `fmu-hung` instead of `failed`.
    pub fn fault(&self) -> Option<Fault> {
        match self {
            Self::Lost { fault, .. } => Some(*fault),
            _ => None,
        }
    }
}

type Result<T, E = EngineError> = std::result::Result<T, E>;

fn fmi(context: impl FnOnce() -> String) -> impl FnOnce(FmiError) -> EngineError {
    move |error| EngineError::Fmi {
        context: context(),
        error,
    }
}

fn plant_err(context: impl FnOnce() -> String) -> impl FnOnce(PlantError) -> EngineError {
    move |error| EngineError::Plant {
        context: context(),
        error,
    }
}

/// A component's error with where it happened, keeping its kind (an FMU's, the plant's).
fn at(context: impl FnOnce() -> String) -> impl FnOnce(ComponentError) -> EngineError {
    move |error| match error {
        ComponentError::Fmi(error) => EngineError::Fmi {
            context: context(),
            error,
        },
        ComponentError::Plant(error) => EngineError::Plant {
            context: context(),
            error,
        },
        ComponentError::Unsupported(message) => EngineError::Invalid {
            context: context(),
            message,
        },
        ComponentError::UnknownVariable(message) => EngineError::UnknownName {
            context: context(),
            message,
        },
        ComponentError::Lost { fault, message } => EngineError::Lost {
            context: context(),
            fault,
            message,
        },
    }
}

/// One stepping component on the bus: the component, where its inputs come from and where its
/// outputs go.
pub(crate) struct Unit {
    pub(crate) name: String,
    pub(crate) component: Box<dyn Component>,
    /// Steps every this many base steps.
    pub(crate) multiple: u64,
    /// The connected inputs' names, in binding order.
    pub(crate) input_names: Vec<String>,
    pub(crate) feeds: Vec<Feed>,
    inputs: Vec<f64>,
    /// The bus slots of the outputs with feedthrough, then of those without.
    feedthrough: Vec<usize>,
    delayed: Vec<usize>,
    values: Vec<f64>,
    pub(crate) after_row: bool,
    pub(crate) init_mode: bool,
    /// Its index in stepping order and the engine's tracker, once ordered (a watchdog reads
    /// which call it is in).
    id: usize,
    calls: CallTracker,
}

impl Unit {
    fn new(
        name: String,
        component: Box<dyn Component>,
        multiple: u64,
        inputs: Vec<(String, Feed)>,
        feedthrough: Vec<usize>,
        delayed: Vec<usize>,
    ) -> Self {
        let (input_names, feeds): (Vec<_>, Vec<_>) = inputs.into_iter().unzip();
        Self {
            name,
            after_row: component.steps_after_row(),
            init_mode: component.has_initialization_mode(),
            component,
            multiple,
            inputs: vec![0.0; feeds.len()],
            input_names,
            feeds,
            values: vec![0.0; feedthrough.len().max(delayed.len())],
            feedthrough,
            delayed,
            id: 0,
            calls: CallTracker::default(),
        }
    }

    #[inline]
    fn active(&self, k: u64) -> bool {
        self.multiple == 1 || k.is_multiple_of(self.multiple)
    }

    /// Whether its step ends at the end of base step k.
    #[inline]
    fn ends(&self, k: u64) -> bool {
        self.multiple == 1 || (k + 1).is_multiple_of(self.multiple)
    }

    /// Evaluates its inputs from the bus at t; a component that steps after the row gets them
    /// now, in its turn.
    #[inline]
    fn gather(&mut self, bus: &mut [f64], t: f64) -> Result<(), ComponentError> {
        for (v, f) in self.inputs.iter_mut().zip(&self.feeds) {
            *v = f.value(bus, t);
        }
        if self.after_row {
            self.set_inputs()?;
        }
        Ok(())
    }

    #[inline]
    fn set_inputs(&mut self) -> Result<(), ComponentError> {
        self.calls.enter(self.id, Call::SetInputs);
        self.component.set_inputs(&self.inputs)
    }

    #[inline]
    fn do_step(&mut self, t: f64, h: f64) -> Result<StepStatus, ComponentError> {
        self.calls.enter(self.id, Call::DoStep);
        self.component.do_step(t, h)
    }

    fn has(&self, group: Group) -> bool {
        !self.slots(group).is_empty()
    }

    fn slots(&self, group: Group) -> &[usize] {
        match group {
            Group::Feedthrough => &self.feedthrough,
            Group::Delayed => &self.delayed,
        }
    }

    /// Reads one group of outputs onto the bus.
    #[inline]
    fn publish(&mut self, group: Group, bus: &mut [f64]) -> Result<(), ComponentError> {
        let n = self.slots(group).len();
        if n == 0 {
            return Ok(());
        }
        self.calls.enter(self.id, Call::GetOutputs);
        self.component.get_outputs(group, &mut self.values[..n])?;
        let slots = match group {
            Group::Feedthrough => &self.feedthrough,
            Group::Delayed => &self.delayed,
        };
        for (slot, v) in slots.iter().zip(&self.values) {
            bus[*slot] = *v;
        }
        Ok(())
    }
}

/// What a component of a running engine is, for `run.json`.
#[derive(Debug, Clone, serde::Serialize)]
pub struct ComponentInfo {
    pub name: String,
    /// `fmu`, `plant` or `source`.
    pub kind: &'static str,
    /// The FMU file or the MJCF model.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub path: Option<String>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub step_multiple: Option<u64>,
    /// MuJoCo substeps per communication step (native plants).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub substeps: Option<usize>,
}

/// Where a run is: not started, between communication points, or ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Phase {
    Ready,
    Running,
    Ended,
}

/// A system made ready to run: plants and FMUs loaded, connections resolved, initialized.
///
/// Stepped whole by [`Engine::run`], or point by point: [`Engine::start`], [`Engine::step`]
/// (one communication step), [`Engine::end`] (the last row) and [`Engine::close`] (the
/// observers' `finish`); [`crate::session::Session`] wraps these with names, overrides and
/// snapshots.
pub struct Engine {
    signals: Vec<Signal>,
    bus: Vec<f64>,
    sources: Vec<(usize, Waveform)>,
    /// The stepping components, in stepping order.
    units: Vec<Unit>,
    algorithm: Algorithm,
    clock: Clock,
    step: f64,
    steps: u64,
    /// The communication point the next step starts from.
    k: u64,
    phase: Phase,
    unconnected: Vec<PortRef>,
    applied_inputs: Vec<usize>,
    components: Vec<ComponentInfo>,
    /// `Some` when profiling ([`Engine::set_profiling`]).
    profile: Option<Profiling>,
    /// Per observer (as given to `start`): whether it draws the scene.
    drawing: Vec<bool>,
    /// The unit whose plant is drawn, and the pose buffer, when an observer draws.
    scene_unit: Option<usize>,
    pose: Option<Pose>,
    /// The names of the stepping components, in stepping order.
    unit_names: Vec<String>,
    /// Inputs held by [`Engine::hold_input`]: (unit, input) and the feed to give back.
    held: Vec<((usize, usize), Feed)>,
    /// Which component call the loop is in ([`Engine::calls`]).
    calls: CallTracker,
    /// Set when a component ended the simulation; the stop time is then that point.
    terminated: Option<FmuEnd>,
    /// The FMUs' String inputs and outputs: not on the bus, so not recorded.
    text_ports: Vec<PortRef>,
}

impl std::fmt::Debug for Engine {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Engine")
            .field("signals", &self.signals.len())
            .field("steps", &self.steps)
            .field("k", &self.k)
            .finish_non_exhaustive()
    }
}

impl Engine {
    /// The bus layout: the CSV's columns.
    pub fn signals(&self) -> &[Signal] {
        &self.signals
    }

    /// Number of communication steps; the recording has one row more (t = 0 … stop_time).
    pub fn steps(&self) -> u64 {
        self.steps
    }

    pub fn step_size(&self) -> f64 {
        self.step
    }

    pub fn algorithm(&self) -> Algorithm {
        self.algorithm
    }

    /// The communication point the next step starts from (0 before the first).
    pub fn point(&self) -> u64 {
        self.k
    }

    /// The time of communication point k.
    pub fn time_at(&self, k: u64) -> f64 {
        self.clock.at(k)
    }

    /// The bus as it is now: the values of [`Engine::signals`].
    pub fn bus(&self) -> &[f64] {
        &self.bus
    }

    /// Inputs no connection feeds (FMU inputs keep their start values; native plant inputs
    /// are 0).
    pub fn unconnected(&self) -> &[PortRef] {
        &self.unconnected
    }

    /// The FMUs' String inputs and outputs, which carry text: neither recorded nor connected
    /// (the inputs keep their start values).
    pub fn text_ports(&self) -> &[PortRef] {
        &self.text_ports
    }

    /// The columns of applied inputs (every native plant input, every summed FMU input).
    pub fn applied_inputs(&self) -> impl Iterator<Item = &Signal> {
        self.applied_inputs.iter().map(|&i| &self.signals[i])
    }

    /// The components, in declaration order.
    pub fn components(&self) -> &[ComponentInfo] {
        &self.components
    }

    /// The names of the stepping components, in stepping order.
    pub fn stepping_order(&self) -> &[String] {
        &self.unit_names
    }

    /// The components their hosts restored after a fault, with how often (`run.json`'s
    /// `recoveries`); empty when none was.
    pub fn recoveries(&self) -> Vec<(String, u32)> {
        self.units
            .iter()
            .map(|u| (u.name.clone(), u.component.recoveries()))
            .filter(|(_, n)| *n > 0)
            .collect()
    }

    /// Which component call the loop is in, for a watchdog on another thread (a call that
    /// does not return: an FMU that hangs).
    pub fn calls(&self) -> CallTracker {
        self.calls.clone()
    }

    /// Times every FMU's `fmi2DoStep` calls from now on (`true`; the totals restart at 0), or
    /// stops (`false`). Off, stepping does not read the clock.
    pub fn set_profiling(&mut self, on: bool) {
        self.profile = on.then(|| Profiling {
            do_step: vec![StepTime::default(); self.units.len()],
            recording: std::time::Duration::ZERO,
            clock_overhead: profile::clock_overhead(),
        });
    }

    /// What profiling measured, when it is on: the time spent in each FMU's `fmi2DoStep`, by
    /// name in stepping order (native plants are not timed), and in the observers.
    pub fn profile(&self) -> Option<Profile> {
        let p = self.profile.as_ref()?;
        let do_step: Vec<(String, StepTime)> = self
            .units
            .iter()
            .zip(&p.do_step)
            .filter(|(u, _)| !u.after_row)
            .map(|(u, t)| (u.name.clone(), *t))
            .collect();
        Some(Profile {
            do_step_total: do_step.iter().map(|(_, t)| t.total).sum(),
            do_step,
            recording: p.recording,
            clock_overhead: p.clock_overhead,
        })
    }

    /// Runs to the stop time, handing every row to the observers in order.
    pub fn run(&mut self, observers: &mut [&mut dyn Observer]) -> Result<Ended> {
        self.run_until(observers, &StopFlag::default())
    }

    /// Runs to the stop time or until `stop` is requested, whichever comes first. The
    /// observers get `start`, one `step` per row and, however the run ends, `finish`. An error
    /// (an FMU, the plant, an observer) ends the run; the rows before it were handed on.
    pub fn run_until(
        &mut self,
        observers: &mut [&mut dyn Observer],
        stop: &StopFlag,
    ) -> Result<Ended> {
        let result = match self.start(observers) {
            Ok(()) => self.step_to_end(observers, stop),
            Err(e) => Err(e),
        };
        self.close(observers, result)
    }

    /// The rest of a started run, to the stop time or until `stop` is requested, then
    /// [`Engine::close`]: the loop of [`Engine::run_until`] and of
    /// [`crate::session::Session::run`].
    pub fn run_started(
        &mut self,
        observers: &mut [&mut dyn Observer],
        stop: &StopFlag,
    ) -> Result<Ended> {
        let result = self.step_to_end(observers, stop);
        self.close(observers, result)
    }

    fn step_to_end(
        &mut self,
        observers: &mut [&mut dyn Observer],
        stop: &StopFlag,
    ) -> Result<Ended> {
        loop {
            let interrupted = stop.requested().filter(|_| self.k < self.steps);
            if self.k == self.steps || interrupted.is_some() {
                return self.end(observers, interrupted);
            }
            self.step(observers)?;
        }
    }

    /// Tells the observers how the run ended (`finish`, each once, also after a failure) and
    /// returns the run's result, or the first observer's error if the run itself succeeded.
    pub fn close(
        &mut self,
        observers: &mut [&mut dyn Observer],
        result: Result<Ended>,
    ) -> Result<Ended> {
        let outcome = Outcome::of(&result);
        let finished = self.notify(observers, &outcome);
        let end = result?;
        finished.map_err(|error| EngineError::Recording {
            at: String::new(),
            error,
        })?;
        Ok(end)
    }

    /// Calls every observer's `finish` with `outcome` (each once, all of them even when one
    /// fails); the first failure is returned.
    pub fn notify(
        &mut self,
        observers: &mut [&mut dyn Observer],
        outcome: &Outcome,
    ) -> std::result::Result<(), RecordingError> {
        self.phase = Phase::Ended;
        self.calls.idle();
        let mut finished = Ok(());
        for o in observers.iter_mut() {
            let r = o.finish(outcome);
            if finished.is_ok() {
                finished = r;
            }
        }
        finished
    }

    /// Hands the observers the bus layout (and the scene, to those that draw it). The same
    /// observers, in the same order, must then be given to every `step` and to `end`.
    pub fn start(&mut self, observers: &mut [&mut dyn Observer]) -> Result<()> {
        if self.phase != Phase::Ready {
            return Err(self.misuse("start", "the run has already started"));
        }
        self.phase = Phase::Running;
        let recording = |error| EngineError::Recording {
            at: String::new(),
            error,
        };
        for o in observers.iter_mut() {
            o.start(&self.signals).map_err(recording)?;
        }
        // The plant's poses, gathered before the step (the plant's state is then that of the
        // row: sensors and kinematics at t), only when an observer draws the scene.
        self.drawing = observers.iter().map(|o| o.wants_scene()).collect();
        self.scene_unit = self.scene_unit().filter(|_| self.drawing.contains(&true));
        self.pose = match self.scene_unit.and_then(|i| self.plant_of(i)) {
            Some(plant) => {
                let scene = plant.scene();
                for (o, _) in observers.iter_mut().zip(&self.drawing).filter(|(_, d)| **d) {
                    o.scene(&scene).map_err(recording)?;
                }
                Some(Pose {
                    qpos: vec![0.0; plant.qpos_len()],
                    bodies: vec![0.0; scene.bodies.len() * mujoco_plant::POSE_LEN],
                })
            }
            None => None,
        };
        Ok(())
    }

    fn misuse(&self, call: &str, why: &str) -> EngineError {
        EngineError::Invalid {
            context: format!("{call} at communication point {}", self.k),
            message: why.to_string(),
        }
    }

    /// One communication step from point k: the components step (Gauss–Seidel or Jacobi, each
    /// by its multiple), row k goes to the observers, the outputs of the step's end are
    /// published; the engine is then at point k + 1.
    pub fn step(&mut self, observers: &mut [&mut dyn Observer]) -> Result<()> {
        if self.phase != Phase::Running {
            return Err(self.misuse("step", "the run is not running (start it first)"));
        }
        if self.k >= self.steps {
            return Err(self.misuse("step", "the run is at its stop time: end it"));
        }
        let (k, n, clock) = (self.k, self.steps, self.clock);
        let t = self.begin_point();
        let mut ended = None;
        match self.algorithm {
            Algorithm::GaussSeidel => {
                for (i, u) in self.units.iter_mut().enumerate() {
                    if u.active(k) {
                        u.gather(&mut self.bus, t)
                            .map_err(at(|| format!("t = {t} s")))?;
                        let p = self.profile.as_mut().map(|p| &mut p.do_step[i]);
                        if let StepStatus::Terminated(end) = step_unit(u, &clock, k, n, p)? {
                            ended = Some((u.name.clone(), end));
                            break;
                        }
                        u.publish(Group::Feedthrough, &mut self.bus)
                            .map_err(at(|| format!("t = {t} s")))?;
                    }
                }
            }
            Algorithm::Jacobi => {
                for u in &mut self.units {
                    if u.active(k) {
                        u.gather(&mut self.bus, t)
                            .map_err(at(|| format!("t = {t} s")))?;
                    }
                }
                for (i, u) in self.units.iter_mut().enumerate() {
                    if u.active(k) {
                        let p = self.profile.as_mut().map(|p| &mut p.do_step[i]);
                        if let StepStatus::Terminated(end) = step_unit(u, &clock, k, n, p)? {
                            ended = Some((u.name.clone(), end));
                            break;
                        }
                    }
                }
            }
        }
        self.calls.idle();
        if let Some((component, end)) = ended {
            self.terminate_at(component, end, t);
            return Ok(());
        }
        self.record(observers, t)?;
        let jacobi = self.algorithm == Algorithm::Jacobi;
        let h = clock.span(k, 1);
        for u in &mut self.units {
            finish_step(u, &mut self.bus, (t, h), k, jacobi)?;
        }
        self.calls.idle();
        self.k += 1;
        Ok(())
    }

    /// A component ended the simulation: the current point becomes the stop time, so that
    /// the run ends there as at its stop time (its row recorded last, the components
    /// terminated), with the FMU's reason as its end.
    fn terminate_at(&mut self, component: String, end: fmi_import::Termination, time: f64) {
        self.steps = self.k;
        self.terminated = Some(FmuEnd {
            component,
            time,
            reason: end.reason,
            last_successful_time: end.last_successful_time,
        });
    }

    /// Whether a component ended the simulation (the run then stands at its new stop time).
    pub fn terminated(&self) -> Option<&FmuEnd> {
        self.terminated.as_ref()
    }

    /// Records the row of the current point as the last one (the stop time, or an earlier
    /// point when the run was interrupted) and terminates the components.
    pub fn end(
        &mut self,
        observers: &mut [&mut dyn Observer],
        interrupted: Option<i32>,
    ) -> Result<Ended> {
        if self.phase != Phase::Running {
            return Err(self.misuse("end", "the run is not running (start it first)"));
        }
        let t = self.begin_point();
        self.record(observers, t)?;
        self.phase = Phase::Ended;
        for u in &mut self.units {
            let name = &u.name;
            u.calls.enter(u.id, Call::Terminate);
            u.component
                .terminate()
                .map_err(at(|| format!("component '{name}'")))?;
        }
        self.calls.idle();
        Ok(match (interrupted, &self.terminated) {
            (Some(signal), _) => Ended::Interrupted { signal },
            (None, Some(end)) => Ended::Terminated(end.clone()),
            (None, None) => Ended::Finished,
        })
    }

    /// The bus as the row of the current point records it before anything steps: time and the
    /// sources at this point, the outputs as they stand. It is what [`Engine::end`] records as
    /// the last row; in the middle of a run, the row of a step also holds what the components
    /// with direct feedthrough publish in it.
    pub fn current_row(&mut self) -> &[f64] {
        self.begin_point();
        &self.bus
    }

    /// Sets the bus for communication point k: time, the sources, the plant's pose.
    fn begin_point(&mut self) -> f64 {
        let t = self.clock.at(self.k);
        self.calls.at(t);
        self.bus[0] = t;
        for (slot, w) in &self.sources {
            self.bus[*slot] = w.value(t);
        }
        if let Some(i) = self.scene_unit
            && let Some(plant) = self.units[i].component.plant()
            && let Some(p) = self.pose.as_mut()
        {
            plant.write_pose(&mut p.qpos, &mut p.bodies);
        }
        t
    }

    /// Hands row k to every observer (and the pose to those that draw).
    fn record(&mut self, observers: &mut [&mut dyn Observer], t: f64) -> Result<()> {
        let k = self.k;
        let recording = self.profile.is_some().then(std::time::Instant::now);
        let at = |error| EngineError::Recording {
            at: format!(" at t = {t} s"),
            error,
        };
        for (o, draws) in observers.iter_mut().zip(&self.drawing) {
            o.step(k, &self.bus).map_err(at)?;
            if let Some(p) = &self.pose
                && *draws
            {
                o.pose(k, p).map_err(at)?;
            }
        }
        if let (Some(started), Some(p)) = (recording, self.profile.as_mut()) {
            p.recording += started.elapsed();
        }
        Ok(())
    }

    /// The scene of the native plant observers draw, and its number of joint positions.
    pub fn scene(&self) -> Option<(mujoco_plant::Scene, usize)> {
        let plant = self.scene_unit().and_then(|i| self.plant_of(i))?;
        Some((plant.scene(), plant.qpos_len()))
    }

    /// The index of the first native plant among the units.
    fn scene_unit(&self) -> Option<usize> {
        self.units
            .iter()
            .position(|u| u.component.plant().is_some())
    }

    fn plant_of(&self, unit: usize) -> Option<&Plant> {
        self.units.get(unit).and_then(|u| u.component.plant())
    }
}

/// Steps a component that steps in its turn from t_k by its multiple of h (less at the end of
/// the run); one that steps after the row does so in [`finish_step`]. With `profile`, the step
/// is timed and added to it.
#[inline]
fn step_unit(
    u: &mut Unit,
    clock: &Clock,
    k: u64,
    n: u64,
    profile: Option<&mut StepTime>,
) -> Result<StepStatus> {
    if u.after_row {
        return Ok(StepStatus::Completed);
    }
    let t = clock.at(k);
    let context = || format!("t = {t} s");
    u.set_inputs().map_err(at(context))?;
    let m = u.multiple.min(n - k);
    let h = clock.span(k, m);
    match profile {
        None => u.do_step(t, h),
        Some(p) => {
            let started = std::time::Instant::now();
            let r = u.do_step(t, h);
            p.total += started.elapsed();
            p.calls += 1;
            r
        }
    }
    .map_err(at(context))
}

/// After the row of step k: components that step after the row step now and publish; the
/// outputs without feedthrough of the components whose step ends here are published (Jacobi:
/// all their outputs).
#[inline]
fn finish_step(
    u: &mut Unit,
    bus: &mut [f64],
    (t, h): (f64, f64),
    k: u64,
    jacobi: bool,
) -> Result<()> {
    if u.after_row {
        // Only native plants step after the row, and they never end the simulation: the row
        // at t is recorded already, so an end here could not be at t.
        if let StepStatus::Terminated(end) =
            u.do_step(t, h).map_err(at(|| plant::plant_context(t)))?
        {
            return Err(EngineError::Invalid {
                context: plant::plant_context(t),
                message: format!(
                    "'{}' steps after the row and cannot end the simulation ({})",
                    u.name, end.reason
                ),
            });
        }
        return u
            .publish(Group::Delayed, bus)
            .map_err(at(|| plant::plant_context(t)));
    }
    if u.ends(k) {
        let context = || format!("t = {t} s");
        if jacobi {
            u.publish(Group::Feedthrough, bus).map_err(at(context))?;
        }
        if u.has(Group::Delayed) {
            u.publish(Group::Delayed, bus).map_err(at(context))?;
        }
    }
    Ok(())
}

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

use std::collections::HashMap;
use std::path::PathBuf;
use std::sync::Arc;

use mujoco_plant::{Disturbance, Perturbation, Plant, PlantError};

use crate::interrupt::StopFlag;
use crate::observer::RecordingError;
pub use crate::observer::{Ended, Observer, Outcome, Pose, Recording};
use control_math::waveform::Waveform;
use fmi_import::model_description::VariableType;
use fmi_import::{Causality, FmiError, Fmu, Instance, ModelDescription};

use crate::system::model::{Algorithm, ComponentKind, Linear, ParameterValue, PortRef, System};
use crate::system::plant::{Load, PlantSection};
use crate::system::wiring::{
    self, Interface, PortInfo, PortKind, PortType, Role, WiringError, source_interface,
};

/// A named signal with its unit.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Signal {
    pub name: String,
    pub unit: String,
    pub description: String,
}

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
    #[error("recording{at}: {error}")]
    Recording { at: String, error: RecordingError },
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

/// How an input gets its value.
#[derive(Debug)]
enum Feed {
    Direct(usize),
    /// `0.0 + Σ terms`, then `+ Σ disturbances`, written to the column if it has one.
    Sum {
        terms: Vec<(usize, Option<Linear>)>,
        disturbances: Vec<Waveform>,
        column: Option<usize>,
    },
}

impl Feed {
    #[inline]
    fn value(&self, bus: &mut [f64], t: f64) -> f64 {
        match self {
            Feed::Direct(slot) => bus[*slot],
            Feed::Sum {
                terms,
                disturbances,
                column,
            } => {
                let mut u = terms.iter().fold(0.0, |acc, &(s, tr)| {
                    acc + match tr {
                        None => bus[s],
                        Some(l) => l.factor * bus[s] + l.offset,
                    }
                });
                u += disturbances.iter().map(|d| d.value(t)).sum::<f64>();
                if let Some(c) = column {
                    bus[*c] = u;
                }
                u
            }
        }
    }
}

/// Inputs or outputs of one FMI type of one FMU.
#[derive(Debug, Default)]
struct Values<T> {
    vrs: Vec<u32>,
    buffer: Vec<T>,
    /// Inputs: where each value comes from.
    feeds: Vec<Feed>,
    /// Outputs: the bus slot of each value.
    slots: Vec<usize>,
}

impl<T: Copy + Default> Values<T> {
    fn push_input(&mut self, vr: u32, feed: Feed) {
        self.vrs.push(vr);
        self.buffer.push(T::default());
        self.feeds.push(feed);
    }

    fn push_output(&mut self, vr: u32, slot: usize) {
        self.vrs.push(vr);
        self.buffer.push(T::default());
        self.slots.push(slot);
    }
}

/// The outputs of an FMU published at one moment.
#[derive(Debug, Default)]
struct Outputs {
    real: Values<f64>,
    integer: Values<i32>,
    boolean: Values<i32>,
}

impl Outputs {
    fn read(&mut self, instance: &mut Instance, bus: &mut [f64]) -> Result<(), FmiError> {
        if !self.real.vrs.is_empty() {
            instance.get_real(&self.real.vrs, &mut self.real.buffer)?;
            for (slot, v) in self.real.slots.iter().zip(&self.real.buffer) {
                bus[*slot] = *v;
            }
        }
        if !self.integer.vrs.is_empty() {
            instance.get_integer(&self.integer.vrs, &mut self.integer.buffer)?;
            for (slot, v) in self.integer.slots.iter().zip(&self.integer.buffer) {
                bus[*slot] = f64::from(*v);
            }
        }
        if !self.boolean.vrs.is_empty() {
            instance.get_boolean(&self.boolean.vrs, &mut self.boolean.buffer)?;
            for (slot, v) in self.boolean.slots.iter().zip(&self.boolean.buffer) {
                bus[*slot] = if *v != 0 { 1.0 } else { 0.0 };
            }
        }
        Ok(())
    }

    fn is_empty(&self) -> bool {
        self.real.vrs.is_empty() && self.integer.vrs.is_empty() && self.boolean.vrs.is_empty()
    }
}

struct FmuUnit {
    instance: Instance,
    multiple: u64,
    real_in: Values<f64>,
    integer_in: Values<i32>,
    boolean_in: Values<bool>,
    /// Outputs with direct feedthrough: published when the FMU has stepped.
    now: Outputs,
    /// Outputs without: published when its step ends (after the row).
    later: Outputs,
}

impl FmuUnit {
    fn gather(&mut self, bus: &mut [f64], t: f64) {
        for (b, f) in self.real_in.buffer.iter_mut().zip(&self.real_in.feeds) {
            *b = f.value(bus, t);
        }
        for (b, f) in self
            .integer_in
            .buffer
            .iter_mut()
            .zip(&self.integer_in.feeds)
        {
            *b = f.value(bus, t) as i32;
        }
        for (b, f) in self
            .boolean_in
            .buffer
            .iter_mut()
            .zip(&self.boolean_in.feeds)
        {
            *b = f.value(bus, t) != 0.0;
        }
    }

    fn set_inputs(&mut self) -> Result<(), FmiError> {
        if !self.real_in.vrs.is_empty() {
            self.instance
                .set_real(&self.real_in.vrs, &self.real_in.buffer)?;
        }
        if !self.integer_in.vrs.is_empty() {
            self.instance
                .set_integer(&self.integer_in.vrs, &self.integer_in.buffer)?;
        }
        if !self.boolean_in.vrs.is_empty() {
            self.instance
                .set_boolean(&self.boolean_in.vrs, &self.boolean_in.buffer)?;
        }
        Ok(())
    }
}

struct PlantUnit {
    plant: Plant,
    /// (plant input index, feed) for every input.
    inputs: Vec<(usize, Feed)>,
    output_slots: Vec<usize>,
}

impl PlantUnit {
    fn publish(&self, bus: &mut [f64]) {
        for (slot, v) in self.output_slots.iter().zip(self.plant.output_values()) {
            bus[*slot] = *v;
        }
    }
}

enum Unit {
    Fmu(Box<FmuUnit>),
    Plant(Box<PlantUnit>),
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

/// A system made ready to run: plants and FMUs loaded, connections resolved.
pub struct Engine {
    signals: Vec<Signal>,
    bus: Vec<f64>,
    sources: Vec<(usize, Waveform)>,
    /// The stepping components, in stepping order.
    units: Vec<Unit>,
    /// Their names (same order), for messages.
    unit_names: Vec<String>,
    algorithm: Algorithm,
    clock: Clock,
    step: f64,
    steps: u64,
    unconnected: Vec<PortRef>,
    applied_inputs: Vec<usize>,
    components: Vec<ComponentInfo>,
    /// `Some` when profiling ([`Engine::set_profiling`]).
    profile: Option<Profiling>,
    // FMUs after the instances (field order = drop order): instances are freed before their library.
    _fmus: Vec<Arc<Fmu>>,
}

impl std::fmt::Debug for Engine {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Engine")
            .field("signals", &self.signals.len())
            .field("steps", &self.steps)
            .finish_non_exhaustive()
    }
}

/// The interface of a loaded FMU: its Real, Integer and Boolean inputs and outputs, in
/// variable order, with their direct feedthrough.
pub fn fmu_interface(md: &ModelDescription) -> Interface {
    let ports = md
        .variables
        .iter()
        .filter_map(|v| {
            let kind = match v.causality {
                Causality::Input => PortKind::Input,
                Causality::Output => PortKind::Output,
                _ => return None,
            };
            let ty = match v.kind {
                VariableType::Real { .. } => PortType::Real,
                VariableType::Integer { .. } => PortType::Integer,
                VariableType::Boolean { .. } => PortType::Boolean,
                _ => return None,
            };
            Some(PortInfo {
                name: v.name.clone(),
                kind,
                ty,
                unit: v.unit().to_string(),
                description: v.description.clone(),
                depends_on: match kind {
                    PortKind::Output => md
                        .dependencies_of(&v.name)
                        .map(|d| d.into_iter().map(str::to_string).collect()),
                    PortKind::Input => None,
                },
            })
        })
        .collect();
    Interface {
        role: Role::Fmu,
        ports,
    }
}

/// The interface of a native plant: its sensors (no feedthrough) and actuators.
pub fn plant_interface(plant: &Plant) -> Interface {
    let mut ports: Vec<PortInfo> = plant
        .outputs()
        .iter()
        .map(|o| PortInfo {
            name: o.name.clone(),
            kind: PortKind::Output,
            ty: PortType::Real,
            unit: o.unit.clone(),
            description: o.description.clone(),
            depends_on: Some(Vec::new()),
        })
        .collect();
    ports.extend(plant.inputs().iter().map(|i| PortInfo {
        name: i.name.clone(),
        kind: PortKind::Input,
        ty: PortType::Real,
        unit: i.unit.clone(),
        description: i.description.clone(),
        depends_on: None,
    }));
    Interface {
        role: Role::NativePlant,
        ports,
    }
}

/// A component while it is being set up.
enum Loaded {
    Source,
    Fmu {
        fmu: Arc<Fmu>,
        instance: Instance,
        multiple: u32,
    },
    Plant(Box<Plant>),
}

impl Engine {
    /// Loads the plants and the FMUs, resolves the wiring, initialises the FMUs.
    pub fn from_system(system: &System, debug_logging: bool) -> Result<Self> {
        let exp = system.experiment;
        let h = exp.step;
        let mut loaded = Vec::new();
        let mut interfaces = Vec::new();
        let mut components = Vec::new();
        // One unpacked, loaded copy of each FMU file, instantiated as often as it is used
        // (as libcosim does): 100 copies of the same binary would each take their own share
        // of the instruction cache and TLB at every step. Not for an FMU that can be
        // instantiated only once per process: each of its instances gets its own copy.
        let mut shared: HashMap<PathBuf, Arc<Fmu>> = HashMap::new();
        for (i, c) in system.components.iter().enumerate() {
            match &c.kind {
                ComponentKind::Source(_) => {
                    interfaces.push(source_interface(&c.kind).unwrap_or(Interface {
                        role: Role::Source,
                        ports: Vec::new(),
                    }));
                    loaded.push(Loaded::Source);
                    components.push(ComponentInfo {
                        name: c.id.to_string(),
                        kind: "source",
                        path: None,
                        step_multiple: None,
                        substeps: None,
                    });
                }
                ComponentKind::NativePlant(section) => {
                    let plant = build_plant(section, h)?;
                    interfaces.push(plant_interface(&plant));
                    components.push(ComponentInfo {
                        name: c.id.to_string(),
                        kind: "plant",
                        path: Some(section.model.display().to_string()),
                        step_multiple: None,
                        substeps: Some(plant.substeps()),
                    });
                    loaded.push(Loaded::Plant(Box::new(plant)));
                }
                ComponentKind::Fmu {
                    path,
                    parameters,
                    step_multiple,
                } => {
                    let fmu = match shared.get(path) {
                        Some(fmu) => Arc::clone(fmu),
                        None => {
                            let fmu = Arc::new(
                                Fmu::load(path)
                                    .map_err(fmi(|| format!("component[{i}] '{}'", c.id)))?,
                            );
                            if !fmu.model_description().instantiate_once {
                                shared.insert(path.clone(), Arc::clone(&fmu));
                            }
                            fmu
                        }
                    };
                    let md = fmu.model_description().clone();
                    let ctx = || format!("component '{}'", c.id);
                    let mut instance = fmu
                        .instantiate(c.id.as_str(), debug_logging)
                        .map_err(fmi(ctx))?;
                    instance
                        .setup_experiment(exp.start, Some(exp.stop))
                        .map_err(fmi(ctx))?;
                    instance.enter_initialization_mode().map_err(fmi(ctx))?;
                    for (name, value) in parameters {
                        set_parameter(&mut instance, &md, name, *value).map_err(|message| {
                            EngineError::Invalid {
                                context: format!(
                                    "component '{}' ('{}'): parameters.{name} = {value}",
                                    c.id,
                                    path.display()
                                ),
                                message,
                            }
                        })?;
                    }
                    interfaces.push(fmu_interface(&md));
                    components.push(ComponentInfo {
                        name: c.id.to_string(),
                        kind: "fmu",
                        path: Some(path.display().to_string()),
                        step_multiple: Some(u64::from(*step_multiple)),
                        substeps: None,
                    });
                    loaded.push(Loaded::Fmu {
                        fmu,
                        instance,
                        multiple: (*step_multiple).max(1),
                    });
                }
            }
        }
        let wiring = wiring::resolve(system, &interfaces)?;

        let mut sources = Vec::new();
        for (c, comp) in system.components.iter().enumerate() {
            if let ComponentKind::Source(signals) = &comp.kind {
                for (&(p, slot), _) in wiring.components[c].outputs.iter().zip(signals) {
                    sources.push((slot, signals[p].signal));
                }
            }
        }
        let feed = |w: &wiring::InputWiring| match w.direct {
            Some(slot) => Feed::Direct(slot),
            None => Feed::Sum {
                terms: w.terms.iter().map(|t| (t.slot, t.transform)).collect(),
                disturbances: w.disturbances.clone(),
                column: w.column,
            },
        };
        let mut units: Vec<Option<Unit>> = Vec::new();
        let mut fmus = Vec::new();
        for (c, l) in loaded.into_iter().enumerate() {
            let cw = &wiring.components[c];
            let iface = &interfaces[c];
            match l {
                Loaded::Source => units.push(None),
                Loaded::Plant(plant) => {
                    let inputs = cw
                        .inputs
                        .iter()
                        .map(|w| {
                            let name = &iface.ports[w.port].name;
                            plant
                                .input_index(name)
                                .map(|index| (index, feed(w)))
                                .map_err(plant_err(|| format!("plant input '{name}'")))
                        })
                        .collect::<Result<Vec<_>>>()?;
                    units.push(Some(Unit::Plant(Box::new(PlantUnit {
                        plant: *plant,
                        inputs,
                        output_slots: cw.outputs.iter().map(|&(_, s)| s).collect(),
                    }))));
                }
                Loaded::Fmu {
                    fmu,
                    instance,
                    multiple,
                } => {
                    let md = fmu.model_description();
                    let vr = |name: &str| md.variable(name).map_or(0, |v| v.value_reference);
                    let mut unit = FmuUnit {
                        instance,
                        multiple: u64::from(multiple),
                        real_in: Values::default(),
                        integer_in: Values::default(),
                        boolean_in: Values::default(),
                        now: Outputs::default(),
                        later: Outputs::default(),
                    };
                    for w in &cw.inputs {
                        let port = &iface.ports[w.port];
                        let r = vr(&port.name);
                        match port.ty {
                            PortType::Real => unit.real_in.push_input(r, feed(w)),
                            PortType::Integer => unit.integer_in.push_input(r, feed(w)),
                            PortType::Boolean => unit.boolean_in.push_input(r, feed(w)),
                        }
                    }
                    for (&(p, slot), &ft) in cw.outputs.iter().zip(&cw.feedthrough) {
                        let port = &iface.ports[p];
                        let out = if ft { &mut unit.now } else { &mut unit.later };
                        let r = vr(&port.name);
                        match port.ty {
                            PortType::Real => out.real.push_output(r, slot),
                            PortType::Integer => out.integer.push_output(r, slot),
                            PortType::Boolean => out.boolean.push_output(r, slot),
                        }
                    }
                    units.push(Some(Unit::Fmu(Box::new(unit))));
                    fmus.push(fmu);
                }
            }
        }

        let applied_inputs = wiring
            .components
            .iter()
            .flat_map(|c| c.inputs.iter().filter_map(|w| w.column))
            .collect();
        let steps = ((exp.stop - exp.start) / h).round() as u64;
        let mut bus = vec![0.0; wiring.signals.len()];
        // Inputs at t = 0 are set during initialisation, as FMI 2.0 intends.
        bus[0] = exp.start;
        for (slot, w) in &sources {
            bus[*slot] = w.value(exp.start);
        }
        for u in units.iter().flatten() {
            if let Unit::Plant(p) = u {
                p.publish(&mut bus);
            }
        }
        match exp.algorithm {
            Algorithm::GaussSeidel => init_in_passes(&mut units, &mut bus, exp.start)?,
            Algorithm::Jacobi => init_like_libcosim(&mut units, &mut bus, exp.start)?,
        }

        let mut slots: Vec<Option<Unit>> = units;
        let mut ordered = Vec::new();
        let mut unit_names = Vec::new();
        for &c in &wiring.order {
            if let Some(u) = slots[c].take() {
                ordered.push(u);
                unit_names.push(system.components[c].id.to_string());
            }
        }
        Ok(Self {
            bus,
            signals: wiring.signals,
            sources,
            units: ordered,
            unit_names,
            algorithm: exp.algorithm,
            clock: Clock::new(exp.algorithm, exp.start, h),
            step: h,
            steps,
            unconnected: wiring.unconnected,
            applied_inputs,
            components,
            profile: None,
            _fmus: fmus,
        })
    }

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

    /// Inputs no connection feeds (FMU inputs keep their start values; native plant inputs
    /// are 0).
    pub fn unconnected(&self) -> &[PortRef] {
        &self.unconnected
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

    /// Times every FMU's `fmi2DoStep` calls from now on (`true`; the totals restart at 0), or
    /// stops (`false`). Off, stepping does not read the clock.
    pub fn set_profiling(&mut self, on: bool) {
        self.profile = on.then(|| Profiling {
            do_step: vec![StepTime::default(); self.units.len()],
            recording: std::time::Duration::ZERO,
            clock_overhead: clock_overhead(),
        });
    }

    /// What profiling measured, when it is on: the time spent in each FMU's `fmi2DoStep`, by
    /// name in stepping order (native plants are not timed), and in the observers.
    pub fn profile(&self) -> Option<Profile> {
        let p = self.profile.as_ref()?;
        let do_step: Vec<(String, StepTime)> = self
            .units
            .iter()
            .zip(&self.unit_names)
            .zip(&p.do_step)
            .filter(|((u, _), _)| matches!(u, Unit::Fmu(_)))
            .map(|((_, n), t)| (n.clone(), *t))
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
        let result = self.step_all(observers, stop);
        let outcome = match &result {
            Ok(end) => Outcome::from(*end),
            Err(e) => Outcome::Failed {
                error: e.to_string(),
            },
        };
        let mut finished = Ok(());
        for o in observers.iter_mut() {
            let r = o.finish(&outcome);
            if finished.is_ok() {
                finished = r;
            }
        }
        let end = result?;
        finished.map_err(|error| EngineError::Recording {
            at: String::new(),
            error,
        })?;
        Ok(end)
    }

    /// The scene of the native plant observers draw, and its number of joint positions.
    pub fn scene(&self) -> Option<(mujoco_plant::Scene, usize)> {
        self.scene_plant().map(|p| (p.scene(), p.qpos_len()))
    }

    /// The first native plant, whose scene observers may draw.
    fn scene_plant(&self) -> Option<&Plant> {
        self.scene_unit().and_then(|i| self.plant_of(i))
    }

    /// The index of the first native plant among the units.
    fn scene_unit(&self) -> Option<usize> {
        self.units.iter().position(|u| matches!(u, Unit::Plant(_)))
    }

    fn plant_of(&self, unit: usize) -> Option<&Plant> {
        match self.units.get(unit) {
            Some(Unit::Plant(p)) => Some(&p.plant),
            _ => None,
        }
    }

    fn step_all(&mut self, observers: &mut [&mut dyn Observer], stop: &StopFlag) -> Result<Ended> {
        let recording = |error| EngineError::Recording {
            at: String::new(),
            error,
        };
        for o in observers.iter_mut() {
            o.start(&self.signals).map_err(recording)?;
        }
        // The plant's poses, gathered before the step (the plant's state is then that of the
        // row: sensors and kinematics at t), only when an observer draws the scene.
        let drawing: Vec<bool> = observers.iter().map(|o| o.wants_scene()).collect();
        let scene_unit = self.scene_unit().filter(|_| drawing.contains(&true));
        let mut pose = match scene_unit.and_then(|i| self.plant_of(i)) {
            Some(plant) => {
                let scene = plant.scene();
                for (o, _) in observers.iter_mut().zip(&drawing).filter(|(_, d)| **d) {
                    o.scene(&scene).map_err(recording)?;
                }
                Some(Pose {
                    qpos: vec![0.0; plant.qpos_len()],
                    bodies: vec![0.0; scene.bodies.len() * mujoco_plant::POSE_LEN],
                })
            }
            None => None,
        };
        let clock = self.clock;
        let n = self.steps;
        let mut k = 0u64;
        let end = loop {
            let t = clock.at(k);
            self.bus[0] = t;
            for (slot, w) in &self.sources {
                self.bus[*slot] = w.value(t);
            }
            if let (Some(p), Some(plant)) =
                (pose.as_mut(), scene_unit.and_then(|i| self.plant_of(i)))
            {
                plant.write_pose(&mut p.qpos, &mut p.bodies);
            }
            let interrupted = stop.requested().filter(|_| k < n);
            let last = k == n || interrupted.is_some();
            if !last {
                match self.algorithm {
                    Algorithm::GaussSeidel => {
                        for (i, u) in self.units.iter_mut().enumerate() {
                            if active(u, k) {
                                gather(u, &mut self.bus, t);
                                let p = self.profile.as_mut().map(|p| &mut p.do_step[i]);
                                step_unit(u, &clock, k, n, p)?;
                                publish_now(u, &mut self.bus, t)?;
                            }
                        }
                    }
                    Algorithm::Jacobi => {
                        for u in &mut self.units {
                            if active(u, k) {
                                gather(u, &mut self.bus, t);
                            }
                        }
                        for (i, u) in self.units.iter_mut().enumerate() {
                            if active(u, k) {
                                let p = self.profile.as_mut().map(|p| &mut p.do_step[i]);
                                step_unit(u, &clock, k, n, p)?;
                            }
                        }
                    }
                }
            }
            let recording = self.profile.is_some().then(std::time::Instant::now);
            let at = |error| EngineError::Recording {
                at: format!(" at t = {t} s"),
                error,
            };
            for (o, draws) in observers.iter_mut().zip(&drawing) {
                o.step(k, &self.bus).map_err(at)?;
                if let Some(p) = &pose
                    && *draws
                {
                    o.pose(k, p).map_err(at)?;
                }
            }
            if let (Some(started), Some(p)) = (recording, self.profile.as_mut()) {
                p.recording += started.elapsed();
            }
            if last {
                break match interrupted {
                    Some(signal) => Ended::Interrupted { signal },
                    None => Ended::Finished,
                };
            }
            let jacobi = self.algorithm == Algorithm::Jacobi;
            for u in &mut self.units {
                finish_step(u, &mut self.bus, t, k, jacobi)?;
            }
            k += 1;
        };
        for (u, name) in self.units.iter_mut().zip(&self.unit_names) {
            if let Unit::Fmu(f) = u {
                f.instance
                    .terminate()
                    .map_err(fmi(|| format!("component '{name}'")))?;
            }
        }
        Ok(end)
    }
}

/// Gauss–Seidel's initialization: FMUs whose outputs all lack feedthrough (plant FMUs,
/// waveforms) first, their outputs published; then the others, in declaration order; then every
/// FMU's outputs are published.
fn init_in_passes(units: &mut [Option<Unit>], bus: &mut [f64], start: f64) -> Result<()> {
    // FMUs whose outputs all lack feedthrough (plant FMUs, waveforms) first, their outputs
    // published; then the others, in declaration order.
    for stateful_pass in [true, false] {
        for u in units.iter_mut().flatten() {
            let Unit::Fmu(f) = u else { continue };
            if f.now.is_empty() != stateful_pass {
                continue;
            }
            f.gather(bus, start);
            let name = f.instance.name().to_string();
            f.set_inputs()
                .map_err(fmi(|| format!("component '{name}'")))?;
            f.instance
                .exit_initialization_mode()
                .map_err(fmi(|| format!("component '{name}'")))?;
            if stateful_pass {
                f.later
                    .read(&mut f.instance, bus)
                    .map_err(fmi(|| format!("component '{name}'")))?;
            }
        }
    }
    for u in units.iter_mut().flatten() {
        if let Unit::Fmu(f) = u {
            let name = f.instance.name().to_string();
            f.now
                .read(&mut f.instance, bus)
                .and_then(|()| f.later.read(&mut f.instance, bus))
                .map_err(fmi(|| format!("component '{name}'")))?;
        }
    }

    Ok(())
}

/// libcosim's initialization (`fixed_step_algorithm::initialize`): in initialization mode, as
/// many iterations as there are FMUs; in each, every FMU first gets the inputs the previous
/// iteration transferred (none in the first: they keep their start values), then all outputs
/// are read onto the bus (a Jacobi iteration: every FMU sees the bus as the previous iteration
/// left it). Then every FMU leaves initialization mode and its outputs are published.
fn init_like_libcosim(units: &mut [Option<Unit>], bus: &mut [f64], start: f64) -> Result<()> {
    let read_all = |f: &mut FmuUnit, bus: &mut [f64]| {
        f.now
            .read(&mut f.instance, bus)
            .and_then(|()| f.later.read(&mut f.instance, bus))
    };
    let fmus = units
        .iter()
        .flatten()
        .filter(|u| matches!(u, Unit::Fmu(_)))
        .count();
    for iteration in 0..fmus {
        if iteration > 0 {
            for u in units.iter_mut().flatten() {
                if let Unit::Fmu(f) = u {
                    f.gather(bus, start);
                }
            }
        }
        for u in units.iter_mut().flatten() {
            if let Unit::Fmu(f) = u {
                let name = f.instance.name().to_string();
                if iteration > 0 {
                    f.set_inputs()
                        .map_err(fmi(|| format!("component '{name}' (initialization)")))?;
                }
                read_all(f, bus).map_err(fmi(|| format!("component '{name}' (initialization)")))?;
            }
        }
    }
    for u in units.iter_mut().flatten() {
        if let Unit::Fmu(f) = u {
            let name = f.instance.name().to_string();
            f.instance
                .exit_initialization_mode()
                .and_then(|()| read_all(f, bus))
                .map_err(fmi(|| format!("component '{name}'")))?;
        }
    }
    Ok(())
}

fn multiple(u: &Unit) -> u64 {
    match u {
        Unit::Fmu(f) => f.multiple,
        Unit::Plant(_) => 1,
    }
}

#[inline]
fn active(u: &Unit, k: u64) -> bool {
    let m = multiple(u);
    m == 1 || k.is_multiple_of(m)
}

#[inline]
fn gather(u: &mut Unit, bus: &mut [f64], t: f64) {
    match u {
        Unit::Fmu(f) => f.gather(bus, t),
        Unit::Plant(p) => {
            for (index, feed) in &p.inputs {
                let v = feed.value(bus, t);
                p.plant.set_input(*index, v);
            }
        }
    }
}

/// The communication points and steps. Gauss–Seidel: `t_k = start + k·h`, a step of m base
/// steps is `m·h`. Jacobi, as libcosim counts time: in integer nanoseconds, `t_k = (start_ns +
/// k·h_ns) / 1e9` and a step from `t_k` is `t_{k+m} − t_k` (its `to_double_time_point` and
/// `to_double_duration`), so that `t_k + h_k` is exactly `t_{k+1}`. For a step that is a whole
/// number of nanoseconds (`h_ns = round(h·1e9)`), these are libcosim's doubles bit for bit.
#[derive(Debug, Clone, Copy)]
struct Clock {
    start: f64,
    h: f64,
    /// Jacobi: (start, h) in nanoseconds.
    ns: Option<(i128, i128)>,
}

impl Clock {
    fn new(algorithm: Algorithm, start: f64, h: f64) -> Self {
        let ns = (algorithm == Algorithm::Jacobi)
            .then(|| ((start * 1e9).round() as i128, (h * 1e9).round() as i128));
        Self { start, h, ns }
    }

    #[inline]
    fn at(&self, k: u64) -> f64 {
        match self.ns {
            None => self.start + k as f64 * self.h,
            Some((start, h)) => (start + i128::from(k) * h) as f64 / 1e9,
        }
    }

    /// The step of `m` base steps from `t_k`.
    #[inline]
    fn span(&self, k: u64, m: u64) -> f64 {
        match self.ns {
            None if m == 1 => self.h,
            None => m as f64 * self.h,
            Some(_) => self.at(k + m) - self.at(k),
        }
    }
}

/// Steps an FMU from t_k by its multiple of h (less at the end of the run); a native plant
/// steps after the row ([`finish_step`]).
/// With `profile`, the `fmi2DoStep` call is timed and added to it.
#[inline]
fn step_unit(
    u: &mut Unit,
    clock: &Clock,
    k: u64,
    n: u64,
    profile: Option<&mut StepTime>,
) -> Result<()> {
    if let Unit::Fmu(f) = u {
        let t = clock.at(k);
        let at = || format!("t = {t} s");
        f.set_inputs().map_err(fmi(at))?;
        let m = f.multiple.min(n - k);
        let h = clock.span(k, m);
        match profile {
            None => f.instance.do_step_at(t, h),
            Some(p) => {
                let started = std::time::Instant::now();
                let r = f.instance.do_step_at(t, h);
                p.total += started.elapsed();
                p.calls += 1;
                r
            }
        }
        .map_err(fmi(at))?;
    }
    Ok(())
}

#[derive(Debug)]
struct Profiling {
    /// Per unit, in stepping order.
    do_step: Vec<StepTime>,
    recording: std::time::Duration,
    clock_overhead: std::time::Duration,
}

/// What timing nothing measures (the least of 1000 tries): each timed call includes about this.
fn clock_overhead() -> std::time::Duration {
    (0..1000)
        .map(|_| std::time::Instant::now().elapsed())
        .min()
        .unwrap_or_default()
}

/// Where a profiled run's time went ([`Engine::set_profiling`]).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Profile {
    /// Each FMU's `fmi2DoStep` calls, by name in stepping order.
    #[serde(serialize_with = "by_name")]
    pub do_step: Vec<(String, StepTime)>,
    /// Their sum: no master can step faster than this.
    #[serde(serialize_with = "as_secs", rename = "do_step_total_s")]
    pub do_step_total: std::time::Duration,
    /// Handing the rows to the observers (CSV, metrics, plot, telemetry, progress, pacing).
    #[serde(serialize_with = "as_secs", rename = "recording_s")]
    pub recording: std::time::Duration,
    /// What timing an empty interval measures: each timed `fmi2DoStep` call includes about
    /// this much of the clock's own cost (subtract `calls ×` it for cheap FMUs).
    #[serde(serialize_with = "as_secs", rename = "clock_overhead_s")]
    pub clock_overhead: std::time::Duration,
}

/// `[{"name", "total_s", "calls"}, …]`, in stepping order.
fn by_name<S: serde::Serializer>(v: &[(String, StepTime)], s: S) -> Result<S::Ok, S::Error> {
    #[derive(serde::Serialize)]
    struct Entry<'a> {
        name: &'a str,
        #[serde(flatten)]
        time: &'a StepTime,
    }
    s.collect_seq(v.iter().map(|(name, time)| Entry { name, time }))
}

/// The wall time spent in one component's `fmi2DoStep` calls.
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize)]
pub struct StepTime {
    #[serde(serialize_with = "as_secs", rename = "total_s")]
    pub total: std::time::Duration,
    pub calls: u64,
}

fn as_secs<S: serde::Serializer>(d: &std::time::Duration, s: S) -> Result<S::Ok, S::Error> {
    s.serialize_f64(d.as_secs_f64())
}

#[inline]
fn publish_now(u: &mut Unit, bus: &mut [f64], t: f64) -> Result<()> {
    if let Unit::Fmu(f) = u {
        f.now
            .read(&mut f.instance, bus)
            .map_err(fmi(|| format!("t = {t} s")))?;
    }
    Ok(())
}

/// After the row of step k: native plants step; outputs without feedthrough of the
/// components whose step ends here are published (Jacobi: all their outputs).
#[inline]
fn finish_step(u: &mut Unit, bus: &mut [f64], t: f64, k: u64, jacobi: bool) -> Result<()> {
    match u {
        Unit::Plant(p) => {
            p.plant
                .step()
                .map_err(plant_err(|| format!("plant step at t = {t} s")))?;
            p.publish(bus);
        }
        Unit::Fmu(f) => {
            if f.multiple == 1 || (k + 1).is_multiple_of(f.multiple) {
                if jacobi {
                    f.now
                        .read(&mut f.instance, bus)
                        .map_err(fmi(|| format!("t = {t} s")))?;
                }
                if !f.later.is_empty() {
                    f.later
                        .read(&mut f.instance, bus)
                        .map_err(fmi(|| format!("t = {t} s")))?;
                }
            }
        }
    }
    Ok(())
}

/// Loads the plant with the scenario's perturbations and loads.
fn build_plant(section: &PlantSection, h: f64) -> Result<Plant> {
    let model = || format!("plant '{}'", section.model.display());
    let mut builder = Plant::builder(&section.model).comm_step(h);
    for (body, factor) in &section.mass_scale {
        builder = builder.scale_body_mass(body, *factor);
    }
    for (actuator, factor) in &section.gain_scale {
        builder = builder.scale_actuator_gain(actuator, *factor);
    }
    for (joint, value) in &section.friction {
        builder = builder.joint_friction(joint, *value);
    }
    for (joint, value) in &section.armature {
        builder = builder.joint_armature(joint, *value);
    }
    for (input, steps) in &section.input_delay {
        builder = if input == "*" {
            builder.input_delay_all(*steps)
        } else {
            builder.input_delay(input, *steps)
        };
    }
    for m in &section.point_mass {
        builder = builder.add_point_mass(&m.body, m.mass, m.pos);
    }
    if !section.gravity {
        builder = builder.perturb(Perturbation::NoGravity);
    }
    for load in &section.load {
        builder = builder.disturbance(match load.clone() {
            Load::JointStep { joint, time, value } => Disturbance::joint_step(joint, time, value),
            Load::JointImpulse {
                joint,
                time,
                impulse,
            } => Disturbance::joint_impulse(joint, time, impulse),
            Load::BodyStep {
                body,
                time,
                force,
                torque,
            } => Disturbance::body_step(body, time, force, torque),
            Load::BodyImpulse {
                body,
                time,
                impulse,
                angular_impulse,
            } => Disturbance::body_impulse(body, time, impulse, angular_impulse),
        });
    }
    let mut plant = builder.build().map_err(plant_err(model))?;
    for (joint, q) in &section.initial_position {
        plant.set_joint_position(joint, *q).map_err(plant_err(|| {
            format!("{}: plant.initial_position.{joint}", model())
        }))?;
    }
    for (joint, v) in &section.initial_velocity {
        plant.set_joint_velocity(joint, *v).map_err(plant_err(|| {
            format!("{}: plant.initial_velocity.{joint}", model())
        }))?;
    }
    Ok(plant)
}

/// Sets a parameter's start value, checking that the FMU has a parameter of that name and a
/// type the value fits.
fn set_parameter(
    instance: &mut Instance,
    md: &ModelDescription,
    name: &str,
    value: ParameterValue,
) -> Result<(), String> {
    let var = md.parameter(name).map_err(|e| e.to_string())?;
    let vr = [var.value_reference];
    match (&var.kind, value) {
        (VariableType::Real { .. }, ParameterValue::Real(x)) => instance.set_real(&vr, &[x]),
        (VariableType::Real { .. }, ParameterValue::Integer(i)) => {
            instance.set_real(&vr, &[i as f64])
        }
        (VariableType::Integer { .. }, ParameterValue::Integer(i)) => {
            let i =
                i32::try_from(i).map_err(|_| format!("{i} does not fit a 32-bit FMI Integer"))?;
            instance.set_integer(&vr, &[i])
        }
        (VariableType::Boolean { .. }, ParameterValue::Bool(b)) => instance.set_boolean(&vr, &[b]),
        (kind, _) => {
            return Err(format!(
                "'{name}' is {}; write {}",
                type_name(kind),
                example(kind)
            ));
        }
    }
    .map_err(|e| e.to_string())
}

fn type_name(kind: &VariableType) -> &'static str {
    match kind {
        VariableType::Real { .. } => "a Real",
        VariableType::Integer { .. } => "an Integer",
        VariableType::Boolean { .. } => "a Boolean",
        VariableType::String { .. } => "a String (not settable from a scenario)",
        VariableType::Enumeration => "an Enumeration (not settable from a scenario)",
    }
}

fn example(kind: &VariableType) -> &'static str {
    match kind {
        VariableType::Real { .. } => "a number such as 1.5",
        VariableType::Integer { .. } => "a whole number such as 4",
        VariableType::Boolean { .. } => "true or false",
        _ => "another parameter",
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn crane(extra: &str) -> PlantSection {
        let model =
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../models/crane3d.xml");
        toml::from_str(&format!(
            "model = {:?}\n{extra}",
            model.display().to_string()
        ))
        .expect("a plant section")
    }

    #[test]
    fn plant_keys_switch_gravity_off_and_set_the_armature() {
        let nominal = build_plant(&crane(""), 0.01).expect("the nominal crane");
        let changed = build_plant(&crane("gravity = false\narmature = { x = 20.0 }"), 0.01)
            .expect("the changed crane");
        assert!(nominal.has_gravity() && !changed.has_gravity());
        // The x drive's calibrated armature is 14.451 kg: its diagonal entry of M grows by the
        // difference, and no other entry changes.
        let (a, b) = (nominal.mass_matrix(), changed.mass_matrix());
        let n = (a.len() as f64).sqrt() as usize;
        let grown: Vec<f64> = (0..n)
            .map(|i| b[i * n + i] - a[i * n + i])
            .filter(|d| d.abs() > 1e-12)
            .collect();
        assert_eq!(grown.len(), 1, "{grown:?}");
        assert!((grown[0] - (20.0 - 14.451)).abs() < 1e-9, "{grown:?}");
    }
}

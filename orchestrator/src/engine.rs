//! The co-simulation loop: references → controller FMUs → plant, at a fixed communication step.
//!
//! All signals live on one bus (a `Vec<f64>`), addressed by indices resolved once before the
//! loop, so the loop itself does no lookups and no allocation. Bus layout, which is also the CSV
//! column order and the telemetry frame layout:
//! `time`, `ref.<name>`…, `plant.<output>`…, `<controller>.<output>`…, `plant.<input>`….
//!
//! Order within a step k (t = k·h): references at t; plant outputs at t (end state of the
//! previous step); each controller gets its inputs, steps from t to t + h and its outputs are
//! read; plant inputs = sum of the controller outputs driving them + disturbances at t; the row
//! is recorded; the plant steps to t + h with those inputs held (zero-order hold). A controller
//! therefore acts on the measurement of the same instant, with no extra sample of delay.
//!
//! Recording is the observers' business ([`crate::observer`]): each row goes to every observer
//! as it is made and the engine keeps nothing, so memory does not grow with the run. A stop
//! request ([`StopFlag`]) is honoured at the next communication point, which is recorded as the
//! last row, like the row at the stop time (with the controller outputs of the step before).

use anyhow::{Context, Result, anyhow, bail};
use mujoco_plant::{Disturbance, Plant};

use crate::fmi::model_description::VariableType;
use crate::fmi::{Causality, Fmu, Instance, ModelDescription};
use crate::interrupt::StopFlag;
pub use crate::observer::{Ended, Observer, Outcome, Recording};
use crate::scenario::{Load, ParameterValue, PlantSection, Scenario, Waveform};

/// A named signal with its unit.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Signal {
    pub name: String,
    pub unit: String,
    pub description: String,
}

struct Controller {
    instance: Instance,
    input_vrs: Vec<u32>,
    input_sources: Vec<usize>,
    input_buffer: Vec<f64>,
    output_vrs: Vec<u32>,
    output_slots: Vec<usize>,
    output_buffer: Vec<f64>,
}

struct PlantInput {
    index: usize,
    slot: usize,
    sources: Vec<usize>,
    disturbances: Vec<Waveform>,
}

/// A scenario made ready to run: plant and FMUs loaded, connections resolved.
pub struct Engine {
    signals: Vec<Signal>,
    bus: Vec<f64>,
    references: Vec<(usize, Waveform)>,
    plant: Plant,
    plant_output_slots: Vec<usize>,
    plant_inputs: Vec<PlantInput>,
    controllers: Vec<Controller>,
    step: f64,
    steps: u64,
    // FMUs after the instances (field order = drop order): instances are freed before their library.
    _fmus: Vec<Fmu>,
}

impl std::fmt::Debug for Engine {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Engine")
            .field("signals", &self.signals.len())
            .field("steps", &self.steps)
            .finish_non_exhaustive()
    }
}

impl Engine {
    /// Loads the plant and the FMUs, instantiates and initialises the controllers.
    pub fn new(scenario: &Scenario, debug_logging: bool) -> Result<Self> {
        let h = scenario.run.step;
        let plant = build_plant(&scenario.plant, h)
            .with_context(|| format!("plant '{}'", scenario.plant.model.display()))?;

        let mut signals = vec![Signal {
            name: "time".into(),
            unit: "s".into(),
            description: "simulation time".into(),
        }];
        let add = |signals: &mut Vec<Signal>, s: Signal| -> Result<usize> {
            if signals.iter().any(|o| o.name == s.name) {
                bail!("two signals are named '{}'", s.name);
            }
            signals.push(s);
            Ok(signals.len() - 1)
        };

        let mut references = Vec::new();
        for r in &scenario.references {
            let slot = add(
                &mut signals,
                Signal {
                    name: format!("ref.{}", r.name),
                    unit: r.unit.clone(),
                    description: "reference".into(),
                },
            )?;
            references.push((slot, r.signal));
        }
        let mut plant_output_slots = Vec::new();
        for o in plant.outputs() {
            plant_output_slots.push(add(
                &mut signals,
                Signal {
                    name: format!("plant.{}", o.name),
                    unit: o.unit.clone(),
                    description: o.description.clone(),
                },
            )?);
        }

        let mut fmus = Vec::new();
        let mut controllers = Vec::new();
        let mut pending_inputs = Vec::new();
        for (i, c) in scenario.controllers.iter().enumerate() {
            let fmu = Fmu::load(&c.fmu).with_context(|| format!("controller[{i}] '{}'", c.name))?;
            let md = fmu.model_description().clone();
            let mut instance = fmu
                .instantiate(&c.name, debug_logging)
                .with_context(|| format!("controller '{}'", c.name))?;
            instance.setup_experiment(0.0, Some(scenario.run.stop_time))?;
            instance.enter_initialization_mode()?;
            for (name, value) in &c.parameters {
                set_parameter(&mut instance, &md, name, *value).with_context(|| {
                    format!(
                        "controller '{}' ('{}'): parameters.{name} = {value}",
                        c.name,
                        c.fmu.display()
                    )
                })?;
            }
            let mut output_vrs = Vec::new();
            let mut output_slots = Vec::new();
            for var in md.with_causality(Causality::Output).filter(|v| v.is_real()) {
                output_vrs.push(var.value_reference);
                output_slots.push(add(
                    &mut signals,
                    Signal {
                        name: format!("{}.{}", c.name, var.name),
                        unit: var.unit().to_string(),
                        description: var.description.clone(),
                    },
                )?);
            }
            for var_name in c.outputs.keys() {
                if !md
                    .with_causality(Causality::Output)
                    .any(|v| &v.name == var_name)
                {
                    bail!(
                        "controller '{}': outputs.{var_name}: '{}' has no output '{var_name}' (outputs: {})",
                        c.name,
                        c.fmu.display(),
                        md.with_causality(Causality::Output)
                            .map(|v| v.name.as_str())
                            .collect::<Vec<_>>()
                            .join(", ")
                    );
                }
            }
            let mut input_vrs = Vec::new();
            let mut input_names = Vec::new();
            for (var_name, source) in &c.inputs {
                let var = md.variable(var_name).filter(|v| v.causality == Causality::Input && v.is_real()).ok_or_else(|| {
                    anyhow!(
                        "controller '{}': inputs.{var_name}: '{}' has no Real input '{var_name}' (inputs: {})",
                        c.name,
                        c.fmu.display(),
                        md.with_causality(Causality::Input).map(|v| v.name.as_str()).collect::<Vec<_>>().join(", ")
                    )
                })?;
                input_vrs.push(var.value_reference);
                input_names.push((var_name.clone(), source.clone()));
            }
            pending_inputs.push(input_names);
            controllers.push(Controller {
                instance,
                input_buffer: vec![0.0; input_vrs.len()],
                input_vrs,
                input_sources: Vec::new(),
                output_buffer: vec![0.0; output_vrs.len()],
                output_vrs,
                output_slots,
            });
            fmus.push(fmu);
        }

        let mut plant_inputs = Vec::new();
        for p in plant.inputs() {
            let slot = add(
                &mut signals,
                Signal {
                    name: format!("plant.{}", p.name),
                    unit: p.unit.clone(),
                    description: p.description.clone(),
                },
            )?;
            let index = plant.input_index(&p.name)?;
            plant_inputs.push(PlantInput {
                index,
                slot,
                sources: Vec::new(),
                disturbances: Vec::new(),
            });
        }
        // `plant_inputs` holds every plant input in the plant's order, so its position is the
        // plant's input index.
        let plant_input_named = |target: &str, key: &str| -> Result<usize> {
            let name = target.trim_start_matches("plant.");
            plant
                .input_index(name)
                .with_context(|| format!("{key} = \"{target}\""))
        };
        for (i, c) in scenario.controllers.iter().enumerate() {
            let md = fmus[i].model_description();
            for (var_name, target) in &c.outputs {
                let p = plant_input_named(
                    target,
                    &format!("controller '{}': outputs.{var_name}", c.name),
                )?;
                let out_pos = md
                    .with_causality(Causality::Output)
                    .filter(|v| v.is_real())
                    .position(|v| &v.name == var_name)
                    .ok_or_else(|| {
                        anyhow!("controller '{}': output '{var_name}' is not Real", c.name)
                    })?;
                plant_inputs[p]
                    .sources
                    .push(controllers[i].output_slots[out_pos]);
            }
        }
        for (i, d) in scenario.disturbances.iter().enumerate() {
            let p = plant_input_named(&d.target, &format!("disturbance[{i}].target"))?;
            plant_inputs[p].disturbances.push(d.signal);
        }
        for (i, inputs) in pending_inputs.into_iter().enumerate() {
            for (var_name, source) in inputs {
                let slot = signals.iter().position(|s| s.name == source).ok_or_else(|| {
                    anyhow!(
                        "controller '{}': inputs.{var_name} = \"{source}\": no such signal (signals: {})",
                        scenario.controllers[i].name,
                        signals.iter().map(|s| s.name.as_str()).collect::<Vec<_>>().join(", ")
                    )
                })?;
                controllers[i].input_sources.push(slot);
            }
        }

        let steps = (scenario.run.stop_time / h).round() as u64;
        let mut engine = Self {
            bus: vec![0.0; signals.len()],
            signals,
            references,
            plant,
            plant_output_slots,
            plant_inputs,
            controllers,
            step: h,
            steps,
            _fmus: fmus,
        };
        // Inputs at t = 0 are set during initialisation, as FMI 2.0 intends.
        engine.sample_sources(0.0);
        for c in &mut engine.controllers {
            gather(&engine.bus, &c.input_sources, &mut c.input_buffer);
            c.instance.set_real(&c.input_vrs, &c.input_buffer)?;
            c.instance.exit_initialization_mode()?;
        }
        Ok(engine)
    }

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

    pub fn plant(&self) -> &Plant {
        &self.plant
    }

    fn sample_sources(&mut self, t: f64) {
        self.bus[0] = t;
        for (slot, w) in &self.references {
            self.bus[*slot] = w.value(t);
        }
        for (slot, v) in self
            .plant_output_slots
            .iter()
            .zip(self.plant.output_values())
        {
            self.bus[*slot] = *v;
        }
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
                error: format!("{e:#}"),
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
        finished.context("recording")?;
        Ok(end)
    }

    fn step_all(&mut self, observers: &mut [&mut dyn Observer], stop: &StopFlag) -> Result<Ended> {
        for o in observers.iter_mut() {
            o.start(&self.signals).context("recording")?;
        }
        let h = self.step;
        let mut k = 0u64;
        let end = loop {
            let t = k as f64 * h;
            self.sample_sources(t);
            let interrupted = stop.requested().filter(|_| k < self.steps);
            let last = k == self.steps || interrupted.is_some();
            if !last {
                for c in &mut self.controllers {
                    gather(&self.bus, &c.input_sources, &mut c.input_buffer);
                    c.instance
                        .set_real(&c.input_vrs, &c.input_buffer)
                        .with_context(|| format!("t = {t} s"))?;
                    c.instance
                        .do_step_at(t, h)
                        .with_context(|| format!("t = {t} s"))?;
                    c.instance
                        .get_real(&c.output_vrs, &mut c.output_buffer)
                        .with_context(|| format!("t = {t} s"))?;
                    for (slot, v) in c.output_slots.iter().zip(&c.output_buffer) {
                        self.bus[*slot] = *v;
                    }
                }
                for p in &self.plant_inputs {
                    let mut u = p.sources.iter().fold(0.0, |acc, &s| acc + self.bus[s]);
                    u += p.disturbances.iter().map(|d| d.value(t)).sum::<f64>();
                    self.bus[p.slot] = u;
                    self.plant.set_input(p.index, u);
                }
            }
            for o in observers.iter_mut() {
                o.step(k, &self.bus)
                    .with_context(|| format!("recording at t = {t} s"))?;
            }
            if last {
                break match interrupted {
                    Some(signal) => Ended::Interrupted { signal },
                    None => Ended::Finished,
                };
            }
            self.plant
                .step()
                .with_context(|| format!("plant step at t = {t} s"))?;
            k += 1;
        };
        for c in &mut self.controllers {
            c.instance.terminate()?;
        }
        Ok(end)
    }
}

/// Loads the plant with the scenario's perturbations and loads.
fn build_plant(section: &PlantSection, h: f64) -> Result<Plant> {
    let mut builder = Plant::builder(&section.model).comm_step(h);
    for (body, factor) in &section.mass_scale {
        builder = builder.scale_body_mass(body, *factor);
    }
    for (actuator, factor) in &section.gain_scale {
        builder = builder.scale_actuator_gain(actuator, *factor);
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
    let mut plant = builder.build()?;
    for (joint, q) in &section.initial_position {
        plant
            .set_joint_position(joint, *q)
            .with_context(|| format!("plant.initial_position.{joint}"))?;
    }
    for (joint, v) in &section.initial_velocity {
        plant
            .set_joint_velocity(joint, *v)
            .with_context(|| format!("plant.initial_velocity.{joint}"))?;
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
) -> Result<()> {
    let var = md
        .variable(name)
        .filter(|v| v.causality == Causality::Parameter)
        .ok_or_else(|| {
            anyhow!(
                "the FMU has no parameter '{name}' (its parameters: {})",
                md.with_causality(Causality::Parameter)
                    .map(|v| v.name.as_str())
                    .collect::<Vec<_>>()
                    .join(", ")
            )
        })?;
    let vr = [var.value_reference];
    match (&var.kind, value) {
        (VariableType::Real { .. }, ParameterValue::Real(x)) => instance.set_real(&vr, &[x])?,
        (VariableType::Real { .. }, ParameterValue::Integer(i)) => {
            instance.set_real(&vr, &[i as f64])?
        }
        (VariableType::Integer { .. }, ParameterValue::Integer(i)) => {
            let i =
                i32::try_from(i).map_err(|_| anyhow!("{i} does not fit a 32-bit FMI Integer"))?;
            instance.set_integer(&vr, &[i])?
        }
        (VariableType::Boolean { .. }, ParameterValue::Bool(b)) => {
            instance.set_boolean(&vr, &[b])?
        }
        (kind, _) => bail!("'{name}' is {}; write {}", type_name(kind), example(kind)),
    }
    Ok(())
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

fn gather(bus: &[f64], sources: &[usize], out: &mut [f64]) {
    for (o, &s) in out.iter_mut().zip(sources) {
        *o = bus[s];
    }
}

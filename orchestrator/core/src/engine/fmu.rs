//! An FMI 2.0 Co-Simulation instance as a [`Component`]: its bound ports as value references
//! grouped by type, so each step makes one `fmi2SetXxx`/`fmi2GetXxx` call per type and group.
//!
//! An Enumeration is an integer signal (FMI 2.0 reads and writes it with `fmi2Get/SetInteger`),
//! so it is an Integer port. String ports carry text, which the bus (numbers) cannot: they are
//! listed ([`fmu_text_ports`]) so that the run says it does not record them, and a connection
//! to or from one is refused naming it ([`text_connection`]).

use std::sync::Arc;

use fmi_import::model_description::VariableType;
use fmi_import::{Causality, FmiError, Fmu, Instance, ModelDescription, Variability};

use super::component::{Component, ComponentError, ComponentState, Group, StepStatus};
use crate::system::model::{ParameterValue, PortRef, Source, System};
use crate::system::wiring::{Interface, PortInfo, PortKind, PortType, Role};

/// The interface of a loaded FMU: its Real, Integer (and Enumeration) and Boolean inputs and
/// outputs, in variable order, with their direct feedthrough.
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
            let ty = port_type(&v.kind)?;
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

fn port_type(kind: &VariableType) -> Option<PortType> {
    match kind {
        VariableType::Real { .. } => Some(PortType::Real),
        VariableType::Integer { .. } | VariableType::Enumeration => Some(PortType::Integer),
        VariableType::Boolean { .. } => Some(PortType::Boolean),
        VariableType::String { .. } => None,
    }
}

/// The String inputs and outputs of an FMU, in variable order: not on the bus, so neither
/// recorded nor connectable.
pub fn fmu_text_ports(md: &ModelDescription) -> Vec<&str> {
    md.variables
        .iter()
        .filter(|v| matches!(v.causality, Causality::Input | Causality::Output))
        .filter(|v| matches!(v.kind, VariableType::String { .. }))
        .map(|v| v.name.as_str())
        .collect()
}

/// Why a connection (or a disturbance) to or from one of `component`'s String ports cannot
/// be, naming it; `None` when there is none. `text` is [`fmu_text_ports`] of its FMU.
pub(crate) fn text_connection(system: &System, component: &str, text: &[&str]) -> Option<String> {
    let is_text =
        |p: &PortRef| p.component.as_str() == component && text.contains(&p.variable.as_str());
    let ends = system.connections.iter().flat_map(|c| {
        let from = match &c.from {
            Source::Port(p) => Some(p),
            Source::Time => None,
        };
        from.into_iter().chain(Some(&c.to))
    });
    let disturbed = system.disturbances.iter().map(|d| &d.to);
    ends.chain(disturbed).find(|p| is_text(p)).map(|p| {
        format!(
            "'{p}' is a String port: it carries text, and connections carry numbers (Real, \
             Integer, Enumeration, Boolean), so it cannot be connected; remove that connection \
             (a String input keeps its start value, a String output is not recorded)"
        )
    })
}

/// Value references of one type, with the positions of their values in the binding order.
#[derive(Debug, Default)]
struct Typed<T> {
    vrs: Vec<u32>,
    at: Vec<usize>,
    buffer: Vec<T>,
}

impl<T: Copy + Default> Typed<T> {
    fn push(&mut self, vr: u32, at: usize) {
        self.vrs.push(vr);
        self.at.push(at);
        self.buffer.push(T::default());
    }
}

/// Ports of one direction (the inputs, or one output group), split by FMI type.
#[derive(Debug, Default)]
struct Ports {
    real: Typed<f64>,
    integer: Typed<i32>,
    /// Booleans as `fmi2GetBoolean` writes them; `flags` as `set_boolean` takes them (inputs),
    /// so no step allocates.
    boolean: Typed<i32>,
    flags: Vec<bool>,
}

impl Ports {
    fn new(md: &ModelDescription, ports: &[&PortInfo]) -> Self {
        let mut p = Ports::default();
        let vr = |name: &str| md.variable(name).map_or(0, |v| v.value_reference);
        for (at, port) in ports.iter().enumerate() {
            let r = vr(&port.name);
            match port.ty {
                PortType::Real => p.real.push(r, at),
                PortType::Integer => p.integer.push(r, at),
                PortType::Boolean => p.boolean.push(r, at),
            }
        }
        p.flags = vec![false; p.boolean.vrs.len()];
        p
    }

    fn set(&mut self, instance: &mut Instance, values: &[f64]) -> Result<(), FmiError> {
        if !self.real.vrs.is_empty() {
            for (b, &i) in self.real.buffer.iter_mut().zip(&self.real.at) {
                *b = values[i];
            }
            instance.set_real(&self.real.vrs, &self.real.buffer)?;
        }
        if !self.integer.vrs.is_empty() {
            for (b, &i) in self.integer.buffer.iter_mut().zip(&self.integer.at) {
                *b = values[i] as i32;
            }
            instance.set_integer(&self.integer.vrs, &self.integer.buffer)?;
        }
        if !self.boolean.vrs.is_empty() {
            for (b, &i) in self.flags.iter_mut().zip(&self.boolean.at) {
                *b = values[i] != 0.0;
            }
            instance.set_boolean(&self.boolean.vrs, &self.flags)?;
        }
        Ok(())
    }

    fn get(&mut self, instance: &mut Instance, out: &mut [f64]) -> Result<(), FmiError> {
        if !self.real.vrs.is_empty() {
            instance.get_real(&self.real.vrs, &mut self.real.buffer)?;
            for (&i, v) in self.real.at.iter().zip(&self.real.buffer) {
                out[i] = *v;
            }
        }
        if !self.integer.vrs.is_empty() {
            instance.get_integer(&self.integer.vrs, &mut self.integer.buffer)?;
            for (&i, v) in self.integer.at.iter().zip(&self.integer.buffer) {
                out[i] = f64::from(*v);
            }
        }
        if !self.boolean.vrs.is_empty() {
            instance.get_boolean(&self.boolean.vrs, &mut self.boolean.buffer)?;
            for (&i, v) in self.boolean.at.iter().zip(&self.boolean.buffer) {
                out[i] = if *v != 0 { 1.0 } else { 0.0 };
            }
        }
        Ok(())
    }
}

/// An FMU instance bound to the bus.
pub(crate) struct FmuComponent {
    instance: Instance,
    inputs: Ports,
    feedthrough: Ports,
    delayed: Ports,
    /// Kept so the library outlives the instance and variables can be looked up by name.
    fmu: Arc<Fmu>,
    /// Inputs fed by a connection: [`Component::set_variable`] refuses them.
    connected: Vec<String>,
}

impl FmuComponent {
    /// `inputs` are the connected inputs in binding order; `outputs` every output with its
    /// feedthrough flag.
    pub(crate) fn new(
        fmu: Arc<Fmu>,
        instance: Instance,
        inputs: &[&PortInfo],
        outputs: &[(&PortInfo, bool)],
    ) -> Self {
        let md = fmu.model_description();
        let group = |ft: bool| -> Vec<&PortInfo> {
            outputs
                .iter()
                .filter(|(_, f)| *f == ft)
                .map(|(p, _)| *p)
                .collect()
        };
        Self {
            inputs: Ports::new(md, inputs),
            feedthrough: Ports::new(md, &group(true)),
            delayed: Ports::new(md, &group(false)),
            connected: inputs.iter().map(|p| p.name.clone()).collect(),
            instance,
            fmu,
        }
    }

    fn variable(&self, name: &str) -> Result<&fmi_import::ScalarVariable, ComponentError> {
        self.fmu.model_description().variable(name).ok_or_else(|| {
            ComponentError::UnknownVariable(format!(
                "FMU '{}' has no variable '{name}'",
                self.fmu.path().display()
            ))
        })
    }
}

impl Component for FmuComponent {
    fn set_inputs(&mut self, values: &[f64]) -> Result<(), ComponentError> {
        Ok(self.inputs.set(&mut self.instance, values)?)
    }

    fn get_outputs(&mut self, group: Group, out: &mut [f64]) -> Result<(), ComponentError> {
        let ports = match group {
            Group::Feedthrough => &mut self.feedthrough,
            Group::Delayed => &mut self.delayed,
        };
        Ok(ports.get(&mut self.instance, out)?)
    }

    fn exit_initialization_mode(&mut self) -> Result<(), ComponentError> {
        Ok(self.instance.exit_initialization_mode()?)
    }

    fn do_step(&mut self, t: f64, h: f64) -> Result<StepStatus, ComponentError> {
        Ok(self.instance.do_step_at(t, h)?)
    }

    fn terminate(&mut self) -> Result<(), ComponentError> {
        Ok(self.instance.terminate()?)
    }

    fn into_fmu_instance(self: Box<Self>) -> Option<(Arc<Fmu>, Instance)> {
        Some((self.fmu, self.instance))
    }

    fn get_variable(&mut self, name: &str) -> Result<f64, ComponentError> {
        let v = self.variable(name)?;
        let vr = [v.value_reference];
        match &v.kind {
            VariableType::Real { .. } => {
                let mut x = [0.0];
                self.instance.get_real(&vr, &mut x)?;
                Ok(x[0])
            }
            VariableType::Integer { .. } | VariableType::Enumeration => {
                let mut x = [0];
                self.instance.get_integer(&vr, &mut x)?;
                Ok(f64::from(x[0]))
            }
            VariableType::Boolean { .. } => {
                let mut x = [0];
                self.instance.get_boolean(&vr, &mut x)?;
                Ok(if x[0] != 0 { 1.0 } else { 0.0 })
            }
            kind => Err(ComponentError::Unsupported(format!(
                "'{name}' is {}: only Real, Integer, Enumeration and Boolean variables have a \
                 value here",
                type_name(kind)
            ))),
        }
    }

    fn set_variable(&mut self, name: &str, value: f64) -> Result<(), ComponentError> {
        let v = self.variable(name)?.clone();
        let refuse = |why: &str| Err(ComponentError::Unsupported(format!("'{name}' {why}")));
        match v.causality {
            Causality::Input if self.connected.iter().any(|c| c == name) => {
                return refuse(
                    "is fed by a connection: override it (Session::override_input) instead",
                );
            }
            Causality::Input => {}
            Causality::Parameter if v.variability == Variability::Tunable => {}
            Causality::Parameter => {
                return refuse(
                    "is a fixed parameter: set it before the start, in the system's parameters",
                );
            }
            _ => return refuse("is neither an input nor a tunable parameter: it cannot be set"),
        }
        let value = match port_type(&v.kind) {
            Some(PortType::Real) => ParameterValue::Real(value),
            Some(PortType::Integer) => ParameterValue::Integer(value as i64),
            Some(PortType::Boolean) => ParameterValue::Bool(value != 0.0),
            None => return refuse("is not a Real, Integer, Enumeration or Boolean variable"),
        };
        set_parameter(&mut self.instance, &v, value).map_err(|e| match e {
            ParameterError::Fmi(e) => ComponentError::Fmi(e),
            e => ComponentError::Unsupported(e.to_string()),
        })
    }

    fn save_state(&mut self, serialize: bool) -> Result<ComponentState, ComponentError> {
        Ok(ComponentState::Fmu(self.instance.save_state(serialize)?))
    }

    fn restore_state(&mut self, state: &ComponentState) -> Result<(), ComponentError> {
        match state {
            ComponentState::Fmu(s) => Ok(self.instance.restore_state(s)?),
            ComponentState::Plant(_) => Err(ComponentError::Unsupported(format!(
                "instance '{}' is an FMU: the state given is a native plant's",
                self.instance.name()
            ))),
        }
    }
}

/// How to make an FMU instance the component the engine steps: its instance name, the
/// experiment, the parameters set in initialization mode, and its bound ports by name (the
/// connected inputs in binding order, every output with its direct feedthrough).
#[derive(Debug, Clone, Copy)]
pub struct FmuSetup<'a> {
    pub instance: &'a str,
    pub start: f64,
    pub stop: f64,
    pub debug_logging: bool,
    pub parameters: &'a [(String, ParameterValue)],
    pub inputs: &'a [String],
    pub outputs: &'a [(String, bool)],
}

/// The FMU instance bound to its ports, as the engine makes it in-process: instantiated, its
/// experiment set up, in initialization mode with its parameters set. A host process serves
/// this same component, so a hosted FMU computes what a local one does, bit for bit.
pub fn fmu_component(
    fmu: Arc<Fmu>,
    setup: &FmuSetup<'_>,
) -> Result<Box<dyn Component>, super::EngineError> {
    let instance = super::build::instantiate(&fmu, setup)?;
    let iface = fmu_interface(fmu.model_description());
    let port =
        |name: &str| {
            iface.ports.iter().find(|p| p.name == name).ok_or_else(|| {
                super::EngineError::UnknownName {
                    context: format!("component '{}'", setup.instance),
                    message: format!(
                        "FMU '{}' has no input or output '{name}'",
                        fmu.path().display()
                    ),
                }
            })
        };
    let inputs = setup
        .inputs
        .iter()
        .map(|n| port(n))
        .collect::<Result<Vec<_>, _>>()?;
    let outputs = setup
        .outputs
        .iter()
        .map(|(n, ft)| port(n).map(|p| (p, *ft)))
        .collect::<Result<Vec<_>, _>>()?;
    let component = FmuComponent::new(Arc::clone(&fmu), instance, &inputs, &outputs);
    Ok(Box::new(component))
}

/// Why a value could not be given to an FMU variable. The message is the one a scenario's
/// `parameters.<name> = <value>` error ends with.
#[derive(Debug, thiserror::Error)]
pub enum ParameterError {
    /// The FMU has no parameter of that name (the description's message, with the fix).
    #[error("{0}")]
    NoSuchParameter(String),
    #[error("{0} does not fit a 32-bit FMI Integer")]
    TooBig(i64),
    #[error("'{name}' is {kind}; write {example}")]
    WrongType {
        name: String,
        kind: &'static str,
        example: &'static str,
    },
    #[error(
        "'{0}' is a String parameter, and a scenario's parameters are numbers and booleans: \
         remove it from the parameters (the FMU's start value then holds)"
    )]
    Text(String),
    #[error("{0}")]
    Fmi(#[from] FmiError),
}

/// Sets a parameter's value by name, checking that the FMU has a parameter of that name and a
/// type the value fits.
pub(crate) fn set_parameter_by_name(
    instance: &mut Instance,
    md: &ModelDescription,
    name: &str,
    value: ParameterValue,
) -> Result<(), ParameterError> {
    let var = md
        .parameter(name)
        .map_err(|e| ParameterError::NoSuchParameter(e.to_string()))?
        .clone();
    set_parameter(instance, &var, value)
}

fn set_parameter(
    instance: &mut Instance,
    var: &fmi_import::ScalarVariable,
    value: ParameterValue,
) -> Result<(), ParameterError> {
    let vr = [var.value_reference];
    match (&var.kind, value) {
        (VariableType::Real { .. }, ParameterValue::Real(x)) => instance.set_real(&vr, &[x]),
        (VariableType::Real { .. }, ParameterValue::Integer(i)) => {
            instance.set_real(&vr, &[i as f64])
        }
        (VariableType::Integer { .. } | VariableType::Enumeration, ParameterValue::Integer(i)) => {
            let i = i32::try_from(i).map_err(|_| ParameterError::TooBig(i))?;
            instance.set_integer(&vr, &[i])
        }
        (VariableType::Boolean { .. }, ParameterValue::Bool(b)) => instance.set_boolean(&vr, &[b]),
        (VariableType::String { .. }, _) => return Err(ParameterError::Text(var.name.clone())),
        (kind, _) => {
            return Err(ParameterError::WrongType {
                name: var.name.clone(),
                kind: type_name(kind),
                example: example(kind),
            });
        }
    }
    .map_err(ParameterError::Fmi)
}

fn type_name(kind: &VariableType) -> &'static str {
    match kind {
        VariableType::Real { .. } => "a Real",
        VariableType::Integer { .. } => "an Integer",
        VariableType::Boolean { .. } => "a Boolean",
        VariableType::String { .. } => "a String",
        VariableType::Enumeration => "an Enumeration",
    }
}

fn example(kind: &VariableType) -> &'static str {
    match kind {
        VariableType::Real { .. } => "a number such as 1.5",
        VariableType::Integer { .. } => "a whole number such as 4",
        VariableType::Enumeration => "the item's value, a whole number such as 2",
        VariableType::Boolean { .. } => "true or false",
        _ => "another parameter",
    }
}

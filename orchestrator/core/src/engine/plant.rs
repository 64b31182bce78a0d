//! A native MuJoCo plant as a [`Component`]: its actuators are the inputs, its sensors the
//! outputs (no feedthrough: the state at the end of the step), built from the system's plant
//! section with its perturbations and loads.

use mujoco_plant::{Disturbance, Perturbation, Plant, PlantState};

use super::component::{Component, ComponentError, ComponentState, Group, StepStatus};
use super::plant_err;
use crate::system::plant::{Load, PlantSection};
use crate::system::wiring::{Interface, PortInfo, PortKind, PortType, Role};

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

/// A native plant bound to the bus: the plant input behind each connected input, the index of
/// each bound output among the plant's outputs.
pub(crate) struct PlantComponent {
    plant: Plant,
    inputs: Vec<usize>,
    outputs: Vec<usize>,
}

impl PlantComponent {
    pub(crate) fn new(plant: Plant, inputs: Vec<usize>, outputs: Vec<usize>) -> Self {
        Self {
            plant,
            inputs,
            outputs,
        }
    }

    fn unknown(&self, name: &str) -> ComponentError {
        ComponentError::UnknownVariable(format!(
            "the plant has no input or output '{name}' (inputs: {}; outputs: {})",
            names(self.plant.inputs()),
            names(self.plant.outputs())
        ))
    }
}

fn names(signals: &[mujoco_plant::SignalInfo]) -> String {
    signals
        .iter()
        .map(|s| s.name.as_str())
        .collect::<Vec<_>>()
        .join(", ")
}

impl Component for PlantComponent {
    fn has_initialization_mode(&self) -> bool {
        false
    }

    fn steps_after_row(&self) -> bool {
        true
    }

    fn set_inputs(&mut self, values: &[f64]) -> Result<(), ComponentError> {
        for (&index, &v) in self.inputs.iter().zip(values) {
            self.plant.set_input(index, v);
        }
        Ok(())
    }

    fn get_outputs(&mut self, group: Group, out: &mut [f64]) -> Result<(), ComponentError> {
        if group == Group::Delayed {
            let values = self.plant.output_values();
            for (o, &i) in out.iter_mut().zip(&self.outputs) {
                *o = values[i];
            }
        }
        Ok(())
    }

    /// The plant's communication step is fixed when it is built; `t` and `h` are the engine's.
    fn do_step(&mut self, _t: f64, _h: f64) -> Result<StepStatus, ComponentError> {
        self.plant.step()?;
        Ok(StepStatus::Completed)
    }

    fn get_variable(&mut self, name: &str) -> Result<f64, ComponentError> {
        if let Some(i) = self.plant.outputs().iter().position(|o| o.name == name) {
            return Ok(self.plant.output_values()[i]);
        }
        match self.plant.input_index(name) {
            Ok(i) => Ok(self.plant.input_values()[i]),
            Err(_) => Err(self.unknown(name)),
        }
    }

    fn set_variable(&mut self, name: &str, value: f64) -> Result<(), ComponentError> {
        let index = self
            .plant
            .input_index(name)
            .map_err(|_| self.unknown(name))?;
        if self.inputs.contains(&index) {
            return Err(ComponentError::Unsupported(format!(
                "'{name}' is a plant input the engine sets at every step: override it \
                 (Session::override_input) instead"
            )));
        }
        self.plant.set_input(index, value);
        Ok(())
    }

    fn save_state(&mut self, _serialize: bool) -> Result<ComponentState, ComponentError> {
        Ok(ComponentState::Plant(self.plant.save_state().to_f64s()))
    }

    fn restore_state(&mut self, state: &ComponentState) -> Result<(), ComponentError> {
        match state {
            ComponentState::Plant(v) => {
                let s = PlantState::from_f64s(v)?;
                Ok(self.plant.restore_state(&s)?)
            }
            ComponentState::Fmu(_) => Err(ComponentError::Unsupported(
                "the native plant cannot take an FMU's state".into(),
            )),
        }
    }

    fn plant(&self) -> Option<&Plant> {
        Some(&self.plant)
    }
}

/// The plant error of a step, with where it happened.
pub(crate) fn plant_context(t: f64) -> String {
    format!("plant step at t = {t} s")
}

/// Loads the plant with the scenario's perturbations and loads.
pub(crate) fn build_plant(section: &PlantSection, h: f64) -> Result<Plant, super::EngineError> {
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

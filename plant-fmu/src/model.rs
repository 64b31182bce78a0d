//! A plant FMU instance: the export layer's [`Model`] over a [`Plant`].
//!
//! `configure` builds the plant from the model file with the perturbation parameters (only the
//! non-neutral ones, so that the nominal FMU is the nominal plant, bit for bit), `initialize`
//! applies the initial joint positions and velocities, `step` holds the inputs for `h /
//! timestep` MuJoCo steps ([`Plant::step_substeps`]) and the outputs are the sensors at the end
//! of the step. Snapshots are [`PlantState`]s: MuJoCo's full integration state, the held inputs
//! and the delay pipelines.

use std::path::PathBuf;
use std::sync::{Arc, Mutex};

use fmi2_export::ModelError;
use fmi2_export::model::Model;
use mujoco_plant::{Disturbance, Perturbation, Plant, PlantError, PlantState};

use crate::layout::Layout;

/// MuJoCo's model compiler is not documented as thread-safe: instances built on several threads
/// at once take turns here (a `static` without heap, so unloading the library leaks nothing).
static COMPILE: Mutex<()> = Mutex::new(());

/// Builds `path` with `configure`, holding the compile lock.
pub fn build(
    path: &std::path::Path,
    configure: impl FnOnce(mujoco_plant::PlantBuilder) -> mujoco_plant::PlantBuilder,
) -> Result<Plant, PlantError> {
    // Warnings become fmi2Error with the reason, not a MUJOCO_LOG.TXT in the host's folder.
    mujoco_plant::keep_mujoco_log_out_of_the_working_directory();
    let _guard = COMPILE
        .lock()
        .unwrap_or_else(|poisoned| poisoned.into_inner());
    configure(Plant::builder(path)).build()
}

/// One instance of a plant FMU.
#[derive(Debug)]
pub struct PlantModel {
    path: PathBuf,
    layout: Arc<Layout>,
    plant: Option<Plant>,
    /// The parameter values `plant` was built with.
    built_with: Vec<f64>,
    /// Why the initial conditions could not be applied (MuJoCo rejected the state).
    initial_error: Option<PlantError>,
}

impl PlantModel {
    /// An unconfigured instance of the model at `path` with the variable `layout`.
    pub fn new(path: PathBuf, layout: Arc<Layout>) -> Self {
        PlantModel {
            path,
            layout,
            plant: None,
            built_with: Vec::new(),
            initial_error: None,
        }
    }

    fn plant(&mut self) -> Result<&mut Plant, ModelError> {
        self.plant
            .as_mut()
            .ok_or(ModelError::NotConfigured("the plant is not built yet"))
    }
}

impl Model for PlantModel {
    fn configure(&mut self, values: &mut [f64]) -> Result<(), ModelError> {
        // Every parameter is fixed, so they change only before initialization ends, when there is
        // no dynamic state to keep: a plant built with other values is simply built again.
        let l = &*self.layout;
        let parameters = &values[l.mass_scale(0)..];
        if self.plant.is_some() && self.built_with == parameters {
            return Ok(());
        }
        let plant = build(&self.path, |mut b| {
            for (i, body) in l.bodies.iter().enumerate() {
                let f = values[l.mass_scale(i)];
                if f != 1.0 {
                    b = b.scale_body_mass(body, f);
                }
            }
            for (i, act) in l.actuators.iter().enumerate() {
                let f = values[l.gain_scale(i)];
                if f != 1.0 {
                    b = b.scale_actuator_gain(act, f);
                }
                let d = values[l.input_delay(i)];
                if d != 0.0 {
                    b = b.input_delay(act, d as usize);
                }
            }
            for (i, j) in l.joints.iter().enumerate() {
                let f = values[l.friction(i)];
                if f != j.friction {
                    b = b.perturb(Perturbation::JointFriction {
                        joint: j.name.clone(),
                        value: f,
                    });
                }
            }
            for (i, j) in l.joints.iter().enumerate() {
                let load = values[l.load(i)];
                if load != 0.0 {
                    let at = values[l.load_time(i)];
                    b = b.disturbance(Disturbance::joint_step(j.name.clone(), at, load));
                }
            }
            if values[l.gravity()] == 0.0 {
                b = b.perturb(Perturbation::NoGravity);
            }
            b
        })
        .map_err(ModelError::physics)?;
        self.built_with = parameters.to_vec();
        self.plant = Some(plant);
        Ok(())
    }

    fn initialize(&mut self, values: &[f64]) {
        let layout = Arc::clone(&self.layout);
        let Some(plant) = self.plant.as_mut() else {
            return;
        };
        // Idempotent (called again whenever an input changes during initialization): a joint
        // already where its parameter puts it is left alone.
        let mut apply = || -> Result<(), mujoco_plant::PlantError> {
            for (i, j) in layout.joints.iter().enumerate() {
                let q = values[layout.initial_position(i)];
                if plant.joint_position(&j.name).ok() != Some(q) {
                    plant.set_joint_position(&j.name, q)?;
                }
                let v = values[layout.initial_velocity(i)];
                if v != 0.0 {
                    plant.set_joint_velocity(&j.name, v)?;
                }
            }
            Ok(())
        };
        self.initial_error = apply().err();
    }

    fn check_initial_state(&self) -> Result<(), ModelError> {
        self.initial_error
            .clone()
            .map_or(Ok(()), |e| Err(ModelError::physics(e)))
    }

    fn outputs(&self, values: &mut [f64]) {
        let first = self.layout.first_output();
        if let Some(plant) = &self.plant {
            values[first..first + self.layout.outputs].copy_from_slice(plant.output_values());
        }
    }

    fn step(&mut self, values: &[f64], h: f64) -> Result<(), ModelError> {
        let inputs = self.layout.inputs;
        let plant = self.plant()?;
        let n = plant.substeps_for(h).map_err(ModelError::physics)?;
        for (i, &u) in values[..inputs].iter().enumerate() {
            plant.set_input(i, u);
        }
        plant.step_substeps(n).map_err(ModelError::physics)
    }

    fn state(&self) -> Vec<f64> {
        self.plant
            .as_ref()
            .map(|p| p.save_state().to_f64s())
            .unwrap_or_default()
    }

    fn set_state(&mut self, state: &[f64]) -> Result<(), ModelError> {
        let state = PlantState::from_f64s(state).map_err(ModelError::physics)?;
        self.plant()?
            .restore_state(&state)
            .map_err(ModelError::physics)
    }
}

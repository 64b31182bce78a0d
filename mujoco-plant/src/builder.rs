//! Building a [`Plant`] from a model file: loading, communication step, metadata checks.

use std::path::{Path, PathBuf};

use mujoco_rs::prelude::MjData;

use crate::check::substeps_for;
use crate::disturbance::Disturbance;
use crate::error::PlantError;
use crate::perturb::{self, Perturbation};
use crate::plant::{Parts, Plant};
use crate::signals::{self, Custom};

impl Plant {
    /// Starts building a plant from the MJCF file at `path`.
    pub fn builder(path: impl AsRef<Path>) -> PlantBuilder {
        PlantBuilder::new(path.as_ref())
    }
}

/// Configures and builds a [`Plant`]. Obtained from [`Plant::builder`].
#[derive(Debug, Clone)]
pub struct PlantBuilder {
    path: PathBuf,
    comm_step: Option<f64>,
    perturbations: Vec<Perturbation>,
    delays: Vec<(Option<String>, usize)>,
    disturbances: Vec<Disturbance>,
}

impl PlantBuilder {
    pub(crate) fn new(path: &Path) -> Self {
        Self {
            path: path.to_owned(),
            comm_step: None,
            perturbations: Vec::new(),
            delays: Vec::new(),
            disturbances: Vec::new(),
        }
    }

    /// Applies a [`Perturbation`] to the model before simulation (the MJCF stays nominal).
    pub fn perturb(mut self, perturbation: Perturbation) -> Self {
        self.perturbations.push(perturbation);
        self
    }

    /// Multiplies the mass and inertia of `body` by `factor` (see
    /// [`Perturbation::ScaleBodyMass`]).
    pub fn scale_body_mass(self, body: &str, factor: f64) -> Self {
        self.perturb(Perturbation::ScaleBodyMass {
            body: body.to_owned(),
            factor,
        })
    }

    /// Attaches a point mass to `body` at `pos` in its frame (see
    /// [`Perturbation::AddPointMass`]).
    pub fn add_point_mass(self, body: &str, mass: f64, pos: [f64; 3]) -> Self {
        self.perturb(Perturbation::AddPointMass {
            body: body.to_owned(),
            mass,
            pos,
        })
    }

    /// Multiplies the gain of `actuator` by `factor` (see [`Perturbation::ScaleActuatorGain`]).
    pub fn scale_actuator_gain(self, actuator: &str, factor: f64) -> Self {
        self.perturb(Perturbation::ScaleActuatorGain {
            actuator: actuator.to_owned(),
            factor,
        })
    }

    /// Coulomb friction `value` on `joint` (see [`Perturbation::JointFriction`]).
    pub fn joint_friction(self, joint: &str, value: f64) -> Self {
        self.perturb(Perturbation::JointFriction {
            joint: joint.to_owned(),
            value,
        })
    }

    /// Sets the armature of `joint` (see [`Perturbation::JointArmature`]).
    pub fn joint_armature(self, joint: &str, value: f64) -> Self {
        self.perturb(Perturbation::JointArmature {
            joint: joint.to_owned(),
            value,
        })
    }

    /// Delays input `input` by `steps` communication steps (a transport delay of
    /// `steps * comm_step` seconds between the controller and the actuator).
    pub fn input_delay(mut self, input: &str, steps: usize) -> Self {
        self.delays.push((Some(input.to_owned()), steps));
        self
    }

    /// Delays every input by `steps` communication steps.
    pub fn input_delay_all(mut self, steps: usize) -> Self {
        self.delays.push((None, steps));
        self
    }

    /// Schedules a [`Disturbance`] (more can be added later with
    /// [`Plant::add_disturbance`]).
    pub fn disturbance(mut self, disturbance: Disturbance) -> Self {
        self.disturbances.push(disturbance);
        self
    }

    /// Sets the communication step `h` in seconds: each [`Plant::step`] advances the simulation
    /// by `h`, in `h / timestep` MuJoCo steps with the inputs held. Without this call the model's
    /// `plant:comm_step` custom numeric is used, or one timestep if it has none.
    /// [`build`](Self::build) fails if `h` is not an integer multiple of the model timestep.
    pub fn comm_step(mut self, h: f64) -> Self {
        self.comm_step = Some(h);
        self
    }

    /// Loads the model by path (so `<include>` and asset files resolve relative to it), reads the
    /// signal metadata and computes the initial outputs.
    ///
    /// # Errors
    /// [`PlantError::Load`] naming the path when MuJoCo cannot load it, [`PlantError::MissingUnit`]
    /// / [`PlantError::UnnamedSignal`] when the signal metadata is incomplete,
    /// [`PlantError::CommStep`] when the communication step does not fit the timestep.
    pub fn build(self) -> Result<Plant, PlantError> {
        let mut model = perturb::load(&self.path, &self.perturbations)?;
        perturb::apply(&self.path, &mut model, &self.perturbations)?;
        let custom = Custom::read(&model);
        let inputs = signals::inputs(&model, &custom, &self.path)?;
        let (outputs, output_adr) = signals::outputs(&model, &custom, &self.path)?;
        let timestep = model.opt().timestep;
        let requested = self
            .comm_step
            .or_else(|| custom.numeric("plant:comm_step"))
            .unwrap_or(timestep);
        let substeps = substeps_for(&self.path, requested, timestep)?;
        let mut delay_steps = vec![0; inputs.len()];
        for (input, steps) in &self.delays {
            match input {
                None => delay_steps.iter_mut().for_each(|d| *d = *steps),
                Some(name) => {
                    let i = signals::index_of(&inputs, name).ok_or_else(|| {
                        PlantError::UnknownInput {
                            name: name.clone(),
                            valid: signals::names(&inputs),
                        }
                    })?;
                    delay_steps[i] = *steps;
                }
            }
        }
        let disturbances = self
            .disturbances
            .iter()
            .map(|d| d.resolve(&self.path, &model))
            .collect::<Result<Vec<_>, _>>()?;
        let mut data = MjData::new(Box::new(model));
        perturb::finish(&mut data, &self.perturbations);
        Ok(Plant::assemble(Parts {
            path: self.path,
            data,
            inputs,
            outputs,
            output_adr,
            substeps,
            delay_steps,
            disturbances,
        }))
    }
}

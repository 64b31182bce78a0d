//! The variable table of a plant FMU, read from its model file through the plant API.
//!
//! Value references run in this order, each group in model order:
//! 1. inputs: one per actuator (`Plant::inputs`), with the model's names, units and descriptions;
//! 2. outputs: one per scalar sensor value (`Plant::outputs`), likewise;
//! 3. parameters, the plant API's perturbations under the names the scenario files use:
//!    - `mass_scale.<body>` (factor on mass and inertia, 1 = nominal),
//!    - `gain_scale.<actuator>` (factor on the actuator gain, 1 = nominal),
//!    - `input_delay.<actuator>` (Integer, whole communication steps, 0 = none),
//!    - `initial_position.<joint>` and `initial_velocity.<joint>` (hinge and slide joints; the
//!      model's `qpos0` and 0 by default),
//!    - `friction.<joint>` (Coulomb friction, the model's `frictionloss` by default),
//!    - `load.<joint>` and `load_time.<joint>` (a step load: the generalized force `load` acts on
//!      the joint from `load_time` on, as paper 001's load disturbance; 0 = none),
//!    - `gravity` (Boolean; false switches the model's gravity off).
//!
//! Every default is neutral: with the declared start values the FMU is the model file as it is,
//! and steps bit for bit like the native plant. All parameters are fixed (they change the
//! compiled model or the initial state, so only before `fmi2ExitInitializationMode`).

use fmi2_export::units;
use fmi2_export::variables::{Causality, Kind, Variability, Variable};
use mujoco_plant::{Plant, ScalarJoint};

/// Largest input delay a parameter accepts, in communication steps (the pipeline is memory).
pub const MAX_DELAY_STEPS: f64 = 1_000_000.0;

/// Where each group of variables sits in the value array.
#[derive(Debug, Clone, PartialEq)]
pub struct Layout {
    /// Number of inputs (actuators); their value references are `0..inputs`.
    pub inputs: usize,
    /// Number of outputs (sensor values), after the inputs.
    pub outputs: usize,
    /// Body names, for `mass_scale.*`.
    pub bodies: Vec<String>,
    /// Actuator (= input) names, for `gain_scale.*` and `input_delay.*`.
    pub actuators: Vec<String>,
    /// Hinge and slide joints, for `initial_*.*` and `friction.*`.
    pub joints: Vec<ScalarJoint>,
}

impl Layout {
    /// The layout of `plant` (built from the nominal model file).
    pub fn of(plant: &Plant) -> Self {
        Layout {
            inputs: plant.inputs().len(),
            outputs: plant.outputs().len(),
            bodies: plant.body_names(),
            actuators: plant.inputs().iter().map(|s| s.name.clone()).collect(),
            joints: plant.scalar_joints(),
        }
    }

    /// Value reference of the first output.
    pub fn first_output(&self) -> usize {
        self.inputs
    }

    /// Value reference of `mass_scale.<bodies[i]>`.
    pub fn mass_scale(&self, i: usize) -> usize {
        self.inputs + self.outputs + i
    }

    /// Value reference of `gain_scale.<actuators[i]>`.
    pub fn gain_scale(&self, i: usize) -> usize {
        self.mass_scale(self.bodies.len()) + i
    }

    /// Value reference of `input_delay.<actuators[i]>`.
    pub fn input_delay(&self, i: usize) -> usize {
        self.gain_scale(self.actuators.len()) + i
    }

    /// Value reference of `initial_position.<joints[i]>`.
    pub fn initial_position(&self, i: usize) -> usize {
        self.input_delay(self.actuators.len()) + i
    }

    /// Value reference of `initial_velocity.<joints[i]>`.
    pub fn initial_velocity(&self, i: usize) -> usize {
        self.initial_position(self.joints.len()) + i
    }

    /// Value reference of `friction.<joints[i]>`.
    pub fn friction(&self, i: usize) -> usize {
        self.initial_velocity(self.joints.len()) + i
    }

    /// Value reference of `load.<joints[i]>`.
    pub fn load(&self, i: usize) -> usize {
        self.friction(self.joints.len()) + i
    }

    /// Value reference of `load_time.<joints[i]>`.
    pub fn load_time(&self, i: usize) -> usize {
        self.load(self.joints.len()) + i
    }

    /// Value reference of `gravity`.
    pub fn gravity(&self) -> usize {
        self.load_time(self.joints.len())
    }

    /// Number of variables.
    pub fn len(&self) -> usize {
        self.gravity() + 1
    }

    /// Never true: every plant has the `gravity` parameter.
    pub fn is_empty(&self) -> bool {
        false
    }
}

/// A fixed parameter with a start value.
fn parameter(
    name: String,
    vr: usize,
    kind: Kind,
    start: f64,
    unit: Option<&str>,
    description: String,
) -> Variable {
    Variable::owned(
        name,
        vr as u32,
        kind,
        Causality::Parameter,
        Variability::Fixed,
        Some(start),
        unit.map(str::to_owned),
        description,
    )
}

/// A signal whose unit the export layer does not define (so no description can declare it).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error(
    "{model}: signal `{signal}` has unit `{unit}`, which fmi2-export does not define; \
     add it with its SI exponents to fmi2-export/src/units.rs"
)]
pub struct UnknownUnit {
    /// The model file.
    pub model: String,
    /// The signal's name.
    pub signal: String,
    /// Its unit.
    pub unit: String,
}

/// A unit the description can define, or the error that says where to add it.
fn known_unit(unit: &str, signal: &str, model: &str) -> Result<(), UnknownUnit> {
    if units::find(unit).is_some() {
        Ok(())
    } else {
        Err(UnknownUnit {
            model: model.to_owned(),
            signal: signal.to_owned(),
            unit: unit.to_owned(),
        })
    }
}

/// The variable table of `plant` (see the module documentation for the order). `model` names
/// the model file in error messages.
pub fn variables(
    plant: &Plant,
    layout: &Layout,
    model: &str,
) -> Result<Vec<Variable>, UnknownUnit> {
    let mut vars = Vec::with_capacity(layout.len());
    for (causality, signals) in [
        (Causality::Input, plant.inputs()),
        (Causality::Output, plant.outputs()),
    ] {
        for s in signals {
            known_unit(&s.unit, &s.name, model)?;
            let start = (causality == Causality::Input).then_some(0.0);
            vars.push(Variable::owned(
                s.name.clone(),
                vars.len() as u32,
                Kind::Real,
                causality,
                Variability::Continuous,
                start,
                Some(s.unit.clone()),
                s.description.clone(),
            ));
        }
    }
    for body in &layout.bodies {
        vars.push(parameter(
            format!("mass_scale.{body}"),
            vars.len(),
            Kind::Real,
            1.0,
            Some("1"),
            format!("Factor on the mass and inertia of body `{body}` (1 = as in the model; > 0)"),
        ));
    }
    for act in &layout.actuators {
        vars.push(parameter(
            format!("gain_scale.{act}"),
            vars.len(),
            Kind::Real,
            1.0,
            Some("1"),
            format!("Factor on the gain of actuator `{act}` (1 = as in the model)"),
        ));
    }
    for act in &layout.actuators {
        let mut v = parameter(
            format!("input_delay.{act}"),
            vars.len(),
            Kind::Integer,
            0.0,
            None,
            format!("Transport delay of input `{act}`, in communication steps (fmi2DoStep calls)"),
        );
        v.min = Some(0.0);
        v.max = Some(MAX_DELAY_STEPS);
        vars.push(v);
    }
    let position_unit = |j: &ScalarJoint| if j.slide { "m" } else { "rad" };
    for j in &layout.joints {
        vars.push(parameter(
            format!("initial_position.{}", j.name),
            vars.len(),
            Kind::Real,
            j.initial_position,
            Some(position_unit(j)),
            format!(
                "Initial position of joint `{}` (default: the model's)",
                j.name
            ),
        ));
    }
    for j in &layout.joints {
        vars.push(parameter(
            format!("initial_velocity.{}", j.name),
            vars.len(),
            Kind::Real,
            0.0,
            Some(if j.slide { "m/s" } else { "rad/s" }),
            format!("Initial velocity of joint `{}`", j.name),
        ));
    }
    let force_unit = |j: &ScalarJoint| if j.slide { "N" } else { "N*m" };
    for j in &layout.joints {
        let mut v = parameter(
            format!("friction.{}", j.name),
            vars.len(),
            Kind::Real,
            j.friction,
            Some(force_unit(j)),
            format!(
                "Coulomb friction on joint `{}` (MuJoCo frictionloss; default: the model's)",
                j.name
            ),
        );
        v.min = Some(0.0);
        vars.push(v);
    }
    for j in &layout.joints {
        vars.push(parameter(
            format!("load.{}", j.name),
            vars.len(),
            Kind::Real,
            0.0,
            Some(force_unit(j)),
            format!(
                "Step load on joint `{}`: a generalized force acting from load_time.{} on (0 = none)",
                j.name, j.name
            ),
        ));
    }
    for j in &layout.joints {
        let mut v = parameter(
            format!("load_time.{}", j.name),
            vars.len(),
            Kind::Real,
            0.0,
            Some("s"),
            format!("When the step load on joint `{}` starts", j.name),
        );
        v.min = Some(0.0);
        vars.push(v);
    }
    vars.push(parameter(
        "gravity".to_owned(),
        vars.len(),
        Kind::Boolean,
        1.0,
        None,
        "Gravity as in the model (false: switched off)".to_owned(),
    ));
    debug_assert_eq!(vars.len(), layout.len());
    Ok(vars)
}

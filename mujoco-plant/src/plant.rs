//! The plant: a MuJoCo model stepped at a communication step with named inputs and outputs.

use std::path::{Path, PathBuf};

use mujoco_rs::mujoco_c::{mjtIntegrator, mjtJoint, mjtStage, mjtWarning};
use mujoco_rs::prelude::MjtObjBase as mjtObj;
use mujoco_rs::prelude::{MjData, MjModel};

use crate::check::{self, finite};
use crate::delay::InputDelay;
use crate::disturbance::{self, Disturbance, Resolved};
use crate::error::PlantError;
use crate::names;
use crate::signals::{self, SignalInfo};

/// Number of MuJoCo warning kinds watched after every step.
const NWARNING: usize = mjtWarning::mjNWARNING as usize;

/// MuJoCo's names for the warning kinds, in `mjtWarning` order, for error messages.
const WARNING_NAMES: [&str; NWARNING] = [
    "mjWARN_INERTIA",
    "mjWARN_CONTACTFULL",
    "mjWARN_CNSTRFULL",
    "mjWARN_BADQPOS",
    "mjWARN_BADQVEL",
    "mjWARN_BADQACC",
    "mjWARN_BADCTRL",
];

/// A MuJoCo model behind named, unit-carrying inputs (actuators) and outputs (sensors).
///
/// One [`step`](Self::step) is one communication step: the inputs are held for
/// [`substeps`](Self::substeps) MuJoCo steps, after which the outputs describe the state at the
/// *end* of the step. (A bare `mj_step` leaves `sensordata` describing the state at the start of
/// the step, which would put a hidden one-step delay into every control loop.)
///
/// Inputs outside an actuator's `ctrlrange` are clamped by MuJoCo (the models set
/// `ctrllimited`), exactly as a saturating amplifier would; [`input_values`](Self::input_values)
/// still reports what was asked for.
///
/// A failed step (MuJoCo warning, NaN) leaves the plant failed: MuJoCo has already reset or
/// corrupted the state, so every later step returns the same error until
/// [`reset`](Self::reset).
#[derive(Debug)]
pub struct Plant {
    path: PathBuf,
    data: MjData<Box<MjModel>>,
    inputs: Vec<SignalInfo>,
    outputs: Vec<SignalInfo>,
    output_adr: Vec<usize>,
    output_values: Vec<f64>,
    input_values: Vec<f64>,
    /// What reaches the actuators this step (the inputs after the delay line).
    applied: Vec<f64>,
    delay: InputDelay,
    delay_steps: Vec<usize>,
    disturbances: Vec<Resolved>,
    substeps: usize,
    timestep: f64,
    /// The model allows `mj_step1` / `mj_step2` splitting (Euler or implicit integrator and no
    /// acceleration-stage sensor), so the end-of-step outputs cost no extra `mj_forward`.
    split: bool,
    /// Some sensor needs the acceleration stage, so the end-of-step refresh is a full
    /// `mj_forward`; otherwise `mj_step1` (positions and velocities) is enough.
    acc_sensor: bool,
    /// `mj_step1` has run on the current state: the next substep may start at `mj_step2`.
    primed: bool,
    warnings_seen: [i32; NWARNING],
    pending: Option<PlantError>,
    failed: Option<PlantError>,
}

impl Plant {
    pub(crate) fn assemble(parts: Parts) -> Self {
        let Parts {
            path,
            data,
            inputs,
            outputs,
            output_adr,
            substeps,
            delay_steps,
            disturbances,
        } = parts;
        let model = data.model();
        let integrator = model.opt().integrator;
        let splittable_integrator = integrator == mjtIntegrator::mjINT_EULER as i32
            || integrator == mjtIntegrator::mjINT_IMPLICIT as i32
            || integrator == mjtIntegrator::mjINT_IMPLICITFAST as i32;
        let acc_sensor = model.sensor_needstage().contains(&mjtStage::mjSTAGE_ACC);
        let timestep = model.opt().timestep;
        let nu = inputs.len();
        let nout = outputs.len();
        let mut plant = Self {
            path,
            data,
            inputs,
            outputs,
            output_adr,
            output_values: vec![0.0; nout],
            input_values: vec![0.0; nu],
            applied: vec![0.0; nu],
            delay: InputDelay::new(&delay_steps),
            delay_steps,
            disturbances,
            substeps,
            timestep,
            split: splittable_integrator && !acc_sensor,
            acc_sensor,
            primed: false,
            warnings_seen: [0; NWARNING],
            pending: None,
            failed: None,
        };
        plant.refresh();
        plant
    }

    /// The inputs (one per actuator, model order).
    pub fn inputs(&self) -> &[SignalInfo] {
        &self.inputs
    }

    /// The outputs (one per scalar sensor value, model order).
    pub fn outputs(&self) -> &[SignalInfo] {
        &self.outputs
    }

    /// Index of the input called `name`.
    ///
    /// # Errors
    /// [`PlantError::UnknownInput`] listing the valid names.
    pub fn input_index(&self, name: &str) -> Result<usize, PlantError> {
        signals::index_of(&self.inputs, name).ok_or_else(|| PlantError::UnknownInput {
            name: name.to_owned(),
            valid: signals::names(&self.inputs),
        })
    }

    /// Index of the output called `name`.
    ///
    /// # Errors
    /// [`PlantError::UnknownOutput`] listing the valid names.
    pub fn output_index(&self, name: &str) -> Result<usize, PlantError> {
        signals::index_of(&self.outputs, name).ok_or_else(|| PlantError::UnknownOutput {
            name: name.to_owned(),
            valid: signals::names(&self.outputs),
        })
    }

    /// Sets input `index` for the following steps (held until set again).
    ///
    /// This is infallible so the hot loop stays branch-free; a bad index or a non-finite value
    /// is reported by the next [`step`](Self::step). Use [`try_set_input`](Self::try_set_input)
    /// to get the index error at once.
    pub fn set_input(&mut self, index: usize, value: f64) {
        if let Err(e) = self.try_set_input(index, value) {
            self.pending.get_or_insert(e);
        }
    }

    /// Like [`set_input`](Self::set_input) but reports a bad index immediately.
    ///
    /// # Errors
    /// [`PlantError::InputIndex`] when `index >= inputs().len()`.
    pub fn try_set_input(&mut self, index: usize, value: f64) -> Result<(), PlantError> {
        let count = self.input_values.len();
        let slot = self
            .input_values
            .get_mut(index)
            .ok_or(PlantError::InputIndex { index, count })?;
        *slot = value;
        Ok(())
    }

    /// The input values as last set (before MuJoCo's ctrlrange clamping).
    pub fn input_values(&self) -> &[f64] {
        &self.input_values
    }

    /// Advances one communication step: `substeps()` MuJoCo steps with the inputs held, then
    /// brings the outputs to the end state.
    ///
    /// # Errors
    /// A bad index or non-finite value given to [`set_input`](Self::set_input), a MuJoCo
    /// warning during the step (instability: `mjWARN_BADQACC`, bad state, full contact
    /// buffers), or a non-finite state or output. After a simulation error the plant stays
    /// failed until [`reset`](Self::reset).
    pub fn step(&mut self) -> Result<(), PlantError> {
        self.step_substeps(self.substeps)
    }

    /// Advances one communication step of `substeps` MuJoCo steps instead of the configured
    /// [`substeps`](Self::substeps): what a master with a variable communication step needs
    /// (the plant FMUs). Everything else is as in [`step`](Self::step): the inputs are held, the
    /// input delay advances by one communication step, and the outputs describe the end of the
    /// step. With `substeps == self.substeps()` the two are the same computation, bit for bit.
    ///
    /// # Errors
    /// As [`step`](Self::step).
    pub fn step_substeps(&mut self, substeps: usize) -> Result<(), PlantError> {
        if let Some(e) = &self.failed {
            return Err(e.clone());
        }
        if let Some(e) = self.pending.take() {
            return Err(e);
        }
        self.check_inputs()?;
        self.delay.shift(&self.input_values, &mut self.applied);
        self.data.ctrl_mut().copy_from_slice(&self.applied);
        let result = self.advance(substeps);
        if let Err(e) = &result {
            self.failed = Some(e.clone());
        }
        result
    }

    fn advance(&mut self, substeps: usize) -> Result<(), PlantError> {
        for i in 0..substeps {
            if !self.disturbances.is_empty() {
                let t = self.data.time();
                disturbance::apply(&self.disturbances, &mut self.data, t, self.timestep);
            }
            // MuJoCo resets the data when it flags a state (time included): the failure is
            // reported at the time of the state it flagged, taken before the call.
            let t = self.data.time();
            if i == 0 && self.primed {
                self.data.step2();
            } else {
                self.data.step();
            }
            self.check_warnings(t)?;
        }
        self.primed = false;
        let t = self.data.time();
        self.refresh();
        self.check_warnings(t)?;
        self.check_finite()
    }

    /// Recomputes the derived quantities of the current state and copies the outputs.
    fn refresh(&mut self) {
        if self.acc_sensor {
            self.data.forward();
        } else {
            self.data.step1();
        }
        // After mj_step1 the next substep may start at mj_step2 (Euler / implicit only: RK4
        // has no split form).
        self.primed = self.split;
        let sensordata = self.data.sensordata();
        for (value, &adr) in self.output_values.iter_mut().zip(&self.output_adr) {
            *value = sensordata.get(adr).copied().unwrap_or(f64::NAN);
        }
    }

    fn check_inputs(&self) -> Result<(), PlantError> {
        match self.input_values.iter().position(|v| !v.is_finite()) {
            None => Ok(()),
            Some(i) => Err(PlantError::NonFiniteInput {
                name: self.inputs[i].name.clone(),
                value: self.input_values[i],
                time: self.time(),
            }),
        }
    }

    /// The first new MuJoCo warning as an error at simulation time `time`.
    fn check_warnings(&mut self, time: f64) -> Result<(), PlantError> {
        let warnings = self.data.warning();
        for (k, (seen, w)) in self.warnings_seen.iter_mut().zip(warnings).enumerate() {
            if w.number > *seen {
                *seen = w.number;
                return Err(PlantError::Simulation {
                    path: self.path.clone(),
                    time,
                    warning: WARNING_NAMES[k],
                    info: w.lastinfo,
                });
            }
        }
        Ok(())
    }

    fn check_finite(&self) -> Result<(), PlantError> {
        let diverged = |what: String| PlantError::Diverged {
            path: self.path.clone(),
            time: self.data.time(),
            what,
        };
        if let Some(i) = self.data.qpos().iter().position(|v| !v.is_finite()) {
            return Err(diverged(format!("qpos[{i}]")));
        }
        if let Some(i) = self.data.qvel().iter().position(|v| !v.is_finite()) {
            return Err(diverged(format!("qvel[{i}]")));
        }
        if let Some(i) = self.output_values.iter().position(|v| !v.is_finite()) {
            return Err(diverged(format!("output `{}`", self.outputs[i].name)));
        }
        Ok(())
    }

    /// The outputs at the end of the last step (or the initial state), in `outputs()` order.
    pub fn output_values(&self) -> &[f64] {
        &self.output_values
    }

    /// Simulation time in seconds.
    pub fn time(&self) -> f64 {
        self.data.time()
    }

    /// The communication step in seconds: `substeps() * timestep()`.
    pub fn comm_step(&self) -> f64 {
        self.substeps as f64 * self.timestep
    }

    /// MuJoCo steps per communication step.
    pub fn substeps(&self) -> usize {
        self.substeps
    }

    /// The number of MuJoCo steps in a communication step of `h` seconds.
    ///
    /// # Errors
    /// [`PlantError::CommStep`] naming both numbers when `h` is not a positive whole multiple
    /// of [`timestep`](Self::timestep).
    pub fn substeps_for(&self, h: f64) -> Result<usize, PlantError> {
        check::substeps_for(&self.path, h, self.timestep)
    }

    /// The named bodies (world excluded), in model order: the targets of
    /// [`Perturbation::ScaleBodyMass`](crate::Perturbation::ScaleBodyMass).
    pub fn body_names(&self) -> Vec<String> {
        let mut names = names::all(self.data.model(), mjtObj::mjOBJ_BODY);
        names.retain(|n| n != "world");
        names
    }

    /// The named hinge and slide joints, in model order, with their nominal initial position
    /// and Coulomb friction: the targets of initial conditions and
    /// [`Perturbation::JointFriction`](crate::Perturbation::JointFriction).
    pub fn scalar_joints(&self) -> Vec<ScalarJoint> {
        let model = self.data.model();
        (0..model.ffi().njnt.max(0) as usize)
            .filter_map(|id| {
                let t = model.jnt_type()[id];
                let slide = t == mjtJoint::mjJNT_SLIDE;
                if !(slide || t == mjtJoint::mjJNT_HINGE) {
                    return None;
                }
                let name = model.id_to_name(mjtObj::mjOBJ_JOINT, id)?;
                if name.is_empty() {
                    return None;
                }
                let qadr = model.jnt_qposadr()[id] as usize;
                let dadr = model.jnt_dofadr()[id] as usize;
                Some(ScalarJoint {
                    name: name.to_owned(),
                    slide,
                    initial_position: model.qpos0().get(qadr).copied().unwrap_or(0.0),
                    friction: model.dof_frictionloss().get(dadr).copied().unwrap_or(0.0),
                })
            })
            .collect()
    }

    /// Whether the model's gravity is not zero.
    pub fn has_gravity(&self) -> bool {
        self.data.model().opt().gravity.iter().any(|&g| g != 0.0)
    }

    /// The model's integration timestep in seconds.
    pub fn timestep(&self) -> f64 {
        self.timestep
    }

    /// The model file this plant was built from.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Returns to the model's initial state (time 0, inputs 0) and clears a failure.
    pub fn reset(&mut self) {
        self.data.reset();
        self.input_values.iter_mut().for_each(|v| *v = 0.0);
        self.applied.iter_mut().for_each(|v| *v = 0.0);
        self.delay.clear();
        self.warnings_seen = [0; NWARNING];
        self.pending = None;
        self.failed = None;
        self.refresh();
    }

    /// Schedules another [`Disturbance`].
    ///
    /// # Errors
    /// [`PlantError::UnknownObject`] when its joint or body does not exist,
    /// [`PlantError::InvalidParameter`] for a non-finite time or load.
    pub fn add_disturbance(&mut self, disturbance: &Disturbance) -> Result<(), PlantError> {
        let resolved = disturbance.resolve(&self.path, self.data.model())?;
        self.disturbances.push(resolved);
        Ok(())
    }

    /// Removes every scheduled disturbance (loads stop from the next step on).
    pub fn clear_disturbances(&mut self) {
        disturbance::apply(&self.disturbances, &mut self.data, f64::NEG_INFINITY, 1.0);
        self.disturbances.clear();
    }

    pub(crate) fn delay_line(&self) -> &InputDelay {
        &self.delay
    }

    pub(crate) fn restore_parts(
        &mut self,
        mujoco: &[f64],
        spec: u32,
        inputs: &[f64],
        delay: &InputDelay,
    ) -> Result<(), mujoco_rs::prelude::MjDataError> {
        self.data.set_state(mujoco, spec)?;
        self.input_values.copy_from_slice(inputs);
        self.delay = delay.clone();
        self.pending = None;
        self.failed = None;
        self.refresh();
        Ok(())
    }

    /// The joint-space inertia matrix M(q) at the current state, `nv x nv` row-major
    /// (`mj_fullM`): what a computed-torque controller calls A(q). Includes armature.
    pub fn mass_matrix(&self) -> Vec<f64> {
        let nv = self.data.model().ffi().nv.max(0) as usize;
        let mut m = vec![0.0; nv * nv];
        // full_m only fails on a wrong buffer length, which nv * nv is not.
        if self.data.full_m(&mut m).is_err() {
            m.iter_mut().for_each(|v| *v = f64::NAN);
        }
        m
    }

    /// MuJoCo's bias force `qfrc_bias` = C(q, q̇) q̇ + gravity term at the current state: the
    /// joint torques that hold the arm still against gravity and Coriolis/centrifugal effects
    /// (i.e. C q̇ − Q^g in paper 001's notation). Computed at the end of every step.
    pub fn bias_forces(&self) -> &[f64] {
        self.data.qfrc_bias()
    }

    /// The input delay of each input, in communication steps.
    pub fn input_delays(&self) -> &[usize] {
        &self.delay_steps
    }

    /// Sets the position of the scalar (hinge or slide) joint `joint` and recomputes the outputs,
    /// e.g. an initial swing angle or the initial arm configuration of a scenario. Velocities
    /// are left as they are.
    ///
    /// # Errors
    /// [`PlantError::UnknownObject`] when the model has no such hinge or slide joint,
    /// [`PlantError::InvalidParameter`] for a non-finite value, [`PlantError::Simulation`] /
    /// [`PlantError::Diverged`] when MuJoCo rejects the resulting state (the plant is then
    /// failed until [`reset`](Self::reset)).
    pub fn set_joint_position(&mut self, joint: &str, value: f64) -> Result<(), PlantError> {
        let adr = self.scalar_joint(joint)?.0;
        finite("joint position", value)?;
        self.data.qpos_mut()[adr] = value;
        self.refresh_checked()
    }

    /// Sets the velocity of the scalar joint `joint` and recomputes the outputs.
    ///
    /// # Errors
    /// As [`set_joint_position`](Self::set_joint_position).
    pub fn set_joint_velocity(&mut self, joint: &str, value: f64) -> Result<(), PlantError> {
        let adr = self.scalar_joint(joint)?.1;
        finite("joint velocity", value)?;
        self.data.qvel_mut()[adr] = value;
        self.refresh_checked()
    }

    /// [`refresh`](Self::refresh) after a change of the state, failing (and leaving the plant
    /// failed, as a failed step does) when MuJoCo rejects the new state: it flags and resets a
    /// huge velocity, for example, which must not pass as the initial state asked for.
    fn refresh_checked(&mut self) -> Result<(), PlantError> {
        let t = self.data.time();
        self.refresh();
        let result = self.check_warnings(t).and_then(|()| self.check_finite());
        if let Err(e) = &result {
            self.failed = Some(e.clone());
        }
        result
    }

    /// Position of the scalar joint `joint` at the current state.
    ///
    /// # Errors
    /// As [`set_joint_position`](Self::set_joint_position).
    pub fn joint_position(&self, joint: &str) -> Result<f64, PlantError> {
        let adr = self.scalar_joint(joint)?.0;
        Ok(self.data.qpos()[adr])
    }

    /// (qpos address, dof address) of a hinge or slide joint.
    pub(crate) fn scalar_joint(&self, joint: &str) -> Result<(usize, usize), PlantError> {
        let model = self.data.model();
        let found = names::id(model, mjtObj::mjOBJ_JOINT, joint).filter(|&id| {
            let t = model.jnt_type()[id];
            t == mjtJoint::mjJNT_HINGE || t == mjtJoint::mjJNT_SLIDE
        });
        match found {
            Some(id) => Ok((
                model.jnt_qposadr()[id] as usize,
                model.jnt_dofadr()[id] as usize,
            )),
            None => Err(PlantError::UnknownObject {
                path: self.path.clone(),
                kind: "hinge or slide joint",
                name: joint.to_owned(),
                valid: names::all(model, mjtObj::mjOBJ_JOINT),
            }),
        }
    }

    /// The underlying MuJoCo model, for analyses the plant API does not cover
    /// (read-only: changing it behind the plant's back would invalidate its bookkeeping).
    pub fn model(&self) -> &MjModel {
        self.data.model()
    }

    /// The underlying MuJoCo data (read-only), e.g. `qpos`, `qfrc_bias` after a step.
    pub fn data(&self) -> &MjData<Box<MjModel>> {
        &self.data
    }
}

/// A hinge or slide joint of the model, as [`Plant::scalar_joints`] lists it.
#[derive(Debug, Clone, PartialEq)]
pub struct ScalarJoint {
    /// The joint's name in the model.
    pub name: String,
    /// A slide joint (position in m) rather than a hinge (rad).
    pub slide: bool,
    /// The model's initial position (`qpos0`), m or rad.
    pub initial_position: f64,
    /// The model's Coulomb friction (`frictionloss`), N or N·m.
    pub friction: f64,
}

/// Everything [`PlantBuilder::build`](crate::PlantBuilder::build) hands over.
pub(crate) struct Parts {
    pub(crate) path: PathBuf,
    pub(crate) data: MjData<Box<MjModel>>,
    pub(crate) inputs: Vec<SignalInfo>,
    pub(crate) outputs: Vec<SignalInfo>,
    pub(crate) output_adr: Vec<usize>,
    pub(crate) substeps: usize,
    pub(crate) delay_steps: Vec<usize>,
    pub(crate) disturbances: Vec<Resolved>,
}

//! [`Instance`]: an FMI 2.0 or an FMI 3.0 instance behind one set of methods, so the engine
//! drives every FMU the same way and an FMI 3 FMU mixes with FMI 2 ones in one system. The
//! model description's `fmiVersion` decides which one [`crate::Fmu::instantiate`] makes.

use crate::FmiError;
use crate::fmi3::Instance3;
use crate::instance::Instance2;
use crate::state::SavedState;
use crate::step::StepStatus;

/// One instance of an FMU of either version.
#[derive(Debug)]
pub enum Instance {
    Fmi2(Instance2),
    Fmi3(Instance3),
}

/// Calls the same method on either version.
macro_rules! both {
    ($self:ident, $i:ident => $call:expr) => {
        match $self {
            Instance::Fmi2($i) => $call,
            Instance::Fmi3($i) => $call,
        }
    };
}

impl Instance {
    pub fn name(&self) -> &str {
        both!(self, i => i.name())
    }

    pub fn setup_experiment(&mut self, start: f64, stop: Option<f64>) -> Result<(), FmiError> {
        both!(self, i => i.setup_experiment(start, stop))
    }

    pub fn enter_initialization_mode(&mut self) -> Result<(), FmiError> {
        both!(self, i => i.enter_initialization_mode())
    }

    pub fn exit_initialization_mode(&mut self) -> Result<(), FmiError> {
        both!(self, i => i.exit_initialization_mode())
    }

    pub fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Result<(), FmiError> {
        both!(self, i => i.set_real(vrs, values))
    }

    pub fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> Result<(), FmiError> {
        both!(self, i => i.set_integer(vrs, values))
    }

    pub fn set_boolean(&mut self, vrs: &[u32], values: &[bool]) -> Result<(), FmiError> {
        both!(self, i => i.set_boolean(vrs, values))
    }

    pub fn get_real(&mut self, vrs: &[u32], values: &mut [f64]) -> Result<(), FmiError> {
        both!(self, i => i.get_real(vrs, values))
    }

    pub fn get_integer(&mut self, vrs: &[u32], values: &mut [i32]) -> Result<(), FmiError> {
        both!(self, i => i.get_integer(vrs, values))
    }

    pub fn get_boolean(&mut self, vrs: &[u32], values: &mut [i32]) -> Result<(), FmiError> {
        both!(self, i => i.get_boolean(vrs, values))
    }

    /// A step from `current_point` by `h`: completed, or the FMU ended the simulation.
    pub fn do_step_at(&mut self, current_point: f64, h: f64) -> Result<StepStatus, FmiError> {
        both!(self, i => i.do_step_at(current_point, h))
    }

    pub fn terminate(&mut self) -> Result<(), FmiError> {
        both!(self, i => i.terminate())
    }

    pub fn save_state(&mut self, serialize: bool) -> Result<SavedState, FmiError> {
        both!(self, i => i.save_state(serialize))
    }

    pub fn restore_state(&mut self, saved: &SavedState) -> Result<(), FmiError> {
        both!(self, i => i.restore_state(saved))
    }
}

//! Summing junction `y = ka·a + kb·b`: a disturbance added onto a signal (a `waveform` FMU's
//! output onto a controller's command, say) in masters that connect one output to one input.
//!
//! Stateless, with direct feedthrough from both inputs. Dimensionless (`1`) throughout: FMI 2.0
//! fixes a variable's unit in the description, so the unit cannot be a parameter.

use std::borrow::Cow;
use std::sync::OnceLock;

use fmi2_export::ModelError;

use crate::controller::{Controller, ControllerInfo, Factory, GENERATION_TOOL};
use crate::variables::Variable;

/// Value reference of the input `a`.
pub const A: usize = 0;
/// Value reference of the input `b`.
pub const B: usize = 1;
/// Value reference of the output `y`.
pub const Y: usize = 2;
const KA: usize = 3;
const KB: usize = 4;

/// The interface; position = value reference.
pub static VARIABLES: [Variable; 5] = [
    Variable::input("a", A as u32, "1", "First summand"),
    Variable::input("b", B as u32, "1", "Second summand"),
    Variable::output("y", Y as u32, "1", "Sum y = ka*a + kb*b"),
    Variable::tunable("ka", KA as u32, 1.0, "1", "Gain of a"),
    Variable::tunable("kb", KB as u32, 1.0, "1", "Gain of b (-1: the difference a - b)"),
];

/// Registry entry.
pub static INFO: ControllerInfo = ControllerInfo {
    model_identifier: Cow::Borrowed("sum"),
    description: Cow::Borrowed("Summing junction y = ka*a + kb*b (a disturbance onto a signal)"),
    generation_tool: GENERATION_TOOL,
    variables: Cow::Borrowed(&VARIABLES),
    feedthrough: &[&[A as u32, B as u32]],
    default_step: 0.01,
    default_stop: 10.0,
    variable_step: true,
    new: Factory::Fn(|| Box::new(Sum::default())),
    guid_cache: OnceLock::new(),
    token_cache: OnceLock::new(),
    fixed_internal_step: None,
};

/// Run-time state: only the gains.
#[derive(Debug, Default, Clone)]
pub struct Sum {
    ka: f64,
    kb: f64,
}

impl Controller for Sum {
    fn configure(&mut self, v: &mut [f64]) -> Result<(), ModelError> {
        self.ka = v[KA];
        self.kb = v[KB];
        Ok(())
    }

    fn initialize(&mut self, _v: &[f64]) {}

    fn outputs(&self, v: &mut [f64]) {
        v[Y] = self.ka * v[A] + self.kb * v[B];
    }

    fn step(&mut self, _v: &[f64], _h: f64) -> Result<(), ModelError> {
        Ok(())
    }

    fn state(&self) -> Vec<f64> {
        Vec::new()
    }

    fn set_state(&mut self, s: &[f64]) -> Result<(), ModelError> {
        fmi2_export::model::restore_no_state("the sum", s)
    }
}

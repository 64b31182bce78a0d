//! Signal source: the orchestrator's scenario waveforms (constant, step, pulse, sine, ramp) as an
//! FMU without inputs, so that a system exported to another master (SSP, libcosim, FMPy) has its
//! references and disturbances.
//!
//! The output is [`control_math::waveform::Waveform::value`], the function the orchestrator's
//! scenarios evaluate, so the signal is the same bit for bit at the same time. The time is the
//! instance's: the start time after `fmi2ExitInitializationMode`, `t + h` after
//! `fmi2DoStep(t, h)` with the master's `currentCommunicationPoint` t (the export layer's clock,
//! handed over by [`Controller::set_time`]). A master that passes `t = k·h` therefore gets
//! `value(k·h + h)` after step k, which is `value((k + 1)·h)` whenever that sum rounds to the
//! product (not always in floating point; it only matters at an instant where the waveform
//! jumps).
//!
//! `y` is declared dimensionless (`1`): FMI 2.0 fixes a variable's unit in the description, so
//! the unit of the signal cannot be a parameter.

use std::borrow::Cow;
use std::sync::OnceLock;

use control_math::waveform::Waveform;
use fmi2_export::ModelError;

use crate::controller::{Controller, ControllerInfo, Factory, GENERATION_TOOL};
use crate::variables::Variable;

/// Value reference of the output `y`.
pub const Y: usize = 0;
const KIND: usize = 1;
const VALUE: usize = 2;
const TIME: usize = 3;
const INITIAL: usize = 4;
const FINAL: usize = 5;
const DURATION: usize = 6;
const AMPLITUDE: usize = 7;
const FREQUENCY: usize = 8;
const PHASE: usize = 9;
const OFFSET: usize = 10;
const SLOPE: usize = 11;
const LIMITED: usize = 12;

/// `kind` of each waveform, as the scenario names it (`kind = "step"`); the position is the
/// value of the `kind` parameter.
pub const KINDS: [&str; 5] = ["constant", "step", "pulse", "sine", "ramp"];

/// The interface; position = value reference. The parameter names are the scenario's keys.
pub static VARIABLES: [Variable; 13] = [
    Variable::output(
        "y",
        Y as u32,
        "1",
        "The waveform at the communication point (dimensionless: FMI fixes units in the description)",
    ),
    Variable::fixed_integer(
        "kind",
        KIND as u32,
        1,
        "Waveform: 0 = constant (value), 1 = step (time, initial, final), \
         2 = pulse (time, duration, amplitude), 3 = sine (time, amplitude, frequency, phase, offset), \
         4 = ramp (time, slope, limited, final)",
    )
    .range(Some(0.0), Some(4.0)),
    Variable::tunable("value", VALUE as u32, 1.0, "1", "Constant: y = value"),
    Variable::tunable(
        "time",
        TIME as u32,
        1.0,
        "s",
        "Step, pulse, sine, ramp: when the waveform starts (jumps are closed on the right: y(time) is the new value)",
    ),
    Variable::tunable("initial", INITIAL as u32, 0.0, "1", "Step: y before time"),
    Variable::tunable(
        "final",
        FINAL as u32,
        1.0,
        "1",
        "Step: y from time on; ramp: the value y is held at when limited is on",
    ),
    Variable::tunable(
        "duration",
        DURATION as u32,
        1.0,
        "s",
        "Pulse: y = amplitude for time <= t < time + duration, else 0",
    )
    .range(Some(0.0), None),
    Variable::tunable(
        "amplitude",
        AMPLITUDE as u32,
        1.0,
        "1",
        "Pulse: height; sine: amplitude",
    ),
    Variable::tunable(
        "frequency",
        FREQUENCY as u32,
        1.0,
        "Hz",
        "Sine: frequency f, y = offset + amplitude*sin(2*pi*f*(t - time) + phase) from time on",
    ),
    Variable::tunable("phase", PHASE as u32, 0.0, "rad", "Sine: phase at t = time"),
    Variable::tunable("offset", OFFSET as u32, 0.0, "1", "Sine: y before time, and the mean"),
    Variable::tunable(
        "slope",
        SLOPE as u32,
        1.0,
        "1/s",
        "Ramp: y = slope*(t - time) from time on, 0 before",
    ),
    Variable::boolean(
        "limited",
        LIMITED as u32,
        false,
        true,
        "Ramp: hold y at final once the ramp reaches it (off: the ramp rises without end)",
    ),
];

/// Registry entry.
pub static INFO: ControllerInfo = ControllerInfo {
    model_identifier: Cow::Borrowed("waveform"),
    description: Cow::Borrowed(
        "Signal source: constant, step, pulse, sine or ramp, as the waveforms of the cosim scenarios",
    ),
    generation_tool: GENERATION_TOOL,
    variables: Cow::Borrowed(&VARIABLES),
    feedthrough: &[&[]],
    default_step: 0.01,
    default_stop: 10.0,
    variable_step: true,
    new: Factory::Fn(|| Box::new(Source::default())),
    guid_cache: OnceLock::new(),
    token_cache: OnceLock::new(),
    fixed_internal_step: None,
};

/// The waveform the parameters in `v` describe.
pub fn from_parameters(v: &[f64]) -> Result<Waveform, ModelError> {
    let time = v[TIME];
    Ok(match v[KIND] as i32 {
        0 => Waveform::Constant { value: v[VALUE] },
        1 => Waveform::Step {
            time,
            initial: v[INITIAL],
            final_value: v[FINAL],
        },
        2 => Waveform::Pulse {
            time,
            duration: v[DURATION],
            amplitude: v[AMPLITUDE],
        },
        3 => Waveform::Sine {
            time,
            amplitude: v[AMPLITUDE],
            frequency: v[FREQUENCY],
            phase: v[PHASE],
            offset: v[OFFSET],
        },
        4 => Waveform::Ramp {
            time,
            slope: v[SLOPE],
            final_value: (v[LIMITED] != 0.0).then_some(v[FINAL]),
        },
        k => {
            return Err(ModelError::BadParameter {
                name: "kind".into(),
                value: f64::from(k),
                rule: format!("is not one of 0..4 ({})", KINDS.join(", ")).into(),
            });
        }
    })
}

/// Run-time state: the configured waveform and the time the outputs describe. It has no dynamic
/// state of its own (the time is the export layer's), so its FMU state is empty.
#[derive(Debug, Clone)]
pub struct Source {
    waveform: Waveform,
    time: f64,
}

impl Default for Source {
    /// Unconfigured: 0.
    fn default() -> Self {
        Source {
            waveform: Waveform::Constant { value: 0.0 },
            time: 0.0,
        }
    }
}

impl Controller for Source {
    fn configure(&mut self, v: &mut [f64]) -> Result<(), ModelError> {
        self.waveform = from_parameters(v)?;
        Ok(())
    }

    fn initialize(&mut self, _v: &[f64]) {}

    fn outputs(&self, v: &mut [f64]) {
        v[Y] = self.waveform.value(self.time);
    }

    fn set_time(&mut self, time: f64) {
        self.time = time;
    }

    fn step(&mut self, _v: &[f64], _h: f64) -> Result<(), ModelError> {
        Ok(())
    }

    fn state(&self) -> Vec<f64> {
        Vec::new()
    }

    fn set_state(&mut self, s: &[f64]) -> Result<(), ModelError> {
        fmi2_export::model::restore_no_state("the waveform", s)
    }
}

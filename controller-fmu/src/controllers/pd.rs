//! Integer-order PD with filter, paper 003 eqs. (10) and (16):
//! `u = u_bias + kp (Td s + 1)/(TN s + 1) (r − y)`, kp = 9727.8, Td = 0.0177 s, TN = 8.7029e-4 s.
//!
//! Signals are in volts as in the paper's identified model (Hall sensor voltage in, coil voltage
//! out). The coil can only attract: with `limit` on, u is clipped to [u_min, u_max] = [0, 10] V
//! (the NI 9263 output range), and `u_bias` sets the operating point around which the PD acts.
//! Both are off / zero by default, giving the paper's linear law. Discretized exactly (ZOH) at
//! the communication step (1 ms in the paper).

use std::sync::OnceLock;

use control_math::statespace::Ss;
use control_math::zpk::Zpk;
use num_complex::Complex64;

use crate::controller::{Controller, ControllerInfo};
use crate::controllers::limits::Limits;
use crate::controllers::linear::{Linear, error_driven};
use crate::math::lti::realize;
use crate::variables::Variable;

const R: usize = 0;
const Y: usize = 1;
const U: usize = 2;
const KP: usize = 3;
const TD: usize = 4;
const TN: usize = 5;
const BIAS: usize = 6;
const LIMIT: usize = 7;
const U_MIN: usize = 8;
const U_MAX: usize = 9;

/// The interface; position = value reference.
pub static VARIABLES: [Variable; 10] = [
    Variable::input(
        "r",
        R as u32,
        "V",
        "Reference beam displacement (sensor voltage), 0 for vibration suppression",
    ),
    Variable::input(
        "y",
        Y as u32,
        "V",
        "Measured beam displacement (Hall sensor voltage)",
    ),
    Variable::output(
        "u",
        U as u32,
        "V",
        "Coil voltage u = u_bias + kp (Td s + 1)/(TN s + 1) e",
    ),
    Variable::tunable(
        "kp",
        KP as u32,
        9727.8,
        "1",
        "Proportional gain (paper 003, eq. 16)",
    ),
    Variable::tunable(
        "Td",
        TD as u32,
        0.0177,
        "s",
        "Derivative time constant (eq. 16)",
    )
    .range(Some(0.0), None),
    Variable::tunable(
        "TN",
        TN as u32,
        8.7029e-4,
        "s",
        "Filter time constant, > 0 (eq. 16)",
    ),
    Variable::tunable(
        "u_bias",
        BIAS as u32,
        0.0,
        "V",
        "Operating-point offset added to u before limiting",
    ),
    Variable::boolean(
        "limit",
        LIMIT as u32,
        false,
        true,
        "Clip u to [u_min, u_max] (the coil only attracts)",
    ),
    Variable::tunable(
        "u_min",
        U_MIN as u32,
        0.0,
        "V",
        "Lower output limit when limit is on",
    ),
    Variable::tunable(
        "u_max",
        U_MAX as u32,
        10.0,
        "V",
        "Upper output limit when limit is on",
    ),
];

/// Registry entry.
pub static INFO: ControllerInfo = ControllerInfo {
    model_identifier: "pd",
    description: "PD with filter kp (Td s + 1)/(TN s + 1) (Birs et al., integer vs fractional PD for vibration suppression, eq. 16)",
    variables: &VARIABLES,
    feedthrough: &[&[R as u32, Y as u32]],
    default_step: 0.001,
    default_stop: 2.0,
    variable_step: true,
    new: || Box::new(Pd::default()),
    guid_cache: OnceLock::new(),
};

/// Run-time state.
#[derive(Debug, Default, Clone)]
pub struct Pd {
    law: Linear,
}

/// `kp (Td s + 1)/(TN s + 1)` as a SISO system.
pub fn transfer(kp: f64, td: f64, tn: f64) -> Result<Ss, String> {
    if tn <= 0.0 {
        return Err(format!("TN = {tn} must be > 0"));
    }
    let poles = vec![Complex64::new(-1.0 / tn, 0.0)];
    let z = if td == 0.0 {
        Zpk {
            gain: kp / tn,
            zeros: vec![],
            poles,
        }
    } else {
        Zpk {
            gain: kp * td / tn,
            zeros: vec![Complex64::new(-1.0 / td, 0.0)],
            poles,
        }
    };
    realize(&z)
}

impl Controller for Pd {
    fn configure(&mut self, v: &mut [f64]) -> Result<(), String> {
        let sys = error_driven(&transfer(v[KP], v[TD], v[TN])?);
        let limits = Limits {
            on: v[LIMIT] != 0.0,
            min: v[U_MIN],
            max: v[U_MAX],
        };
        self.law.configure(sys, limits, 0..0, v[BIAS])
    }

    fn initialize(&mut self, _v: &[f64]) {
        self.law.reset();
    }

    fn outputs(&self, v: &mut [f64]) {
        v[U] = self.law.output(v[R], v[Y]);
    }

    fn step(&mut self, v: &[f64], h: f64) -> Result<(), String> {
        self.law.step(v[R], v[Y], h)
    }

    fn state(&self) -> Vec<f64> {
        self.law.state()
    }

    fn set_state(&mut self, s: &[f64]) -> Result<(), String> {
        self.law.set_state(s)
    }
}

//! λ-tuned PID with noise filter, paper 001 eq. (13):
//! `u = −kp·q_f − kd·q̇_f + ki·∫(q_d − q_f) dt`, `q_f = q/(Tf s + 1)`.
//!
//! P and D act on the filtered measurement and I on the error, which is what makes the reference
//! response of the double-integrator loop free of overshoot. Defaults are eq. (25) with λ = 0.5:
//! kd = 3, kp = 4, ki = 2, Tf = 0.125. The output is the outer-loop acceleration command of the
//! computed-torque scheme (eq. 11: q̈ = u), in rad/s².
//!
//! Realization (control-math's `pid_filtered_measurement`, the one the design tools analyse),
//! inputs [r = q_d, y = q], states [∫(q_d − q_f), q_f]:
//! `A = [[0, −1], [0, −1/Tf]]`, `B = [[1, 0], [0, 1/Tf]]`, `C = [ki, kd/Tf − kp]`,
//! `D = [0, −kd/Tf]`, discretized exactly (ZOH) at each step size. The filter starts at the
//! first measurement (no derivative kick when the arm does not start at zero), the integral at 0.

use std::sync::OnceLock;

use crate::controller::{Controller, ControllerInfo};
use crate::controllers::limits::Limits;
use crate::controllers::linear::Linear;
use crate::variables::Variable;
use control_math::statespace::{Ss, pid_filtered_measurement};

const R: usize = 0;
const Y: usize = 1;
const U: usize = 2;
const KP: usize = 3;
const KI: usize = 4;
const KD: usize = 5;
const TF: usize = 6;
const LIMIT: usize = 7;
const U_MIN: usize = 8;
const U_MAX: usize = 9;

/// The interface; position = value reference.
pub static VARIABLES: [Variable; 10] = [
    Variable::input("r", R as u32, "rad", "Reference joint angle q_d"),
    Variable::input("y", Y as u32, "rad", "Measured joint angle q"),
    Variable::output(
        "u",
        U as u32,
        "rad/s2",
        "Acceleration command u = -kp*qf - kd*dqf/dt + ki*integral(qd - qf) (eq. 13)",
    ),
    Variable::tunable(
        "kp",
        KP as u32,
        4.0,
        "1/s2",
        "Proportional gain on the filtered measurement (eq. 25: 1/lambda^2)",
    ),
    Variable::tunable(
        "ki",
        KI as u32,
        2.0,
        "1/s3",
        "Integral gain on the error (eq. 25: 1/(4 lambda^3))",
    ),
    Variable::tunable(
        "kd",
        KD as u32,
        3.0,
        "1/s",
        "Derivative gain on the filtered measurement (eq. 25: 3/(2 lambda))",
    ),
    Variable::tunable(
        "Tf",
        TF as u32,
        0.125,
        "s",
        "Noise filter time constant, > 0 (eq. 25: lambda/4)",
    ),
    Variable::boolean(
        "limit",
        LIMIT as u32,
        false,
        true,
        "Clamp u to [u_min, u_max], freezing the integral while saturated",
    ),
    Variable::tunable(
        "u_min",
        U_MIN as u32,
        -100.0,
        "rad/s2",
        "Lower output limit when limit is on",
    ),
    Variable::tunable(
        "u_max",
        U_MAX as u32,
        100.0,
        "rad/s2",
        "Upper output limit when limit is on",
    ),
];

/// Registry entry.
pub static INFO: ControllerInfo = ControllerInfo {
    model_identifier: "pid",
    description: "PID with noise filter, P and D on the filtered measurement, I on the error (Mandic et al., Robust PID control for robot manipulators, eq. 13)",
    variables: &VARIABLES,
    feedthrough: &[&[Y as u32]],
    default_step: 0.001,
    default_stop: 20.0,
    variable_step: true,
    new: || Box::new(Pid::default()),
    guid_cache: OnceLock::new(),
};

/// Run-time state.
#[derive(Debug, Default, Clone)]
pub struct Pid {
    law: Linear,
}

/// The realization described in the module docs.
pub fn realization(kp: f64, ki: f64, kd: f64, tf: f64) -> Result<Ss, String> {
    if tf <= 0.0 {
        return Err(format!("Tf = {tf} must be > 0"));
    }
    pid_filtered_measurement(kp, ki, kd, tf).map_err(|e| e.to_string())
}

impl Controller for Pid {
    fn configure(&mut self, v: &mut [f64]) -> Result<(), String> {
        let sys = realization(v[KP], v[KI], v[KD], v[TF])?;
        let limits = Limits {
            on: v[LIMIT] != 0.0,
            min: v[U_MIN],
            max: v[U_MAX],
        };
        self.law.configure(sys, limits, 0..1, 0.0)
    }

    fn initialize(&mut self, v: &[f64]) {
        let _ = self.law.set_state(&[0.0, v[Y]]);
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

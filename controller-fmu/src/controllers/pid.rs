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

use std::borrow::Cow;
use std::sync::OnceLock;

use fmi2_export::ModelError;

use crate::controller::{ControllerInfo, Factory, GENERATION_TOOL};
use crate::controllers::limits::{LimitSpec, OutputRange};
use crate::controllers::linear::{Linear, LinearController, LinearLaw, Realization};
use crate::controllers::siso::{self, Signals, Y};
use crate::variables::Variable;
use control_math::statespace::{Ss, pid_filtered_measurement};

const KP: usize = 3;
const KI: usize = 4;
const KD: usize = 5;
const TF: usize = 6;
const LIMIT: usize = siso::first_limit(&VARIABLES);

/// The interface; position = value reference.
pub static VARIABLES: [Variable; 10] = siso::table(
    Signals {
        unit_in: "rad",
        r: "Reference joint angle q_d",
        y: "Measured joint angle q",
        unit_out: "rad/s2",
        u: "Acceleration command u = -kp*qf - kd*dqf/dt + ki*integral(qd - qf) (eq. 13)",
    },
    [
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
    ],
    LimitSpec {
        flag: "Clamp u to [u_min, u_max], freezing the integral while saturated",
        range: OutputRange {
            unit: "rad/s2",
            min: -100.0,
            min_description: "Lower output limit when limit is on",
            max: 100.0,
            max_description: "Upper output limit when limit is on",
        },
    },
);

/// Registry entry.
pub static INFO: ControllerInfo = ControllerInfo {
    model_identifier: Cow::Borrowed("pid"),
    description: Cow::Borrowed(
        "PID with noise filter, P and D on the filtered measurement, I on the error (Mandic et al., Robust PID control for robot manipulators, eq. 13)",
    ),
    generation_tool: GENERATION_TOOL,
    variables: Cow::Borrowed(&VARIABLES),
    feedthrough: &[&[Y as u32]],
    default_step: 0.001,
    default_stop: 20.0,
    variable_step: true,
    new: Factory::Fn(|| Box::new(LinearController::<Pid>::default())),
    guid_cache: OnceLock::new(),
    token_cache: OnceLock::new(),
    fixed_internal_step: None,
};

/// The law: the realization below, the integral (state 0) held by anti-windup.
#[derive(Debug, Default, Clone)]
pub struct Pid;

/// The realization described in the module docs.
pub fn realization(kp: f64, ki: f64, kd: f64, tf: f64) -> Result<Ss, ModelError> {
    if tf <= 0.0 {
        return Err(ModelError::bad_parameter("Tf", tf, "must be > 0"));
    }
    pid_filtered_measurement(kp, ki, kd, tf).map_err(ModelError::numerics)
}

impl LinearLaw for Pid {
    const LIMIT: usize = LIMIT;

    fn realize(&mut self, v: &mut [f64]) -> Result<Realization, ModelError> {
        Ok(Realization {
            sys: realization(v[KP], v[KI], v[KD], v[TF])?,
            hold: 0..1,
            bias: 0.0,
        })
    }

    fn initialize(&self, law: &mut Linear, v: &[f64]) {
        let _ = law.set_state(&[0.0, v[Y]]);
    }
}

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
use fmi2_export::ModelError;

use std::borrow::Cow;

use crate::controller::{ControllerInfo, Factory, GENERATION_TOOL};
use crate::controllers::limits::{self, LimitSpec, OutputRange};
use crate::controllers::linear::{LinearController, LinearLaw, Realization, error_driven};
use crate::controllers::siso::{self, R, Signals, Y};
use crate::math::lti::realize;
use crate::variables::Variable;

const KP: usize = 3;
const TD: usize = 4;
const TN: usize = 5;
const BIAS: usize = 6;
const LIMIT: usize = siso::first_limit(&VARIABLES);

/// The beam of paper 003, which `fopd` controls too: Hall sensor voltage in, coil voltage out.
pub const BEAM: Signals = Signals {
    unit_in: "V",
    r: "Reference beam displacement (sensor voltage), 0 for vibration suppression",
    y: "Measured beam displacement (Hall sensor voltage)",
    unit_out: "V",
    u: "Coil voltage u = u_bias + kp (Td s + 1)/(TN s + 1) e",
};

/// The coil's limits, shared with `fopd` (same actuator): a pure clamp to the NI 9263's
/// [0, 10] V, since the coil only attracts.
pub const COIL: LimitSpec = LimitSpec {
    flag: "Clip u to [u_min, u_max] (the coil only attracts)",
    range: OutputRange {
        unit: "V",
        min: 0.0,
        min_description: "Lower output limit when limit is on",
        max: 10.0,
        max_description: "Upper output limit when limit is on",
    },
};

/// The interface; position = value reference.
pub static VARIABLES: [Variable; 10] = siso::table(
    BEAM,
    [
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
        limits::bias_variable(BIAS, "V"),
    ],
    COIL,
);

/// Registry entry.
pub static INFO: ControllerInfo = ControllerInfo {
    model_identifier: Cow::Borrowed("pd"),
    description: Cow::Borrowed(
        "PD with filter kp (Td s + 1)/(TN s + 1) (Birs et al., integer vs fractional PD for vibration suppression, eq. 16)",
    ),
    generation_tool: GENERATION_TOOL,
    variables: Cow::Borrowed(&VARIABLES),
    feedthrough: &[&[R as u32, Y as u32]],
    default_step: 0.001,
    default_stop: 2.0,
    variable_step: true,
    new: Factory::Fn(|| Box::new(LinearController::<Pd>::default())),
    guid_cache: OnceLock::new(),
    token_cache: OnceLock::new(),
    fixed_internal_step: None,
};

/// The law: a filtered PD on the error around `u_bias`, nothing held (a pure clamp).
#[derive(Debug, Default, Clone)]
pub struct Pd;

/// `kp (Td s + 1)/(TN s + 1)` as a SISO system.
pub fn transfer(kp: f64, td: f64, tn: f64) -> Result<Ss, ModelError> {
    if tn <= 0.0 {
        return Err(ModelError::bad_parameter("TN", tn, "must be > 0"));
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

impl LinearLaw for Pd {
    const LIMIT: usize = LIMIT;

    fn realize(&mut self, v: &mut [f64]) -> Result<Realization, ModelError> {
        Ok(Realization {
            sys: error_driven(&transfer(v[KP], v[TD], v[TN])?),
            hold: 0..0,
            bias: v[BIAS],
        })
    }
}

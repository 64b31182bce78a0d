//! PI controller `u = Kp·e + Ki·∫e dt`, `e = r − y` (paper 002, optimal PI; Table 3, x axis:
//! Kp = 25.32, Ki = 31.1, for the crane's cart position in m and the normalized drive input).
//!
//! Discretization: with e held over [t, t+h] the integrator advances by exactly h·e, so the
//! discrete law equals the continuous one at every sample instant for any h; variable steps need
//! no recomputation.

use std::borrow::Cow;
use std::sync::OnceLock;

use fmi2_export::ModelError;

use crate::controller::{Controller, ControllerInfo, Factory, GENERATION_TOOL};
use crate::controllers::limits::{LimitSpec, Limits, OutputRange};
use crate::controllers::siso::{self, R, Signals, U, Y};
use crate::variables::Variable;

const KP: usize = 3;
const KI: usize = 4;
const LIMIT: usize = siso::first_limit(&VARIABLES);

/// The cart-position loop of paper 002's crane, which `fopi` controls too: position in m in,
/// normalized drive command out.
pub const CART: Signals = Signals {
    unit_in: "m",
    r: "Reference r",
    y: "Measurement y",
    unit_out: "1",
    u: "Control u = Kp*e + Ki*integral(e), e = r - y",
};

/// The crane drive's range, shared with `fopi` (same actuator).
pub const PWM: OutputRange = OutputRange {
    unit: "1",
    min: -1.0,
    min_description: "Lower output limit when limit is on (normalized PWM)",
    max: 1.0,
    max_description: "Upper output limit when limit is on (normalized PWM)",
};

/// The interface; position = value reference.
pub static VARIABLES: [Variable; 8] = siso::table(
    CART,
    [
        Variable::tunable(
            "Kp",
            KP as u32,
            25.32,
            "1/m",
            "Proportional gain (paper 002, Table 3, x axis)",
        ),
        Variable::tunable(
            "Ki",
            KI as u32,
            31.1,
            "1/(m.s)",
            "Integral gain (paper 002, Table 3, x axis)",
        ),
    ],
    LimitSpec {
        flag: "Clamp u to [u_min, u_max] with conditional-integration anti-windup (off: the paper's linear PI)",
        range: PWM,
    },
);

/// Registry entry.
pub static INFO: ControllerInfo = ControllerInfo {
    model_identifier: Cow::Borrowed("pi"),
    description: Cow::Borrowed(
        "PI controller Kp + Ki/s (Buljevic et al., Examples of robust controller design, Table 3)",
    ),
    generation_tool: GENERATION_TOOL,
    variables: Cow::Borrowed(&VARIABLES),
    feedthrough: &[&[R as u32, Y as u32]],
    default_step: 0.01,
    default_stop: 10.0,
    variable_step: true,
    new: Factory::Fn(|| Box::new(Pi::default())),
    guid_cache: OnceLock::new(),
    token_cache: OnceLock::new(),
    fixed_internal_step: None,
};

/// Run-time state.
#[derive(Debug, Default, Clone)]
pub struct Pi {
    kp: f64,
    ki: f64,
    limits: Limits,
    /// ∫e dt since the start time.
    integral: f64,
}

impl Pi {
    fn unclamped(&self, e: f64) -> f64 {
        self.kp * e + self.ki * self.integral
    }
}

impl Controller for Pi {
    fn configure(&mut self, v: &mut [f64]) -> Result<(), ModelError> {
        let limits = Limits::read(v, LIMIT);
        limits.validate()?;
        self.kp = v[KP];
        self.ki = v[KI];
        self.limits = limits;
        Ok(())
    }

    fn initialize(&mut self, _v: &[f64]) {
        self.integral = 0.0;
    }

    fn outputs(&self, v: &mut [f64]) {
        let u = self.unclamped(v[R] - v[Y]);
        v[U] = self.limits.clamp(u);
    }

    fn step(&mut self, v: &[f64], h: f64) -> Result<(), ModelError> {
        let e = v[R] - v[Y];
        let hold = self.limits.hold_integrator(self.unclamped(e), self.ki * e);
        if !hold {
            self.integral += h * e;
        }
        Ok(())
    }

    fn state(&self) -> Vec<f64> {
        vec![self.integral]
    }

    fn set_state(&mut self, s: &[f64]) -> Result<(), ModelError> {
        match s {
            [x] => {
                self.integral = *x;
                Ok(())
            }
            _ => Err(ModelError::StateLength {
                model: "PI",
                expected: 1,
                got: s.len(),
            }),
        }
    }
}

//! Fractional PI, paper 002 eq. (5): `u = Kp(1 + 1/(Ti s)^α) e = (Kp + Ki s^{−α}) e`,
//! `Ki = Kp / Ti^α`; Table 4, x axis: Kp = 6.0389, Ki = 11.9823, α = 0.7.
//!
//! `s^{−α}` is Oustaloup's approximation, paper 002 eq. (6), with N zero/pole pairs on
//! [w_low, w_high] (defaults N = 4, [0.1, 100] rad/s as in the paper) and the gain chosen so the
//! magnitude is exact at √(w_low·w_high) (see [`crate::math::fractional::oustaloup`]). The
//! rational controller is discretized exactly (ZOH) at each step size. Outside the band the
//! approximation is a plain gain: at DC `Ki s^{−α}` becomes finite, so the loop keeps a small
//! steady-state error the true fractional integrator would remove.
//!
//! With `limit` on, the Oustaloup states (the fractional integral) are frozen while the output
//! is saturated and would be driven further out.

use std::sync::OnceLock;

use control_math::statespace::Ss;
use fmi2_export::ModelError;

use std::borrow::Cow;

use crate::controller::{ControllerInfo, Factory, GENERATION_TOOL};
use crate::controllers::limits::LimitSpec;
use crate::controllers::linear::{LinearController, LinearLaw, Realization, error_driven};
use crate::controllers::pi;
use crate::controllers::siso::{self, R, Signals, Y};
use crate::math::fractional::oustaloup;
use crate::math::lti::realize;
use crate::variables::Variable;

const KP: usize = 3;
const KI: usize = 4;
const ALPHA: usize = 5;
const N: usize = 6;
const W_LOW: usize = 7;
const W_HIGH: usize = 8;
const TI: usize = 9;
const LIMIT: usize = siso::first_limit(&VARIABLES);

/// The interface; position = value reference.
pub static VARIABLES: [Variable; 13] = siso::table(
    Signals {
        u: "Control u = (Kp + Ki s^-alpha) e, e = r - y",
        ..pi::CART
    },
    [
        Variable::tunable(
            "Kp",
            KP as u32,
            6.0389,
            "1/m",
            "Proportional gain (paper 002, Table 4, x axis)",
        ),
        Variable::tunable(
            "Ki",
            KI as u32,
            11.9823,
            "1",
            "Fractional integral gain Kp/Ti^alpha, unit 1/(m s^alpha) (Table 4, x axis)",
        )
        .without_unit(),
        Variable::fixed(
            "alpha",
            ALPHA as u32,
            0.7,
            "1",
            "Integration order, 0 < alpha < 1 (paper 002, section 4)",
        ),
        Variable::fixed_integer("N", N as u32, 4, "Oustaloup order: zero/pole pairs (eq. 6)")
            .range(Some(1.0), Some(30.0)),
        Variable::fixed(
            "w_low",
            W_LOW as u32,
            0.1,
            "rad/s",
            "Lower edge of the Oustaloup band",
        ),
        Variable::fixed(
            "w_high",
            W_HIGH as u32,
            100.0,
            "rad/s",
            "Upper edge of the Oustaloup band",
        ),
        Variable::calculated(
            "Ti",
            TI as u32,
            "s",
            "Integral time (Kp/Ki)^(1/alpha) of eq. 5 (0 when Kp/Ki is not positive)",
        ),
    ],
    LimitSpec {
        flag: "Clamp u to [u_min, u_max], freezing the integral states while saturated",
        range: pi::PWM,
    },
);

/// Registry entry.
pub static INFO: ControllerInfo = ControllerInfo {
    model_identifier: Cow::Borrowed("fopi"),
    description: Cow::Borrowed(
        "Fractional PI Kp(1 + 1/(Ti s)^alpha) with Oustaloup's approximation (Buljevic et al., Examples of robust controller design, eq. 5, Table 4)",
    ),
    generation_tool: GENERATION_TOOL,
    variables: Cow::Borrowed(&VARIABLES),
    feedthrough: &[&[R as u32, Y as u32]],
    default_step: 0.01,
    default_stop: 10.0,
    variable_step: true,
    new: Factory::Fn(|| Box::new(LinearController::<Fopi>::default())),
    guid_cache: OnceLock::new(),
    token_cache: OnceLock::new(),
    fixed_internal_step: None,
};

/// The law: `Kp + Ki s^{−α}` on the error, the Oustaloup states held by anti-windup.
#[derive(Debug, Default, Clone)]
pub struct Fopi;

/// `Kp + Ki · ORA(s^{−α})` as a SISO system; the Oustaloup states come first.
pub fn transfer(kp: f64, ki: f64, alpha: f64, n: usize, wl: f64, wh: f64) -> Result<Ss, ModelError> {
    let mut ora = oustaloup(-alpha, wl, wh, n)?;
    ora.gain *= ki;
    Ok(realize(&ora)?.parallel(&Ss::gain(kp)))
}

impl LinearLaw for Fopi {
    const LIMIT: usize = LIMIT;

    fn realize(&mut self, v: &mut [f64]) -> Result<Realization, ModelError> {
        let alpha = v[ALPHA];
        if !(alpha > 0.0 && alpha < 1.0) {
            return Err(ModelError::bad_parameter("alpha", alpha, "must be in (0, 1)"));
        }
        let n = v[N] as usize;
        let sys = error_driven(&transfer(v[KP], v[KI], alpha, n, v[W_LOW], v[W_HIGH])?);
        let ratio = v[KP] / v[KI];
        v[TI] = if ratio > 0.0 && ratio.is_finite() {
            ratio.powf(1.0 / alpha)
        } else {
            0.0
        };
        Ok(Realization {
            sys,
            hold: 0..n,
            bias: 0.0,
        })
    }
}

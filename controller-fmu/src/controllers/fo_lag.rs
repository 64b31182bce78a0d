//! Fractional-order lag compensator with reference prefilter, paper 000:
//! `u = C(s)(F(s) r − y)`, `C(s) = Kc((a s + 1)/(b s + 1))^α` (eq. 1),
//! `F(s) = 1/(tau_f s + 1)`, tau_f = 0.5 s; eq. (14) parameters Kc = 6.6517, a = 0.0114243 s,
//! b = 21.7816 s, α = 0.503186.
//!
//! C(s) is replaced by its [order/order] Padé approximant about the real point s0. Recomputing
//! eq. (16), the paper's 4th-order approximation, shows it is exactly this approximant about
//! s0 = 2 rad/s (every printed zero, pole and the gain agree to the printed digits), so the
//! defaults reproduce eq. (16). The approximant matches C at s0 and is close over roughly
//! [0.3, 40] rad/s around ωgc = 10 rad/s, but not at DC (5.847 V/rad instead of Kc). Kc is
//! tunable (it scales the approximant exactly); the shape parameters are fixed. tau_f = 0 removes
//! the prefilter (the paper's 30 % overshoot case). The prefilter starts at the first measurement,
//! so a step reference is filtered from where the joint is.
//!
//! Units follow paper 000's loop: motor-shaft angle in rad (q_m = N q), armature voltage in V.
//! With `limit` on, u is clamped to [u_min, u_max] (±24 V, an assumption: the paper gives none),
//! with conditional-integration anti-windup on the compensator's states (not the prefilter's).
//! The compensator has no pure integrator, but its low-frequency gain is 35 times its
//! high-frequency gain, reached through a pole at 0.108 rad/s: a quasi-integrator with a 9 s time
//! constant, which a saturation of a few seconds charges far past the limit without it.

use std::sync::OnceLock;

use control_math::statespace::Ss;
use fmi2_export::ModelError;

use std::borrow::Cow;

use crate::controller::{ControllerInfo, Factory, GENERATION_TOOL};
use crate::controllers::limits::{LimitSpec, OutputRange};
use crate::controllers::linear::{
    Linear, LinearController, LinearLaw, Realization, with_prefilter,
};
use crate::controllers::siso::{self, R, Signals, Y};
use crate::math::fractional::pade_lag;
use crate::math::lti::realize;
use crate::variables::Variable;

const KC: usize = 3;
const A: usize = 4;
const B: usize = 5;
const ALPHA: usize = 6;
const ORDER: usize = 7;
const S0: usize = 8;
const TAU_F: usize = 9;
const LIMIT: usize = siso::first_limit(&VARIABLES);

/// The interface; position = value reference.
pub static VARIABLES: [Variable; 13] = siso::table(
    Signals {
        unit_in: "rad",
        r: "Reference motor-shaft angle",
        y: "Measured motor-shaft angle",
        unit_out: "V",
        u: "Armature voltage u = C(s)(F(s) r - y)",
    },
    [
        Variable::tunable(
            "Kc",
            KC as u32,
            6.6517,
            "V/rad",
            "Compensator gain (paper 000, eq. 14)",
        ),
        Variable::fixed("a", A as u32, 0.0114243, "s", "Zero time constant (eq. 14)")
            .range(Some(0.0), None),
        Variable::fixed("b", B as u32, 21.7816, "s", "Pole time constant (eq. 14)")
            .range(Some(0.0), None),
        Variable::fixed(
            "alpha",
            ALPHA as u32,
            0.503186,
            "1",
            "Fractional order (eq. 14)",
        )
        .range(Some(0.0), None),
        Variable::fixed_integer(
            "order",
            ORDER as u32,
            4,
            "Order of the Pade approximant (eq. 16 is order 4)",
        )
        .range(Some(1.0), Some(8.0)),
        Variable::fixed(
            "s0",
            S0 as u32,
            2.0,
            "rad/s",
            "Real expansion point of the Pade approximant (2 reproduces eq. 16)",
        )
        .range(Some(0.0), None),
        Variable::fixed(
            "tau_f",
            TAU_F as u32,
            0.5,
            "s",
            "Reference prefilter time constant, 0 = no prefilter",
        )
        .range(Some(0.0), None),
    ],
    LimitSpec {
        flag: "Clamp u to [u_min, u_max], freezing the compensator states while saturated",
        range: OutputRange {
            unit: "V",
            min: -24.0,
            min_description: "Lower voltage limit when limit is on (assumed)",
            max: 24.0,
            max_description: "Upper voltage limit when limit is on (assumed)",
        },
    },
);

/// Registry entry.
pub static INFO: ControllerInfo = ControllerInfo {
    model_identifier: Cow::Borrowed("fo_lag"),
    description: Cow::Borrowed(
        "Fractional-order lag compensator Kc((as+1)/(bs+1))^alpha, Pade approximation, reference prefilter (Mandic et al., FO lag compensator for robot manipulators, eqs. 1, 14, 16)",
    ),
    generation_tool: GENERATION_TOOL,
    variables: Cow::Borrowed(&VARIABLES),
    // r feeds through when tau_f = 0; declared so the structure holds for every tau_f.
    feedthrough: &[&[R as u32, Y as u32]],
    default_step: 0.001,
    default_stop: 5.0,
    variable_step: true,
    new: Factory::Fn(|| Box::new(LinearController::<FoLag>::default())),
    guid_cache: OnceLock::new(),
    token_cache: OnceLock::new(),
    fixed_internal_step: None,
};

/// The law: compensator after the optional prefilter, the compensator's states held by
/// anti-windup. Remembers whether the prefilter is present, which decides the initial state.
#[derive(Debug, Default, Clone)]
pub struct FoLag {
    prefilter: bool,
}

/// The rational compensator (without prefilter).
pub fn compensator(
    kc: f64,
    a: f64,
    b: f64,
    alpha: f64,
    order: usize,
    s0: f64,
) -> Result<Ss, ModelError> {
    let mut z = pade_lag(a, b, alpha, s0, order)?;
    z.gain *= kc;
    realize(&z)
}

impl LinearLaw for FoLag {
    const LIMIT: usize = LIMIT;

    fn realize(&mut self, v: &mut [f64]) -> Result<Realization, ModelError> {
        let c = compensator(v[KC], v[A], v[B], v[ALPHA], v[ORDER] as usize, v[S0])?;
        self.prefilter = v[TAU_F] > 0.0;
        // The compensator's states follow the prefilter's (see `with_prefilter`).
        let first = usize::from(self.prefilter);
        let hold = first..first + c.order();
        Ok(Realization {
            sys: with_prefilter(&c, v[TAU_F]),
            hold,
            bias: 0.0,
        })
    }

    fn initialize(&self, law: &mut Linear, v: &[f64]) {
        law.reset();
        if self.prefilter {
            let mut x = law.state();
            if let Some(xf) = x.first_mut() {
                *xf = v[Y];
            }
            let _ = law.set_state(&x);
        }
    }
}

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

use crate::controller::{Controller, ControllerInfo};
use crate::controllers::limits::Limits;
use crate::controllers::linear::{Linear, with_prefilter};
use crate::math::fractional::pade_lag;
use crate::math::lti::realize;
use crate::variables::Variable;

const R: usize = 0;
const Y: usize = 1;
const U: usize = 2;
const KC: usize = 3;
const A: usize = 4;
const B: usize = 5;
const ALPHA: usize = 6;
const ORDER: usize = 7;
const S0: usize = 8;
const TAU_F: usize = 9;
const LIMIT: usize = 10;
const U_MIN: usize = 11;
const U_MAX: usize = 12;

/// The interface; position = value reference.
pub static VARIABLES: [Variable; 13] = [
    Variable::input("r", R as u32, "rad", "Reference motor-shaft angle"),
    Variable::input("y", Y as u32, "rad", "Measured motor-shaft angle"),
    Variable::output("u", U as u32, "V", "Armature voltage u = C(s)(F(s) r - y)"),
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
    Variable::boolean(
        "limit",
        LIMIT as u32,
        false,
        true,
        "Clamp u to [u_min, u_max], freezing the compensator states while saturated",
    ),
    Variable::tunable(
        "u_min",
        U_MIN as u32,
        -24.0,
        "V",
        "Lower voltage limit when limit is on (assumed)",
    ),
    Variable::tunable(
        "u_max",
        U_MAX as u32,
        24.0,
        "V",
        "Upper voltage limit when limit is on (assumed)",
    ),
];

/// Registry entry.
pub static INFO: ControllerInfo = ControllerInfo {
    model_identifier: "fo_lag",
    description: "Fractional-order lag compensator Kc((as+1)/(bs+1))^alpha, Pade approximation, reference prefilter (Mandic et al., FO lag compensator for robot manipulators, eqs. 1, 14, 16)",
    variables: &VARIABLES,
    // r feeds through when tau_f = 0; declared so the structure holds for every tau_f.
    feedthrough: &[&[R as u32, Y as u32]],
    default_step: 0.001,
    default_stop: 5.0,
    variable_step: true,
    new: || Box::new(FoLag::default()),
    guid_cache: OnceLock::new(),
};

/// Run-time state.
#[derive(Debug, Default, Clone)]
pub struct FoLag {
    law: Linear,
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
) -> Result<Ss, String> {
    let mut z = pade_lag(a, b, alpha, s0, order)?;
    z.gain *= kc;
    realize(&z)
}

impl Controller for FoLag {
    fn configure(&mut self, v: &mut [f64]) -> Result<(), String> {
        let c = compensator(v[KC], v[A], v[B], v[ALPHA], v[ORDER] as usize, v[S0])?;
        self.prefilter = v[TAU_F] > 0.0;
        // The compensator's states follow the prefilter's (see `with_prefilter`).
        let first = usize::from(self.prefilter);
        let held = first..first + c.order();
        let sys = with_prefilter(&c, v[TAU_F]);
        let limits = Limits {
            on: v[LIMIT] != 0.0,
            min: v[U_MIN],
            max: v[U_MAX],
        };
        self.law.configure(sys, limits, held, 0.0)
    }

    fn initialize(&mut self, v: &[f64]) {
        self.law.reset();
        if self.prefilter {
            let mut x = self.law.state();
            if let Some(xf) = x.first_mut() {
                *xf = v[Y];
            }
            let _ = self.law.set_state(&x);
        }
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

//! Fractional PD, paper 003 eqs. (5) and (16): `u = u_bias + kp (1 + kd D^μ) e`,
//! kp = 465.9, kd = 1.65, μ = 0.728, discretized at the communication step (1 ms in the paper).
//!
//! Two discretizations, chosen by the fixed parameter `method`:
//! - `0`, Grünwald–Letnikov (default): `D^μ e(t_k) ≈ h^{−μ} Σ_{j<L} w_j e(t_{k−j})` over the last
//!   L = `memory` samples (short-memory principle). The signal is taken as 0 before the start
//!   time (lower terminal at t0), as in the Riemann–Liouville/Caputo definitions. Cost per step is
//!   O(L); the truncation error decays like L^{−μ}. Any 0 < μ ≤ 2.
//! - `1`, Oustaloup (paper 002 eq. 6, `N` pairs on [w_low, w_high]) for `s^μ`, 0 < μ < 1, then the
//!   exact ZOH discretization of that rational controller. Cost per step O(N²).
//!
//! The sample at the current instant is the current input, so the output follows a newly set
//! input immediately (direct feedthrough); DoStep appends the held input to the history. Both
//! forms assume one fixed step, so the FMU declares `canHandleVariableCommunicationStepSize=
//! "false"` and rejects a step size different from the first one.
//!
//! Signals are in volts as for `pd`; `u_bias` and the [u_min, u_max] clip (off by default) model
//! the coil that can only attract.

use std::sync::OnceLock;

use crate::controller::{Controller, ControllerInfo};
use crate::controllers::limits::Limits;
use crate::controllers::linear::{Linear, error_driven};
use crate::math::fractional::{gl_weights, oustaloup};
use crate::math::lti::StateSpace;
use crate::variables::Variable;

const R: usize = 0;
const Y: usize = 1;
const U: usize = 2;
const KP: usize = 3;
const KD: usize = 4;
const MU: usize = 5;
const METHOD: usize = 6;
const MEMORY: usize = 7;
const N: usize = 8;
const W_LOW: usize = 9;
const W_HIGH: usize = 10;
const BIAS: usize = 11;
const LIMIT: usize = 12;
const U_MIN: usize = 13;
const U_MAX: usize = 14;

/// `method` value for Grünwald–Letnikov.
pub const GRUNWALD_LETNIKOV: i32 = 0;
/// `method` value for Oustaloup + ZOH.
pub const OUSTALOUP: i32 = 1;

/// The interface; position = value reference.
pub static VARIABLES: [Variable; 15] = [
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
        "Coil voltage u = u_bias + kp (1 + kd D^mu) e",
    ),
    Variable::tunable(
        "kp",
        KP as u32,
        465.9,
        "1",
        "Proportional gain (paper 003, eq. 16)",
    ),
    Variable {
        unit: None,
        ..Variable::tunable(
            "kd",
            KD as u32,
            1.65,
            "1",
            "Derivative gain, unit s^mu (eq. 16)",
        )
    },
    Variable::fixed(
        "mu",
        MU as u32,
        0.728,
        "1",
        "Differentiation order, 0 < mu <= 2 (Oustaloup: < 1) (eq. 16)",
    ),
    Variable::fixed_integer(
        "method",
        METHOD as u32,
        GRUNWALD_LETNIKOV,
        "Discretization: 0 = Grunwald-Letnikov, 1 = Oustaloup + exact ZOH",
    )
    .range(Some(0.0), Some(1.0)),
    Variable::fixed_integer(
        "memory",
        MEMORY as u32,
        1000,
        "Grunwald-Letnikov memory length L in samples (short-memory principle)",
    )
    .range(Some(1.0), Some(1_000_000.0)),
    Variable::fixed_integer("N", N as u32, 4, "Oustaloup order (method 1)")
        .range(Some(1.0), Some(30.0)),
    Variable::fixed(
        "w_low",
        W_LOW as u32,
        10.0,
        "rad/s",
        "Lower edge of the Oustaloup band (method 1); centred on wcg = 250 rad/s by default",
    ),
    Variable::fixed(
        "w_high",
        W_HIGH as u32,
        10000.0,
        "rad/s",
        "Upper edge of the Oustaloup band (method 1)",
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
    model_identifier: "fopd",
    description: "Fractional PD kp(1 + kd s^mu), Grunwald-Letnikov or Oustaloup discretization (Birs et al., integer vs fractional PD for vibration suppression, eq. 16)",
    variables: &VARIABLES,
    feedthrough: &[&[R as u32, Y as u32]],
    default_step: 0.001,
    default_stop: 2.0,
    variable_step: false,
    new: || Box::new(Fopd::default()),
    guid_cache: OnceLock::new(),
};

/// Grünwald–Letnikov state: the last inputs in a ring buffer.
#[derive(Debug, Clone, Default)]
struct Gl {
    /// w_j h^{−μ}, recomputed when h is first known.
    weights: Vec<f64>,
    mu: f64,
    /// e(t_{k−1}), e(t_{k−2}), … stored circularly; `head` is where the newest goes next.
    history: Vec<f64>,
    head: usize,
}

impl Gl {
    /// h^{−μ} Σ w_j e_{k−j} with e_k = `current`.
    fn derivative(&self, current: f64) -> f64 {
        let Some((w0, rest)) = self.weights.split_first() else {
            return 0.0;
        };
        let mut acc = w0 * current;
        // The newest sample is at head − 1, then downwards, then wrapping from the end.
        let (newest, oldest) = self.history.split_at(self.head);
        for (wj, e) in rest
            .iter()
            .zip(newest.iter().rev().chain(oldest.iter().rev()))
        {
            acc += wj * e;
        }
        acc
    }

    fn push(&mut self, e: f64) {
        if self.history.is_empty() {
            return;
        }
        self.history[self.head] = e;
        self.head = (self.head + 1) % self.history.len();
    }
}

/// Run-time state.
#[derive(Debug, Clone, Default)]
pub struct Fopd {
    method: i32,
    kp: f64,
    kd: f64,
    bias: f64,
    limits: Option<Limits>,
    gl: Gl,
    /// h of the first step (the weights depend on it).
    h: Option<f64>,
    law: Linear,
}

/// `kp (1 + kd · ORA(s^μ))` as a SISO system (method 1).
pub fn oustaloup_transfer(
    kp: f64,
    kd: f64,
    mu: f64,
    n: usize,
    wl: f64,
    wh: f64,
) -> Result<StateSpace, String> {
    let ora = oustaloup(mu, wl, wh, n)?;
    let d = StateSpace::from_zpk(kp * kd * ora.k, &ora.zeros, &ora.poles)?;
    Ok(d.parallel(&StateSpace::gain(kp)))
}

impl Fopd {
    fn set_weights(&mut self, h: f64) {
        let scale = h.powf(-self.gl.mu);
        self.gl.weights = gl_weights(self.gl.mu, self.gl.history.len() + 1)
            .into_iter()
            .map(|w| w * scale)
            .collect();
    }
}

impl Controller for Fopd {
    fn configure(&mut self, v: &mut [f64]) -> Result<(), String> {
        let mu = v[MU];
        self.method = v[METHOD] as i32;
        self.kp = v[KP];
        self.kd = v[KD];
        self.bias = v[BIAS];
        let limits = Limits {
            on: v[LIMIT] != 0.0,
            min: v[U_MIN],
            max: v[U_MAX],
        };
        limits.validate()?;
        self.limits = Some(limits);
        if self.method == OUSTALOUP {
            let sys = error_driven(&oustaloup_transfer(
                v[KP],
                v[KD],
                mu,
                v[N] as usize,
                v[W_LOW],
                v[W_HIGH],
            )?);
            return self.law.configure(sys, limits, 0..0, v[BIAS]);
        }
        if !(mu > 0.0 && mu <= 2.0) {
            return Err(format!("mu = {mu} must be in (0, 2]"));
        }
        let memory = (v[MEMORY] as usize).saturating_sub(1);
        if self.gl.history.len() != memory || self.gl.mu != mu {
            self.gl = Gl {
                weights: Vec::new(),
                mu,
                history: vec![0.0; memory],
                head: 0,
            };
        }
        if let Some(h) = self.h {
            self.set_weights(h);
        }
        Ok(())
    }

    fn initialize(&mut self, _v: &[f64]) {
        self.h = None;
        self.gl.history.iter_mut().for_each(|e| *e = 0.0);
        self.gl.head = 0;
        self.gl.weights.clear();
        self.law.reset();
    }

    fn outputs(&self, v: &mut [f64]) {
        if self.method == OUSTALOUP {
            v[U] = self.law.output(v[R], v[Y]);
            return;
        }
        let e = v[R] - v[Y];
        // Before the first step h is unknown: the output is the proportional part (the
        // derivative of a signal that starts now is not defined until a sample interval exists).
        let d = if self.gl.weights.is_empty() {
            0.0
        } else {
            self.gl.derivative(e)
        };
        let u = self.bias + self.kp * (e + self.kd * d);
        v[U] = self.limits.map_or(u, |l| l.clamp(u));
    }

    fn step(&mut self, v: &[f64], h: f64) -> Result<(), String> {
        match self.h {
            None => {
                self.h = Some(h);
                if self.method != OUSTALOUP {
                    self.set_weights(h);
                }
            }
            Some(h0) if (h - h0).abs() > 1e-9 * h0 => {
                return Err(format!(
                    "communicationStepSize = {h} differs from the first step {h0}; this FMU needs a fixed step (canHandleVariableCommunicationStepSize=\"false\")"
                ));
            }
            Some(_) => {}
        }
        if self.method == OUSTALOUP {
            return self.law.step(v[R], v[Y], h);
        }
        self.gl.push(v[R] - v[Y]);
        Ok(())
    }

    fn state(&self) -> Vec<f64> {
        // [h or 0, head, history...] for GL; the block state for Oustaloup.
        let mut s = vec![self.h.unwrap_or(0.0)];
        if self.method == OUSTALOUP {
            s.extend(self.law.state());
        } else {
            s.push(self.gl.head as f64);
            s.extend(&self.gl.history);
        }
        s
    }

    fn set_state(&mut self, s: &[f64]) -> Result<(), String> {
        let (&h, rest) = s.split_first().ok_or("empty FOPD state")?;
        self.h = (h > 0.0).then_some(h);
        if self.method == OUSTALOUP {
            self.law.set_state(rest)?;
            return Ok(());
        }
        let (&head, hist) = rest
            .split_first()
            .ok_or("FOPD state lacks the history head")?;
        if hist.len() != self.gl.history.len()
            || !(head >= 0.0 && (head as usize) < hist.len().max(1))
        {
            return Err(format!(
                "FOPD history has {} samples, expected {}",
                hist.len(),
                self.gl.history.len()
            ));
        }
        self.gl.history.copy_from_slice(hist);
        self.gl.head = head as usize;
        match self.h {
            Some(h) => self.set_weights(h),
            None => self.gl.weights.clear(),
        }
        Ok(())
    }
}

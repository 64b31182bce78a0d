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

use control_math::statespace::Ss;
use fmi2_export::ModelError;

use std::borrow::Cow;

use crate::controller::{Controller, ControllerInfo, Factory, GENERATION_TOOL};
use crate::controllers::limits::{self, Limits};
use crate::controllers::linear::{Linear, error_driven};
use crate::controllers::pd;
use crate::controllers::siso::{self, R, Signals, U, Y};
use crate::math::fractional::{gl_weights, oustaloup};
use crate::math::lti::realize;
use crate::variables::Variable;

const KP: usize = 3;
const KD: usize = 4;
const MU: usize = 5;
const METHOD: usize = 6;
const MEMORY: usize = 7;
const N: usize = 8;
const W_LOW: usize = 9;
const W_HIGH: usize = 10;
const BIAS: usize = 11;
const LIMIT: usize = siso::first_limit(&VARIABLES);

/// `method` value for Grünwald–Letnikov.
pub const GRUNWALD_LETNIKOV: i32 = 0;
/// `method` value for Oustaloup + ZOH.
pub const OUSTALOUP: i32 = 1;

/// The interface; position = value reference.
pub static VARIABLES: [Variable; 15] = siso::table(
    Signals {
        u: "Coil voltage u = u_bias + kp (1 + kd D^mu) e",
        ..pd::BEAM
    },
    [
        Variable::tunable(
            "kp",
            KP as u32,
            465.9,
            "1",
            "Proportional gain (paper 003, eq. 16)",
        ),
        Variable::tunable(
            "kd",
            KD as u32,
            1.65,
            "1",
            "Derivative gain, unit s^mu (eq. 16)",
        )
        .without_unit(),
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
        limits::bias_variable(BIAS, "V"),
    ],
    pd::COIL,
);

/// Registry entry.
pub static INFO: ControllerInfo = ControllerInfo {
    model_identifier: Cow::Borrowed("fopd"),
    description: Cow::Borrowed(
        "Fractional PD kp(1 + kd s^mu), Grunwald-Letnikov or Oustaloup discretization (Birs et al., integer vs fractional PD for vibration suppression, eq. 16)",
    ),
    generation_tool: GENERATION_TOOL,
    variables: Cow::Borrowed(&VARIABLES),
    feedthrough: &[&[R as u32, Y as u32]],
    default_step: 0.001,
    default_stop: 2.0,
    variable_step: false,
    new: Factory::Fn(|| Box::new(Fopd::default())),
    guid_cache: OnceLock::new(),
    token_cache: OnceLock::new(),
    fixed_internal_step: None,
};

/// Grünwald–Letnikov state: the last L − 1 inputs.
///
/// The history is a ring buffer stored twice (`buf[i]` and `buf[i + m]` hold the same sample), so
/// the last m samples are always the contiguous slice `buf[head..head + m]`, oldest first. The
/// weights are stored in the matching order, which turns the convolution into one dot product
/// over two slices that the compiler vectorizes (four partial sums).
#[derive(Debug, Clone, Default)]
struct Gl {
    /// h^{−μ} w_0 (for the current sample).
    w0: f64,
    /// h^{−μ} w_j for j = m..1 (oldest sample first), m = history length.
    w_rev: Vec<f64>,
    mu: f64,
    /// Number of past samples kept (L − 1).
    m: usize,
    buf: Vec<f64>,
    /// Index of the oldest sample in `buf[..m]`; the next sample overwrites it.
    head: usize,
}

impl Gl {
    fn new(mu: f64, m: usize) -> Self {
        Gl {
            w0: 0.0,
            w_rev: Vec::new(),
            mu,
            m,
            buf: vec![0.0; 2 * m],
            head: 0,
        }
    }

    fn has_weights(&self) -> bool {
        !self.w_rev.is_empty() || (self.m == 0 && self.w0 != 0.0)
    }

    fn set_weights(&mut self, h: f64) {
        let scale = h.powf(-self.mu);
        let w = gl_weights(self.mu, self.m + 1);
        self.w0 = w[0] * scale;
        self.w_rev = w[1..].iter().rev().map(|x| x * scale).collect();
    }

    /// The ring buffer as stored (`head` marks the oldest sample), for snapshots.
    fn window_in_storage_order(&self) -> &[f64] {
        &self.buf[..self.m]
    }

    fn clear_weights(&mut self) {
        self.w0 = 0.0;
        self.w_rev.clear();
    }

    /// Samples oldest first.
    fn window(&self) -> &[f64] {
        &self.buf[self.head..self.head + self.m]
    }

    /// h^{−μ} Σ w_j e_{k−j} with e_k = `current`.
    fn derivative(&self, current: f64) -> f64 {
        let (w, x) = (&self.w_rev, self.window());
        let mut acc = [0.0; 4];
        let (wc, xc) = (w.chunks_exact(4), x.chunks_exact(4));
        let (wr, xr) = (wc.remainder(), xc.remainder());
        for (a, b) in wc.zip(xc) {
            for k in 0..4 {
                acc[k] += a[k] * b[k];
            }
        }
        let tail: f64 = wr.iter().zip(xr).map(|(a, b)| a * b).sum();
        self.w0 * current + (acc[0] + acc[1]) + (acc[2] + acc[3]) + tail
    }

    fn push(&mut self, e: f64) {
        if self.m == 0 {
            return;
        }
        self.buf[self.head] = e;
        self.buf[self.head + self.m] = e;
        self.head = (self.head + 1) % self.m;
    }
}

/// Run-time state.
#[derive(Debug, Clone, Default)]
pub struct Fopd {
    method: i32,
    kp: f64,
    kd: f64,
    bias: f64,
    limits: Limits,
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
) -> Result<Ss, ModelError> {
    let mut ora = oustaloup(mu, wl, wh, n)?;
    ora.gain *= kp * kd;
    Ok(realize(&ora)?.parallel(&Ss::gain(kp)))
}

impl Fopd {
    fn set_weights(&mut self, h: f64) {
        self.gl.set_weights(h);
    }
}

impl Controller for Fopd {
    fn configure(&mut self, v: &mut [f64]) -> Result<(), ModelError> {
        let mu = v[MU];
        self.method = v[METHOD] as i32;
        self.kp = v[KP];
        self.kd = v[KD];
        self.bias = v[BIAS];
        let limits = Limits::read(v, LIMIT);
        limits.validate()?;
        self.limits = limits;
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
            return Err(ModelError::bad_parameter("mu", mu, "must be in (0, 2]"));
        }
        let memory = (v[MEMORY] as usize).saturating_sub(1);
        if self.gl.m != memory || self.gl.mu != mu {
            self.gl = Gl::new(mu, memory);
        }
        if let Some(h) = self.h {
            self.set_weights(h);
        }
        Ok(())
    }

    fn initialize(&mut self, _v: &[f64]) {
        self.h = None;
        self.gl.buf.iter_mut().for_each(|e| *e = 0.0);
        self.gl.head = 0;
        self.gl.clear_weights();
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
        let d = if self.gl.has_weights() {
            self.gl.derivative(e)
        } else {
            0.0
        };
        let u = self.bias + self.kp * (e + self.kd * d);
        v[U] = self.limits.clamp(u);
    }

    fn step(&mut self, v: &[f64], h: f64) -> Result<(), ModelError> {
        match self.h {
            None => {
                self.h = Some(h);
                if self.method != OUSTALOUP {
                    self.set_weights(h);
                }
            }
            Some(h0) if (h - h0).abs() > 1e-9 * h0 => {
                return Err(ModelError::StepSizeChanged { h, first: h0 });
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
            s.extend(self.gl.window_in_storage_order());
        }
        s
    }

    fn set_state(&mut self, s: &[f64]) -> Result<(), ModelError> {
        let (&h, rest) = s
            .split_first()
            .ok_or(ModelError::MalformedState("empty FOPD state"))?;
        self.h = (h > 0.0).then_some(h);
        if self.method == OUSTALOUP {
            self.law.set_state(rest)?;
            return Ok(());
        }
        let (&head, hist) = rest
            .split_first()
            .ok_or(ModelError::MalformedState("FOPD state lacks the history head"))?;
        let m = self.gl.m;
        if hist.len() != m || !(head >= 0.0 && head.fract() == 0.0 && (head as usize) < m.max(1)) {
            return Err(ModelError::HistoryLength {
                model: "FOPD",
                expected: m,
                got: hist.len(),
            });
        }
        self.gl.buf[..m].copy_from_slice(hist);
        self.gl.buf[m..].copy_from_slice(hist);
        self.gl.head = head as usize;
        match self.h {
            Some(h) => self.set_weights(h),
            None => self.gl.clear_weights(),
        }
        Ok(())
    }
}

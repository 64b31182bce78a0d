//! The run-time core shared by the rational controllers: a two-input (r, y) state-space law,
//! discretized exactly at the communication step, with optional output limits and
//! conditional-integration anti-windup on the states that form the integral action.

use std::ops::Range;

use control_math::statespace::{Ss, error_feedback};
use fmi2_export::ModelError;
use nalgebra::DMatrix;

use crate::controller::Controller;
use crate::controllers::limits::Limits;
use crate::controllers::siso::{R, U, Y};
use crate::math::lti::Block;

/// A SISO law `C(s)` acting on the error: inputs `[r, y]`, `u = C(s)(r − y)`.
pub fn error_driven(c: &Ss) -> Ss {
    error_feedback(c, None)
}

/// `u = C(s)(F(s) r − y)` with the reference prefilter `F(s) = 1/(tau s + 1)`; the prefilter's
/// state comes first, and it is the prefilter's output (so it can start at the first
/// measurement). `tau = 0` means no prefilter.
pub fn with_prefilter(c: &Ss, tau: f64) -> Ss {
    if tau == 0.0 {
        return error_driven(c);
    }
    let f = Ss {
        a: DMatrix::from_element(1, 1, -1.0 / tau),
        b: DMatrix::from_element(1, 1, 1.0 / tau),
        c: DMatrix::from_element(1, 1, 1.0),
        d: DMatrix::from_element(1, 1, 0.0),
    };
    error_feedback(c, Some(&f))
}

/// A configured linear law with limits. The default is unconfigured: output 0 (plus no bias),
/// limits off, nothing held.
#[derive(Debug, Clone, Default)]
pub struct Linear {
    block: Option<Block>,
    limits: Limits,
    hold: Range<usize>,
    bias: f64,
}

impl Linear {
    /// Installs a (new) realization; keeps the state when the order is unchanged. `hold` are the
    /// states frozen by anti-windup; `bias` is added to the output before limiting.
    pub fn configure(
        &mut self,
        sys: Ss,
        limits: Limits,
        hold: Range<usize>,
        bias: f64,
    ) -> Result<(), ModelError> {
        limits.validate()?;
        if hold.end > sys.order() {
            return Err(ModelError::Internal("anti-windup states out of range"));
        }
        match &mut self.block {
            Some(b) => b.set_system(sys),
            None => self.block = Some(Block::new(sys)),
        }
        self.limits = limits;
        self.hold = hold;
        self.bias = bias;
        Ok(())
    }

    fn unclamped(&self, r: f64, y: f64) -> f64 {
        self.bias + self.block.as_ref().map_or(0.0, |b| b.output(0, &[r, y]))
    }

    /// The output for the current state and inputs.
    pub fn output(&self, r: f64, y: f64) -> f64 {
        self.limits.clamp(self.unclamped(r, y))
    }

    /// Sets the state (e.g. the prefilter or noise filter at the initial measurement).
    pub fn set_state(&mut self, x: &[f64]) -> Result<(), ModelError> {
        configured(&mut self.block)?.set_state(x)
    }

    /// Zeroes the state.
    pub fn reset(&mut self) {
        if let Some(b) = self.block.as_mut() {
            let n = b.state().len();
            let _ = b.set_state(&vec![0.0; n]);
        }
    }

    /// The state.
    pub fn state(&self) -> Vec<f64> {
        self.block
            .as_ref()
            .map_or_else(Vec::new, |b| b.state().to_vec())
    }

    /// One exact ZOH step; with limits on, the `hold` states keep their values if the output is
    /// saturated and their change would push it further out.
    pub fn step(&mut self, r: f64, y: f64, h: f64) -> Result<(), ModelError> {
        if !self.limits.on || self.hold.is_empty() {
            return configured(&mut self.block)?.step(&[r, y], h);
        }
        let u0 = self.unclamped(r, y);
        let block = configured(&mut self.block)?;
        let before: Vec<f64> = block.state()[self.hold.clone()].to_vec();
        block.step(&[r, y], h)?;
        let sys = block.system();
        let du: f64 = self
            .hold
            .clone()
            .zip(&before)
            .map(|(i, old)| sys.c[(0, i)] * (block.state()[i] - old))
            .sum();
        if self.limits.hold_integrator(u0, du) {
            let mut x = block.state().to_vec();
            x[self.hold.clone()].copy_from_slice(&before);
            block.set_state(&x)?;
        }
        Ok(())
    }
}

/// The configured block, or why there is none yet.
fn configured(block: &mut Option<Block>) -> Result<&mut Block, ModelError> {
    block
        .as_mut()
        .ok_or(ModelError::NotConfigured("not configured"))
}

/// What [`LinearLaw::realize`] derives from the parameters: the two-input system, the states
/// anti-windup freezes, and the output offset.
#[derive(Debug, Clone)]
pub struct Realization {
    /// Inputs `[r, y]`, output `u` before the bias and the limits.
    pub sys: Ss,
    /// The states that form the integral action (empty: a pure clamp).
    pub hold: Range<usize>,
    /// Added to the output before limiting.
    pub bias: f64,
}

/// The part of a rational SISO controller that is its own: how the parameters become a
/// realization, and where the state starts. Everything else (limits, exact discretization,
/// outputs, snapshots) is the same for all of them and lives in [`LinearController`], so a law
/// file holds the law and nothing that could drift from its siblings.
pub trait LinearLaw: Default + Send {
    /// Value reference of the `limit` variable (see [`crate::controllers::limits::variables`]).
    const LIMIT: usize;

    /// The realization for the parameters in `v`; may write calculated parameters into `v`.
    fn realize(&mut self, v: &mut [f64]) -> Result<Realization, ModelError>;

    /// Puts the state at its initial value for the inputs in `v`; by default all zero.
    fn initialize(&self, law: &mut Linear, _v: &[f64]) {
        law.reset();
    }
}

/// A [`Controller`] made of one [`Linear`] law described by `L`.
#[derive(Debug, Clone, Default)]
pub struct LinearController<L> {
    spec: L,
    law: Linear,
}

impl<L: LinearLaw> Controller for LinearController<L> {
    fn configure(&mut self, v: &mut [f64]) -> Result<(), ModelError> {
        let r = self.spec.realize(v)?;
        let limits = Limits::read(v, L::LIMIT);
        self.law.configure(r.sys, limits, r.hold, r.bias)
    }

    fn initialize(&mut self, v: &[f64]) {
        self.spec.initialize(&mut self.law, v);
    }

    fn outputs(&self, v: &mut [f64]) {
        v[U] = self.law.output(v[R], v[Y]);
    }

    fn step(&mut self, v: &[f64], h: f64) -> Result<(), ModelError> {
        self.law.step(v[R], v[Y], h)
    }

    fn state(&self) -> Vec<f64> {
        self.law.state()
    }

    fn set_state(&mut self, s: &[f64]) -> Result<(), ModelError> {
        self.law.set_state(s)
    }
}

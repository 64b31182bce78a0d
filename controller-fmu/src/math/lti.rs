//! Exact zero-order-hold stepping of control-math's state-space systems at run time.
//!
//! With the inputs held over a step of length h (FMI 2.0 CS without input interpolation),
//! `x(t+h) = e^{Ah} x(t) + ∫₀ʰ e^{Aτ} dτ B u` is exact, so a controller discretized this way
//! equals its continuous law at every sample instant; Tustin or Euler would not. Φ and Γ come
//! from [`Ss::zoh`] and are cached per h, so a master that changes h pays one exponential per
//! distinct step size and a step at a known h does not allocate.
//!
//! Realizations come from [`Ss::from_zpk`] (first- and second-order sections in series): the
//! approximations' zeros and poles spread over several decades, where a single companion form
//! would be badly conditioned.

use std::sync::Arc;

use control_math::statespace::Ss;
use control_math::zpk::Zpk;
use fmi2_export::ModelError;
use nalgebra::DMatrix;
use num_complex::Complex64;

/// The cascade realization of `z`, with the error as an FMU's.
pub fn realize(z: &Zpk) -> Result<Ss, ModelError> {
    Ss::from_zpk(z).map_err(ModelError::numerics)
}

/// Transfer matrix entry (output i, input j) at s: `C (sI − A)⁻¹ B + D`, for checking a
/// realization against the law it stands for. `None` if s is an eigenvalue of A.
pub fn freq(sys: &Ss, i: usize, j: usize, s: Complex64) -> Option<Complex64> {
    let n = sys.order();
    let d = Complex64::new(sys.d[(i, j)], 0.0);
    if n == 0 {
        return Some(d);
    }
    let m = DMatrix::from_fn(n, n, |r, c| {
        let diag = if r == c { s } else { Complex64::new(0.0, 0.0) };
        diag - sys.a[(r, c)]
    });
    let b = DMatrix::from_fn(n, 1, |r, _| Complex64::new(sys.b[(r, j)], 0.0));
    let x = m.lu().solve(&b)?;
    Some(d + (0..n).map(|r| x[r] * sys.c[(i, r)]).sum::<Complex64>())
}

/// Φ and Γ of one step size, row-major so a step is a pair of contiguous dot products.
#[derive(Debug, Clone)]
struct Discrete {
    h: f64,
    phi: Vec<f64>,
    gamma: Vec<f64>,
}

/// A discretized system with its state: what a controller steps at run time.
#[derive(Debug, Clone)]
pub struct Block {
    sys: Ss,
    x: Vec<f64>,
    scratch: Vec<f64>,
    cache: Option<Discrete>,
}

impl Block {
    /// A block at zero state.
    pub fn new(sys: Ss) -> Self {
        let n = sys.order();
        Block {
            sys,
            x: vec![0.0; n],
            scratch: vec![0.0; n],
            cache: None,
        }
    }

    /// The continuous system.
    pub fn system(&self) -> &Ss {
        &self.sys
    }

    /// Replaces the system, keeping the state if the order is unchanged (a retuned gain must
    /// not reset the controller).
    pub fn set_system(&mut self, sys: Ss) {
        if sys.order() != self.sys.order() {
            self.x = vec![0.0; sys.order()];
            self.scratch = vec![0.0; sys.order()];
        }
        if sys != self.sys {
            self.cache = None;
        }
        self.sys = sys;
    }

    /// The state vector.
    pub fn state(&self) -> &[f64] {
        &self.x
    }

    /// Sets the state; fails on a length mismatch.
    pub fn set_state(&mut self, x: &[f64]) -> Result<(), ModelError> {
        if x.len() != self.x.len() {
            return Err(ModelError::StateEntries {
                expected: self.x.len(),
                got: x.len(),
            });
        }
        self.x.copy_from_slice(x);
        Ok(())
    }

    /// Output i for inputs `u` at the current state: `C x + D u`.
    pub fn output(&self, i: usize, u: &[f64]) -> f64 {
        // Row iterators rather than (i, j) indexing: no bounds check per term in the hot path.
        let s = &self.sys;
        let cx: f64 = s.c.row(i).iter().zip(&self.x).map(|(c, x)| c * x).sum();
        let du: f64 = s.d.row(i).iter().zip(u).map(|(d, u)| d * u).sum();
        cx + du
    }

    /// Advances by h with `u` held; recomputes Φ, Γ only when h changes.
    pub fn step(&mut self, u: &[f64], h: f64) -> Result<(), ModelError> {
        let n = self.x.len();
        if n == 0 {
            return Ok(());
        }
        if self.cache.as_ref().is_none_or(|d| d.h != h) {
            let (phi, gamma) = self.sys.zoh(h).map_err(|e| ModelError::Discretization {
                h,
                cause: Arc::new(e),
            })?;
            // nalgebra stores column-major: the transpose's storage is the row-major order.
            self.cache = Some(Discrete {
                h,
                phi: phi.transpose().as_slice().to_vec(),
                gamma: gamma.transpose().as_slice().to_vec(),
            });
        }
        let Some(d) = &self.cache else {
            return Err(ModelError::Internal("no discretization"));
        };
        let m = self.sys.b.ncols();
        for i in 0..n {
            let mut v = 0.0;
            for (p, x) in d.phi[i * n..(i + 1) * n].iter().zip(&self.x) {
                v += p * x;
            }
            for (g, uj) in d.gamma[i * m..(i + 1) * m].iter().zip(u) {
                v += g * uj;
            }
            self.scratch[i] = v;
        }
        std::mem::swap(&mut self.x, &mut self.scratch);
        if self.x.iter().all(|x| x.is_finite()) {
            Ok(())
        } else {
            Err(ModelError::NonFiniteState("controller"))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn realization_has_the_transfer_function() {
        let z = Zpk {
            gain: 2.5,
            zeros: vec![
                Complex64::new(-3.0, 0.0),
                Complex64::new(-1.0, 2.0),
                Complex64::new(-1.0, -2.0),
            ],
            poles: vec![
                Complex64::new(-0.5, 0.0),
                Complex64::new(-40.0, 0.0),
                Complex64::new(-2.0, 5.0),
                Complex64::new(-2.0, -5.0),
            ],
        };
        let sys = realize(&z).unwrap();
        for w in [0.01, 0.3, 1.0, 7.0, 100.0] {
            let s = Complex64::new(0.0, w);
            let (got, want) = (freq(&sys, 0, 0, s).unwrap(), z.eval(s));
            assert!(
                (got - want).norm() < 1e-12 * want.norm(),
                "w = {w}: {got} vs {want}"
            );
        }
    }

    #[test]
    fn step_of_first_order_lag_is_exact_and_follows_h() {
        // 1/(s + 2): x+ = e^{-2h} x + (1 - e^{-2h})/2 u, y = x.
        let z = Zpk {
            gain: 1.0,
            zeros: vec![],
            poles: vec![Complex64::new(-2.0, 0.0)],
        };
        let mut b = Block::new(realize(&z).unwrap());
        let mut want = 0.0;
        for h in [0.1, 0.1, 0.25] {
            b.step(&[3.0], h).unwrap();
            let e = (-2.0 * h).exp();
            want = e * want + (1.0 - e) / 2.0 * 3.0;
            assert!((b.output(0, &[3.0]) - want).abs() < 1e-15, "h = {h}");
        }
    }
}

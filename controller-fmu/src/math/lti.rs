//! Continuous-time state-space systems and their exact zero-order-hold discretization.
//!
//! With the inputs held over a step of length h (FMI 2.0 CS without input interpolation),
//! `x(t+h) = e^{Ah} x(t) + ∫₀ʰ e^{Aτ} dτ B u` is exact, so a controller discretized this way
//! equals its continuous law at every sample instant; Tustin or Euler would not. Φ and Γ come
//! from one matrix exponential of `[[A, B], [0, 0]]·h` (Van Loan) and are cached per h, so a
//! master that changes h pays one exponential per distinct step size.
//!
//! Realizations are built from first- and second-order sections in series: the approximations'
//! zeros and poles spread over several decades, where a single companion form would be badly
//! conditioned.

use super::matrix::{Matrix, expm};
use super::poly::Complex;

/// `x' = A x + B u`, `y = C x + D u`.
#[derive(Debug, Clone, PartialEq)]
pub struct StateSpace {
    /// n × n.
    pub a: Matrix,
    /// n × m.
    pub b: Matrix,
    /// p × n.
    pub c: Matrix,
    /// p × m.
    pub d: Matrix,
}

impl StateSpace {
    /// Number of states.
    pub fn order(&self) -> usize {
        self.a.rows
    }

    /// A static SISO gain.
    pub fn gain(k: f64) -> Self {
        StateSpace {
            a: Matrix::zeros(0, 0),
            b: Matrix::zeros(0, 1),
            c: Matrix::zeros(1, 0),
            d: Matrix {
                rows: 1,
                cols: 1,
                data: vec![k],
            },
        }
    }

    /// SISO `(b1 s + b0) / (s + a0)` (first order, proper).
    fn first_order(b1: f64, b0: f64, a0: f64) -> Self {
        StateSpace {
            a: Matrix {
                rows: 1,
                cols: 1,
                data: vec![-a0],
            },
            b: Matrix {
                rows: 1,
                cols: 1,
                data: vec![1.0],
            },
            c: Matrix {
                rows: 1,
                cols: 1,
                data: vec![b0 - b1 * a0],
            },
            d: Matrix {
                rows: 1,
                cols: 1,
                data: vec![b1],
            },
        }
    }

    /// SISO `(b2 s² + b1 s + b0) / (s² + a1 s + a0)` in controllable canonical form.
    fn second_order(b2: f64, b1: f64, b0: f64, a1: f64, a0: f64) -> Self {
        StateSpace {
            a: Matrix {
                rows: 2,
                cols: 2,
                data: vec![0.0, 1.0, -a0, -a1],
            },
            b: Matrix {
                rows: 2,
                cols: 1,
                data: vec![0.0, 1.0],
            },
            c: Matrix {
                rows: 1,
                cols: 2,
                data: vec![b0 - b2 * a0, b1 - b2 * a1],
            },
            d: Matrix {
                rows: 1,
                cols: 1,
                data: vec![b2],
            },
        }
    }

    /// SISO `k · ∏(s − zᵢ) / ∏(s − pᵢ)` as a cascade of sections. Complex roots must come in
    /// conjugate pairs; the system must be proper (no more zeros than poles).
    pub fn from_zpk(k: f64, zeros: &[Complex], poles: &[Complex]) -> Result<Self, String> {
        if zeros.len() > poles.len() {
            return Err(format!(
                "{} zeros but {} poles: not proper",
                zeros.len(),
                poles.len()
            ));
        }
        let zq = quadratics(zeros)?;
        let mut pq = quadratics(poles)?;
        // Pair each numerator factor with a denominator factor of the same degree when possible.
        let mut sys = StateSpace::gain(k);
        let mut numer = zq;
        // Second-order denominators first take second-order numerators, then pairs of first-order.
        pq.sort_by_key(|q| std::cmp::Reverse(q.len()));
        for den in pq {
            let section = if den.len() == 3 {
                let num = take_degree(&mut numer, 2);
                let (b2, b1, b0) = match num.len() {
                    3 => (num[2], num[1], num[0]),
                    2 => (0.0, num[1], num[0]),
                    _ => (0.0, 0.0, num.first().copied().unwrap_or(1.0)),
                };
                StateSpace::second_order(b2, b1, b0, den[1], den[0])
            } else {
                let num = take_degree(&mut numer, 1);
                let (b1, b0) = if num.len() == 2 {
                    (num[1], num[0])
                } else {
                    (0.0, 1.0)
                };
                StateSpace::first_order(b1, b0, den[0])
            };
            sys = sys.series(&section);
        }
        if !numer.is_empty() {
            return Err("internal: unmatched numerator factors".into());
        }
        Ok(sys)
    }

    /// `next ∘ self`: the output of `self` drives `next`.
    pub fn series(&self, next: &StateSpace) -> StateSpace {
        let (n1, n2) = (self.order(), next.order());
        let m = self.b.cols;
        let p = next.c.rows;
        let n = n1 + n2;
        let mut a = Matrix::zeros(n, n);
        let mut b = Matrix::zeros(n, m);
        let mut c = Matrix::zeros(p, n);
        let b2c1 = next.b.mul(&self.c);
        let b2d1 = next.b.mul(&self.d);
        let d2c1 = next.d.mul(&self.c);
        for i in 0..n1 {
            for j in 0..n1 {
                *a.at_mut(i, j) = self.a.at(i, j);
            }
            for j in 0..m {
                *b.at_mut(i, j) = self.b.at(i, j);
            }
        }
        for i in 0..n2 {
            for j in 0..n1 {
                *a.at_mut(n1 + i, j) = b2c1.at(i, j);
            }
            for j in 0..n2 {
                *a.at_mut(n1 + i, n1 + j) = next.a.at(i, j);
            }
            for j in 0..m {
                *b.at_mut(n1 + i, j) = b2d1.at(i, j);
            }
        }
        for i in 0..p {
            for j in 0..n1 {
                *c.at_mut(i, j) = d2c1.at(i, j);
            }
            for j in 0..n2 {
                *c.at_mut(i, n1 + j) = next.c.at(i, j);
            }
        }
        StateSpace {
            a,
            b,
            c,
            d: next.d.mul(&self.d),
        }
    }

    /// `self + other` (same inputs, outputs added).
    pub fn parallel(&self, other: &StateSpace) -> StateSpace {
        let (n1, n2) = (self.order(), other.order());
        let n = n1 + n2;
        let (m, p) = (self.b.cols, self.c.rows);
        let mut a = Matrix::zeros(n, n);
        let mut b = Matrix::zeros(n, m);
        let mut c = Matrix::zeros(p, n);
        for (off, s) in [(0, self), (n1, other)] {
            for i in 0..s.order() {
                for j in 0..s.order() {
                    *a.at_mut(off + i, off + j) = s.a.at(i, j);
                }
                for j in 0..m {
                    *b.at_mut(off + i, j) = s.b.at(i, j);
                }
            }
            for i in 0..p {
                for j in 0..s.order() {
                    *c.at_mut(i, off + j) = s.c.at(i, j);
                }
            }
        }
        StateSpace {
            a,
            b,
            c,
            d: self.d.add_scaled(1.0, &other.d),
        }
    }

    /// Scales the output.
    pub fn scale_output(&self, k: f64) -> StateSpace {
        StateSpace {
            c: self.c.scale(k),
            d: self.d.scale(k),
            ..self.clone()
        }
    }

    /// Φ = e^{Ah} and Γ = ∫₀ʰ e^{Aτ} dτ B.
    pub fn zoh(&self, h: f64) -> Option<(Matrix, Matrix)> {
        let (n, m) = (self.order(), self.b.cols);
        let mut big = Matrix::zeros(n + m, n + m);
        for i in 0..n {
            for j in 0..n {
                *big.at_mut(i, j) = self.a.at(i, j) * h;
            }
            for j in 0..m {
                *big.at_mut(i, n + j) = self.b.at(i, j) * h;
            }
        }
        let e = expm(&big)?;
        Some((e.block(0, 0, n, n), e.block(0, n, n, m)))
    }

    /// Evaluates the transfer matrix entry (output i, input j) at s (for tests and checks).
    pub fn freq(&self, i: usize, j: usize, s: Complex) -> Option<Complex> {
        // (sI − A)^{-1} B column j via a real 2n system for the complex solve.
        let n = self.order();
        let mut big = Matrix::zeros(2 * n, 2 * n);
        let mut rhs = Matrix::zeros(2 * n, 1);
        for r in 0..n {
            for c in 0..n {
                let a = -self.a.at(r, c) + if r == c { s.re } else { 0.0 };
                let im = if r == c { s.im } else { 0.0 };
                *big.at_mut(r, c) = a;
                *big.at_mut(r, n + c) = -im;
                *big.at_mut(n + r, c) = im;
                *big.at_mut(n + r, n + c) = a;
            }
            *rhs.at_mut(r, 0) = self.b.at(r, j);
        }
        let x = if n == 0 {
            Matrix::zeros(0, 1)
        } else {
            big.solve(&rhs)?
        };
        let mut out = Complex::real(self.d.at(i, j));
        for r in 0..n {
            out = out
                + Complex::new(
                    self.c.at(i, r) * x.at(r, 0),
                    self.c.at(i, r) * x.at(n + r, 0),
                );
        }
        Some(out)
    }
}

/// Groups roots into real factors, each as ascending coefficients: `[-r, 1]` for a real root,
/// `[|z|², −2 Re z, 1]` for a conjugate pair.
fn quadratics(roots: &[Complex]) -> Result<Vec<Vec<f64>>, String> {
    let mut out = Vec::new();
    let mut used = vec![false; roots.len()];
    for i in 0..roots.len() {
        if used[i] {
            continue;
        }
        used[i] = true;
        let r = roots[i];
        if r.im == 0.0 {
            out.push(vec![-r.re, 1.0]);
            continue;
        }
        let partner = (0..roots.len()).find(|&j| !used[j] && roots[j] == r.conj());
        let Some(j) = partner else {
            return Err(format!("complex root {r:?} has no conjugate"));
        };
        used[j] = true;
        out.push(vec![r.re * r.re + r.im * r.im, -2.0 * r.re, 1.0]);
    }
    Ok(out)
}

/// Removes numerator factors of total degree ≤ `degree` and multiplies them.
fn take_degree(factors: &mut Vec<Vec<f64>>, degree: usize) -> Vec<f64> {
    let mut acc = vec![1.0];
    let mut left = degree;
    while left > 0 {
        let Some(pos) = factors
            .iter()
            .position(|f| f.len() - 1 == left)
            .or_else(|| factors.iter().position(|f| f.len() - 1 <= left))
        else {
            break;
        };
        let f = factors.remove(pos);
        left -= f.len() - 1;
        acc = super::poly::mul(&acc, &f);
    }
    acc
}

/// A discretized system with its state: what a controller steps at run time.
#[derive(Debug, Clone)]
pub struct Block {
    sys: StateSpace,
    x: Vec<f64>,
    scratch: Vec<f64>,
    cache: Option<(f64, Matrix, Matrix)>,
}

impl Block {
    /// A block at zero state.
    pub fn new(sys: StateSpace) -> Self {
        let n = sys.order();
        Block {
            sys,
            x: vec![0.0; n],
            scratch: vec![0.0; n],
            cache: None,
        }
    }

    /// The continuous system.
    pub fn system(&self) -> &StateSpace {
        &self.sys
    }

    /// Replaces the system, keeping the state if the order is unchanged (a retuned gain must
    /// not reset the controller).
    pub fn set_system(&mut self, sys: StateSpace) {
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
    pub fn set_state(&mut self, x: &[f64]) -> Result<(), String> {
        if x.len() != self.x.len() {
            return Err(format!(
                "state has {} entries, expected {}",
                x.len(),
                self.x.len()
            ));
        }
        self.x.copy_from_slice(x);
        Ok(())
    }

    /// Output i for inputs `u` at the current state: `C x + D u`.
    pub fn output(&self, i: usize, u: &[f64]) -> f64 {
        let s = &self.sys;
        let mut y = 0.0;
        for (j, x) in self.x.iter().enumerate() {
            y += s.c.at(i, j) * x;
        }
        for (j, uj) in u.iter().enumerate() {
            y += s.d.at(i, j) * uj;
        }
        y
    }

    /// Advances by h with `u` held; recomputes Φ, Γ only when h changes.
    pub fn step(&mut self, u: &[f64], h: f64) -> Result<(), String> {
        let n = self.x.len();
        if n == 0 {
            return Ok(());
        }
        if self.cache.as_ref().is_none_or(|(ch, _, _)| *ch != h) {
            let (phi, gamma) = self
                .sys
                .zoh(h)
                .ok_or_else(|| format!("the discretization at h = {h} is not finite"))?;
            self.cache = Some((h, phi, gamma));
        }
        let Some((_, phi, gamma)) = &self.cache else {
            return Err("internal: no discretization".into());
        };
        for i in 0..n {
            let mut v = 0.0;
            let row = &phi.data[i * n..(i + 1) * n];
            for (p, x) in row.iter().zip(&self.x) {
                v += p * x;
            }
            let grow = &gamma.data[i * gamma.cols..(i + 1) * gamma.cols];
            for (g, uj) in grow.iter().zip(u) {
                v += g * uj;
            }
            self.scratch[i] = v;
        }
        std::mem::swap(&mut self.x, &mut self.scratch);
        if self.x.iter().all(|x| x.is_finite()) {
            Ok(())
        } else {
            Err("the controller state became non-finite".into())
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn zpk_realization_has_the_transfer_function() {
        let zeros = [
            Complex::real(-3.0),
            Complex::new(-1.0, 2.0),
            Complex::new(-1.0, -2.0),
        ];
        let poles = [
            Complex::real(-0.5),
            Complex::real(-40.0),
            Complex::new(-2.0, 5.0),
            Complex::new(-2.0, -5.0),
        ];
        let sys = StateSpace::from_zpk(2.5, &zeros, &poles).unwrap();
        for w in [0.01, 0.3, 1.0, 7.0, 100.0] {
            let s = Complex::new(0.0, w);
            let mut want = Complex::real(2.5);
            for z in zeros {
                want = want * (s - z);
            }
            for p in poles {
                want = want / (s - p);
            }
            let got = sys.freq(0, 0, s).unwrap();
            assert!(
                (got - want).abs() < 1e-12 * want.abs(),
                "w = {w}: {got:?} vs {want:?}"
            );
        }
    }

    #[test]
    fn zoh_of_first_order_lag_is_exact() {
        // 1/(s + 2): x+ = e^{-2h} x + (1 - e^{-2h})/2 u.
        let sys = StateSpace::from_zpk(1.0, &[], &[Complex::real(-2.0)]).unwrap();
        let (phi, gamma) = sys.zoh(0.1).unwrap();
        let e = (-0.2f64).exp();
        assert!((phi.at(0, 0) - e).abs() < 1e-15);
        assert!((gamma.at(0, 0) - (1.0 - e) / 2.0).abs() < 1e-15);
    }
}

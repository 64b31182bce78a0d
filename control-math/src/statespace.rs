//! State-space realisations, loop interconnection and exact zero-order-hold simulation.
//!
//! Time responses of rational loops are computed from the matrix exponential: for inputs that are
//! constant between samples (steps aligned with the grid) `x[k+1] = e^{Ah} x[k] + ∫₀ʰ e^{Aτ}dτ B u[k]`
//! is the exact solution at the sample instants, with no integration error to tune.

use crate::error::{Error, Result};
use crate::poly;
use crate::tf::Tf;
use crate::zpk::Zpk;
use nalgebra::{DMatrix, DVector};
use num_complex::Complex64;

/// `x' = A x + B u`, `y = C x + D u`.
#[derive(Clone, Debug, PartialEq)]
pub struct Ss {
    /// State matrix (n×n).
    pub a: DMatrix<f64>,
    /// Input matrix (n×m).
    pub b: DMatrix<f64>,
    /// Output matrix (p×n).
    pub c: DMatrix<f64>,
    /// Feedthrough (p×m).
    pub d: DMatrix<f64>,
}

impl Ss {
    /// A static gain (no states).
    pub fn gain(k: f64) -> Self {
        Ss {
            a: DMatrix::zeros(0, 0),
            b: DMatrix::zeros(0, 1),
            c: DMatrix::zeros(1, 0),
            d: DMatrix::from_element(1, 1, k),
        }
    }

    /// Number of states.
    pub fn order(&self) -> usize {
        self.a.nrows()
    }

    /// Controllable canonical form of a proper `num/den` (the form scipy's `tf2ss` uses).
    pub fn from_polys(num: &[f64], den: &[f64]) -> Result<Self> {
        let den = poly::trim(den);
        let num = poly::trim(num);
        if den[0] == 0.0 {
            return Err(Error::InvalidArgument("zero denominator".into()));
        }
        let n = den.len() - 1;
        if num.len() > den.len() {
            return Err(Error::InvalidArgument(
                "improper transfer function (more zeros than poles) has no state space".into(),
            ));
        }
        let lead = den[0];
        let den: Vec<f64> = den.iter().map(|c| c / lead).collect();
        let mut nump = vec![0.0; n + 1 - num.len()];
        nump.extend(num.iter().map(|c| c / lead));
        let d = nump[0];
        let mut a = DMatrix::zeros(n, n);
        let mut b = DMatrix::zeros(n, 1);
        let mut c = DMatrix::zeros(1, n);
        for j in 0..n {
            a[(0, j)] = -den[j + 1];
            c[(0, j)] = nump[j + 1] - d * den[j + 1];
        }
        for i in 1..n {
            a[(i, i - 1)] = 1.0;
        }
        if n > 0 {
            b[(0, 0)] = 1.0;
        }
        Ok(Ss {
            a,
            b,
            c,
            d: DMatrix::from_element(1, 1, d),
        })
    }

    /// Cascade of first- and second-order sections: well conditioned even for orders where the
    /// expanded polynomial would not be.
    pub fn from_zpk(z: &Zpk) -> Result<Self> {
        let pole_units = units(&z.poles)?;
        let mut zero_units = units(&z.zeros)?;
        // Give each pole section the zeros it can take: pairs first, then singles.
        zero_units.sort_by_key(|u| std::cmp::Reverse(u.len()));
        let mut sections: Vec<(Vec<Complex64>, Vec<Complex64>)> =
            pole_units.into_iter().map(|p| (Vec::new(), p)).collect();
        sections.sort_by_key(|s| std::cmp::Reverse(s.1.len()));
        for zu in zero_units {
            let slot = sections
                .iter_mut()
                .find(|(zs, ps)| zs.len() + zu.len() <= ps.len());
            match slot {
                Some((zs, _)) => zs.extend(zu),
                None => {
                    return Err(Error::InvalidArgument(
                        "improper zero-pole-gain system (more zeros than poles)".into(),
                    ));
                }
            }
        }
        let mut ss = Ss::gain(z.gain);
        for (zs, ps) in sections {
            let sec = Ss::from_polys(&poly::from_roots(&zs), &poly::from_roots(&ps))?;
            ss = sec.series(&ss);
        }
        Ok(ss)
    }

    /// Realises a rational transfer-function tree (fails on fractional powers and delays: choose
    /// an approximation first, see [`crate::approx::rationalize`]).
    pub fn from_tf(tf: &Tf) -> Result<Self> {
        match tf {
            Tf::Rational { num, den } => Ss::from_polys(num, den),
            Tf::Zpk(z) => Ss::from_zpk(z),
            Tf::Product(t) => t
                .iter()
                .try_fold(Ss::gain(1.0), |acc, x| Ok(Ss::from_tf(x)?.series(&acc))),
            Tf::Sum(t) => {
                let mut it = t.iter();
                let first = it
                    .next()
                    .ok_or_else(|| Error::InvalidArgument("empty sum".into()))?;
                it.try_fold(Ss::from_tf(first)?, |acc, x| {
                    Ok(acc.parallel(&Ss::from_tf(x)?))
                })
            }
            Tf::Delay(tau) if *tau == 0.0 => Ok(Ss::gain(1.0)),
            Tf::Power(_, a) if a.fract() == 0.0 => {
                let (n, d) = tf.to_polys()?;
                Ss::from_polys(&n, &d)
            }
            _ => Err(Error::InvalidArgument(
                "no finite state space for a fractional power or a delay: rationalise first".into(),
            )),
        }
    }

    /// `other` followed by `self` (SISO: `self · other`).
    pub fn series(&self, other: &Ss) -> Ss {
        let (n1, n2) = (other.order(), self.order());
        let n = n1 + n2;
        let m = other.b.ncols();
        let p = self.c.nrows();
        let mut a = DMatrix::zeros(n, n);
        a.view_mut((0, 0), (n1, n1)).copy_from(&other.a);
        a.view_mut((n1, n1), (n2, n2)).copy_from(&self.a);
        a.view_mut((n1, 0), (n2, n1))
            .copy_from(&(&self.b * &other.c));
        let mut b = DMatrix::zeros(n, m);
        b.view_mut((0, 0), (n1, m)).copy_from(&other.b);
        b.view_mut((n1, 0), (n2, m))
            .copy_from(&(&self.b * &other.d));
        let mut c = DMatrix::zeros(p, n);
        c.view_mut((0, 0), (p, n1)).copy_from(&(&self.d * &other.c));
        c.view_mut((0, n1), (p, n2)).copy_from(&self.c);
        Ss {
            a,
            b,
            c,
            d: &self.d * &other.d,
        }
    }

    /// Parallel sum with the same input (SISO: `self + other`).
    pub fn parallel(&self, other: &Ss) -> Ss {
        let (n1, n2) = (self.order(), other.order());
        let mut a = DMatrix::zeros(n1 + n2, n1 + n2);
        a.view_mut((0, 0), (n1, n1)).copy_from(&self.a);
        a.view_mut((n1, n1), (n2, n2)).copy_from(&other.a);
        let mut b = DMatrix::zeros(n1 + n2, self.b.ncols());
        b.view_mut((0, 0), (n1, self.b.ncols())).copy_from(&self.b);
        b.view_mut((n1, 0), (n2, other.b.ncols()))
            .copy_from(&other.b);
        let mut c = DMatrix::zeros(self.c.nrows(), n1 + n2);
        c.view_mut((0, 0), (self.c.nrows(), n1)).copy_from(&self.c);
        c.view_mut((0, n1), (other.c.nrows(), n2))
            .copy_from(&other.c);
        Ss {
            a,
            b,
            c,
            d: &self.d + &other.d,
        }
    }

    /// Eigenvalues of A.
    pub fn poles(&self) -> Vec<Complex64> {
        if self.order() == 0 {
            return Vec::new();
        }
        self.a.complex_eigenvalues().iter().copied().collect()
    }

    /// True if every eigenvalue of A has a negative real part.
    pub fn is_stable(&self) -> bool {
        self.unstable_pole_count() == 0
    }

    /// Eigenvalues of A with a real part ≥ 0.
    pub fn unstable_pole_count(&self) -> usize {
        self.poles().iter().filter(|p| p.re >= 0.0).count()
    }

    /// Exact zero-order-hold discretisation at step `h`: `(e^{Ah}, ∫₀ʰ e^{Aτ}dτ B)`, from the
    /// exponential of the augmented matrix `[[A, B], [0, 0]]·h`.
    pub fn zoh(&self, h: f64) -> Result<(DMatrix<f64>, DMatrix<f64>)> {
        if !(h.is_finite() && h > 0.0) {
            return Err(Error::InvalidArgument(format!(
                "time step must be > 0, got {h}"
            )));
        }
        let (n, m) = (self.order(), self.b.ncols());
        let mut aug = DMatrix::zeros(n + m, n + m);
        aug.view_mut((0, 0), (n, n)).copy_from(&(&self.a * h));
        aug.view_mut((0, n), (n, m)).copy_from(&(&self.b * h));
        let e = aug.exp();
        if e.iter().any(|v| !v.is_finite()) {
            return Err(Error::Numerical("matrix exponential overflowed".into()));
        }
        Ok((
            e.view((0, 0), (n, n)).into_owned(),
            e.view((0, n), (n, m)).into_owned(),
        ))
    }

    /// Simulates from rest with inputs held constant over each step: `input(t_k)` gives the
    /// input vector on `[t_k, t_k + h)`. Returns the sample times and the outputs (one row per
    /// output). Exact at the samples for such piecewise-constant inputs.
    pub fn simulate(
        &self,
        t_end: f64,
        h: f64,
        input: &dyn Fn(f64) -> Vec<f64>,
    ) -> Result<(Vec<f64>, Vec<Vec<f64>>)> {
        let (ad, bd) = self.zoh(h)?;
        let steps = (t_end / h).round() as usize;
        let p = self.c.nrows();
        let m = self.b.ncols();
        let mut x = DVector::zeros(self.order());
        let mut t = Vec::with_capacity(steps + 1);
        let mut y = vec![Vec::with_capacity(steps + 1); p];
        for k in 0..=steps {
            let tk = k as f64 * h;
            let u = DVector::from_vec(input(tk));
            if u.len() != m {
                return Err(Error::InvalidArgument(format!(
                    "input has {} entries, expected {m}",
                    u.len()
                )));
            }
            let yk = &self.c * &x + &self.d * &u;
            for (row, v) in y.iter_mut().zip(yk.iter()) {
                row.push(*v);
            }
            t.push(tk);
            x = &ad * &x + &bd * &u;
        }
        Ok((t, y))
    }
}

/// Splits roots into conjugate pairs and real pairs/singles (sections of order ≤ 2).
fn units(roots: &[Complex64]) -> Result<Vec<Vec<Complex64>>> {
    let tol = 1e-9;
    let mut real: Vec<f64> = Vec::new();
    let mut upper: Vec<Complex64> = Vec::new();
    let mut lower = 0usize;
    for r in roots {
        if r.im.abs() <= tol * r.norm().max(1.0) {
            real.push(r.re);
        } else if r.im > 0.0 {
            upper.push(*r);
        } else {
            lower += 1;
        }
    }
    if lower != upper.len() {
        return Err(Error::InvalidArgument(
            "complex roots must come in conjugate pairs".into(),
        ));
    }
    real.sort_by(f64::total_cmp);
    let mut out: Vec<Vec<Complex64>> = upper.iter().map(|r| vec![*r, r.conj()]).collect();
    for ch in real.chunks(2) {
        out.push(ch.iter().map(|&x| Complex64::new(x, 0.0)).collect());
    }
    Ok(out)
}

/// A SISO controller with two inputs `[r, y]` and output `u`.
pub type TwoInputController = Ss;

/// Error-feedback controller `u = C(s)·(F(s)·r − y)` (F = 1 without prefilter) as a
/// two-input system `[r, y] → u`.
pub fn error_feedback(c: &Ss, prefilter: Option<&Ss>) -> TwoInputController {
    let f = prefilter.cloned().unwrap_or_else(|| Ss::gain(1.0));
    // e = [F, -1]·[r; y]; a two-input system (r, y) -> e:
    let nf = f.order();
    let mut b = DMatrix::zeros(nf, 2);
    b.view_mut((0, 0), (nf, 1)).copy_from(&f.b);
    let mut d = DMatrix::zeros(1, 2);
    d[(0, 0)] = f.d[(0, 0)];
    d[(0, 1)] = -1.0;
    let e = Ss {
        a: f.a.clone(),
        b,
        c: f.c.clone(),
        d,
    };
    c.series(&e)
}

/// Paper 001 eq. 13: `u = −k_p q_f − k_d q̇_f + k_i ∫(r − q_f)dt`, `q_f = y/(T_f s + 1)`. P and D act
/// on the filtered measurement, I on the error; the loop transfer is still eq. 15.
pub fn pid_filtered_measurement(kp: f64, ki: f64, kd: f64, tf: f64) -> Result<TwoInputController> {
    if tf.is_nan() || tf <= 0.0 {
        return Err(Error::InvalidArgument(
            "filter time constant T_f must be > 0".into(),
        ));
    }
    // states [∫(r − q_f), q_f]
    let a = DMatrix::from_row_slice(2, 2, &[0.0, -1.0, 0.0, -1.0 / tf]);
    let b = DMatrix::from_row_slice(2, 2, &[1.0, 0.0, 0.0, 1.0 / tf]);
    let c = DMatrix::from_row_slice(1, 2, &[ki, -kp + kd / tf]);
    let d = DMatrix::from_row_slice(1, 2, &[0.0, -kd / tf]);
    Ok(Ss { a, b, c, d })
}

/// Closes the loop of plant `g` (input `u + d`, output `y`) and a two-input controller
/// `[r, y] → u`. The result has inputs `[r, d]` and outputs `[y, u]`.
pub fn close_loop(g: &Ss, k: &TwoInputController) -> Result<Ss> {
    let (ng, nk) = (g.order(), k.order());
    let dg = g.d[(0, 0)];
    let (dkr, dky) = (k.d[(0, 0)], k.d[(0, 1)]);
    let den = 1.0 - dky * dg;
    if den.abs() < 1e-12 {
        return Err(Error::InvalidArgument(
            "algebraic loop is ill-posed (1 − D_K·D_G = 0)".into(),
        ));
    }
    // u = (C_K x_K + D_Kr r + D_Ky C_G x_G + D_Ky D_G d) / den
    let n = ng + nk;
    let mut cu = DMatrix::zeros(1, n);
    cu.view_mut((0, 0), (1, ng))
        .copy_from(&(&g.c * (dky / den)));
    cu.view_mut((0, ng), (1, nk)).copy_from(&(&k.c / den));
    let mut du = DMatrix::zeros(1, 2);
    du[(0, 0)] = dkr / den;
    du[(0, 1)] = dky * dg / den;
    // y = C_G x_G + D_G (u + d)
    let mut cy = DMatrix::zeros(1, n);
    cy.view_mut((0, 0), (1, ng)).copy_from(&g.c);
    let cy = cy + &cu * dg;
    let mut dy = &du * dg;
    dy[(0, 1)] += dg;
    let mut a = DMatrix::zeros(n, n);
    a.view_mut((0, 0), (ng, ng)).copy_from(&g.a);
    a.view_mut((ng, ng), (nk, nk)).copy_from(&k.a);
    let bg = g.b.column(0).into_owned();
    let bkr = k.b.column(0).into_owned();
    let bky = k.b.column(1).into_owned();
    let mut b = DMatrix::zeros(n, 2);
    // x_G' += B_G (u + d)
    let mut bg_full = DMatrix::zeros(n, 1);
    bg_full.view_mut((0, 0), (ng, 1)).copy_from(&bg);
    a += &bg_full * &cu;
    b += &bg_full * &du;
    {
        let mut v = b.view_mut((0, 1), (ng, 1));
        v += &bg;
    }
    // x_K' += B_Kr r + B_Ky y
    let mut bky_full = DMatrix::zeros(n, 1);
    bky_full.view_mut((ng, 0), (nk, 1)).copy_from(&bky);
    a += &bky_full * &cy;
    b += &bky_full * &dy;
    {
        let mut v = b.view_mut((ng, 0), (nk, 1));
        v += &bkr;
    }
    let mut c = DMatrix::zeros(2, n);
    c.row_mut(0).copy_from(&cy.row(0));
    c.row_mut(1).copy_from(&cu.row(0));
    let mut d = DMatrix::zeros(2, 2);
    d.row_mut(0).copy_from(&dy.row(0));
    d.row_mut(1).copy_from(&du.row(0));
    Ok(Ss { a, b, c, d })
}

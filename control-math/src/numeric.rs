//! Scalar root finding and minimisation (argmin's Brent solvers) behind two small functions, and
//! bracket scanning: every "solve" in this crate first brackets sign changes on a grid, then refines
//! each bracket to machine-level accuracy, so a reported crossover is a root, not a grid point.

use crate::error::{Error, Result, from_argmin};
use argmin::core::{CostFunction, Executor, State};
use argmin::solver::brent::{BrentOpt, BrentRoot};

struct Scalar<'a>(&'a dyn Fn(f64) -> f64);

impl CostFunction for Scalar<'_> {
    type Param = f64;
    type Output = f64;
    fn cost(&self, p: &f64) -> std::result::Result<f64, argmin::core::Error> {
        Ok((self.0)(*p))
    }
}

/// Root of `f` in `[lo, hi]` (f(lo), f(hi) of opposite signs), relative tolerance ~1e-14.
pub fn find_root(f: &dyn Fn(f64) -> f64, lo: f64, hi: f64) -> Result<f64> {
    let (flo, fhi) = (f(lo), f(hi));
    if flo == 0.0 {
        return Ok(lo);
    }
    if fhi == 0.0 {
        return Ok(hi);
    }
    if !(flo.is_finite() && fhi.is_finite()) || flo.signum() == fhi.signum() {
        return Err(Error::Numerical(format!("no sign change in [{lo}, {hi}]")));
    }
    let res = Executor::new(Scalar(f), BrentRoot::new(lo, hi, 1e-14))
        .configure(|s| s.max_iters(200))
        .run()
        .map_err(|e| from_argmin("root finding", e))?;
    res.state()
        .get_best_param()
        .copied()
        .ok_or_else(|| Error::Numerical("root finder returned no point".into()))
}

/// Minimum of `f` on `[lo, hi]` (Brent's method; returns `(x, f(x))`).
pub fn minimize(f: &dyn Fn(f64) -> f64, lo: f64, hi: f64) -> Result<(f64, f64)> {
    let res = Executor::new(Scalar(f), BrentOpt::new(lo, hi).set_tolerance(1e-12, 1e-13))
        .configure(|s| s.max_iters(300))
        .run()
        .map_err(|e| from_argmin("minimisation", e))?;
    let x = res
        .state()
        .get_best_param()
        .copied()
        .ok_or_else(|| Error::Numerical("minimiser returned no point".into()))?;
    Ok((x, f(x)))
}

/// All roots of `f` on a grid of points `xs` (ascending): every sign change refined by Brent.
pub fn all_roots(f: &dyn Fn(f64) -> f64, xs: &[f64]) -> Vec<f64> {
    let vals: Vec<f64> = xs.iter().map(|&x| f(x)).collect();
    let mut out = Vec::new();
    for i in 0..xs.len().saturating_sub(1) {
        let (a, b) = (vals[i], vals[i + 1]);
        if a == 0.0 {
            out.push(xs[i]);
        } else if a.is_finite()
            && b.is_finite()
            && a.signum() != b.signum()
            && b != 0.0
            && let Ok(r) = find_root(f, xs[i], xs[i + 1])
        {
            out.push(r);
        }
    }
    out
}

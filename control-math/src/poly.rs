//! Real polynomials with coefficients in descending powers (the numpy / python-control order,
//! so numbers can be pasted between the two without reversing).

use crate::error::{Error, Result};
use crate::jet::Jet;
use nalgebra::DMatrix;
use num_complex::Complex64;

/// Evaluates `p(x)` by Horner's rule; `p` in descending powers.
pub fn eval(p: &[f64], x: Complex64) -> Complex64 {
    p.iter()
        .fold(Complex64::new(0.0, 0.0), |acc, &c| acc * x + c)
}

/// Evaluates `p` on a jet.
pub fn eval_jet(p: &[f64], x: &Jet) -> Jet {
    p.iter()
        .fold(Jet::constant(Complex64::new(0.0, 0.0)), |acc, &c| {
            acc.mul(x).add(&Jet::constant(Complex64::new(c, 0.0)))
        })
}

/// Drops leading zero coefficients (keeps at least one coefficient).
pub fn trim(p: &[f64]) -> Vec<f64> {
    let first = p
        .iter()
        .position(|&c| c != 0.0)
        .unwrap_or(p.len().saturating_sub(1));
    if p.is_empty() {
        vec![0.0]
    } else {
        p[first..].to_vec()
    }
}

/// Degree after trimming (a zero polynomial has degree 0 here).
pub fn degree(p: &[f64]) -> usize {
    trim(p).len() - 1
}

/// Product.
pub fn mul(a: &[f64], b: &[f64]) -> Vec<f64> {
    let mut r = vec![0.0; a.len() + b.len() - 1];
    for (i, &x) in a.iter().enumerate() {
        for (j, &y) in b.iter().enumerate() {
            r[i + j] += x * y;
        }
    }
    r
}

/// Sum (aligned on the constant term).
pub fn add(a: &[f64], b: &[f64]) -> Vec<f64> {
    let n = a.len().max(b.len());
    let mut r = vec![0.0; n];
    for (i, &x) in a.iter().rev().enumerate() {
        r[n - 1 - i] += x;
    }
    for (i, &x) in b.iter().rev().enumerate() {
        r[n - 1 - i] += x;
    }
    r
}

/// Multiplies by a scalar.
pub fn scale(a: &[f64], k: f64) -> Vec<f64> {
    a.iter().map(|c| c * k).collect()
}

/// Monic real polynomial with the given roots (complex roots must come in conjugate pairs).
pub fn from_roots(roots: &[Complex64]) -> Vec<f64> {
    let mut p = vec![Complex64::new(1.0, 0.0)];
    for r in roots {
        let mut q = vec![Complex64::new(0.0, 0.0); p.len() + 1];
        for (i, &c) in p.iter().enumerate() {
            q[i] += c;
            q[i + 1] -= c * r;
        }
        p = q;
    }
    p.iter().map(|c| c.re).collect()
}

/// Roots as eigenvalues of the companion matrix (what numpy.roots does).
pub fn roots(p: &[f64]) -> Result<Vec<Complex64>> {
    let p = trim(p);
    if p.iter().any(|c| !c.is_finite()) {
        return Err(Error::Numerical(
            "polynomial has non-finite coefficients".into(),
        ));
    }
    // Zero roots from trailing zeros, handled exactly.
    let nz = p.iter().rev().take_while(|&&c| c == 0.0).count();
    let core = &p[..p.len() - nz];
    let n = core.len() - 1;
    let mut out = vec![Complex64::new(0.0, 0.0); nz];
    if n == 0 {
        return Ok(out);
    }
    let mut m = DMatrix::<f64>::zeros(n, n);
    for j in 0..n {
        m[(0, j)] = -core[j + 1] / core[0];
    }
    for i in 1..n {
        m[(i, i - 1)] = 1.0;
    }
    out.extend(m.complex_eigenvalues().iter().copied());
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn roots_round_trip() {
        let p = from_roots(&[
            Complex64::new(-1.0, 2.0),
            Complex64::new(-1.0, -2.0),
            Complex64::new(-3.0, 0.0),
            Complex64::new(0.0, 0.0),
        ]);
        let mut r = roots(&p).unwrap();
        r.sort_by(|a, b| a.re.total_cmp(&b.re).then(a.im.total_cmp(&b.im)));
        assert!((r[0] - Complex64::new(-3.0, 0.0)).norm() < 1e-12);
        assert!((r[3] - Complex64::new(0.0, 0.0)).norm() < 1e-12);
        assert_eq!(add(&[1.0, 2.0], &[1.0, 0.0, 0.0]), vec![1.0, 1.0, 2.0]);
    }
}

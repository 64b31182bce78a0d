//! Padé approximants: from a Taylor series, of the fractional lag `((a s+1)/(b s+1))^α`, and of a
//! delay.
//!
//! Paper 000's eq. 16 is the [4/4] Padé approximant of `C_opt(s)` about the real point `s₀ = 2`
//! rad/s. Recomputation shows it: with `z = (a s+1)/(b s+1)`, `z₀ = z(s₀)`, the [4/4] Padé
//! approximant of `(z/z₀)^α` in `w = z/z₀ − 1` (coefficients `binom(α, k)`), mapped back through
//! `s = (z − 1)/(a − z b)`, gives zeros 0.3108, 1.434, 5.673, 37.27, poles 0.1076, 0.7055, 2.79,
//! 12.88 and gain 0.16926, every printed digit. Because `z` is a Möbius function of `s`, this is
//! the same as the [4/4] Padé approximant of `C(s)` in `s` about `s₀`. The natural centre is the
//! geometric mean of the corner frequencies, `1/√(ab) = 2.0047` rad/s for eq. 15; the paper rounded
//! it to 2. The approximation is exact at `s₀` (not at DC: its DC gain is 5.847, not K_c = 6.6517).

use crate::error::{Error, Result};
use crate::poly;
use crate::zpk::Zpk;
use nalgebra::{DMatrix, DVector};
use num_complex::Complex64;

/// [m/n] Padé approximant of the series `Σ c[k] x^k` (needs `c.len() ≥ m + n + 1`). Returns
/// numerator and denominator coefficients in ascending powers, denominator normalised to
/// `q[0] = 1`.
pub fn pade_from_taylor(c: &[f64], m: usize, n: usize) -> Result<(Vec<f64>, Vec<f64>)> {
    if c.len() < m + n + 1 {
        return Err(Error::InvalidArgument(format!(
            "[{m}/{n}] Padé needs {} Taylor coefficients, got {}",
            m + n + 1,
            c.len()
        )));
    }
    let coef = |i: isize| if i < 0 { 0.0 } else { c[i as usize] };
    let mut q = vec![1.0];
    if n > 0 {
        let mut mat = DMatrix::zeros(n, n);
        let mut rhs = DVector::zeros(n);
        for r in 0..n {
            let k = (m + 1 + r) as isize;
            for j in 1..=n {
                mat[(r, j - 1)] = coef(k - j as isize);
            }
            rhs[r] = -coef(k);
        }
        let sol = mat.lu().solve(&rhs).ok_or_else(|| {
            Error::Numerical("Padé system is singular (degenerate series)".into())
        })?;
        q.extend(sol.iter());
    }
    let p = (0..=m)
        .map(|k| {
            (0..=k.min(n))
                .map(|j| q[j] * coef(k as isize - j as isize))
                .sum()
        })
        .collect();
    Ok((p, q))
}

/// Generalised binomial coefficients `binom(α, k)`, k = 0..len: the Taylor series of `(1+x)^α`.
fn binomial_series(alpha: f64, len: usize) -> Vec<f64> {
    let mut c = Vec::with_capacity(len);
    let mut v = 1.0;
    for k in 0..len {
        c.push(v);
        v *= (alpha - k as f64) / (k as f64 + 1.0);
    }
    c
}

/// [n/n] Padé approximant of `k_c ((a s+1)/(b s+1))^α` about the real point `s0 > 0` (see the
/// module docs: this reproduces paper 000 eq. 16 with n = 4, s0 = 2).
pub fn pade_fo_lag(kc: f64, a: f64, b: f64, alpha: f64, n: usize, s0: f64) -> Result<Zpk> {
    if !(a > 0.0 && b > 0.0 && a != b && s0 > 0.0 && n >= 1 && alpha.is_finite()) {
        return Err(Error::InvalidArgument(format!(
            "need a, b > 0, a ≠ b, s0 > 0, n ≥ 1 (got a={a}, b={b}, s0={s0}, n={n})"
        )));
    }
    let z0 = (a * s0 + 1.0) / (b * s0 + 1.0);
    let (p, q) = pade_from_taylor(&binomial_series(alpha, 2 * n + 1), n, n)?;
    let to_s = |asc: &[f64]| -> Result<Vec<Complex64>> {
        let desc: Vec<f64> = asc.iter().rev().copied().collect();
        Ok(poly::roots(&desc)?
            .into_iter()
            .filter_map(|x| {
                let z = (x + 1.0) * z0;
                let den = Complex64::new(a, 0.0) - z * b;
                (den.norm() > 1e-14).then(|| (z - 1.0) / den)
            })
            .collect())
    };
    let zeros = to_s(&p)?;
    let poles = to_s(&q)?;
    let shape = Zpk {
        gain: 1.0,
        zeros,
        poles,
    };
    let target = kc * z0.powf(alpha);
    let gain = target / shape.eval(Complex64::new(s0, 0.0)).re;
    if !gain.is_finite() {
        return Err(Error::Numerical(
            "Padé approximant has a pole at its expansion point".into(),
        ));
    }
    Ok(Zpk { gain, ..shape })
}

/// [n/n] Padé approximant of `e^{-τ s}` (the one python-control's `pade` returns).
pub fn pade_delay(tau: f64, n: usize) -> Result<Zpk> {
    if !(tau.is_finite() && tau >= 0.0) || n == 0 {
        return Err(Error::InvalidArgument(format!(
            "need τ ≥ 0 and n ≥ 1, got τ={tau}, n={n}"
        )));
    }
    if tau == 0.0 {
        return Ok(Zpk {
            gain: 1.0,
            zeros: vec![],
            poles: vec![],
        });
    }
    // e^{-x} ≈ Σ (-1)^k c_k x^k / Σ c_k x^k, c_k = (2n-k)! n! / ((2n)! k! (n-k)!)
    let mut c = vec![1.0];
    for k in 1..=n {
        let prev = c[k - 1];
        c.push(prev * (n - k + 1) as f64 / ((2 * n - k + 1) as f64 * k as f64));
    }
    let num_desc: Vec<f64> = (0..=n)
        .rev()
        .map(|k| c[k] * tau.powi(k as i32) * if k % 2 == 1 { -1.0 } else { 1.0 })
        .collect();
    let den_desc: Vec<f64> = (0..=n).rev().map(|k| c[k] * tau.powi(k as i32)).collect();
    let zeros = poly::roots(&num_desc)?;
    let poles = poly::roots(&den_desc)?;
    let gain = num_desc[0] / den_desc[0];
    Ok(Zpk { gain, zeros, poles })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pade_of_exp_is_textbook() {
        // [1/1] of e^x: (1 + x/2)/(1 - x/2)
        let (p, q) = pade_from_taylor(&[1.0, 1.0, 0.5], 1, 1).unwrap();
        assert!((p[1] - 0.5).abs() < 1e-15 && (q[1] + 0.5).abs() < 1e-15);
        let d = pade_delay(0.1, 3).unwrap();
        let s = Complex64::new(0.0, 2.0);
        assert!((d.eval(s) - (-s * 0.1).exp()).norm() < 1e-9);
    }
}

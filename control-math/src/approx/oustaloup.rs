//! Oustaloup's recursive approximation of `s^α` (paper 002, eq. 6).
//!
//! Eq. 6 fixes the zeros and poles: `μ₁ = ω_l √η`, `ν_n = μ_n γ`, `μ_{n+1} = ν_n η`, with
//! `γ = (ω_h/ω_l)^{α/N}`, `η = (ω_h/ω_l)^{(1−α)/N}` — N cells, each a zero followed by a pole, laid
//! symmetrically (in log frequency) inside the band. The gain `k_f` is left open by the paper;
//! here it makes the approximation exact in magnitude at the band centre `ω_c = √(ω_l ω_h)`,
//! where `|s^α| = ω_c^α`. The same formulas hold for α < 0 (fractional integrator), the poles then
//! lying below their zeros.

use crate::error::{Error, Result};
use crate::zpk::Zpk;
use num_complex::Complex64;

/// An Oustaloup approximation and the data that defined it.
#[derive(Clone, Debug, PartialEq)]
pub struct Oustaloup {
    /// The approximation `k_f Π (1 + s/μ)/(1 + s/ν)` in zero-pole-gain form.
    pub zpk: Zpk,
    /// `k_f` of eq. 6.
    pub k_f: f64,
    /// Zero frequencies `μ_{z,n}` (rad/s).
    pub zero_freqs: Vec<f64>,
    /// Pole frequencies `ν_{p,n}` (rad/s).
    pub pole_freqs: Vec<f64>,
}

/// Oustaloup approximation of `s^alpha` with `n` cells on `[w_l, w_h]` rad/s (paper 002 eq. 6,
/// `k_f` exact in magnitude at the band centre).
pub fn oustaloup(alpha: f64, n: usize, w_l: f64, w_h: f64) -> Result<Oustaloup> {
    if n == 0 {
        return Err(Error::InvalidArgument(
            "Oustaloup order N must be ≥ 1".into(),
        ));
    }
    if !(w_l > 0.0 && w_h > w_l && w_h.is_finite()) {
        return Err(Error::InvalidArgument(format!(
            "band must satisfy 0 < ω_l < ω_h, got [{w_l}, {w_h}]"
        )));
    }
    if !alpha.is_finite() {
        return Err(Error::InvalidArgument("order α must be finite".into()));
    }
    let ratio = w_h / w_l;
    let gamma = ratio.powf(alpha / n as f64);
    let eta = ratio.powf((1.0 - alpha) / n as f64);
    let mut zeros = Vec::with_capacity(n);
    let mut poles = Vec::with_capacity(n);
    let mut mu = w_l * eta.sqrt();
    for _ in 0..n {
        let nu = mu * gamma;
        zeros.push(mu);
        poles.push(nu);
        mu = nu * eta;
    }
    // Π (1 + s/μ)/(1 + s/ν) = Π (ν/μ) · Π (s + μ)/(s + ν)
    let shape = Zpk {
        gain: zeros.iter().zip(&poles).map(|(m, v)| v / m).product(),
        zeros: zeros.iter().map(|&m| Complex64::new(-m, 0.0)).collect(),
        poles: poles.iter().map(|&v| Complex64::new(-v, 0.0)).collect(),
    };
    let wc = (w_l * w_h).sqrt();
    let k_f = wc.powf(alpha) / shape.eval(Complex64::new(0.0, wc)).norm();
    let zpk = Zpk {
        gain: shape.gain * k_f,
        ..shape
    };
    Ok(Oustaloup {
        zpk,
        k_f,
        zero_freqs: zeros,
        pole_freqs: poles,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exact_magnitude_at_centre_and_symmetric_layout() {
        let o = oustaloup(0.5, 5, 0.01, 100.0).unwrap();
        let g = o.zpk.eval(Complex64::new(0.0, 1.0));
        assert!((g.norm() - 1.0).abs() < 1e-12);
        // symmetric: first zero · last pole = ω_l ω_h
        let p = o.zero_freqs[0] * o.pole_freqs[4];
        assert!((p - 1.0).abs() < 1e-9);
        // phase near α·90° at the centre
        assert!((g.arg().to_degrees() - 45.0).abs() < 1.0);
    }
}

//! FO-PD `k_p(1 + k_d s^μ)` from gain crossover ω_cg, phase margin φ_m and a flat phase at ω_cg
//! (paper 003, eqs. 4–9).
//!
//! Eq. 8 (phase) is solved for `X = k_d ω^μ` in closed form, `X = sin θ / sin(μπ/2 − θ)` with θ
//! the phase the controller must add — the same condition as eq. 8 but without the `tan`'s
//! branch ambiguity. Eq. 9 (flat phase) then becomes one equation in μ, bracketed on a grid over
//! the admissible `μ ∈ (2θ/π, 2]` and refined by Brent. `k_p` follows from the magnitude condition.

use super::wrap_pi;
use crate::error::{Error, Result};
use crate::numeric::all_roots;
use crate::tf::{Tf, phase_derivatives};
use serde::Serialize;
use std::f64::consts::{FRAC_PI_2, PI};

/// An FO-PD controller.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Fopd {
    /// Proportional gain.
    pub kp: f64,
    /// Derivative gain.
    pub kd: f64,
    /// Fractional order μ.
    pub mu: f64,
}

/// All solutions of eqs. 8–9 (ascending μ) and the magnitude condition. Err if there is none.
pub fn fopd_design(g: &Tf, wcg: f64, pm_deg: f64) -> Result<Vec<Fopd>> {
    if !(wcg > 0.0 && wcg.is_finite() && pm_deg > 0.0 && pm_deg < 180.0) {
        return Err(Error::InvalidArgument(
            "need ω_cg > 0 and 0 < φ_m < 180°".into(),
        ));
    }
    let d = phase_derivatives(g, wcg);
    let theta = wrap_pi(-PI + pm_deg.to_radians() - d[0]);
    fopd_solve(wcg, theta, -d[1], g.freq(wcg).norm(), pm_deg)
}

/// Eqs. 8–9 and the magnitude condition for given plant data at ω_cg: the phase lead θ to add
/// (rad), `x = −d∠G/dω` and `|G(jω_cg)|`.
pub fn fopd_solve(wcg: f64, theta: f64, x: f64, mag: f64, pm_deg: f64) -> Result<Vec<Fopd>> {
    if theta.is_nan() || theta <= 0.0 {
        return Err(Error::NoSolution(format!(
            "the controller would have to add {:.2}° (phase lag); a PD^μ only adds lead",
            theta.to_degrees()
        )));
    }
    if theta >= PI {
        return Err(Error::NoSolution("required phase lead reaches 180°".into()));
    }
    let big_x = |mu: f64| theta.sin() / (mu * FRAC_PI_2 - theta).sin();
    let resid = |mu: f64| {
        let xx = big_x(mu);
        let (c, s) = ((mu * FRAC_PI_2).cos(), (mu * FRAC_PI_2).sin());
        mu * xx * s / (wcg * (1.0 + 2.0 * xx * c + xx * xx)) - x
    };
    let mu_lo = 2.0 * theta / PI;
    let grid: Vec<f64> = (1..=4000)
        .map(|i| mu_lo + (2.0 - mu_lo) * i as f64 / 4000.0)
        .collect();
    let sols: Vec<Fopd> = all_roots(&resid, &grid)
        .into_iter()
        .map(|mu| {
            let xx = big_x(mu);
            let c = (mu * FRAC_PI_2).cos();
            Fopd {
                kp: 1.0 / (mag * (1.0 + 2.0 * xx * c + xx * xx).sqrt()),
                kd: xx / wcg.powf(mu),
                mu,
            }
        })
        .filter(|f| f.kd > 0.0 && f.kp.is_finite() && f.kp > 0.0)
        .collect();
    if sols.is_empty() {
        return Err(Error::NoSolution(format!(
            "no μ ∈ (0, 2] gives both {pm_deg}° margin and a flat phase at ω_cg = {wcg} rad/s"
        )));
    }
    Ok(sols)
}

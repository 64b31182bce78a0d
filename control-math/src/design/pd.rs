//! PD with filter `k_p(T_d s + 1)/(T_N s + 1)` from ω_cg, φ_m and a flat phase (paper 003,
//! eqs. 10–14).
//!
//! The phase condition, with `z = tan θ` (θ the lead to add), is
//! `T_d(ω − z T_N ω²) − T_N ω − z = 0` — recomputation from `atan(ωT_d) − atan(ωT_N) = θ` gives
//! `−z` where the printed eq. 12 has `+z`. The flat-phase condition is eq. 13,
//! `T_d/(1 + T_d²ω²) − T_N/(1 + T_N²ω²) = x` with `x = −d∠G/dω`; the printed eq. 14 drops the
//! factor `(1 + T_d²ω²)(1 + T_N²ω²)` multiplying `x`. This module solves the correct equations;
//! paper 003's printed PD (eq. 16) is their solution — to every printed digit — once the plant's
//! phase at ω_cg is read as −180° and its gain as −92.7 dB, while the printed equations have no
//! admissible solution at all (see the reproduction report). [`pd_solve`] takes those plant
//! readings explicitly.

use super::wrap_pi;
use crate::error::{Error, Result};
use crate::numeric::all_roots;
use crate::tf::{Tf, phase_derivatives};
use serde::Serialize;
use std::f64::consts::{FRAC_PI_2, PI};

/// A PD with first-order filter.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Pd {
    /// Proportional gain.
    pub kp: f64,
    /// Derivative time constant T_d.
    pub td: f64,
    /// Filter time constant T_N.
    pub tn: f64,
}

/// All solutions with `0 < T_N < T_d` (ascending T_N). Err if none.
pub fn pd_design(g: &Tf, wcg: f64, pm_deg: f64) -> Result<Vec<Pd>> {
    if !(wcg > 0.0 && wcg.is_finite() && pm_deg > 0.0 && pm_deg < 180.0) {
        return Err(Error::InvalidArgument(
            "need ω_cg > 0 and 0 < φ_m < 180°".into(),
        ));
    }
    let d = phase_derivatives(g, wcg);
    let theta = wrap_pi(-PI + pm_deg.to_radians() - d[0]);
    pd_solve(wcg, theta, -d[1], g.freq(wcg).norm(), pm_deg)
}

/// The corrected eqs. 12–13 and the magnitude condition for given plant data at ω_cg: the
/// phase lead θ (rad), `x = −d∠G/dω` and `|G(jω_cg)|`.
pub fn pd_solve(wcg: f64, theta: f64, x: f64, mag: f64, pm_deg: f64) -> Result<Vec<Pd>> {
    if !(theta > 0.0 && theta < FRAC_PI_2) {
        return Err(Error::NoSolution(format!(
            "a first-order PD adds between 0° and 90°; {:.2}° is needed",
            theta.to_degrees()
        )));
    }
    let z = theta.tan();
    let w = wcg;
    let tn_max = 1.0 / (z * w); // denominator ω − zT_Nω² must stay positive
    let td_of = |tn: f64| (z + tn * w) / (w - z * tn * w * w);
    let resid = |u: f64| {
        let tn = tn_max * u.exp();
        let td = td_of(tn);
        td / (1.0 + td * td * w * w) - tn / (1.0 + tn * tn * w * w) - x
    };
    let us: Vec<f64> = (0..=4000)
        .map(|i| (1e-12f64).ln() * (1.0 - i as f64 / 4000.0) - 1e-12)
        .collect();
    let sols: Vec<Pd> = all_roots(&resid, &us)
        .into_iter()
        .map(|u| {
            let tn = tn_max * u.exp();
            let td = td_of(tn);
            Pd {
                kp: ((tn * tn * w * w + 1.0) / (td * td * w * w + 1.0)).sqrt() / mag,
                td,
                tn,
            }
        })
        .filter(|p| p.tn > 0.0 && p.td > p.tn && p.kp.is_finite())
        .collect();
    if sols.is_empty() {
        return Err(Error::NoSolution(format!(
            "no 0 < T_N < T_d meets {pm_deg}° and a flat phase at ω_cg = {wcg} rad/s"
        )));
    }
    Ok(sols)
}

//! Maione's symmetrical-optimum tuning of the FOPI `K_p(1 + 1/(T_i s)^α)` for `K/(s(T s + 1))`
//! (paper 002, section 3, after Maione & Lino 2007).
//!
//! Recomputation shows what the formulas encode: the crossover is placed at `ω_gc = 1/T_i`, where
//! `1 + (jω T_i)^α = C + jS` with `C = 1 + cos(απ/2)`, `S = sin(απ/2)` and `|C + jS|² = 2C`. The
//! `K_p` formula is `|L(j/T_i)| = 1`; the PM formula is `π + arg L(j/T_i)` with `T/T_i = a⁻²`; the
//! formula for `a` is that PM formula solved for `a` (by `tan(x − y)`). So the printed `θ_b = tan(PM_α)`
//! is the *specified* phase margin — the paper does not print it; its Table 4 y-row is reproduced by
//! PM = 43°. [`maione_fopi_flat`] instead chooses `a` so the phase is flat at `ω_gc`
//! (`α S/(2C) = a²/(1 + a⁴)`), which gives the largest phase margin this structure reaches.

use crate::error::{Error, Result};
use serde::Serialize;
use std::f64::consts::FRAC_PI_2;

/// A FOPI designed by Maione's rules.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct MaioneFopi {
    /// Fractional order α.
    pub alpha: f64,
    /// Phase margin (degrees) the design achieves (exact FOPI).
    pub pm_deg: f64,
    /// Maione's `a` (`T_i = a² T`).
    pub a: f64,
    /// Integral time `T_i`.
    pub ti: f64,
    /// Proportional gain `K_p`.
    pub kp: f64,
    /// Integral gain `K_i = K_p / T_i^α`.
    pub ki: f64,
    /// Gain-crossover frequency `1/T_i` (rad/s).
    pub wgc: f64,
}

fn check(k: f64, t: f64, alpha: f64) -> Result<()> {
    if !(k > 0.0 && t > 0.0 && k.is_finite() && t.is_finite()) {
        return Err(Error::InvalidArgument(format!(
            "plant needs K > 0, T > 0, got K={k}, T={t}"
        )));
    }
    if !(alpha > 0.0 && alpha < 1.0) {
        return Err(Error::InvalidArgument(format!(
            "α must lie in (0, 1), got {alpha}"
        )));
    }
    Ok(())
}

fn finish(k: f64, t: f64, alpha: f64, a2: f64) -> Result<MaioneFopi> {
    let c = 1.0 + (FRAC_PI_2 * alpha).cos();
    let s = (FRAC_PI_2 * alpha).sin();
    if !(a2.is_finite() && a2 > 0.0) {
        return Err(Error::NoSolution(format!(
            "a² = {a2}: the phase margin cannot be reached with α = {alpha}"
        )));
    }
    let a = a2.sqrt();
    let ti = a2 * t;
    let kp = ((1.0 + a2 * a2) / (2.0 * a2 * a2 * c)).sqrt() / (k * ti);
    let pm = (s / c).atan() - (1.0 / a2).atan() + FRAC_PI_2 * (1.0 - alpha);
    Ok(MaioneFopi {
        alpha,
        pm_deg: pm.to_degrees(),
        a,
        ti,
        kp,
        ki: kp / ti.powf(alpha),
        wgc: 1.0 / ti,
    })
}

/// Maione's rules for a specified phase margin `pm_deg`. Err if that margin is unreachable
/// (no positive `a²`).
pub fn maione_fopi(k: f64, t: f64, alpha: f64, pm_deg: f64) -> Result<MaioneFopi> {
    check(k, t, alpha)?;
    let c = 1.0 + (FRAC_PI_2 * alpha).cos();
    let s = (FRAC_PI_2 * alpha).sin();
    let ta = (FRAC_PI_2 - FRAC_PI_2 * alpha).tan();
    let tb = pm_deg.to_radians().tan();
    let num = c * (1.0 + ta * tb) - s * (ta - tb);
    let den = c * (ta - tb) + s * (1.0 + ta * tb);
    let d = finish(k, t, alpha, num / den)?;
    if (d.pm_deg - pm_deg).abs() > 1e-6 {
        return Err(Error::NoSolution(format!(
            "PM = {pm_deg}° is outside the range reachable with α = {alpha} (formula gives {:.3}°)",
            d.pm_deg
        )));
    }
    Ok(d)
}

/// The flat-phase variant: `a` such that `d arg L/dω = 0` at `ω_gc = 1/T_i` (largest PM).
pub fn maione_fopi_flat(k: f64, t: f64, alpha: f64) -> Result<MaioneFopi> {
    check(k, t, alpha)?;
    let c = 1.0 + (FRAC_PI_2 * alpha).cos();
    let s = (FRAC_PI_2 * alpha).sin();
    let r = alpha * s / (2.0 * c); // a²/(1 + a⁴) = r, take the root a² > 1
    let disc = 1.0 / (r * r) - 4.0;
    if disc < 0.0 {
        return Err(Error::NoSolution("no flat-phase point for this α".into()));
    }
    finish(k, t, alpha, (1.0 / r + disc.sqrt()) / 2.0)
}

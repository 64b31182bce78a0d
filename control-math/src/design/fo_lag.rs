//! Symmetrical-optimum design of the fractional lag `K_c((a s+1)/(b s+1))^α` (paper 000, eq. 12):
//! `min (μ₃)²` subject to `|L(jω_gc)| = 1`, `180° + φ(ω_gc) = φ*`, `μ₁ = 0`, where `μ_p` is the
//! p-th derivative of the loop phase with respect to ω at ω_gc.
//!
//! Four unknowns, three equality constraints: the feasible set is a curve. Parametrising it by the
//! pole time constant `b` (for each `b`, the phase and `μ₁` conditions fix `a` and `α`, the
//! magnitude condition fixes `K_c`) turns (12) into a one-dimensional problem that can be examined
//! whole before anything is minimised. For paper 000's motor (eq. 13, ω_gc = 10 rad/s, 45°), `μ₃²`
//! decreases monotonically as `b → ∞`, towards a limit that is not attained: problem (12) has **no
//! finite minimiser**, and the printed optimum (eq. 14, b = 21.78) is where the authors' optimiser
//! stopped, not a minimum. [`symmetrical_optimum`] therefore returns
//! [`Error::NoFiniteMinimum`] unless the caller bounds `b` (a lowest admissible pole frequency
//! `1/b`), in which case the minimiser lies on that bound and is reported as such.

use super::wrap_pi;
use crate::error::{Error, Result};
use crate::freq::log_grid;
use crate::numeric::{all_roots, minimize};
use crate::tf::{Tf, phase_derivatives};
use serde::Serialize;

/// Specification of problem (12).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct SoSpec {
    /// Gain-crossover frequency ω_gc (rad/s).
    pub wgc: f64,
    /// Phase margin φ* (degrees).
    pub pm_deg: f64,
    /// Largest admissible `b` (s); `None` = unbounded, as in the paper.
    pub b_max: Option<f64>,
}

/// A point of the feasible curve of (12).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct FoLag {
    /// Gain K_c.
    pub kc: f64,
    /// Zero time constant a (s).
    pub a: f64,
    /// Pole time constant b (s).
    pub b: f64,
    /// Fractional order α.
    pub alpha: f64,
    /// μ₁ = dφ/dω at ω_gc (rad·s).
    pub mu1: f64,
    /// μ₃ = d³φ/dω³ at ω_gc (rad·s³).
    pub mu3: f64,
}

/// Result of the symmetrical-optimum design.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct SoDesign {
    /// The compensator.
    pub lag: FoLag,
    /// True if the minimiser is the bound `b = b_max` (the unbounded problem has none).
    pub at_bound: bool,
    /// μ₃ in the limit b → ∞ (the unattained infimum direction), for reference.
    pub mu3_limit: f64,
}

fn f1(c: f64, w: f64) -> f64 {
    c / (1.0 + c * c * w * w)
}

fn f3(c: f64, w: f64) -> f64 {
    let q = 1.0 + c * c * w * w;
    -2.0 * c.powi(3) * (1.0 - 3.0 * c * c * w * w) / q.powi(3)
}

/// Loop phase data the constraints need.
#[derive(Clone, Copy, Debug)]
struct PlantAt {
    w: f64,
    mag: f64,
    delta: f64,
    d1: f64,
    d3: f64,
}

fn plant_at(g: &Tf, spec: &SoSpec) -> Result<PlantAt> {
    if !(spec.wgc > 0.0 && spec.wgc.is_finite() && spec.pm_deg > 0.0 && spec.pm_deg < 180.0) {
        return Err(Error::InvalidArgument(
            "need ω_gc > 0 and 0 < φ* < 180°".into(),
        ));
    }
    let w = spec.wgc;
    let d = phase_derivatives(g, w);
    let mag = g.freq(w).norm();
    // required compensator phase at ω_gc: φ* − π − φ_G, on (−π, π]
    let delta = wrap_pi(spec.pm_deg.to_radians() - std::f64::consts::PI - d[0]);
    if !(mag.is_finite() && mag > 0.0) {
        return Err(Error::InvalidArgument(
            "plant gain at ω_gc is zero or infinite".into(),
        ));
    }
    if delta >= 0.0 {
        return Err(Error::NoSolution(format!(
            "the plant needs {:.2}° of phase lead at ω_gc; a lag compensator only removes phase",
            delta.to_degrees()
        )));
    }
    Ok(PlantAt {
        w,
        mag,
        delta,
        d1: d[1],
        d3: d[3],
    })
}

fn lag_from(p: &PlantAt, a: f64, b: f64) -> FoLag {
    let w = p.w;
    let alpha = p.delta / ((a * w).atan() - (b * w).atan());
    let ratio = ((1.0 + a * a * w * w) / (1.0 + b * b * w * w)).powf(alpha / 2.0);
    FoLag {
        kc: 1.0 / (p.mag * ratio),
        a,
        b,
        alpha,
        mu1: alpha * (f1(a, w) - f1(b, w)) + p.d1,
        mu3: alpha * (f3(a, w) - f3(b, w)) + p.d3,
    }
}

/// The point of the feasible curve with pole time constant `b`: solves the phase and μ₁
/// conditions for `(a, α)` with `0 < a < b`, `α > 0`. If several `a` solve them, the one with the
/// smallest |μ₃| is returned. Err if none does.
pub fn feasible_point(g: &Tf, spec: &SoSpec, b: f64) -> Result<FoLag> {
    let p = plant_at(g, spec)?;
    point(&p, b)
}

fn point(p: &PlantAt, b: f64) -> Result<FoLag> {
    if !(b > 0.0 && b.is_finite()) {
        return Err(Error::InvalidArgument(format!("b must be > 0, got {b}")));
    }
    let resid = |u: f64| {
        let a = b * u.exp();
        lag_from(p, a, b).mu1
    };
    // a = b·e^u, u ∈ [ln 1e-12, 0)
    let us: Vec<f64> = (0..=600)
        .map(|i| (1e-12f64).ln() * (1.0 - i as f64 / 600.0) - 1e-9)
        .collect();
    all_roots(&resid, &us)
        .into_iter()
        .map(|u| lag_from(p, b * u.exp(), b))
        .filter(|l| l.alpha > 0.0 && l.alpha.is_finite() && l.kc.is_finite())
        .min_by(|x, y| x.mu3.abs().total_cmp(&y.mu3.abs()))
        .ok_or_else(|| {
            Error::NoSolution(format!(
                "no (a, α) meets the phase and μ₁ conditions for b = {b}"
            ))
        })
}

/// Solves problem (12). Without `b_max` it returns `Err(NoFiniteMinimum)` when `μ₃²` keeps
/// decreasing towards the end of the admissible range (`b → ∞`), as it does for paper 000.
pub fn symmetrical_optimum(g: &Tf, spec: &SoSpec) -> Result<SoDesign> {
    let p = plant_at(g, spec)?;
    let w = p.w;
    let b_far = 1e9 / w;
    let mu3_limit = point(&p, b_far)?.mu3;
    let b_hi = match spec.b_max {
        Some(bm) if !(bm > 0.0 && bm.is_finite()) => {
            return Err(Error::InvalidArgument(format!(
                "b_max must be > 0, got {bm}"
            )));
        }
        Some(bm) => bm,
        None => b_far,
    };
    let grid = log_grid((1e-3 / w).min(b_hi / 10.0), b_hi, 40)?;
    let pts: Vec<(f64, f64)> = grid
        .iter()
        .filter_map(|&b| point(&p, b).ok().map(|l| (b, l.mu3 * l.mu3)))
        .collect();
    let (i, _) = pts
        .iter()
        .enumerate()
        .min_by(|x, y| x.1.1.total_cmp(&y.1.1))
        .ok_or_else(|| Error::NoSolution("no b gives a feasible compensator".into()))?;
    if i == pts.len() - 1 {
        // Minimum at the upper end of the admissible range.
        return match spec.b_max {
            Some(bm) => Ok(SoDesign {
                lag: point(&p, bm)?,
                at_bound: true,
                mu3_limit,
            }),
            None => {
                let monotone = pts.windows(2).all(|w| w[1].1 <= w[0].1);
                let how = if monotone {
                    "decreases monotonically"
                } else {
                    "reaches its smallest values"
                };
                Err(Error::NoFiniteMinimum(format!(
                    "μ₃² {how} along the feasible curve as b → ∞ (scanned b ∈ [{:.3e}, {:.3e}] s; \
                     μ₃ → {mu3_limit:.4e}, never attained); bound b (b_max) to make problem (12) well posed",
                    pts[0].0,
                    pts[pts.len() - 1].0
                )))
            }
        };
    }
    let lo = pts[i.saturating_sub(1)].0.ln();
    let hi = pts[(i + 1).min(pts.len() - 1)].0.ln();
    let f = |u: f64| point(&p, u.exp()).map_or(f64::INFINITY, |l| l.mu3 * l.mu3);
    let (u, _) = minimize(&f, lo, hi)?;
    Ok(SoDesign {
        lag: point(&p, u.exp())?,
        at_bound: false,
        mu3_limit,
    })
}

/// The compensator as a transfer function.
pub fn fo_lag_tf(l: &FoLag) -> Tf {
    crate::catalog::fo_lag(l.kc, l.a, l.b, l.alpha)
}

//! Stability margins and sensitivity peaks of a loop `L = C·G`, refined by root finding.
//!
//! Conventions follow python-control's `stability_margins` so the two can be compared number
//! for number: a gain crossover is a root of `|L(jω)| = 1`, a phase crossover a root of
//! `Im L(jω) = 0` with `Re L < 0`; the phase margin at a crossover is `(arg L mod 360°) − 180°`;
//! the reported gain margin is the one closest to 1 (0 dB), the reported phase margin the one of
//! smallest magnitude. The delay margin at a crossover is `PM/ω_gc` with PM taken in `[0, 2π)`
//! (MATLAB's `allmargin` convention), and the smallest over crossovers is reported.
//! Grids only bracket; every reported frequency is a refined root or extremum.

use crate::error::{Error, Result};
use crate::freq::log_grid;
use crate::numeric::{all_roots, minimize};
use crate::tf::{Tf, phase_derivatives};
use num_complex::Complex64;
use serde::Serialize;

/// Frequency range searched (rad/s) and grid density used for bracketing.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Band {
    /// Lowest frequency.
    pub lo: f64,
    /// Highest frequency.
    pub hi: f64,
    /// Bracketing grid points per decade.
    pub per_decade: usize,
}

impl Default for Band {
    fn default() -> Self {
        Band {
            lo: 1e-4,
            hi: 1e6,
            per_decade: 200,
        }
    }
}

/// Gain, phase and delay margins.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Margins {
    /// Gain margin as a ratio (∞ if the phase never crosses −180°).
    pub gain_margin: f64,
    /// Gain margin in dB.
    pub gain_margin_db: f64,
    /// Phase-crossover frequency of the reported gain margin.
    pub phase_crossover: Option<f64>,
    /// Phase margin in degrees (∞ if |L| never crosses 1).
    pub phase_margin_deg: f64,
    /// Gain-crossover frequency of the reported phase margin.
    pub gain_crossover: Option<f64>,
    /// Smallest delay that destabilises the loop (s); ∞ without gain crossover.
    pub delay_margin: f64,
    /// All gain crossovers found.
    pub gain_crossovers: Vec<f64>,
    /// All phase crossovers found.
    pub phase_crossovers: Vec<f64>,
}

/// Margins of loop `l` searched on `band`.
pub fn margins(l: &Tf, band: Band) -> Result<Margins> {
    let grid: Vec<f64> = log_grid(band.lo, band.hi, band.per_decade)?
        .iter()
        .map(|w| w.ln())
        .collect();
    let logmag = |u: f64| l.freq(u.exp()).norm().ln();
    let wgc: Vec<f64> = all_roots(&logmag, &grid)
        .into_iter()
        .map(f64::exp)
        .collect();
    let imag = |u: f64| {
        let v = l.freq(u.exp());
        v.im / v.norm()
    };
    let wpc: Vec<f64> = all_roots(&imag, &grid)
        .into_iter()
        .map(f64::exp)
        .filter(|&w| l.freq(w).re < 0.0)
        .collect();
    let mut out = Margins {
        gain_margin: f64::INFINITY,
        gain_margin_db: f64::INFINITY,
        phase_crossover: None,
        phase_margin_deg: f64::INFINITY,
        gain_crossover: None,
        delay_margin: f64::INFINITY,
        gain_crossovers: wgc.clone(),
        phase_crossovers: wpc.clone(),
    };
    for &w in &wpc {
        let gm = 1.0 / l.freq(w).norm();
        if gm.ln().abs() < out.gain_margin.ln().abs() {
            out.gain_margin = gm;
            out.gain_margin_db = 20.0 * gm.log10();
            out.phase_crossover = Some(w);
        }
    }
    for &w in &wgc {
        let pm = phase_margin_at(l, w);
        if pm.abs() < out.phase_margin_deg.abs() {
            out.phase_margin_deg = pm;
            out.gain_crossover = Some(w);
        }
        let dm = pm.rem_euclid(360.0).to_radians() / w;
        out.delay_margin = out.delay_margin.min(dm);
    }
    Ok(out)
}

/// `(arg L(jω) mod 360°) − 180°`, degrees.
pub fn phase_margin_at(l: &Tf, w: f64) -> f64 {
    l.freq(w).arg().to_degrees().rem_euclid(360.0) - 180.0
}

/// A peak of a magnitude function: value and frequency.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Peak {
    /// Peak value (absolute, not dB).
    pub value: f64,
    /// Frequency of the peak (rad/s).
    pub omega: f64,
    /// True if the largest grid value was at an end of the band (the supremum may lie outside).
    pub at_band_edge: bool,
}

/// Global maximum of `|h(jω)|` on `band`: grid, then Brent on the bracketing interval.
pub fn peak(h: &dyn Fn(f64) -> f64, band: Band) -> Result<Peak> {
    let grid = log_grid(band.lo, band.hi, band.per_decade)?;
    let vals: Vec<f64> = grid.iter().map(|&w| h(w)).collect();
    if vals.iter().any(|v| v.is_nan()) {
        return Err(Error::Numerical(
            "frequency response is NaN on the grid".into(),
        ));
    }
    let (i, &v) = vals
        .iter()
        .enumerate()
        .max_by(|a, b| a.1.total_cmp(b.1))
        .ok_or_else(|| Error::Numerical("empty grid".into()))?;
    if i == 0 || i == grid.len() - 1 {
        return Ok(Peak {
            value: v,
            omega: grid[i],
            at_band_edge: true,
        });
    }
    let f = |u: f64| -h(10f64.powf(u));
    let (u, fu) = minimize(&f, grid[i - 1].log10(), grid[i + 1].log10())?;
    let (value, omega) = if -fu >= v {
        (-fu, 10f64.powf(u))
    } else {
        (v, grid[i])
    };
    Ok(Peak {
        value,
        omega,
        at_band_edge: false,
    })
}

/// Sensitivity `S = 1/(1 + L)`.
pub fn sensitivity(l: &Tf, w: f64) -> Complex64 {
    1.0 / (1.0 + l.freq(w))
}

/// Ms = max |S(jω)|.
pub fn ms(l: &Tf, band: Band) -> Result<Peak> {
    peak(&|w| sensitivity(l, w).norm(), band)
}

/// Mp = max |T(jω)|, T = L/(1 + L).
pub fn mp(l: &Tf, band: Band) -> Result<Peak> {
    peak(
        &|w| {
            let v = l.freq(w);
            (v / (1.0 + v)).norm()
        },
        band,
    )
}

/// Paper 002's Q = max |K_i·G(jω)/(jω) / (1 + C G)|: the load-disturbance-to-output response scaled
/// by `K_i/s`, whose value tends to 1 at ω → 0 for integral control. `Q ≈ 1` means no resonant
/// peak, hence a non-oscillating load response whose IAE is close to its lower bound `1/K_i`.
pub fn q_measure(c: &Tf, g: &Tf, ki: f64, band: Band) -> Result<Peak> {
    peak(
        &|w| {
            let s = Complex64::new(0.0, w);
            let gv = g.freq(w);
            (ki * gv / s / (1.0 + c.freq(w) * gv)).norm()
        },
        band,
    )
}

/// Paper 001 eq. 26: noise gain `Mn = lim_{ω→∞} |C/(1 + C G)|`. For rational C and G the limit is
/// computed exactly from leading coefficients; otherwise by evaluating at growing ω until it
/// settles. Err if the limit is infinite (improper controller) or does not settle.
pub fn noise_gain(c: &Tf, g: &Tf) -> Result<f64> {
    if let (Ok((nc, dc)), Ok((ng, dg))) = (c.to_polys(), g.to_polys()) {
        use crate::poly;
        let num = poly::trim(&poly::mul(&nc, &dg));
        let den = poly::trim(&poly::add(&poly::mul(&dc, &dg), &poly::mul(&nc, &ng)));
        return match num.len().cmp(&den.len()) {
            std::cmp::Ordering::Less => Ok(0.0),
            std::cmp::Ordering::Equal => Ok((num[0] / den[0]).abs()),
            std::cmp::Ordering::Greater => Err(Error::NoSolution(
                "noise gain is unbounded (improper C/(1+CG))".into(),
            )),
        };
    }
    let f = |w: f64| {
        let cv = c.freq(w);
        (cv / (1.0 + cv * g.freq(w))).norm()
    };
    let mut prev = f(1e6);
    for k in 7..=14 {
        let v = f(10f64.powi(k));
        if !v.is_finite() || v > 1e3 * prev.max(1e-300) {
            break;
        }
        if (v - prev).abs() <= 1e-9 * v.max(1e-300) {
            return Ok(v);
        }
        prev = v;
    }
    Err(Error::NoSolution(
        "noise gain does not converge as ω → ∞ (unbounded)".into(),
    ))
}

/// Phase slope dφ/dω (rad per rad/s) and dφ/d ln ω at ω.
pub fn phase_slope(l: &Tf, w: f64) -> (f64, f64) {
    let d = phase_derivatives(l, w);
    (d[1], d[1] * w)
}

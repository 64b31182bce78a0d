//! Frequency grids and Bode data.

use crate::error::{Error, Result};
use crate::tf::Tf;
use serde::Serialize;

/// Logarithmic grid from `lo` to `hi` (inclusive) with `per_decade` points per decade.
pub fn log_grid(lo: f64, hi: f64, per_decade: usize) -> Result<Vec<f64>> {
    if !(lo > 0.0 && hi > lo && hi.is_finite() && per_decade > 0) {
        return Err(Error::InvalidArgument(format!(
            "bad frequency range [{lo}, {hi}]"
        )));
    }
    let decades = (hi / lo).log10();
    let n = (decades * per_decade as f64).ceil() as usize;
    Ok((0..=n)
        .map(|i| lo * 10f64.powf(decades * i as f64 / n as f64))
        .collect())
}

/// Bode data: magnitude in dB and unwrapped phase in degrees.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Bode {
    /// Frequencies (rad/s).
    pub omega: Vec<f64>,
    /// 20 log10 |G(jω)|.
    pub mag_db: Vec<f64>,
    /// Unwrapped arg G(jω), degrees (continuous along the grid, starting on the principal branch).
    pub phase_deg: Vec<f64>,
}

/// Bode data of `g` on `omega` (ascending).
pub fn bode(g: &Tf, omega: &[f64]) -> Bode {
    let mut mag_db = Vec::with_capacity(omega.len());
    let mut phase_deg = Vec::with_capacity(omega.len());
    let mut prev: Option<f64> = None;
    for &w in omega {
        let v = g.freq(w);
        mag_db.push(20.0 * v.norm().log10());
        let mut p = v.arg().to_degrees();
        if let Some(q) = prev {
            p += 360.0 * ((q - p) / 360.0).round();
        }
        prev = Some(p);
        phase_deg.push(p);
    }
    Bode {
        omega: omega.to_vec(),
        mag_db,
        phase_deg,
    }
}

//! Step-response metrics, one implementation for the whole project.
//!
//! Definitions (python-control `step_info`, on the samples as given, no interpolation, so both
//! give identical numbers on the same time grid; use a fine grid):
//! - final value `y∞`: supplied (e.g. the DC gain) — not the last sample;
//! - rise time: first sample with `y ≥ 0.9·y∞` minus first sample with `y ≥ 0.1·y∞`
//!   (signs flipped for negative `y∞`);
//! - settling time: the sample after the last one with `|y/y∞ − 1| ≥ 2 %`;
//! - overshoot: `100·(max(sign(y∞)·y) − |y∞|)/|y∞|` if positive, else 0 (percent);
//! - peak: max |y| and its time.
//!
//! IAE = ∫|e|dt, ISE = ∫e²dt by the trapezoidal rule on the samples.

use crate::error::{Error, Result};
use serde::Serialize;

/// Step-response characteristics (python-control `step_info` conventions).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct StepInfo {
    /// 10–90 % rise time (s).
    pub rise_time: f64,
    /// 2 % settling time (s); NaN if not settled within the record.
    pub settling_time: f64,
    /// Overshoot (%).
    pub overshoot: f64,
    /// Peak |y|.
    pub peak: f64,
    /// Time of the peak (s).
    pub peak_time: f64,
    /// Final value used.
    pub final_value: f64,
}

/// Step metrics of `y(t)` against the final value `y_final` with a settling band `threshold`
/// (0.02 for 2 %).
pub fn step_info(t: &[f64], y: &[f64], y_final: f64, threshold: f64) -> Result<StepInfo> {
    if t.len() != y.len() || t.is_empty() {
        return Err(Error::InvalidArgument(
            "time and output must be non-empty and of equal length".into(),
        ));
    }
    if !y_final.is_finite() || y_final == 0.0 {
        return Err(Error::InvalidArgument(format!(
            "final value must be finite and non-zero, got {y_final}"
        )));
    }
    let sgn = y_final.signum();
    let first = |lim: f64| y.iter().position(|&v| sgn * (v - lim * y_final) >= 0.0);
    let rise_time = match (first(0.1), first(0.9)) {
        (Some(lo), Some(hi)) => t[hi] - t[lo],
        _ => f64::NAN,
    };
    let settled = y
        .iter()
        .rposition(|&v| (v / y_final - 1.0).abs() >= threshold)
        .map_or(0, |i| i + 1);
    let settling_time = if settled < t.len() {
        t[settled]
    } else {
        f64::NAN
    };
    let y_os = y.iter().map(|v| sgn * v).fold(f64::NEG_INFINITY, f64::max);
    let dy = y_os.abs() - y_final.abs();
    let overshoot = if dy > 0.0 {
        (100.0 * dy / y_final).abs()
    } else {
        0.0
    };
    let (ip, peak) =
        y.iter()
            .map(|v| v.abs())
            .enumerate()
            .fold(
                (0, f64::NEG_INFINITY),
                |acc, (i, v)| if v > acc.1 { (i, v) } else { acc },
            );
    Ok(StepInfo {
        rise_time,
        settling_time,
        overshoot,
        peak,
        peak_time: t[ip],
        final_value: y_final,
    })
}

/// ∫|e| dt (trapezoidal).
pub fn iae(t: &[f64], e: &[f64]) -> f64 {
    trapz(t, &e.iter().map(|v| v.abs()).collect::<Vec<_>>())
}

/// ∫e² dt (trapezoidal).
pub fn ise(t: &[f64], e: &[f64]) -> f64 {
    trapz(t, &e.iter().map(|v| v * v).collect::<Vec<_>>())
}

fn trapz(t: &[f64], f: &[f64]) -> f64 {
    t.windows(2)
        .zip(f.windows(2))
        .map(|(tt, ff)| 0.5 * (tt[1] - tt[0]) * (ff[0] + ff[1]))
        .sum()
}

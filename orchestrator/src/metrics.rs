//! Step-response metrics of a recorded signal against its reference, on top of control-math's
//! single implementation of the step-response definitions (python-control conventions).
//!
//! Definitions (python-control `step_info` conventions, relative to the step of size
//! Δ = r_final − y(t_step) that starts at `t_step`):
//! - overshoot: max(0, (peak − r_final)/Δ)·100 %, peak taken in the direction of the step;
//! - rise time: from the first crossing of y0 + 10 %·Δ to the first crossing of y0 + 90 %·Δ;
//! - settling time: from `t_step` to the first sample after which |y − r_final| ≤ 2 %·|Δ| holds
//!   until the end of the record (`None` if it never settles within the record);
//! - IAE = ∫|r − y|dt and ISE = ∫(r − y)²dt from `t_step` to the end, trapezoidal rule;
//! - steady-state error: r_final − y at the last sample;
//! - peak deviation: max |y − y(t_step)| from `t_step` on, and the deviation settling time: from
//!   `t_step` to the first sample after which |y − y(t_step)| ≤ 2 % of the peak deviation holds
//!   to the end. These judge disturbance rejection (a constant reference, a disturbance at
//!   `t_step`, the loop at rest before it), where the reference does not move and overshoot,
//!   rise and settling do not apply; a static offset the controller leaves (a PD's) does not
//!   count against it.

use control_math::metrics;
use serde::Serialize;

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StepMetrics {
    pub signal: String,
    pub reference: String,
    pub unit: String,
    pub step_time: f64,
    pub final_reference: f64,
    pub final_value: f64,
    pub overshoot_percent: f64,
    pub rise_time: Option<f64>,
    pub settling_time: Option<f64>,
    pub iae: f64,
    pub ise: f64,
    pub steady_state_error: f64,
    pub peak_deviation: f64,
    pub deviation_settling_time: Option<f64>,
}

/// Computes the metrics; `t`, `y`, `r` have equal lengths ≥ 2 and `t` increases.
/// `reference_steps` is false for a regulation problem (a constant reference): then only the
/// integral errors and the deviation figures are computed.
pub fn step_metrics(
    t: &[f64],
    y: &[f64],
    r: &[f64],
    step_time: f64,
    reference_steps: bool,
) -> Option<StepMetrics> {
    let n = t.len();
    if n < 2 || y.len() != n || r.len() != n {
        return None;
    }
    let k0 = t.iter().position(|&ti| ti >= step_time).unwrap_or(0);
    let y0 = y[k0];
    let r_final = r[n - 1];
    // The window from the step on, with its time measured from the step.
    let tw: Vec<f64> = t[k0..].iter().map(|ti| ti - step_time).collect();
    let ew: Vec<f64> = r[k0..]
        .iter()
        .zip(&y[k0..])
        .map(|(ri, yi)| ri - yi)
        .collect();
    let mut metrics = StepMetrics {
        signal: String::new(),
        reference: String::new(),
        unit: String::new(),
        step_time,
        final_reference: r_final,
        final_value: y[n - 1],
        overshoot_percent: 0.0,
        rise_time: None,
        settling_time: None,
        iae: metrics::iae(&tw, &ew),
        ise: metrics::ise(&tw, &ew),
        steady_state_error: r_final - y[n - 1],
        peak_deviation: 0.0,
        deviation_settling_time: None,
    };
    let deviation = |k: usize| (y[k] - y0).abs();
    metrics.peak_deviation = (k0..n).map(deviation).fold(0.0, f64::max);
    metrics.deviation_settling_time = settle(t, k0, step_time, |k| {
        deviation(k) > 0.02 * metrics.peak_deviation
    });
    let delta = r_final - y0;
    if !reference_steps || delta == 0.0 || !delta.is_finite() {
        return Some(metrics);
    }
    // Rise, settling and overshoot of the response relative to where the step started:
    // control-math's python-control `step_info` on y − y(t_step) against Δ.
    let zw: Vec<f64> = y[k0..].iter().map(|yi| yi - y0).collect();
    if let Ok(info) = metrics::step_info(&tw, &zw, delta, 0.02) {
        let finite = |v: f64| v.is_finite().then_some(v);
        metrics.overshoot_percent = info.overshoot;
        metrics.rise_time = finite(info.rise_time);
        metrics.settling_time = finite(info.settling_time);
    }
    Some(metrics)
}

/// Time from `step_time` to the first sample after which `outside` is false to the end of the
/// record; `None` when the last sample is still outside.
fn settle(t: &[f64], k0: usize, step_time: f64, outside: impl Fn(usize) -> bool) -> Option<f64> {
    let n = t.len();
    match (k0..n).rev().find(|&k| outside(k)) {
        None => Some(t[k0] - step_time),
        Some(k) if k + 1 < n => Some(t[k + 1] - step_time),
        Some(_) => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// First-order lag y = 1 − e^(−t/τ): rise time τ·ln 9, settling τ·ln 50, IAE = τ, no overshoot.
    #[test]
    fn first_order_lag_matches_analytic_values() {
        let tau = 0.5;
        let dt = 1e-4;
        let t: Vec<f64> = (0..=100_000).map(|k| k as f64 * dt).collect();
        let y: Vec<f64> = t.iter().map(|&ti| 1.0 - (-ti / tau).exp()).collect();
        let r = vec![1.0; t.len()];
        let m = step_metrics(&t, &y, &r, 0.0, true).unwrap();
        assert!((m.rise_time.unwrap() - tau * 9f64.ln()).abs() < 2.0 * dt);
        assert!((m.settling_time.unwrap() - tau * 50f64.ln()).abs() < 2.0 * dt);
        assert!((m.iae - tau).abs() < 1e-6);
        assert!((m.ise - tau / 2.0).abs() < 1e-6);
        assert_eq!(m.overshoot_percent, 0.0);
    }

    /// Second-order underdamped: overshoot = exp(−πζ/√(1−ζ²)).
    #[test]
    fn underdamped_overshoot_matches_formula() {
        let (zeta, wn) = (0.3f64, 2.0f64);
        let wd = wn * (1.0 - zeta * zeta).sqrt();
        let t: Vec<f64> = (0..=200_000).map(|k| k as f64 * 1e-4).collect();
        let y: Vec<f64> = t
            .iter()
            .map(|&ti| {
                1.0 - (-zeta * wn * ti).exp() * ((wd * ti).cos() + zeta * wn / wd * (wd * ti).sin())
            })
            .collect();
        let m = step_metrics(&t, &y, &vec![1.0; t.len()], 0.0, true).unwrap();
        let expected = 100.0 * (-std::f64::consts::PI * zeta / (1.0 - zeta * zeta).sqrt()).exp();
        assert!(
            (m.overshoot_percent - expected).abs() < 1e-3,
            "{} vs {expected}",
            m.overshoot_percent
        );
    }

    /// A decaying oscillation after a disturbance at t = 1 s: y = A·e^(−σx)·sin(ωx), x = t − 1,
    /// whose peak is at x* = atan(ω/σ)/ω.
    #[test]
    fn disturbance_peak_and_deviation_settling() {
        let (a, sigma, w) = (0.5, 2.0, 20.0);
        let t: Vec<f64> = (0..=60_000).map(|k| k as f64 * 1e-4).collect();
        let y: Vec<f64> = t
            .iter()
            .map(|&ti| {
                let x = (ti - 1.0).max(0.0);
                a * (-sigma * x).exp() * (w * x).sin()
            })
            .collect();
        let m = step_metrics(&t, &y, &vec![0.0; t.len()], 1.0, false).unwrap();
        let x_peak = (w / sigma).atan() / w;
        let peak = a * (-sigma * x_peak).exp() * (w * x_peak).sin();
        assert!(
            (m.peak_deviation - peak).abs() < 1e-6,
            "{} vs {peak}",
            m.peak_deviation
        );
        // The envelope falls to 2 % of the peak at ln(A/(0.02·peak))/σ; the last excursion
        // beyond the band is at most one half-period earlier.
        let settle = m.deviation_settling_time.unwrap();
        let envelope = (a / (0.02 * peak)).ln() / sigma;
        assert!(
            settle <= envelope + 1e-3 && settle > envelope - std::f64::consts::PI / w,
            "{settle} vs {envelope}"
        );
        assert_eq!((m.rise_time, m.overshoot_percent), (None, 0.0));
    }

    #[test]
    fn never_settling_is_none() {
        let t: Vec<f64> = (0..100).map(|k| k as f64 * 0.1).collect();
        let y: Vec<f64> = t.iter().map(|&ti| 0.5 * ti.sin()).collect();
        let m = step_metrics(&t, &y, &vec![1.0; t.len()], 0.0, true).unwrap();
        assert_eq!(m.settling_time, None);
    }
}

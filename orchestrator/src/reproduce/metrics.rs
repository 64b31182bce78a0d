//! What the verdicts are judged on: a disturbance (or reference) response's peak deviation,
//! recovery time, IAE and whether it settles, with the thresholds the report states.

/// A response from the disturbance on.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DisturbanceMetrics {
    /// max |y − target| from the disturbance on.
    pub peak: f64,
    /// Time from the disturbance to the last exit from the settling band; `None` when the
    /// response is still outside it at the end.
    pub recovery: Option<f64>,
    /// ∫|y − target| dt from the disturbance on (trapezoidal).
    pub iae: f64,
    /// |y − target| at the end.
    pub final_error: f64,
    /// Within the band over the last second.
    pub settled: bool,
}

/// The crane's settling band: 2 % of the peak deviation, at least 0.1 mm.
pub fn band(peak: f64) -> f64 {
    (0.02 * peak).max(CRANE_FLOOR)
}

/// The smallest band of the crane experiments [m]: below it the payload's residual swing and the
/// numbers' printing resolution decide.
const CRANE_FLOOR: f64 = 1e-4;

/// The metrics of `y` (sampled at `t`) against `target` from `t_d` on, with the crane's band.
pub fn disturbance_metrics(t: &[f64], y: &[f64], target: f64, t_d: f64) -> DisturbanceMetrics {
    disturbance_metrics_with(t, y, target, t_d, CRANE_FLOOR)
}

/// The metrics with a band of 2 % of the peak deviation, at least `floor`.
pub fn disturbance_metrics_with(
    t: &[f64],
    y: &[f64],
    target: f64,
    t_d: f64,
    floor: f64,
) -> DisturbanceMetrics {
    let from = t.iter().position(|&ti| ti >= t_d).unwrap_or(t.len());
    let (t, y) = (&t[from..], &y[from..]);
    let e: Vec<f64> = y.iter().map(|v| (v - target).abs()).collect();
    let finite = e.iter().all(|v| v.is_finite());
    let peak = if finite {
        e.iter().copied().fold(0.0, f64::max)
    } else {
        f64::INFINITY
    };
    let band = (0.02 * peak).max(floor);
    let end = t.last().copied().unwrap_or(t_d);
    let last_out = e.iter().rposition(|&v| v.is_nan() || v > band);
    let recovery = match last_out {
        None => Some(0.0),
        Some(k) if k + 1 < t.len() => Some(t[k + 1] - t_d),
        Some(_) => None,
    };
    let settled = finite
        && t.iter()
            .zip(&e)
            .filter(|(ti, _)| **ti >= end - 1.0)
            .all(|(_, v)| *v <= band);
    let iae = t
        .windows(2)
        .zip(e.windows(2))
        .map(|(tt, ee)| 0.5 * (tt[1] - tt[0]) * (ee[0] + ee[1]))
        .sum();
    DisturbanceMetrics {
        peak,
        recovery,
        iae,
        final_error: e.last().copied().unwrap_or(0.0),
        settled,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_decaying_response_recovers_and_settles_a_growing_one_does_not() {
        let t: Vec<f64> = (0..1001).map(|k| f64::from(k) * 0.01).collect();
        // e^{-(t-3)}·sin after a disturbance at 3 s: peak < 1, back within 2 % of it by ~7 s.
        let y: Vec<f64> = t
            .iter()
            .map(|&ti| {
                if ti < 3.0 {
                    0.0
                } else {
                    (-(ti - 3.0)).exp() * (5.0 * (ti - 3.0)).sin()
                }
            })
            .collect();
        let m = disturbance_metrics(&t, &y, 0.0, 3.0);
        assert!(m.settled && m.peak > 0.5 && m.peak < 1.0, "{m:?}");
        let r = m.recovery.unwrap();
        assert!(r > 2.0 && r < 4.5, "{r}");
        let grow: Vec<f64> = t
            .iter()
            .map(|&ti| (ti - 3.0).max(0.0) * (9.0 * ti).sin())
            .collect();
        let g = disturbance_metrics(&t, &grow, 0.0, 3.0);
        assert!(!g.settled && g.recovery.is_none(), "{g:?}");
    }
}

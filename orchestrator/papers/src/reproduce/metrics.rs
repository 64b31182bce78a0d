//! What the verdicts are judged on: a disturbance (or reference) response's peak deviation,
//! recovery time, IAE and whether it settles, with the thresholds the report states.

use super::Check;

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
    /// Within the band over the last `Settle::hold` seconds.
    pub settled: Check,
}

/// How a response is judged: its band is 2 % of its peak deviation, at least `floor`; it has
/// settled when it stays within the band over the record's last `hold` seconds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Settle {
    pub floor: f64,
    pub hold: f64,
}

/// The crane experiments' rule: at least 0.1 mm (below it the payload's residual swing and the
/// numbers' printing resolution decide), over the last second.
pub const CRANE: Settle = Settle {
    floor: 1e-4,
    hold: 1.0,
};

/// The settling band's share of the peak deviation.
pub const BAND_SHARE: f64 = 0.02;

impl Settle {
    /// The band around a response whose peak deviation is `peak`.
    pub fn band(self, peak: f64) -> f64 {
        (BAND_SHARE * peak).max(self.floor)
    }
}

/// The crane's settling band (see [`CRANE`]).
pub fn band(peak: f64) -> f64 {
    CRANE.band(peak)
}

/// The metrics of `y` (sampled at `t`) against `target` from `t_d` on, by the crane's rule.
pub fn disturbance_metrics(t: &[f64], y: &[f64], target: f64, t_d: f64) -> DisturbanceMetrics {
    disturbance_metrics_with(t, y, target, t_d, CRANE)
}

/// The metrics of `y` against `target` from `t_d` on, judged by `rule`.
pub fn disturbance_metrics_with(
    t: &[f64],
    y: &[f64],
    target: f64,
    t_d: f64,
    rule: Settle,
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
    let band = rule.band(peak);
    let end = t.last().copied().unwrap_or(t_d);
    let last_out = e.iter().rposition(|&v| v.is_nan() || v > band);
    let recovery = match last_out {
        None => Some(0.0),
        Some(k) if k + 1 < t.len() => Some(t[k + 1] - t_d),
        Some(_) => None,
    };
    // A non-finite deviation makes the band infinite or NaN: it cannot pass (`at_most` fails
    // on NaN, and the peak of a diverged run is infinite).
    let settled = Check::below(peak, f64::INFINITY).and(Check::all(
        t.iter()
            .zip(&e)
            .filter(|(ti, _)| **ti >= end - rule.hold)
            .map(|(_, v)| Check::at_most(*v, band)),
    ));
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

/// The dominant frequency of `y` from `from` on [Hz], by counting the crossings of its mean
/// (NaN with fewer than three samples).
pub fn crossing_frequency(t: &[f64], y: &[f64], from: f64) -> f64 {
    let pts: Vec<(f64, f64)> = t
        .iter()
        .zip(y)
        .filter(|(ti, _)| **ti >= from)
        .map(|(a, b)| (*a, *b))
        .collect();
    if pts.len() < 3 {
        return f64::NAN;
    }
    let mean = pts.iter().map(|p| p.1).sum::<f64>() / pts.len() as f64;
    let crossings = pts
        .windows(2)
        .filter(|w| (w[0].1 - mean) * (w[1].1 - mean) < 0.0)
        .count();
    let span = pts[pts.len() - 1].0 - pts[0].0;
    crossings as f64 / (2.0 * span)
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
        assert!(m.settled.holds() && m.peak > 0.5 && m.peak < 1.0, "{m:?}");
        let r = m.recovery.unwrap();
        assert!(r > 2.0 && r < 4.5, "{r}");
        let grow: Vec<f64> = t
            .iter()
            .map(|&ti| (ti - 3.0).max(0.0) * (9.0 * ti).sin())
            .collect();
        let g = disturbance_metrics(&t, &grow, 0.0, 3.0);
        assert!(!g.settled.holds() && g.recovery.is_none(), "{g:?}");
    }

    #[test]
    fn the_crossing_frequency_of_a_sine_is_its_frequency() {
        // 7.3 Hz over 10 s at 1 kHz: 146 crossings over 10 s, ±1 at the ends (0.05 Hz).
        let t: Vec<f64> = (0..10_001).map(|k| f64::from(k) * 1e-3).collect();
        let y: Vec<f64> = t
            .iter()
            .map(|&ti| 2.0 + (2.0 * std::f64::consts::PI * 7.3 * ti + 0.3).sin())
            .collect();
        let f = crossing_frequency(&t, &y, 0.0);
        assert!((f - 7.3).abs() < 0.06, "{f}");
        assert!(crossing_frequency(&t[..2], &y[..2], 0.0).is_nan());
    }
}

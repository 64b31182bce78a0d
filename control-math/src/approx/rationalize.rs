//! Replacing the irrational nodes of a transfer function by rational approximations.

use super::{oustaloup, pade_delay, pade_fo_lag};
use crate::error::{Error, Result};
use crate::freq::log_grid;
use crate::tf::Tf;
use serde::Serialize;

/// Which approximation each irrational node gets.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ApproxOptions {
    /// Oustaloup cells N for `s^α`.
    pub oustaloup_n: usize,
    /// Oustaloup band lower edge ω_l (rad/s).
    pub w_l: f64,
    /// Oustaloup band upper edge ω_h (rad/s).
    pub w_h: f64,
    /// Padé order for `((a s+1)/(b s+1))^α`.
    pub lag_order: usize,
    /// Padé expansion point for the fractional lag; `None` = `1/√(ab)`.
    pub lag_center: Option<f64>,
    /// Padé order for delays.
    pub delay_order: usize,
}

impl ApproxOptions {
    /// Paper 002's FOPI implementation: N = 4 on [0.1, 100] rad/s; paper 000's eq. 16 order.
    pub fn papers() -> Self {
        Self {
            oustaloup_n: 4,
            w_l: 0.1,
            w_h: 100.0,
            lag_order: 4,
            lag_center: None,
            delay_order: 6,
        }
    }

    /// For time-domain simulation of the *fractional* loop: Oustaloup with 5 cells per decade on
    /// [1e-7, 1e7] rad/s, Padé orders 10. An Oustaloup approximation degrades over the last one to
    /// three decades inside each band edge (phase errors decay slowly), so the accuracy is stated
    /// on [1e-4, 1e4] rad/s: there the error is below 1e-4 dB and 0.05°, and below 1e-5 dB and
    /// 1e-3° on [1e-2, 1e2] (asserted by the tests). The
    /// [10/10] Padé of a fractional lag, being a one-point expansion, is looser: 0.03 dB and
    /// 0.16° at worst on [1e-4, 1e4] for paper 000's compensator.
    pub fn accurate() -> Self {
        Self {
            oustaloup_n: 70,
            w_l: 1e-7,
            w_h: 1e7,
            lag_order: 10,
            lag_center: None,
            delay_order: 10,
        }
    }
}

/// Returns a rational tree: every `s^α` (or `(c s)^α`) by Oustaloup, every `((a s+1)/(b s+1))^α`
/// by Padé about its centre, every delay by Padé.
pub fn rationalize(tf: &Tf, o: &ApproxOptions) -> Result<Tf> {
    Ok(match tf {
        Tf::Rational { .. } | Tf::Zpk(_) => tf.clone(),
        Tf::Power(b, a) if a.fract() == 0.0 => Tf::Power(Box::new(rationalize(b, o)?), *a),
        Tf::Power(b, alpha) => match b.as_ref() {
            Tf::Rational { num, den } if num.len() == 2 && num[1] == 0.0 && den.len() == 1 => {
                // (c s)^α = c^α s^α
                let c = num[0] / den[0];
                if c <= 0.0 {
                    return Err(Error::InvalidArgument("(c s)^α needs c > 0".into()));
                }
                let mut z = oustaloup(*alpha, o.oustaloup_n, o.w_l, o.w_h)?.zpk;
                z.gain *= c.powf(*alpha);
                Tf::Zpk(z)
            }
            Tf::Rational { num, den }
                if num.len() == 2 && den.len() == 2 && num[1] != 0.0 && den[1] != 0.0 =>
            {
                // ((a s + 1)/(b s + 1))^α up to a constant factor
                let k = num[1] / den[1];
                let (a, bb) = (num[0] / num[1], den[0] / den[1]);
                if k <= 0.0 {
                    return Err(Error::InvalidArgument(
                        "fractional lag needs a positive gain".into(),
                    ));
                }
                let s0 = o.lag_center.unwrap_or(1.0 / (a * bb).sqrt());
                Tf::Zpk(pade_fo_lag(k.powf(*alpha), a, bb, *alpha, o.lag_order, s0)?)
            }
            _ => {
                return Err(Error::InvalidArgument(
                    "only (c·s)^α and ((a s+1)/(b s+1))^α have a rational approximation here"
                        .into(),
                ));
            }
        },
        Tf::Sum(t) => Tf::Sum(t.iter().map(|x| rationalize(x, o)).collect::<Result<_>>()?),
        Tf::Product(t) => Tf::Product(t.iter().map(|x| rationalize(x, o)).collect::<Result<_>>()?),
        Tf::Delay(tau) => Tf::Zpk(pade_delay(*tau, o.delay_order)?),
    })
}

/// Largest magnitude (dB) and phase (degrees) error of `approx` against `exact` on a
/// logarithmic grid of `[w_lo, w_hi]`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct ApproxError {
    /// max |20 log10 |approx/exact||.
    pub max_mag_db: f64,
    /// max |arg(approx/exact)| in degrees.
    pub max_phase_deg: f64,
}

/// Measures the approximation error on `[w_lo, w_hi]` (400 points per decade).
pub fn approximation_error(exact: &Tf, approx: &Tf, w_lo: f64, w_hi: f64) -> Result<ApproxError> {
    let grid = log_grid(w_lo, w_hi, 400)?;
    let mut e = ApproxError {
        max_mag_db: 0.0,
        max_phase_deg: 0.0,
    };
    for w in grid {
        let r = approx.freq(w) / exact.freq(w);
        e.max_mag_db = e.max_mag_db.max((20.0 * r.norm().log10()).abs());
        e.max_phase_deg = e.max_phase_deg.max(r.arg().to_degrees().abs());
    }
    Ok(e)
}

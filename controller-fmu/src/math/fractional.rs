//! The papers' fractional-order operators as the FMUs run them.
//!
//! - [`oustaloup`]: paper 002, eq. (6), from [`control_math::approx::oustaloup`] (k_f makes the
//!   magnitude exact at the band's geometric centre √(ωl ωh)).
//! - [`pade_lag`]: paper 000, eq. (16), the [n/n] Padé approximant of `((as+1)/(bs+1))^α` about
//!   a real point s0, from [`control_math::approx::pade_fo_lag`]. About **s0 = 2 rad/s** it
//!   reproduces every printed zero, pole and the gain; it is therefore not exact at s = 0.
//! - [`gl_weights`]: Grünwald–Letnikov coefficients of D^μ, for the short-memory discrete form.
//!
//! The wrappers add the checks an FMU parameter needs beyond control-math's: an order the
//! approximation is meant for, and no unstable controller pole.

use control_math::zpk::Zpk;
use fmi2_export::ModelError;
use num_complex::Complex64;

/// Why an approximation is not available for the parameters asked for.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ApproxError {
    /// Oustaloup's order outside `0 < |alpha| < 1`.
    #[error("Oustaloup needs 0 < |alpha| < 1, got {alpha}")]
    OustaloupOrder {
        /// The fractional order.
        alpha: f64,
    },
    /// Oustaloup's band is empty or not positive.
    #[error("Oustaloup band needs 0 < w_low < w_high, got [{low}, {high}]")]
    OustaloupBand {
        /// The lower edge, rad/s.
        low: f64,
        /// The upper edge, rad/s.
        high: f64,
    },
    /// No zero/pole pair asked for.
    #[error("Oustaloup order N must be at least 1")]
    OustaloupPairs,
    /// A lag/lead whose coefficients or expansion point are not positive.
    #[error(
        "need a > 0, b > 0, alpha > 0, s0 > 0; got a = {a}, b = {b}, alpha = {alpha}, s0 = {s0}"
    )]
    LagParameters {
        /// Lead time constant.
        a: f64,
        /// Lag time constant.
        b: f64,
        /// Fractional order.
        alpha: f64,
        /// Expansion point.
        s0: f64,
    },
    /// A Padé order outside 1..=12.
    #[error("Padé order must be in 1..=12, got {n}")]
    PadeOrder {
        /// The order asked for.
        n: usize,
    },
    /// The approximant would make an unstable controller.
    #[error("the order-{n} Padé approximant about s0 = {s0} has an unstable pole {pole}")]
    UnstablePole {
        /// The order.
        n: usize,
        /// The expansion point.
        s0: f64,
        /// The first pole in the closed right half-plane.
        pole: Complex64,
    },
    /// control-math's approximation failed.
    #[error(transparent)]
    Design(#[from] control_math::Error),
}

impl From<ApproxError> for ModelError {
    fn from(e: ApproxError) -> Self {
        ModelError::numerics(e)
    }
}

/// Oustaloup's approximation of `s^α`, `0 < |α| < 1`, with `n` zero/pole pairs on [ωl, ωh].
///
/// |α| < 1 is required because eq. (6) approximates a fractional power only; integer parts are
/// realized exactly by the controllers themselves.
pub fn oustaloup(alpha: f64, wl: f64, wh: f64, n: usize) -> Result<Zpk, ApproxError> {
    if !(alpha != 0.0 && alpha.abs() < 1.0) {
        return Err(ApproxError::OustaloupOrder { alpha });
    }
    if !(wl > 0.0 && wh > wl && wh.is_finite()) {
        return Err(ApproxError::OustaloupBand { low: wl, high: wh });
    }
    if n == 0 {
        return Err(ApproxError::OustaloupPairs);
    }
    Ok(control_math::approx::oustaloup(alpha, n, wl, wh)?.zpk)
}

/// The [n/n] Padé approximant of the FO lag/lead `((as+1)/(bs+1))^α` about s = s0 (unit gain:
/// the caller's Kc multiplies it).
///
/// Fails for an order beyond 12 (the approximant's coefficients are then ill-conditioned) and
/// if the result has a pole in the closed right half-plane (an unstable controller would be
/// worse than no approximation).
pub fn pade_lag(a: f64, b: f64, alpha: f64, s0: f64, n: usize) -> Result<Zpk, ApproxError> {
    if !(a > 0.0 && b > 0.0 && alpha > 0.0 && s0 > 0.0) {
        return Err(ApproxError::LagParameters { a, b, alpha, s0 });
    }
    if n == 0 || n > 12 {
        return Err(ApproxError::PadeOrder { n });
    }
    let z = control_math::approx::pade_fo_lag(1.0, a, b, alpha, n, s0)?;
    if let Some(&pole) = z.poles.iter().find(|p| p.re >= 0.0) {
        return Err(ApproxError::UnstablePole { n, s0, pole });
    }
    Ok(z)
}

/// Grünwald–Letnikov weights `w_j = (−1)^j C(μ, j)`, j = 0..=len−1 (recurrence
/// `w_j = w_{j−1}(1 − (μ+1)/j)`), so `D^μ f(t_k) ≈ h^{−μ} Σ_j w_j f(t_{k−j})`.
pub fn gl_weights(mu: f64, len: usize) -> Vec<f64> {
    let mut w = Vec::with_capacity(len);
    let mut last = 1.0;
    for j in 0..len {
        if j > 0 {
            last *= 1.0 - (mu + 1.0) / j as f64;
        }
        w.push(last);
    }
    w
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pade_about_two_reproduces_paper_000_eq_16() {
        let z = pade_lag(0.0114243, 21.7816, 0.503186, 2.0, 4).unwrap();
        // Printed: 0.16926 (s+37.27)(s+5.673)(s+1.434)(s+0.3108) / ((s+12.88)(s+2.79)(s+0.7055)(s+0.1076))
        let printed_zeros = [-37.27, -5.673, -1.434, -0.3108];
        let printed_poles = [-12.88, -2.79, -0.7055, -0.1076];
        let mut zr: Vec<f64> = z.zeros.iter().map(|c| c.re).collect();
        let mut pr: Vec<f64> = z.poles.iter().map(|c| c.re).collect();
        zr.sort_by(f64::total_cmp);
        pr.sort_by(f64::total_cmp);
        assert!(
            z.zeros
                .iter()
                .chain(&z.poles)
                .all(|c| c.im.abs() <= 1e-9 * c.re.abs())
        );
        for (got, want) in zr
            .iter()
            .zip(printed_zeros)
            .chain(pr.iter().zip(printed_poles))
        {
            // Each printed value is rounded to 4 significant digits.
            assert!((got - want).abs() <= 0.5e-3 * want.abs(), "{got} vs {want}");
        }
        let kc = 6.6517;
        assert!((kc * z.gain - 0.16926).abs() < 0.5e-5, "{}", z.gain);
        // Exact at the expansion point.
        let exact = kc * ((0.0114243 * 2.0 + 1.0) / (21.7816 * 2.0 + 1.0f64)).powf(0.503186);
        let at_s0 = kc * z.eval(Complex64::new(2.0, 0.0)).re;
        assert!((at_s0 - exact).abs() < 1e-12 * exact);
        assert_eq!(
            pade_lag(0.0114243, 21.7816, 0.503186, 2.0, 13)
                .unwrap_err()
                .to_string(),
            "Padé order must be in 1..=12, got 13"
        );
    }

    #[test]
    fn oustaloup_is_exact_at_the_centre_and_close_in_band() {
        let z = oustaloup(-0.7, 0.1, 100.0, 4).unwrap();
        let wc = (0.1f64 * 100.0).sqrt();
        let g = z.eval(Complex64::new(0.0, wc));
        assert!((g.norm() - wc.powf(-0.7)).abs() < 1e-12 * wc.powf(-0.7));
        // Eq. (6) with N = 4 over three decades is coarse: the phase is about 3 degrees short of
        // 63 degrees at the centre and 8 degrees short at 0.5 and 20 rad/s (symmetric in log w).
        let deg = |w: f64| z.eval(Complex64::new(0.0, w)).arg().to_degrees();
        assert!((deg(wc) + 63.0).abs() < 3.0, "{}", deg(wc));
        assert!((deg(0.5) + 63.0).abs() < 9.0 && (deg(0.5) - deg(20.0)).abs() < 1e-9);
        assert_eq!(
            oustaloup(1.0, 0.1, 100.0, 4).unwrap_err().to_string(),
            "Oustaloup needs 0 < |alpha| < 1, got 1"
        );
        assert_eq!(
            oustaloup(0.5, 10.0, 1.0, 4).unwrap_err().to_string(),
            "Oustaloup band needs 0 < w_low < w_high, got [10, 1]"
        );
    }

    #[test]
    fn gl_weights_sum_to_zero_for_integer_order() {
        let w = gl_weights(1.0, 5);
        assert_eq!(w, vec![1.0, -1.0, 0.0, 0.0, 0.0]);
        let w = gl_weights(0.5, 3);
        assert_eq!(w, vec![1.0, -0.5, -0.125]);
    }
}

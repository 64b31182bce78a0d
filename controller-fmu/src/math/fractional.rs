//! Rational and discrete approximations of the papers' fractional-order operators.
//!
//! - [`oustaloup`]: paper 002, eq. (6) — N zero/pole pairs recursively spaced over [ωl, ωh]. The
//!   paper leaves the gain k_f open; here it makes the magnitude exact at the band's geometric
//!   centre √(ωl ωh) (the usual choice, and the one that makes the approximation symmetric in
//!   log-frequency about that centre).
//! - [`pade_lag`]: paper 000, eq. (16) — the [n/n] Padé approximant of `Kc((as+1)/(bs+1))^α`
//!   from its Taylor series about a real point s0. Recomputing eq. (16) shows it is this
//!   approximant about **s0 = 2 rad/s** (zeros, poles and gain agree with every printed digit);
//!   it is therefore not exact at s = 0 (DC gain 5.847 instead of Kc = 6.6517).
//! - [`gl_weights`]: Grünwald–Letnikov coefficients of D^μ, for the short-memory discrete form.

use super::poly::{self, Complex};

/// A SISO rational function as gain, zeros and poles: `k ∏(s − z) / ∏(s − p)`.
#[derive(Debug, Clone, PartialEq)]
pub struct Zpk {
    /// Gain multiplying the monic factors.
    pub k: f64,
    /// Zeros.
    pub zeros: Vec<Complex>,
    /// Poles.
    pub poles: Vec<Complex>,
}

impl Zpk {
    /// Value at s.
    pub fn eval(&self, s: Complex) -> Complex {
        let mut v = Complex::real(self.k);
        for z in &self.zeros {
            v = v * (s - *z);
        }
        for p in &self.poles {
            v = v / (s - *p);
        }
        v
    }
}

/// Oustaloup's approximation of `s^α`, `0 < |α| < 1`, with `n` zero/pole pairs on [ωl, ωh].
///
/// For α > 0 the zeros are μ₁ = ωl √η, μₙ₊₁ = νₙ η and the poles νₙ = μₙ γ with
/// γ = (ωh/ωl)^{α/n}, η = (ωh/ωl)^{(1−α)/n} (paper 002, eq. 6). For α < 0 the approximation of
/// `s^{|α|}` is inverted, which is the same recursion with α replaced by −α.
pub fn oustaloup(alpha: f64, wl: f64, wh: f64, n: usize) -> Result<Zpk, String> {
    if !(alpha != 0.0 && alpha.abs() < 1.0) {
        return Err(format!("Oustaloup needs 0 < |alpha| < 1, got {alpha}"));
    }
    if !(wl > 0.0 && wh > wl && wh.is_finite()) {
        return Err(format!(
            "Oustaloup band needs 0 < w_low < w_high, got [{wl}, {wh}]"
        ));
    }
    if n == 0 {
        return Err("Oustaloup order N must be at least 1".into());
    }
    let a = alpha.abs();
    let ratio = wh / wl;
    let gamma = ratio.powf(a / n as f64);
    let eta = ratio.powf((1.0 - a) / n as f64);
    let mut zeros = Vec::with_capacity(n);
    let mut poles = Vec::with_capacity(n);
    let mut mu = wl * eta.sqrt();
    for _ in 0..n {
        let nu = mu * gamma;
        zeros.push(mu);
        poles.push(nu);
        mu = nu * eta;
    }
    // ∏ (1 + s/μ)/(1 + s/ν) = ∏(ν/μ) · ∏ (s + μ)/(s + ν); k_f from |G(jωc)| = ωc^α.
    let mut z = Zpk {
        k: 1.0,
        zeros: zeros.iter().map(|m| Complex::real(-m)).collect(),
        poles: poles.iter().map(|v| Complex::real(-v)).collect(),
    };
    if alpha < 0.0 {
        std::mem::swap(&mut z.zeros, &mut z.poles);
    }
    let wc = (wl * wh).sqrt();
    let mag = z.eval(Complex::new(0.0, wc)).abs();
    z.k = wc.powf(alpha) / mag;
    Ok(z)
}

/// Taylor coefficients of `Kc((a s + 1)/(b s + 1))^α` about s0, in powers of (s − s0).
fn lag_taylor(kc: f64, a: f64, b: f64, alpha: f64, s0: f64, order: usize) -> Vec<f64> {
    // log f = log Kc + α(log(1 + a s) − log(1 + b s)); expand, then exponentiate the series
    // with the recurrence k e_k = Σ_{j=1..k} j l_j e_{k−j} (from e' = l' e).
    let mut l = vec![0.0; order + 1];
    l[0] = kc.ln() + alpha * ((1.0 + a * s0).ln() - (1.0 + b * s0).ln());
    let (ra, rb) = (a / (1.0 + a * s0), b / (1.0 + b * s0));
    for (k, lk) in l.iter_mut().enumerate().skip(1) {
        let sign = if k % 2 == 1 { 1.0 } else { -1.0 };
        *lk = alpha * sign * (ra.powi(k as i32) - rb.powi(k as i32)) / k as f64;
    }
    let mut e = vec![0.0; order + 1];
    e[0] = l[0].exp();
    for k in 1..=order {
        let mut s = 0.0;
        for j in 1..=k {
            s += j as f64 * l[j] * e[k - j];
        }
        e[k] = s / k as f64;
    }
    e
}

/// The [n/n] Padé approximant of the FO lag/lead compensator `Kc((as+1)/(bs+1))^α` about s = s0.
///
/// Fails if the linear system for the denominator is singular or the result has a pole in the
/// closed right half-plane (an unstable controller would be worse than no approximation).
pub fn pade_lag(kc: f64, a: f64, b: f64, alpha: f64, s0: f64, n: usize) -> Result<Zpk, String> {
    if !(kc.is_finite() && kc != 0.0 && a > 0.0 && b > 0.0 && alpha > 0.0 && s0 > 0.0) {
        return Err(format!(
            "need Kc != 0, a > 0, b > 0, alpha > 0, s0 > 0; got Kc = {kc}, a = {a}, b = {b}, alpha = {alpha}, s0 = {s0}"
        ));
    }
    if n == 0 || n > 12 {
        return Err(format!("Padé order must be in 1..=12, got {n}"));
    }
    // Work in τ = (s − s0)/s0 so the coefficients are of comparable size.
    let c: Vec<f64> = lag_taylor(kc, a, b, alpha, s0, 2 * n)
        .iter()
        .enumerate()
        .map(|(k, x)| x * s0.powi(k as i32))
        .collect();
    // Denominator q (q0 = 1): Σ_{j=0..n} q_j c_{k−j} = 0 for k = n+1..2n.
    let mut m = super::matrix::Matrix::zeros(n, n);
    let mut rhs = super::matrix::Matrix::zeros(n, 1);
    for r in 0..n {
        let k = n + 1 + r;
        for j in 1..=n {
            *m.at_mut(r, j - 1) = c[k - j];
        }
        *rhs.at_mut(r, 0) = -c[k];
    }
    let q_tail = m.solve(&rhs).ok_or("the Padé system is singular")?;
    let mut q = vec![1.0];
    q.extend((0..n).map(|j| q_tail.at(j, 0)));
    let p: Vec<f64> = (0..=n)
        .map(|k| (0..=k).map(|j| q[j] * c[k - j]).sum())
        .collect();
    // Back to s: τ = (s − s0)/s0, i.e. coefficient k in τ is coefficient k / s0^k in (s − s0).
    let unscale = |v: &[f64]| -> Vec<f64> {
        let in_shifted: Vec<f64> = v
            .iter()
            .enumerate()
            .map(|(k, x)| x / s0.powi(k as i32))
            .collect();
        poly::shift(&in_shifted, s0)
    };
    let (num, den) = (unscale(&p), unscale(&q));
    let lead_n = *num.last().ok_or("empty numerator")?;
    let lead_d = *den.last().ok_or("empty denominator")?;
    let zeros = poly::roots(&num).ok_or("numerator roots did not converge")?;
    let poles = poly::roots(&den).ok_or("denominator roots did not converge")?;
    if let Some(p) = poles.iter().find(|p| p.re >= 0.0) {
        return Err(format!(
            "the order-{n} Padé approximant about s0 = {s0} has an unstable pole {p:?}"
        ));
    }
    Ok(Zpk {
        k: lead_n / lead_d,
        zeros,
        poles,
    })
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
        let z = pade_lag(6.6517, 0.0114243, 21.7816, 0.503186, 2.0, 4).unwrap();
        // Printed: 0.16926 (s+37.27)(s+5.673)(s+1.434)(s+0.3108) / ((s+12.88)(s+2.79)(s+0.7055)(s+0.1076))
        let printed_zeros = [-37.27, -5.673, -1.434, -0.3108];
        let printed_poles = [-12.88, -2.79, -0.7055, -0.1076];
        let mut zr: Vec<f64> = z.zeros.iter().map(|c| c.re).collect();
        let mut pr: Vec<f64> = z.poles.iter().map(|c| c.re).collect();
        zr.sort_by(f64::total_cmp);
        pr.sort_by(f64::total_cmp);
        assert!(z.zeros.iter().chain(&z.poles).all(|c| c.im == 0.0));
        for (got, want) in zr
            .iter()
            .zip(printed_zeros)
            .chain(pr.iter().zip(printed_poles))
        {
            // Each printed value is rounded to 4 significant digits.
            assert!((got - want).abs() <= 0.5e-3 * want.abs(), "{got} vs {want}");
        }
        assert!((z.k - 0.16926).abs() < 0.5e-5, "{}", z.k);
        // Exact at the expansion point.
        let s0 = Complex::real(2.0);
        let exact = 6.6517 * ((0.0114243 * 2.0 + 1.0) / (21.7816 * 2.0 + 1.0f64)).powf(0.503186);
        assert!((z.eval(s0).re - exact).abs() < 1e-12 * exact);
    }

    #[test]
    fn oustaloup_is_exact_at_the_centre_and_close_in_band() {
        let z = oustaloup(-0.7, 0.1, 100.0, 4).unwrap();
        let wc = (0.1f64 * 100.0).sqrt();
        let g = z.eval(Complex::new(0.0, wc));
        assert!((g.abs() - wc.powf(-0.7)).abs() < 1e-12 * wc.powf(-0.7));
        // Eq. (6) with N = 4 over three decades is coarse: the phase is about 3 degrees short of
        // 63 degrees at the centre and 8 degrees short at 0.5 and 20 rad/s (symmetric in log w).
        let deg = |w: f64| {
            let g = z.eval(Complex::new(0.0, w));
            g.im.atan2(g.re).to_degrees()
        };
        assert!((deg(wc) + 63.0).abs() < 3.0, "{}", deg(wc));
        assert!((deg(0.5) + 63.0).abs() < 9.0 && (deg(0.5) - deg(20.0)).abs() < 1e-9);
        assert!(oustaloup(1.0, 0.1, 100.0, 4).is_err());
        assert!(oustaloup(0.5, 10.0, 1.0, 4).is_err());
    }

    #[test]
    fn gl_weights_sum_to_zero_for_integer_order() {
        let w = gl_weights(1.0, 5);
        assert_eq!(w, vec![1.0, -1.0, 0.0, 0.0, 0.0]);
        let w = gl_weights(0.5, 3);
        assert_eq!(w, vec![1.0, -0.5, -0.125]);
    }
}

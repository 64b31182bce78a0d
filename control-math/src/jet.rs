//! Truncated Taylor series ("jets") over the complex numbers.
//!
//! Evaluating a transfer function on `s = jω₀ + j·t` as a series in `t` gives the exact
//! derivatives of its frequency response with respect to ω — phase slope, the third phase
//! derivative of the symmetrical optimum, the slope of `ln|L|` for Newton steps — without finite
//! differences and their step-size trade-off. Fractional powers follow `x^α = exp(α ln x)` on the
//! principal branch, which is continuous on the positive imaginary axis where it is used.

use num_complex::Complex64;

/// Number of Taylor coefficients carried (derivatives up to order `JET_LEN - 1`).
pub const JET_LEN: usize = 5;

/// A truncated Taylor series `Σ c[k] t^k`, k < [`JET_LEN`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Jet {
    /// Taylor coefficients (not derivatives: `c[k] = f⁽ᵏ⁾/k!`).
    pub c: [Complex64; JET_LEN],
}

impl Jet {
    /// The constant `v`.
    pub fn constant(v: Complex64) -> Self {
        let mut c = [Complex64::new(0.0, 0.0); JET_LEN];
        c[0] = v;
        Self { c }
    }

    /// The independent variable `v + slope·t`.
    pub fn variable(v: Complex64, slope: Complex64) -> Self {
        let mut j = Self::constant(v);
        j.c[1] = slope;
        j
    }

    /// `s = jω + j t`: the Laplace variable moving along the imaginary axis at frequency ω.
    pub fn on_imaginary_axis(omega: f64) -> Self {
        Self::variable(Complex64::new(0.0, omega), Complex64::new(0.0, 1.0))
    }

    /// Value at t = 0.
    pub fn value(&self) -> Complex64 {
        self.c[0]
    }

    /// k-th derivative at t = 0 (`k! · c[k]`).
    pub fn derivative(&self, k: usize) -> Complex64 {
        let mut f = 1.0;
        for i in 2..=k {
            f *= i as f64;
        }
        self.c[k] * f
    }

    /// Multiplies by a complex scalar.
    pub fn scale(&self, k: Complex64) -> Self {
        let mut r = *self;
        for c in &mut r.c {
            *c *= k;
        }
        r
    }

    /// Sum.
    pub fn add(&self, o: &Self) -> Self {
        let mut r = *self;
        for (a, b) in r.c.iter_mut().zip(o.c.iter()) {
            *a += b;
        }
        r
    }

    /// Difference.
    pub fn sub(&self, o: &Self) -> Self {
        self.add(&o.scale(Complex64::new(-1.0, 0.0)))
    }

    /// Cauchy product.
    pub fn mul(&self, o: &Self) -> Self {
        let mut c = [Complex64::new(0.0, 0.0); JET_LEN];
        for (k, ck) in c.iter_mut().enumerate() {
            for i in 0..=k {
                *ck += self.c[i] * o.c[k - i];
            }
        }
        Self { c }
    }

    /// Quotient; non-finite if the divisor's value is zero.
    pub fn div(&self, o: &Self) -> Self {
        let mut q = [Complex64::new(0.0, 0.0); JET_LEN];
        for k in 0..JET_LEN {
            let mut acc = self.c[k];
            for i in 1..=k {
                acc -= o.c[i] * q[k - i];
            }
            q[k] = acc / o.c[0];
        }
        Self { c: q }
    }

    /// Natural logarithm (principal branch for the value).
    pub fn ln(&self) -> Self {
        let a = &self.c;
        let mut l = [Complex64::new(0.0, 0.0); JET_LEN];
        l[0] = a[0].ln();
        for k in 1..JET_LEN {
            let mut acc = a[k];
            for i in 1..k {
                acc -= l[i] * a[k - i] * (i as f64 / k as f64);
            }
            l[k] = acc / a[0];
        }
        Self { c: l }
    }

    /// Exponential.
    pub fn exp(&self) -> Self {
        let a = &self.c;
        let mut e = [Complex64::new(0.0, 0.0); JET_LEN];
        e[0] = a[0].exp();
        for k in 1..JET_LEN {
            let mut acc = Complex64::new(0.0, 0.0);
            for i in 1..=k {
                acc += a[i] * e[k - i] * i as f64;
            }
            e[k] = acc / k as f64;
        }
        Self { c: e }
    }

    /// Real power on the principal branch, `exp(α ln x)`.
    pub fn powf(&self, alpha: f64) -> Self {
        self.ln().scale(Complex64::new(alpha, 0.0)).exp()
    }

    /// True if every coefficient is finite.
    pub fn is_finite(&self) -> bool {
        self.c.iter().all(|c| c.re.is_finite() && c.im.is_finite())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn derivatives_of_a_power_match_calculus() {
        // f(t) = (2 + t)^0.5 at t = 0: f' = 0.5·2^-0.5, f''' = 0.375·2^-2.5
        let x = Jet::variable(Complex64::new(2.0, 0.0), Complex64::new(1.0, 0.0));
        let f = x.powf(0.5);
        assert!((f.derivative(1).re - 0.5 * 2f64.powf(-0.5)).abs() < 1e-15);
        assert!((f.derivative(3).re - 0.375 * 2f64.powf(-2.5)).abs() < 1e-15);
        let g = x.div(&x.mul(&x)); // 1/x
        assert!((g.derivative(2).re - 2.0 / 8.0).abs() < 1e-15);
    }
}

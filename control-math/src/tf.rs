//! Transfer functions, rational and fractional-order, as a small expression tree evaluated on
//! `s = jω`.
//!
//! Fractional operators are not rational, so they cannot be polynomials; keeping the expression
//! (`((a s+1)/(b s+1))^α`, `K_p(1 + (T_i s)^-α)`, `e^{-τ s}`) lets the frequency response be exact and
//! leaves the choice of rational approximation (Oustaloup, Padé) to the caller, who must state its
//! accuracy.

use crate::error::{Error, Result};
use crate::jet::Jet;
use crate::poly;
use crate::zpk::Zpk;
use num_complex::Complex64;
use serde::Serialize;

/// A transfer function.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub enum Tf {
    /// `num(s)/den(s)`, coefficients in descending powers.
    Rational {
        /// Numerator.
        num: Vec<f64>,
        /// Denominator.
        den: Vec<f64>,
    },
    /// Zero-pole-gain form.
    Zpk(Zpk),
    /// `base^exponent` on the principal branch (continuous on the positive imaginary axis).
    Power(Box<Tf>, f64),
    /// Sum of terms.
    Sum(Vec<Tf>),
    /// Product of factors.
    Product(Vec<Tf>),
    /// Pure delay `e^{-τ s}`, τ ≥ 0 seconds.
    Delay(f64),
}

impl Tf {
    /// `num/den`; fails on an empty or zero denominator or non-finite coefficients.
    pub fn rational(num: &[f64], den: &[f64]) -> Result<Self> {
        if num.is_empty() || den.is_empty() {
            return Err(Error::InvalidArgument("empty polynomial".into()));
        }
        if num.iter().chain(den.iter()).any(|c| !c.is_finite()) {
            return Err(Error::InvalidArgument("non-finite coefficient".into()));
        }
        if den.iter().all(|&c| c == 0.0) {
            return Err(Error::InvalidArgument("zero denominator".into()));
        }
        Ok(Tf::Rational {
            num: poly::trim(num),
            den: poly::trim(den),
        })
    }

    /// A constant gain.
    pub fn gain(k: f64) -> Self {
        Tf::Rational {
            num: vec![k],
            den: vec![1.0],
        }
    }

    /// The Laplace variable `s`.
    pub fn s() -> Self {
        Tf::Rational {
            num: vec![1.0, 0.0],
            den: vec![1.0],
        }
    }

    /// `s^alpha` (fractional differentiator for α > 0, integrator for α < 0).
    pub fn s_pow(alpha: f64) -> Self {
        Tf::Power(Box::new(Tf::s()), alpha)
    }

    /// `self^alpha`.
    pub fn powf(self, alpha: f64) -> Self {
        Tf::Power(Box::new(self), alpha)
    }

    /// Series connection `self · other`.
    pub fn series(self, other: Tf) -> Self {
        match (self, other) {
            (Tf::Product(mut a), Tf::Product(b)) => {
                a.extend(b);
                Tf::Product(a)
            }
            (Tf::Product(mut a), b) => {
                a.push(b);
                Tf::Product(a)
            }
            (a, b) => Tf::Product(vec![a, b]),
        }
    }

    /// Parallel connection `self + other`.
    pub fn parallel(self, other: Tf) -> Self {
        match (self, other) {
            (Tf::Sum(mut a), b) => {
                a.push(b);
                Tf::Sum(a)
            }
            (a, b) => Tf::Sum(vec![a, b]),
        }
    }

    /// Pure delay.
    pub fn delay(tau: f64) -> Result<Self> {
        if !(tau.is_finite() && tau >= 0.0) {
            return Err(Error::InvalidArgument(format!(
                "delay must be finite and ≥ 0, got {tau}"
            )));
        }
        Ok(Tf::Delay(tau))
    }

    /// Value at a complex `s`.
    pub fn eval(&self, s: Complex64) -> Complex64 {
        match self {
            Tf::Rational { num, den } => poly::eval(num, s) / poly::eval(den, s),
            Tf::Zpk(z) => z.eval(s),
            Tf::Power(b, a) => {
                let v = b.eval(s);
                if v == Complex64::new(0.0, 0.0) {
                    if *a > 0.0 {
                        v
                    } else {
                        Complex64::new(f64::INFINITY, 0.0)
                    }
                } else {
                    (v.ln() * a).exp()
                }
            }
            Tf::Sum(t) => t.iter().map(|x| x.eval(s)).sum(),
            Tf::Product(t) => t.iter().map(|x| x.eval(s)).product(),
            Tf::Delay(tau) => (-s * tau).exp(),
        }
    }

    /// Frequency response at ω (rad/s).
    pub fn freq(&self, omega: f64) -> Complex64 {
        self.eval(Complex64::new(0.0, omega))
    }

    /// Value on a jet (exact derivatives).
    pub fn eval_jet(&self, s: &Jet) -> Jet {
        match self {
            Tf::Rational { num, den } => poly::eval_jet(num, s).div(&poly::eval_jet(den, s)),
            Tf::Zpk(z) => z.eval_jet(s),
            Tf::Power(b, a) => b.eval_jet(s).powf(*a),
            Tf::Sum(t) => t
                .iter()
                .fold(Jet::constant(Complex64::new(0.0, 0.0)), |acc, x| {
                    acc.add(&x.eval_jet(s))
                }),
            Tf::Product(t) => t
                .iter()
                .fold(Jet::constant(Complex64::new(1.0, 0.0)), |acc, x| {
                    acc.mul(&x.eval_jet(s))
                }),
            Tf::Delay(tau) => s.scale(Complex64::new(-tau, 0.0)).exp(),
        }
    }

    /// True if the tree has no fractional power and no delay (so it has a finite state space).
    pub fn is_rational(&self) -> bool {
        match self {
            Tf::Rational { .. } | Tf::Zpk(_) => true,
            Tf::Power(b, a) => a.fract() == 0.0 && b.is_rational(),
            Tf::Sum(t) | Tf::Product(t) => t.iter().all(Tf::is_rational),
            Tf::Delay(tau) => *tau == 0.0,
        }
    }

    /// Collapses a rational tree to one `num/den` pair (exact polynomial arithmetic). Meant for
    /// low-order systems: high-order approximations should stay in [`Zpk`] form.
    pub fn to_polys(&self) -> Result<(Vec<f64>, Vec<f64>)> {
        match self {
            Tf::Rational { num, den } => Ok((num.clone(), den.clone())),
            Tf::Zpk(z) => Ok(z.to_polys()),
            Tf::Power(b, a) if a.fract() == 0.0 => {
                let (n, d) = b.to_polys()?;
                let (n, d) = if *a < 0.0 { (d, n) } else { (n, d) };
                let mut rn = vec![1.0];
                let mut rd = vec![1.0];
                for _ in 0..(a.abs() as usize) {
                    rn = poly::mul(&rn, &n);
                    rd = poly::mul(&rd, &d);
                }
                Ok((rn, rd))
            }
            Tf::Sum(t) => t.iter().try_fold((vec![0.0], vec![1.0]), |(an, ad), x| {
                let (bn, bd) = x.to_polys()?;
                Ok((poly::add(&poly::mul(&an, &bd), &poly::mul(&bn, &ad)), poly::mul(&ad, &bd)))
            }),
            Tf::Product(t) => t.iter().try_fold((vec![1.0], vec![1.0]), |(an, ad), x| {
                let (bn, bd) = x.to_polys()?;
                Ok((poly::mul(&an, &bn), poly::mul(&ad, &bd)))
            }),
            Tf::Delay(tau) if *tau == 0.0 => Ok((vec![1.0], vec![1.0])),
            _ => Err(Error::InvalidArgument(
                "transfer function is not rational (fractional power or delay): approximate it first"
                    .into(),
            )),
        }
    }
}

/// Phase φ(ω) = arg L(jω) and its derivatives dᵏφ/dωᵏ (k = 1..4), exact via jets. The phase
/// itself is the principal value in (-π, π]; derivatives do not depend on the branch.
pub fn phase_derivatives(l: &Tf, omega: f64) -> [f64; 5] {
    let j = l.eval_jet(&Jet::on_imaginary_axis(omega)).ln();
    let mut out = [0.0; 5];
    for (k, o) in out.iter_mut().enumerate() {
        *o = j.derivative(k).im;
    }
    out
}

/// `d ln|L(jω)| / dω`, exact via jets.
pub fn log_magnitude_slope(l: &Tf, omega: f64) -> f64 {
    l.eval_jet(&Jet::on_imaginary_axis(omega))
        .ln()
        .derivative(1)
        .re
}

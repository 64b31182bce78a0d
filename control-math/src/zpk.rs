//! Zero-pole-gain form `k·Π(s − zᵢ)/Π(s − pᵢ)`.
//!
//! High-order rational approximations (Oustaloup over many decades, Padé delays) are kept in this
//! form: their polynomial coefficients span so many orders of magnitude that expanding them loses
//! the very accuracy the high order was chosen for.

use crate::jet::Jet;
use crate::poly;
use num_complex::Complex64;
use serde::Serialize;

/// `gain · Π(s − zeros) / Π(s − poles)`. Complex zeros/poles come in conjugate pairs.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Zpk {
    /// Leading gain `k`.
    pub gain: f64,
    /// Zeros.
    pub zeros: Vec<Complex64>,
    /// Poles.
    pub poles: Vec<Complex64>,
}

impl Zpk {
    /// Evaluates at a complex `s`.
    pub fn eval(&self, s: Complex64) -> Complex64 {
        let mut v = Complex64::new(self.gain, 0.0);
        for z in &self.zeros {
            v *= s - z;
        }
        for p in &self.poles {
            v /= s - p;
        }
        v
    }

    /// Evaluates on a jet.
    pub fn eval_jet(&self, s: &Jet) -> Jet {
        let mut v = Jet::constant(Complex64::new(self.gain, 0.0));
        for z in &self.zeros {
            v = v.mul(&s.sub(&Jet::constant(*z)));
        }
        for p in &self.poles {
            v = v.div(&s.sub(&Jet::constant(*p)));
        }
        v
    }

    /// Expands to numerator / denominator polynomials (descending powers).
    pub fn to_polys(&self) -> (Vec<f64>, Vec<f64>) {
        (
            poly::scale(&poly::from_roots(&self.zeros), self.gain),
            poly::from_roots(&self.poles),
        )
    }

    /// Zero-frequency gain (infinite if a pole is at the origin).
    pub fn dc_gain(&self) -> f64 {
        self.eval(Complex64::new(0.0, 0.0)).re
    }
}

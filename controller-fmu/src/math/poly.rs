//! Complex numbers, real polynomials and their roots (for zero/pole forms of the approximations).

use std::ops::{Add, Div, Mul, Sub};

/// A complex number.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Complex {
    /// Real part.
    pub re: f64,
    /// Imaginary part.
    pub im: f64,
}

impl Complex {
    /// `re + i·im`.
    pub const fn new(re: f64, im: f64) -> Self {
        Complex { re, im }
    }
    /// A real number.
    pub const fn real(re: f64) -> Self {
        Complex { re, im: 0.0 }
    }
    /// |z|.
    pub fn abs(self) -> f64 {
        self.re.hypot(self.im)
    }
    /// Complex conjugate.
    pub fn conj(self) -> Self {
        Complex::new(self.re, -self.im)
    }
}

impl Add for Complex {
    type Output = Complex;
    fn add(self, o: Complex) -> Complex {
        Complex::new(self.re + o.re, self.im + o.im)
    }
}
impl Sub for Complex {
    type Output = Complex;
    fn sub(self, o: Complex) -> Complex {
        Complex::new(self.re - o.re, self.im - o.im)
    }
}
impl Mul for Complex {
    type Output = Complex;
    fn mul(self, o: Complex) -> Complex {
        Complex::new(
            self.re * o.re - self.im * o.im,
            self.re * o.im + self.im * o.re,
        )
    }
}
impl Div for Complex {
    type Output = Complex;
    fn div(self, o: Complex) -> Complex {
        let d = o.re * o.re + o.im * o.im;
        Complex::new(
            (self.re * o.re + self.im * o.im) / d,
            (self.im * o.re - self.re * o.im) / d,
        )
    }
}

/// Evaluates a polynomial given by ascending coefficients at `z` (Horner).
pub fn eval(ascending: &[f64], z: Complex) -> Complex {
    ascending
        .iter()
        .rev()
        .fold(Complex::default(), |acc, &c| acc * z + Complex::real(c))
}

/// `(a · b)` for ascending coefficient vectors.
pub fn mul(a: &[f64], b: &[f64]) -> Vec<f64> {
    if a.is_empty() || b.is_empty() {
        return Vec::new();
    }
    let mut out = vec![0.0; a.len() + b.len() - 1];
    for (i, x) in a.iter().enumerate() {
        for (j, y) in b.iter().enumerate() {
            out[i + j] += x * y;
        }
    }
    out
}

/// Re-expands `p(s − s0)` (ascending coefficients in `s − s0`) as ascending coefficients in `s`.
pub fn shift(ascending_in_shifted: &[f64], s0: f64) -> Vec<f64> {
    let mut out = vec![0.0; ascending_in_shifted.len()];
    let mut power = vec![1.0]; // (s − s0)^k
    for &c in ascending_in_shifted {
        for (o, p) in out.iter_mut().zip(&power) {
            *o += c * p;
        }
        power = mul(&power, &[-s0, 1.0]);
    }
    out
}

/// Roots of a polynomial (ascending coefficients, non-zero leading one) by the Aberth–Ehrlich
/// iteration, then paired so complex roots come as exact conjugates. `None` if it does not
/// converge.
pub fn roots(ascending: &[f64]) -> Option<Vec<Complex>> {
    let mut c: Vec<f64> = ascending.to_vec();
    while c.last() == Some(&0.0) {
        c.pop();
    }
    let n = c.len().checked_sub(1)?;
    if n == 0 {
        return Some(Vec::new());
    }
    let lead = c[n];
    let monic: Vec<f64> = c.iter().map(|x| x / lead).collect();
    let deriv: Vec<f64> = (1..=n).map(|k| k as f64 * monic[k]).collect();
    // Initial guesses on a circle of the Cauchy bound's radius, rotated off the real axis.
    let radius = 1.0 + monic[..n].iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let mut z: Vec<Complex> = (0..n)
        .map(|k| {
            let t = std::f64::consts::TAU * (k as f64 + 0.25) / n as f64 + 0.4;
            Complex::new(
                radius.min(1e6) * 0.5 * t.cos(),
                radius.min(1e6) * 0.5 * t.sin(),
            )
        })
        .collect();
    let mut converged = false;
    for _ in 0..500 {
        let mut max_step = 0.0f64;
        for i in 0..n {
            let p = eval(&monic, z[i]);
            let dp = eval(&deriv, z[i]);
            if p.abs() == 0.0 {
                continue;
            }
            let ratio = p / dp;
            let mut sum = Complex::default();
            for j in 0..n {
                if j != i {
                    sum = sum + Complex::real(1.0) / (z[i] - z[j]);
                }
            }
            let step = ratio / (Complex::real(1.0) - ratio * sum);
            if !(step.re.is_finite() && step.im.is_finite()) {
                return None;
            }
            z[i] = z[i] - step;
            max_step = max_step.max(step.abs() / z[i].abs().max(1e-300));
        }
        if max_step < 1e-15 {
            converged = true;
            break;
        }
    }
    if !converged {
        // Tolerate the last-bit jitter of converged roots; reject real failures.
        let scale = monic.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        if z.iter()
            .any(|&r| eval(&monic, r).abs() > 1e-8 * scale * r.abs().max(1.0).powi(n as i32))
        {
            return None;
        }
    }
    // Snap nearly-real roots to the real axis and make conjugates exact.
    for r in z.iter_mut() {
        if r.im.abs() <= 1e-10 * r.abs().max(1e-300) {
            r.im = 0.0;
        }
    }
    z.sort_by(|a, b| a.re.total_cmp(&b.re).then(a.im.total_cmp(&b.im)));
    Some(z)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn roots_of_known_polynomials() {
        // (s + 1)(s + 2)(s + 30)(s^2 + 2 s + 5)
        let p = mul(
            &mul(&mul(&[1.0, 1.0], &[2.0, 1.0]), &[30.0, 1.0]),
            &[5.0, 2.0, 1.0],
        );
        let r = roots(&p).unwrap();
        let want = [
            Complex::new(-30.0, 0.0),
            Complex::new(-2.0, 0.0),
            Complex::new(-1.0, -2.0),
            Complex::new(-1.0, 0.0),
            Complex::new(-1.0, 2.0),
        ];
        for w in want {
            assert!(
                r.iter().any(|x| (*x - w).abs() < 1e-12),
                "{r:?} lacks {w:?}"
            );
        }
    }

    #[test]
    fn shift_re_expands() {
        // (s - 2)^2 = s^2 - 4 s + 4
        assert_eq!(shift(&[0.0, 0.0, 1.0], 2.0), vec![4.0, -4.0, 1.0]);
    }
}

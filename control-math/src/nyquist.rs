//! Closed-loop stability of `1 + L(s)` by the argument principle on the Nyquist contour, for
//! loops that are rational, fractional-order (`s^α` on the principal branch) or delayed, evaluated
//! exactly: no rational approximation decides the verdict.
//!
//! Eigenvalues of a rational approximation are not a sound test for fractional loops: a wide
//! Oustaloup band puts near-cancelled pole/zero pairs at its edges, where the eigenvalue error
//! decides the sign of a real part near zero. The argument principle needs only values of `L`.
//!
//! The contour encloses the right half plane: down the imaginary axis from `+jR` to `+jε`,
//! around the origin on a half circle of radius `ε` into the right half plane (so that
//! integrators and `s^{-α}` stay outside), on to `−jR`, and back on the half circle of radius `R`:
//! counter-clockwise. `1 + L` is analytic inside (the principal branch of `s^α` is cut along the
//! negative real axis), so the number of closed-loop poles there is `Z = P + Δarg(1 + L)/2π`,
//! with `P` the open-loop poles in the right half plane ([`rhp_poles`]). By conjugate symmetry the lower half of the
//! axis turns the argument as much as the upper half.
//!
//! The argument is followed with adaptive subdivision until no step turns it by more than
//! 0.3 rad, so the fast rotation of a delay's phase is resolved. `R` is taken where `|L| < 0.05`
//! from there on (two decades checked), so that beyond it `1 + L` stays near 1 and cannot wind;
//! `ε` is 1e-7 rad/s. A closed-loop pole closer than that to the origin, or on the imaginary
//! axis, cannot be decided and is reported as such.

use crate::error::{Error, Result};
use crate::poly;
use crate::tf::Tf;
use num_complex::Complex64;
use serde::Serialize;
use std::f64::consts::PI;

/// The verdict of the Nyquist criterion.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct NyquistStability {
    /// Closed-loop poles in the open right half plane: `Z = P + N`.
    pub closed_loop_rhp_poles: usize,
    /// Open-loop poles in the open right half plane.
    pub open_loop_rhp_poles: usize,
    /// Clockwise encirclements of −1 by `L` along the contour.
    pub encirclements: i64,
    /// The radius of the outer half circle (rad/s).
    pub radius: f64,
    /// The smallest `|1 + L|` met on the contour (how close a closed-loop pole came to it).
    pub min_distance: f64,
}

impl NyquistStability {
    pub fn stable(&self) -> bool {
        self.closed_loop_rhp_poles == 0
    }
}

/// Radius of the half circle around the origin (rad/s).
const EPSILON: f64 = 1e-7;
/// Largest turn of the argument between two evaluated points (rad).
const MAX_TURN: f64 = 0.3;
/// Subdivisions of one step at most (2^-40 of it): enough for any delay below R.
const MAX_DEPTH: u32 = 40;

/// Applies the Nyquist criterion to the loop `l` (see the module documentation).
pub fn nyquist_stability(l: &Tf) -> Result<NyquistStability> {
    let p = rhp_poles(l)?;
    let f = |s: Complex64| Complex64::new(1.0, 0.0) + l.eval(s);
    let radius = outer_radius(l)?;
    let mut tracker = Tracker::new(f(Complex64::new(0.0, radius)));
    // Down the positive imaginary axis, in ln ω.
    let (u0, u1) = (radius.ln(), EPSILON.ln());
    follow(
        &f,
        &mut tracker,
        |u: f64| Complex64::new(0.0, u.exp()),
        u0,
        u1,
    )?;
    let upper = tracker.turned;
    let min_axis = tracker.min_norm;
    // Around the origin: θ from π/2 to −π/2.
    let mut arc = Tracker::new(tracker.last);
    follow(
        &f,
        &mut arc,
        |th: f64| Complex64::from_polar(EPSILON, th),
        PI / 2.0,
        -PI / 2.0,
    )?;
    // The outer half circle: θ from −π/2 to π/2.
    let mut outer = Tracker::new(f(Complex64::new(0.0, -radius)));
    follow(
        &f,
        &mut outer,
        |th: f64| Complex64::from_polar(radius, th),
        -PI / 2.0,
        PI / 2.0,
    )?;
    // The path goes down the axis with the right half plane on its left: counter-clockwise
    // around it, so the argument turns by +2π(Z − P). (It is the standard contour, ω from −∞
    // to ∞ and the arc clockwise, walked backwards: N = Z − P clockwise encirclements of −1.)
    let turned = 2.0 * upper + arc.turned + outer.turned;
    let windings = turned / (2.0 * PI);
    let n = windings.round();
    let min_distance = min_axis.min(arc.min_norm).min(outer.min_norm);
    if (windings - n).abs() > 0.05 || min_distance < 1e-9 {
        return Err(Error::Numerical(format!(
            "the Nyquist contour passes through or next to a closed-loop pole (|1 + L| down to \
             {min_distance:.2e}, {windings:.3} turns): the loop is at the stability boundary"
        )));
    }
    let z = p as i64 + n as i64;
    Ok(NyquistStability {
        closed_loop_rhp_poles: usize::try_from(z).map_err(|_| {
            Error::Numerical(format!(
                "the argument principle gave {z} closed-loop poles (P = {p}, N = {n}): the \
                 open-loop pole count is wrong for this loop"
            ))
        })?,
        open_loop_rhp_poles: p,
        encirclements: n as i64,
        radius,
        min_distance,
    })
}

/// The argument of `f` followed continuously.
struct Tracker {
    last: Complex64,
    turned: f64,
    min_norm: f64,
}

impl Tracker {
    fn new(start: Complex64) -> Self {
        Self {
            last: start,
            turned: 0.0,
            min_norm: start.norm(),
        }
    }
}

/// Follows `f(path(x))` for `x` from `a` to `b` in 2000 steps, each subdivided until it turns the
/// argument by less than [`MAX_TURN`].
fn follow(
    f: &dyn Fn(Complex64) -> Complex64,
    t: &mut Tracker,
    path: impl Fn(f64) -> Complex64,
    a: f64,
    b: f64,
) -> Result<()> {
    const STEPS: usize = 2000;
    let mut x0 = a;
    for k in 1..=STEPS {
        let x1 = a + (b - a) * k as f64 / STEPS as f64;
        step(f, t, &path, x0, x1, 0)?;
        x0 = x1;
    }
    Ok(())
}

fn step(
    f: &dyn Fn(Complex64) -> Complex64,
    t: &mut Tracker,
    path: &impl Fn(f64) -> Complex64,
    x0: f64,
    x1: f64,
    depth: u32,
) -> Result<()> {
    let v = f(path(x1));
    if !(v.re.is_finite() && v.im.is_finite()) {
        return Err(Error::Numerical(format!(
            "1 + L is not finite at s = {}: a pole on the Nyquist contour",
            path(x1)
        )));
    }
    let turn = (v / t.last).arg();
    if turn.abs() > MAX_TURN && depth < MAX_DEPTH {
        let mid = 0.5 * (x0 + x1);
        step(f, t, path, x0, mid, depth + 1)?;
        return step(f, t, path, mid, x1, depth + 1);
    }
    t.turned += turn;
    t.last = v;
    t.min_norm = t.min_norm.min(v.norm());
    Ok(())
}

/// A frequency above every crossover beyond which `|L(jω)| < 0.05` for two decades, and `|L|`
/// stays below 0.5 on the outer half circle (so `1 + L` keeps to the right half plane there).
fn outer_radius(l: &Tf) -> Result<f64> {
    let small = |w: f64| l.freq(w).norm() < 0.05;
    let mut w: f64 = 1.0;
    for _ in 0..200 {
        let clear = (0..=40).all(|k| small(w * 10f64.powf(k as f64 / 20.0)));
        let arc_ok = (0..=100).all(|k| {
            let th = -PI / 2.0 + PI * k as f64 / 100.0;
            l.eval(Complex64::from_polar(w, th)).norm() < 0.5
        });
        if clear && arc_ok {
            return Ok(w);
        }
        w *= 2.0;
        if w > 1e12 {
            break;
        }
    }
    Err(Error::InvalidArgument(
        "|L(jω)| does not fall below 0.05 at high frequency: the Nyquist test needs a strictly \
         proper loop"
            .into(),
    ))
}

/// Poles of `l` in the open right half plane. Rational parts count their poles; a delay has
/// none; a fractional power `b^α` has none when `b` has neither poles nor zeros there (its
/// principal branch is then analytic in the right half plane). Anything else (a fractional power
/// of a base with right-half-plane zeros or poles) is an error rather than a guess.
pub fn rhp_poles(l: &Tf) -> Result<usize> {
    Ok(match l {
        Tf::Rational { den, .. } => count_rhp(&poly::roots(den)?),
        Tf::Zpk(z) => count_rhp(&z.poles),
        Tf::Delay(_) => 0,
        Tf::Sum(t) | Tf::Product(t) => t.iter().map(rhp_poles).sum::<Result<usize>>()?,
        Tf::Power(b, a) if a.fract() == 0.0 && *a >= 0.0 => rhp_poles(b)? * (*a as usize),
        Tf::Power(b, a) if a.fract() == 0.0 => rhp_zeros(b)? * (a.abs() as usize),
        Tf::Power(b, a) => {
            if rhp_poles(b)? != 0 || rhp_zeros(b)? != 0 {
                return Err(Error::InvalidArgument(format!(
                    "a fractional power (^{a}) of a factor with right-half-plane poles or zeros: \
                     its branch points lie inside the Nyquist contour"
                )));
            }
            0
        }
    })
}

/// Zeros in the open right half plane, where they can be counted from the factors.
fn rhp_zeros(l: &Tf) -> Result<usize> {
    Ok(match l {
        Tf::Rational { num, .. } => count_rhp(&poly::roots(num)?),
        Tf::Zpk(z) => count_rhp(&z.zeros),
        Tf::Delay(_) => 0,
        Tf::Product(t) => t.iter().map(rhp_zeros).sum::<Result<usize>>()?,
        Tf::Power(b, a) if *a >= 0.0 => {
            if a.fract() == 0.0 {
                rhp_zeros(b)? * (*a as usize)
            } else {
                rhp_zeros(b)?
            }
        }
        Tf::Power(b, _) => rhp_poles(b)?,
        Tf::Sum(_) => {
            return Err(Error::InvalidArgument(
                "the right-half-plane zeros of a sum raised to a negative or fractional power \
                 are not known: write the loop as a product of factors"
                    .into(),
            ));
        }
    })
}

fn count_rhp(roots: &[Complex64]) -> usize {
    roots
        .iter()
        .filter(|r| r.re > 1e-12 * r.norm().max(1.0))
        .count()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rational(num: &[f64], den: &[f64]) -> Tf {
        Tf::rational(num, den).unwrap_or_else(|_| Tf::gain(0.0))
    }

    fn z(l: &Tf) -> usize {
        nyquist_stability(l).map_or(usize::MAX, |v| v.closed_loop_rhp_poles)
    }

    /// K/(s(s+1)(s+2)) is stable for K < 6 (Routh); its closed-loop RHP poles agree with the
    /// eigenvalues of the closed loop's characteristic polynomial s³ + 3s² + 2s + K.
    #[test]
    fn agrees_with_the_characteristic_polynomial_on_rational_loops() {
        for k in [0.5, 3.0, 5.9, 6.1, 10.0, 100.0] {
            let l = rational(&[k], &[1.0, 3.0, 2.0, 0.0]);
            let char_roots = poly::roots(&[1.0, 3.0, 2.0, k]).unwrap_or_default();
            assert_eq!(z(&l), count_rhp(&char_roots), "K = {k}");
        }
        assert_eq!(z(&rational(&[3.0], &[1.0, 3.0, 2.0, 0.0])), 0);
        assert_eq!(z(&rational(&[10.0], &[1.0, 3.0, 2.0, 0.0])), 2);
    }

    /// An open-loop unstable plant 1/(s − 1) under gain K: stable for K > 1 (P = 1, one
    /// counter-clockwise encirclement).
    #[test]
    fn counts_open_loop_unstable_poles() {
        let stable = nyquist_stability(&rational(&[2.0], &[1.0, -1.0]).series(
            rational(&[1.0], &[0.01, 1.0]), // a fast lag keeps it strictly proper
        ))
        .unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(
            (
                stable.open_loop_rhp_poles,
                stable.encirclements,
                stable.closed_loop_rhp_poles
            ),
            (1, -1, 0)
        );
        let unstable = rational(&[0.5], &[1.0, -1.0]).series(rational(&[1.0], &[0.01, 1.0]));
        assert_eq!(z(&unstable), 1);
    }

    /// e^{-τs}/s under gain K is stable for K·τ < π/2 (the phase −π/2 − Kτ reaches −π at ω = K).
    #[test]
    fn a_delay_destabilises_past_its_margin() {
        let l = |k: f64, tau: f64| {
            rational(&[k], &[1.0, 0.0])
                .series(Tf::delay(tau).unwrap_or(Tf::Delay(0.0)))
                .series(rational(&[1.0], &[1e-4, 1.0]))
        };
        assert_eq!(z(&l(1.0, 1.5)), 0);
        assert_eq!(z(&l(1.0, 1.6)), 2);
        assert_eq!(z(&l(10.0, 0.15)), 0);
        assert_eq!(z(&l(10.0, 0.16)), 2);
    }

    /// A fractional integrator k/s^α with 0 < α < 2 in unity feedback: the characteristic
    /// equation s^α + k = 0 has roots at |s| = k^{1/α}, arg s = ±π/α, in the right half plane only
    /// when π/α < π/2, i.e. never for α < 2 (Matignon's criterion): always stable.
    #[test]
    fn fractional_integrators_are_stable_below_order_two() {
        for alpha in [0.5, 1.0, 1.5, 1.9] {
            let l = Tf::s_pow(-alpha)
                .series(Tf::gain(3.0))
                .series(rational(&[1.0], &[1e-4, 1.0]));
            assert_eq!(z(&l), 0, "α = {alpha}");
        }
        // With a delay, k·s^{-α}e^{-τs}: phase −απ/2 − τω at |L| = 1, ω = k^{1/α}.
        // α = 1.5, k = 1: −135° − τ rad reaches −180° at τ = π/4.
        let l = |tau: f64| {
            Tf::s_pow(-1.5)
                .series(Tf::delay(tau).unwrap_or(Tf::Delay(0.0)))
                .series(rational(&[1.0], &[1e-4, 1.0]))
        };
        assert_eq!(z(&l(0.7)), 0);
        assert_ne!(z(&l(0.9)), 0);
    }
}

//! Frequency-domain error of the rational approximations the FMUs run, against the exact
//! fractional-order operators evaluated with `num-complex` (principal-branch complex powers,
//! independent of the crate's own complex arithmetic and of the approximation code).
//!
//! The approximants are the state-space systems the controllers step (`fo_lag::compensator`,
//! `fopi::transfer`, built from the FMUs' declared defaults), evaluated at jω. The asserted
//! maxima are the numbers stated in controller-fmu/README.md; the same numbers are reproduced in
//! Python from scipy's Padé and eq. (6) (tests/python/test_fmu_fo_lag.py, test_fmu_fopi.py).

#![allow(clippy::unwrap_used, clippy::expect_used)]

use control_math::statespace::Ss;
use controller_fmu::controllers::{fo_lag, fopi};
use controller_fmu::math::fractional::oustaloup;
use controller_fmu::math::lti::{freq, realize};
use controller_fmu::registry;
use num_complex::Complex64;

/// Points of the log-spaced grid over 0.1–100 rad/s (10 000 per decade).
const POINTS: usize = 30_001;

/// The declared default of a controller's parameter.
fn start(id: &str, name: &str) -> f64 {
    registry::find(id)
        .and_then(|c| c.variable(name))
        .and_then(|v| v.start)
        .unwrap()
}

/// Largest |magnitude error| (dB) and |phase error| (deg) of `approx` against `exact` on the
/// grid points inside [lo, hi].
fn max_errors(
    approx: impl Fn(f64) -> Complex64,
    exact: impl Fn(Complex64) -> Complex64,
    lo: f64,
    hi: f64,
) -> (f64, f64) {
    let mut worst = (0.0_f64, 0.0_f64);
    for k in 0..POINTS {
        let w = 10f64.powf(-1.0 + 3.0 * k as f64 / (POINTS - 1) as f64);
        if w < lo * (1.0 - 1e-12) || w > hi * (1.0 + 1e-12) {
            continue;
        }
        // The ratio's argument is the phase difference without any wrapping ambiguity.
        let ratio = approx(w) / exact(Complex64::new(0.0, w));
        worst.0 = worst.0.max((20.0 * ratio.norm().log10()).abs());
        worst.1 = worst.1.max(ratio.arg().to_degrees().abs());
    }
    worst
}

fn at(sys: &Ss) -> impl Fn(f64) -> Complex64 + '_ {
    move |w| freq(sys, 0, 0, Complex64::new(0.0, w)).unwrap()
}

/// Asserts the maximum errors of `sys` against `exact` in each band, `(lo, hi, (dB, deg))`, equal
/// the figures stated in the README to their three significant digits.
fn assert_stated(
    what: &str,
    sys: &Ss,
    exact: impl Fn(Complex64) -> Complex64 + Copy,
    bands: &[(f64, f64, (f64, f64))],
) {
    let ok = |g: f64, s: f64| (g - s).abs() <= 0.005 * s;
    for &(lo, hi, stated) in bands {
        let got = max_errors(at(sys), exact, lo, hi);
        assert!(
            ok(got.0, stated.0) && ok(got.1, stated.1),
            "{what}, {lo}-{hi} rad/s: max errors {:.4} dB, {:.3} deg; README states {} dB, {} deg",
            got.0,
            got.1,
            stated.0,
            stated.1
        );
    }
}

#[test]
fn fo_lag_eq_16_pade_against_the_exact_compensator() {
    // Paper 000, eq. (14), written out rather than read from the FMU.
    let (kc, a, b, alpha) = (6.6517, 0.0114243, 21.7816, 0.503186);
    let exact = |s: Complex64| kc * ((a * s + 1.0) / (b * s + 1.0)).powf(alpha);
    let c = fo_lag::compensator(
        start("fo_lag", "Kc"),
        start("fo_lag", "a"),
        start("fo_lag", "b"),
        start("fo_lag", "alpha"),
        start("fo_lag", "order") as usize,
        start("fo_lag", "s0"),
    )
    .unwrap();
    assert_stated(
        "fo_lag",
        &c,
        exact,
        &[
            (0.1, 100.0, (0.386, 5.46)),
            (0.3, 40.0, (0.376, 2.35)),
            (1.0, 10.0, (0.0519, 0.193)),
        ],
    );
}

#[test]
fn fopi_oustaloup_against_the_exact_fractional_pi_inside_its_band() {
    // Paper 002, eq. (5) and Table 4.
    let (kp, ki, alpha) = (6.0389, 11.9823, 0.7);
    let (n, wl, wh) = (
        start("fopi", "N") as usize,
        start("fopi", "w_low"),
        start("fopi", "w_high"),
    );
    assert_eq!((n, wl, wh), (4, 0.1, 100.0));
    let ora = oustaloup(-alpha, wl, wh, n).unwrap();
    let op = realize(&ora).unwrap();
    let power = |s: Complex64| s.powf(-alpha);
    assert_stated(
        "s^-alpha",
        &op,
        power,
        &[
            (wl, wh, (1.88, 31.7)),
            (0.5, 20.0, (0.115, 7.94)),
            (1.0, 10.0, (0.0512, 3.99)),
        ],
    );

    let law = fopi::transfer(
        start("fopi", "Kp"),
        start("fopi", "Ki"),
        start("fopi", "alpha"),
        n,
        wl,
        wh,
    )
    .unwrap();
    let exact = |s: Complex64| kp + ki * s.powf(-alpha);
    assert_stated(
        "FOPI",
        &law,
        exact,
        &[
            (wl, wh, (1.41, 30.1)),
            (0.5, 20.0, (0.209, 6.64)),
            (1.0, 10.0, (0.164, 2.82)),
        ],
    );
}

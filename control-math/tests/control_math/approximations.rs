//! Accuracy of the rational approximations, measured against the exact fractional frequency
//! response (analytic: |(jω)^α| = ω^α, arg = απ/2).

#![allow(clippy::unwrap_used)] // helpers outside #[test] fns panic on failure, as a test should

use control_math::Tf;
use control_math::approx::{ApproxOptions, approximation_error, oustaloup, rationalize};
use control_math::catalog::Controller;
use num_complex::Complex64;

#[test]
fn oustaloup_is_exact_at_the_centre_and_bounded_in_the_band() {
    // Paper 002's FOPI approximation: s^-0.7, N = 4, [0.1, 100].
    let o = oustaloup(-0.7, 4, 0.1, 100.0).unwrap();
    let wc = (0.1f64 * 100.0).sqrt();
    let v = o.zpk.eval(Complex64::new(0.0, wc));
    assert!((v.norm() - wc.powf(-0.7)).abs() < 1e-12 * wc.powf(-0.7));
    // "Valid inside the band" holds only away from its edges: N = 4 on three decades has 1.9 dB
    // and 31.7° error at ω_l and ω_h themselves (approximation_error on [0.1, 100]), but on the
    // central decade [1, 10] it is 0.05 dB and 4.0°. These are the figures the FMUs inherit.
    let edge = approximation_error(&Tf::s_pow(-0.7), &Tf::Zpk(o.zpk.clone()), 0.1, 100.0).unwrap();
    assert!(
        edge.max_mag_db > 1.5 && edge.max_phase_deg > 30.0,
        "{edge:?}"
    );
    let e = approximation_error(&Tf::s_pow(-0.7), &Tf::Zpk(o.zpk.clone()), 1.0, 10.0).unwrap();
    assert!(e.max_mag_db < 0.1 && e.max_phase_deg < 4.5, "{e:?}");
}

#[test]
fn accurate_options_are_accurate_where_they_claim() {
    let c = Controller::Fopi {
        kp: 6.0389,
        ki: 11.9823,
        alpha: 0.7,
    }
    .tf()
    .unwrap();
    let r = rationalize(&c, &ApproxOptions::accurate()).unwrap();
    let e = approximation_error(&c, &r, 1e-4, 1e4).unwrap();
    assert!(e.max_mag_db < 1e-4 && e.max_phase_deg < 0.05, "{e:?}");
    let e = approximation_error(&c, &r, 1e-2, 1e2).unwrap();
    assert!(e.max_mag_db < 1e-5 && e.max_phase_deg < 1e-3, "{e:?}");
    let lag = Controller::FoLag {
        kc: 6.6517,
        a: 0.0114243,
        b: 21.7816,
        alpha: 0.503186,
    }
    .tf()
    .unwrap();
    let r = rationalize(&lag, &ApproxOptions::accurate()).unwrap();
    // One-point Padé: best near its centre, 0.03 dB / 0.16° at the ends of eight decades.
    let e = approximation_error(&lag, &r, 1e-4, 1e4).unwrap();
    assert!(e.max_mag_db < 0.05 && e.max_phase_deg < 0.2, "{e:?}");
}

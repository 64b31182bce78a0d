//! control-math against python-control / scipy. Reference numbers come from
//! tests/python/reference/control_math_reference.py (python-control 0.10.2, scipy 1.17.1); each
//! tolerance says what limits the agreement.

#![allow(clippy::unwrap_used)] // helpers outside #[test] fns panic on failure, as a test should

use control_math::Tf;
use control_math::approx::{pade_delay, pade_fo_lag};
use control_math::margins::{Band, margins, ms};
use control_math::metrics::step_info;
use control_math::response::{Signals, Structure, simulate};
use num_complex::Complex64;

fn tf(n: &[f64], d: &[f64]) -> Tf {
    Tf::rational(n, d).unwrap()
}

#[test]
fn margins_match_python_control() {
    // (loop, gm, pm, wpc, wgc, ms); python-control computes the crossings as polynomial roots,
    // we refine by Brent: both are exact to ~1e-12, tolerance 1e-8 relative.
    let cases = [
        (
            tf(&[0.3176 * 31.45, 0.3176 * 28.0], &[0.1066, 1.0, 0.0, 0.0]),
            f64::INFINITY,
            43.88259629728935,
            f64::NAN,
            7.750827105587476,
            1.6060659743441656,
        ),
        (
            tf(&[50.0], &[1.0, 6.0, 11.0, 6.0]),
            1.2,
            5.9902941318199225,
            3.3166247903554,
            3.0475941168856617,
            11.367370319372174,
        ),
        (
            tf(&[3.0, 4.0, 2.0], &[0.125, 1.0, 0.0, 0.0, 0.0]),
            0.2,
            43.545411155675566,
            0.8944271909999159,
            2.9022049180524374,
            1.4310835055998652,
        ),
    ];
    for (l, gm, pm, wpc, wgc, msv) in cases {
        let m = margins(&l, Band::default()).unwrap();
        let rel = |a: f64, b: f64| ((a - b) / b).abs();
        if gm.is_finite() {
            assert!(
                rel(m.gain_margin, gm) < 1e-8,
                "gm {} vs {gm}",
                m.gain_margin
            );
            assert!(rel(m.phase_crossover.unwrap(), wpc) < 1e-8);
        } else {
            assert!(m.gain_margin.is_infinite());
        }
        assert!(
            rel(m.phase_margin_deg, pm) < 1e-8,
            "pm {} vs {pm}",
            m.phase_margin_deg
        );
        assert!(rel(m.gain_crossover.unwrap(), wgc) < 1e-8);
        // python-control's Ms is the max over a 50-points-per-decade-free dense grid (400001
        // points on 8 decades): grid error ≤ 1e-6 relative; ours is refined, so ≥ and close.
        let p = ms(&l, Band::default()).unwrap();
        assert!(
            p.value >= msv * (1.0 - 1e-12) && rel(p.value, msv) < 1e-6,
            "ms {} vs {msv}",
            p.value
        );
    }
}

#[test]
fn step_response_and_step_info_match_python_control() {
    // G = 1/(s² + 0.8 s + 1) as the closed loop of C = 1 with L = 1/(s² + 0.8 s): exact ZOH on the
    // same 1 ms grid as python-control's exact solution, so values agree to ~1e-12.
    let plant = tf(&[1.0], &[1.0, 0.8, 0.0]);
    let s = Structure::ErrorFeedback {
        c: Tf::gain(1.0),
        prefilter: None,
    };
    let sig = Signals {
        reference: 1.0,
        disturbance: 0.0,
        disturbance_time: 0.0,
    };
    let r = simulate(
        &plant,
        &s,
        sig,
        20.0,
        1e-3,
        &control_math::approx::ApproxOptions::papers(),
    )
    .unwrap();
    for (i, v) in [
        (1000, 0.3599150492524782),
        (5000, 1.0760872077505392),
        (10000, 1.0156496926775482),
    ] {
        assert!((r.y[i] - v).abs() < 1e-10, "y[{i}] = {} vs {v}", r.y[i]);
    }
    let info = step_info(&r.t, &r.y, 1.0, 0.02).unwrap();
    // Same sample-based definitions: identical up to the time grid (1e-9 s).
    assert!((info.rise_time - 1.463).abs() < 1e-9);
    assert!((info.settling_time - 8.41).abs() < 1e-9);
    assert!((info.overshoot - 25.38267145851565).abs() < 1e-7);
    assert!((info.peak_time - 3.428).abs() < 1e-9);
}

#[test]
fn eq16_pade_matches_scipy_pade() {
    // scipy.interpolate.pade on binom(α, k), mapped to s: same construction, independent code;
    // agreement limited by the two root finders (~1e-10).
    let z = pade_fo_lag(6.6517, 0.0114243, 21.7816, 0.503186, 4, 2.0).unwrap();
    let mut zeros: Vec<f64> = z.zeros.iter().map(|r| -r.re).collect();
    let mut poles: Vec<f64> = z.poles.iter().map(|r| -r.re).collect();
    zeros.sort_by(f64::total_cmp);
    poles.sort_by(f64::total_cmp);
    let rz = [
        0.310786831222384,
        1.434251389372473,
        5.67266988937538,
        37.27023699031879,
    ];
    let rp = [
        0.107550387439856,
        0.705507998164066,
        2.79007939661918,
        12.881826508766105,
    ];
    for (a, b) in zeros.iter().zip(rz).chain(poles.iter().zip(rp)) {
        assert!((a - b).abs() / b < 1e-9, "{a} vs {b}");
    }
    // exact at the expansion point s0 = 2
    let exact = control_math::catalog::fo_lag(6.6517, 0.0114243, 21.7816, 0.503186)
        .eval(Complex64::new(2.0, 0.0));
    assert!((z.eval(Complex64::new(2.0, 0.0)) - exact).norm() < 1e-12);
}

#[test]
fn delay_pade_matches_python_control() {
    let h = pade_delay(0.2, 5).unwrap().eval(Complex64::new(0.0, 3.0));
    assert!((h - Complex64::new(0.8253356149098803, -0.5646424733947402)).norm() < 1e-10);
}

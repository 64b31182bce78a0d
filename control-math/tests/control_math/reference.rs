//! control-math against python-control / scipy. The reference numbers are in `reference.json`
//! beside this file, written by tests/python/reference/control_math_reference.py with the pinned
//! python-control and scipy; tests/python/test_reference_scripts.py recomputes them and fails if
//! the file is not what those libraries give. Each tolerance says what limits the agreement.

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

/// `reference.json`.
fn reference() -> serde_json::Value {
    serde_json::from_str(include_str!("reference.json")).unwrap()
}

fn num(v: &serde_json::Value) -> f64 {
    v.as_f64().unwrap()
}

fn nums(v: &serde_json::Value) -> Vec<f64> {
    v.as_array().unwrap().iter().map(num).collect()
}

#[test]
fn margins_match_python_control() {
    // (loop, gm, pm, wpc, wgc, ms); python-control computes the crossings as polynomial roots,
    // we refine by Brent: both are exact to ~1e-12, tolerance 1e-8 relative.
    // null: an infinite gain margin, no phase crossover.
    let r = reference();
    let cases = r["margins"].as_array().unwrap().iter().map(|c| {
        (
            tf(&nums(&c["num"]), &nums(&c["den"])),
            c["gm"].as_f64().unwrap_or(f64::INFINITY),
            num(&c["pm"]),
            c["wpc"].as_f64().unwrap_or(f64::NAN),
            num(&c["wgc"]),
            num(&c["ms"]),
        )
    });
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
    let reference = reference();
    let want = &reference["step"];
    for sample in want["samples"].as_array().unwrap() {
        let (i, v) = (sample[0].as_u64().unwrap() as usize, num(&sample[1]));
        assert!((r.y[i] - v).abs() < 1e-10, "y[{i}] = {} vs {v}", r.y[i]);
    }
    let info = step_info(&r.t, &r.y, 1.0, 0.02).unwrap();
    // Same sample-based definitions: identical up to the time grid (1e-9 s).
    assert!((info.rise_time - num(&want["rise_time"])).abs() < 1e-9);
    assert!((info.settling_time - num(&want["settling_time"])).abs() < 1e-9);
    assert!((info.overshoot - num(&want["overshoot"])).abs() < 1e-7);
    assert!((info.peak_time - num(&want["peak_time"])).abs() < 1e-9);
}

#[test]
fn eq16_pade_matches_scipy_pade() {
    // scipy.interpolate.pade on binom(α, k), mapped to s: same construction, independent code;
    // agreement limited by the two root finders (~1e-10).
    let reference = reference();
    let e = &reference["eq16"];
    let (kc, a, b, alpha) = (num(&e["kc"]), num(&e["a"]), num(&e["b"]), num(&e["alpha"]));
    let (order, s0) = (e["order"].as_u64().unwrap() as usize, num(&e["s0"]));
    let z = pade_fo_lag(kc, a, b, alpha, order, s0).unwrap();
    let mut zeros: Vec<f64> = z.zeros.iter().map(|r| -r.re).collect();
    let mut poles: Vec<f64> = z.poles.iter().map(|r| -r.re).collect();
    zeros.sort_by(f64::total_cmp);
    poles.sort_by(f64::total_cmp);
    let (rz, rp) = (nums(&e["zeros"]), nums(&e["poles"]));
    assert_eq!((zeros.len(), poles.len()), (rz.len(), rp.len()));
    for (a, b) in zeros.iter().zip(rz).chain(poles.iter().zip(rp)) {
        assert!((a - b).abs() / b < 1e-9, "{a} vs {b}");
    }
    // exact at the expansion point s0
    let exact = control_math::catalog::fo_lag(kc, a, b, alpha).eval(Complex64::new(s0, 0.0));
    assert!((z.eval(Complex64::new(s0, 0.0)) - exact).norm() < 1e-12);
}

#[test]
fn delay_pade_matches_python_control() {
    let reference = reference();
    let d = &reference["delay_pade"];
    let order = d["order"].as_u64().unwrap() as usize;
    let h = pade_delay(num(&d["tau"]), order)
        .unwrap()
        .eval(Complex64::new(0.0, num(&d["w"])));
    assert!((h - Complex64::new(num(&d["re"]), num(&d["im"]))).norm() < 1e-10);
}

//! The smart beam against paper 003's identified model and against beam statics.
// Test helpers outside #[test] functions panic on failure by design.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use crate::common;

use std::f64::consts::PI;

use common::{model, rel};
use mujoco_plant::{Disturbance, Plant};

const H: f64 = 0.001;

/// Discrete Fourier transform of `y` (sampled every H) at frequency `f` Hz: the zero-padded
/// FFT evaluated exactly where it is needed. Returns (re, im) of Σ y_k e^{-j2πf kH}.
fn dft(y: &[f64], f: f64) -> (f64, f64) {
    let w = 2.0 * PI * f * H;
    let (c, s) = (w.cos(), w.sin());
    // Rotating phasor by recurrence, renormalized every 1024 samples to keep it on the circle.
    let (mut pr, mut pi) = (1.0f64, 0.0f64);
    let (mut re, mut im) = (0.0, 0.0);
    for (k, &v) in y.iter().enumerate() {
        re += v * pr;
        im += v * pi;
        let (nr, ni) = (pr * c + pi * s, pi * c - pr * s);
        (pr, pi) = (nr, ni);
        if k % 1024 == 1023 {
            let n = (pr * pr + pi * pi).sqrt();
            (pr, pi) = (pr / n, pi / n);
        }
    }
    (re, im)
}

fn mag(y: &[f64], f: f64) -> f64 {
    let (re, im) = dft(y, f);
    re.hypot(im)
}

/// Peak frequency of |Y| between `lo` and `hi` Hz: coarse grid, then golden-section search.
fn peak(y: &[f64], lo: f64, hi: f64) -> f64 {
    let n = 400;
    let grid: Vec<f64> = (0..=n)
        .map(|i| lo + (hi - lo) * i as f64 / n as f64)
        .collect();
    let best = grid
        .iter()
        .copied()
        .max_by(|a, b| mag(y, *a).total_cmp(&mag(y, *b)))
        .unwrap();
    let step = (hi - lo) / n as f64;
    let (mut a, mut b) = (best - step, best + step);
    let g = (5f64.sqrt() - 1.0) / 2.0;
    for _ in 0..60 {
        let (c, d) = (b - g * (b - a), a + g * (b - a));
        if mag(y, c) > mag(y, d) {
            b = d;
        } else {
            a = c;
        }
    }
    0.5 * (a + b)
}

/// Half-power bandwidth damping ratio around the peak `fp`: ζ = (f₊ − f₋) / (2 fp), the
/// frequencies where |Y|² falls to half its peak (bisection on each side).
fn half_power_zeta(y: &[f64], fp: f64) -> f64 {
    let target = mag(y, fp) / 2f64.sqrt();
    let side = |mut inner: f64, mut outer: f64| {
        for _ in 0..60 {
            let mid = 0.5 * (inner + outer);
            if mag(y, mid) > target {
                inner = mid;
            } else {
                outer = mid;
            }
        }
        0.5 * (inner + outer)
    };
    let lo = side(fp, fp * 0.9);
    let hi = side(fp, fp * 1.1);
    (hi - lo) / (2.0 * fp)
}

/// Records output `out` for `seconds` with the plant as built, coil commands from `u(k)`.
fn record(plant: &mut Plant, out: &str, seconds: f64, u: impl Fn(usize) -> [f64; 2]) -> Vec<f64> {
    let idx = plant.output_index(out).unwrap();
    let n = (seconds / plant.comm_step()).round() as usize;
    (0..n)
        .map(|k| {
            let [c1, c2] = u(k);
            plant.set_input(0, c1);
            plant.set_input(1, c2);
            plant.step().unwrap();
            plant.output_values()[idx]
        })
        .collect()
}

/// The nominal beam with coil 2's hit at t = 0: full command (1 N) for 1 ms carries 1e-3 N·s,
/// delivered as an impulse on magnet 2.
fn beam_hit_by_coil2() -> Plant {
    Plant::builder(model("beam.xml"))
        .disturbance(Disturbance::body_impulse(
            "magnet2",
            0.0,
            [0.0, 0.0, 1e-3],
            [0.0; 3],
        ))
        .build()
        .unwrap()
}

/// Paper 003: a coil-2 impulse, then the spectrum of the Hall signal peaks at f1 = 15 Hz
/// (within 2 %; the model's mode is the paper's ωn = 95 rad/s = 15.12 Hz, which the paper
/// quotes as 15 Hz) with ζ1 within 20 % of 0.006 (half-power bandwidth of a 20 s record:
/// the frequency resolution is exact by the DFT, the ±20 % covers the second mode's skirt and
/// the beam's slight gravity-stiffness coupling).
#[test]
fn coil2_impulse_spectrum_gives_f1_and_zeta1() {
    // Coil 2 at full command (1 N) for 1 ms carries 1e-3 N·s: the same hit as an impulse.
    let mut beam = beam_hit_by_coil2();
    assert_eq!(beam.substeps(), 10);
    let y = record(&mut beam, "hall", 20.0, |_| [0.0, 0.0]);
    let f1 = peak(&y, 5.0, 40.0);
    let zeta = half_power_zeta(&y, f1);
    println!(
        "coil-2 impulse: f1 = {f1:.4} Hz (paper 15 Hz, 95 rad/s = 15.120 Hz), zeta1 = {zeta:.5} (paper 0.0060)"
    );
    assert!(rel(f1, 15.0) < 0.02, "f1 = {f1}");
    assert!(rel(zeta, 1.14 / 190.0) < 0.2, "zeta = {zeta}");
}

/// Coil 1 -> Hall over 1-20 Hz against the paper's 1.245 / (s² + 1.14 s + 9025), from a 1 ms
/// full-command pulse: G(jω) = e^{-jωH} Σ y_k e^{-jωkH} / (u H) · H for samples at the step ends.
/// The Hall gain was set (make_beam.py) so that the first mode's residue equals the paper's
/// 1.245, i.e. the documented scale between the model's N → m response and the paper's V → V
/// one is coil gain × Hall gain = 0.1 N/V × 3.96855 V/m. Away from resonance the second mode
/// (which the paper's 2nd-order model leaves out) adds its quasi-static share: 10 % tolerance on
/// magnitude, 10° on phase.
#[test]
fn coil1_response_matches_paper_transfer_function() {
    let mut beam = Plant::builder(model("beam.xml")).build().unwrap();
    let u0 = 10.0;
    let y = record(&mut beam, "hall", 20.0, |k| {
        [if k == 0 { u0 } else { 0.0 }, 0.0]
    });
    for f in [
        1.0, 2.0, 5.0, 8.0, 10.0, 12.0, 14.0, 14.8, 15.1, 15.4, 16.0, 18.0, 20.0,
    ] {
        let w = 2.0 * PI * f;
        let (re, im) = dft(&y, f);
        // Undo the one-sample offset (samples are taken at the end of each step).
        let (c, s) = ((w * H).cos(), -(w * H).sin());
        let (hr, hi) = ((re * c - im * s) / u0, (re * s + im * c) / u0);
        // Paper: G = 1.245 / (9025 − ω² + j 1.14 ω).
        let (dr, di) = (9025.0 - w * w, 1.14 * w);
        let d2 = dr * dr + di * di;
        let (gr, gi) = (1.245 * dr / d2, -1.245 * di / d2);
        let ratio = hr.hypot(hi) / gr.hypot(gi);
        let dphase = (hi.atan2(hr) - gi.atan2(gr) + 3.0 * PI).rem_euclid(2.0 * PI) - PI;
        println!(
            "{f:5.1} Hz: |model| / |paper| = {ratio:.4}, phase difference {:+.2} deg",
            dphase.to_degrees()
        );
        assert!((ratio - 1.0).abs() < 0.1, "{f} Hz: ratio {ratio}");
        assert!(dphase.to_degrees().abs() < 10.0, "{f} Hz: phase {dphase}");
    }
}

/// The coils only attract: a negative command gives no force at all (bit-identical to no
/// command), and commands beyond 10 V act as 10 V.
#[test]
fn negative_coil_command_produces_no_force() {
    let run = |u: f64| {
        let mut beam = Plant::builder(model("beam.xml")).build().unwrap();
        record(&mut beam, "tip", 0.2, |_| [u, 0.0])
    };
    let idle = run(0.0);
    assert!(
        idle.iter().all(|v| v.abs() < 1e-12),
        "the nominal beam rests straight"
    );
    assert_eq!(run(-5.0), idle);
    assert_eq!(run(25.0), run(10.0));
    assert!(
        run(1.0).iter().any(|&v| v > 1e-6),
        "a positive command pulls the beam up"
    );
}

/// Paper 003's robustness test: 2 g at the free end. It sags the tip by Δm g Σ (L − h_j)² / k
/// (small-angle statics of the hinge chain: hinges at h_j = 0.02 … 0.22 m, k = EI / l_seg =
/// 45 N·m/rad; 1 %: the time average over the last 10 s includes a decayed oscillation) and
/// lowers the first mode.
#[test]
fn tip_mass_sags_and_lowers_the_first_mode() {
    let mut heavy = Plant::builder(model("beam.xml"))
        .add_point_mass("seg6", 0.002, [0.02, 0.0, 0.0])
        .build()
        .unwrap();
    let y = record(&mut heavy, "tip", 20.0, |_| [0.0, 0.0]);
    let sum: f64 = (0..6)
        .map(|j| (0.24 - (j as f64 + 0.5) * 0.04).powi(2))
        .sum();
    let k = 20e9 * 0.04 * 0.003f64.powi(3) / 12.0 / 0.04;
    let sag = -0.002 * 9.81 * sum / k;
    let mean = y[10_000..].iter().sum::<f64>() / 10_000.0;
    println!("2 g tip mass: static tip deflection {mean:.4e} m, statics {sag:.4e} m");
    assert!(rel(mean, sag) < 0.01, "{mean} vs {sag}");
    let f_heavy = peak(&y, 5.0, 40.0);
    let mut nominal = beam_hit_by_coil2();
    let f_nominal = peak(&record(&mut nominal, "tip", 5.0, |_| [0.0, 0.0]), 5.0, 40.0);
    println!("first mode: nominal {f_nominal:.3} Hz, with 2 g at the tip {f_heavy:.3} Hz");
    assert!(f_heavy < f_nominal && f_heavy > 0.95 * f_nominal);
}

//! Shared test helpers: model paths, the papers' excitation signals and the identification fits.
//!
//! The fits are written out here (not taken from a library) so what "identified" means is on the
//! page: plain least squares on the simulated response, as the papers describe.
#![allow(dead_code)]

use std::path::PathBuf;

/// `models/NAME` in the repository.
pub fn model(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("..")
        .join("models")
        .join(name)
}

/// Paper 002's identification input (Sect. 5.1): u(t) = 0.2 sin(πt + 0.23) + 0.3 sin(0.2πt).
pub fn paper002_input(t: f64) -> f64 {
    use std::f64::consts::PI;
    0.2 * (PI * t + 0.23).sin() + 0.3 * (0.2 * PI * t).sin()
}

/// Exact zero-order-hold response of K/(s(Ts+1)) from rest to the held inputs `u`, sampled
/// every `h`: `u.len() + 1` samples starting with 0.
pub fn integrator_lag_response(k: f64, t: f64, u: &[f64], h: f64) -> Vec<f64> {
    let e = (-h / t).exp();
    let (mut pos, mut vel) = (0.0, 0.0);
    let mut out = Vec::with_capacity(u.len() + 1);
    out.push(0.0);
    for &uk in u {
        let v_ss = k * uk;
        pos += v_ss * h + (vel - v_ss) * t * (1.0 - e);
        vel = v_ss + (vel - v_ss) * e;
        out.push(pos);
    }
    out
}

/// Least-squares fit of K/(s(Ts+1)) to a position record `y` (samples every `h`, `y[0]` at the
/// start, the input `u[k]` held over sample interval k): minimizes Σ(y − ŷ(K, T))² over the
/// output error, by Gauss-Newton with a finite-difference Jacobian, started from the
/// equation-error estimate. Returns (K, T).
pub fn fit_integrator_lag(u: &[f64], y: &[f64], h: f64) -> (f64, f64) {
    assert_eq!(y.len(), u.len() + 1);
    let y0 = y[0];
    let y: Vec<f64> = y.iter().map(|v| v - y0).collect();
    let (mut k, mut t) = equation_error_start(u, &y, h);
    let cost = |k: f64, t: f64| -> f64 {
        integrator_lag_response(k, t, u, h)
            .iter()
            .zip(&y)
            .map(|(a, b)| (a - b).powi(2))
            .sum()
    };
    let mut c = cost(k, t);
    for _ in 0..100 {
        let base = integrator_lag_response(k, t, u, h);
        let (dk, dt) = (1e-7 * k.abs().max(1e-6), 1e-7 * t.abs().max(1e-6));
        let jk: Vec<f64> = integrator_lag_response(k + dk, t, u, h)
            .iter()
            .zip(&base)
            .map(|(a, b)| (a - b) / dk)
            .collect();
        let jt: Vec<f64> = integrator_lag_response(k, t + dt, u, h)
            .iter()
            .zip(&base)
            .map(|(a, b)| (a - b) / dt)
            .collect();
        let r: Vec<f64> = y.iter().zip(&base).map(|(a, b)| a - b).collect();
        let dot = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| x * y).sum::<f64>();
        let (a11, a12, a22) = (dot(&jk, &jk), dot(&jk, &jt), dot(&jt, &jt));
        let (b1, b2) = (dot(&jk, &r), dot(&jt, &r));
        let det = a11 * a22 - a12 * a12;
        let (sk, st) = ((a22 * b1 - a12 * b2) / det, (a11 * b2 - a12 * b1) / det);
        // Step halving keeps Gauss-Newton monotone.
        let mut lambda = 1.0;
        loop {
            let (nk, nt) = (k + lambda * sk, (t + lambda * st).max(1e-6));
            let nc = cost(nk, nt);
            if nc <= c || lambda < 1e-6 {
                let converged = ((nk - k) / k).abs() < 1e-12 && ((nt - t) / t).abs() < 1e-12;
                (k, t, c) = (nk, nt, nc);
                if converged {
                    return (k, t);
                }
                break;
            }
            lambda *= 0.5;
        }
    }
    (k, t)
}

/// Equation-error start for the fit: integrating T ÿ + ẏ = K u once gives
/// y(t) = K ∫u − T ẏ(t) (from rest), linear in (K, T); ẏ is taken by central differences.
fn equation_error_start(u: &[f64], y: &[f64], h: f64) -> (f64, f64) {
    let n = u.len();
    let (mut s11, mut s12, mut s22, mut r1, mut r2) = (0.0, 0.0, 0.0, 0.0, 0.0);
    let mut integral = 0.0;
    for i in 1..n {
        integral += u[i - 1] * h;
        let v = (y[i + 1] - y[i - 1]) / (2.0 * h);
        let (p1, p2) = (integral, -v);
        s11 += p1 * p1;
        s12 += p1 * p2;
        s22 += p2 * p2;
        r1 += p1 * y[i];
        r2 += p2 * y[i];
    }
    let det = s11 * s22 - s12 * s12;
    let k = (s22 * r1 - s12 * r2) / det;
    let t = (s11 * r2 - s12 * r1) / det;
    (k, t.max(1e-3))
}

/// Mean frequency in Hz of an oscillation from its zero crossings (linear interpolation between
/// samples), `y` sampled every `h` and centred on `centre`.
pub fn zero_crossing_frequency(y: &[f64], centre: f64, h: f64) -> f64 {
    let mut crossings = Vec::new();
    for i in 1..y.len() {
        let (a, b) = (y[i - 1] - centre, y[i] - centre);
        if a == 0.0 || a * b < 0.0 {
            crossings.push((i - 1) as f64 * h + h * a / (a - b));
        }
    }
    assert!(crossings.len() >= 3, "too few zero crossings");
    let span = crossings[crossings.len() - 1] - crossings[0];
    (crossings.len() - 1) as f64 / (2.0 * span)
}

/// Relative deviation |a/b − 1|.
pub fn rel(a: f64, b: f64) -> f64 {
    (a / b - 1.0).abs()
}

//! Paper 000: FO lag compensator, symmetrical optimum (eqs. 13–16).

use super::{Row, Status, rounds_to, row, st};
use control_math::approx::{ApproxOptions, approximation_error, pade_fo_lag, rationalize};
use control_math::catalog::{fo_lag, integrator_lag, neuroarm_motor_from_datasheet};
use control_math::design::fo_lag::{SoSpec, feasible_point, symmetrical_optimum};
use control_math::error::{Error, Result};
use control_math::metrics::step_info;
use control_math::response::{Signals, Structure, simulate};
use control_math::tf::{Tf, phase_derivatives};
use control_math::zpk::Zpk;

/// Printed eq. 14.
pub const KC: f64 = 6.6517;
/// Printed eq. 14.
pub const A: f64 = 0.0114243;
/// Printed eq. 14.
pub const B: f64 = 21.7816;
/// Printed eq. 14.
pub const ALPHA: f64 = 0.503186;
/// Printed eq. 16 zeros (negated), poles (negated), gain.
pub const EQ16: ([f64; 4], [f64; 4], f64) = (
    [0.3108, 1.434, 5.673, 37.27],
    [0.1076, 0.7055, 2.79, 12.88],
    0.16926,
);

/// Plant of eq. 13.
pub fn plant() -> Tf {
    integrator_lag(22.515, 0.0056409)
}

/// Sorted magnitudes of negated real parts (the printed `(s + x)` factors).
pub fn factors(roots: &[num_complex::Complex64]) -> Vec<f64> {
    let mut v: Vec<f64> = roots.iter().map(|r| -r.re).collect();
    v.sort_by(f64::total_cmp);
    v
}

fn fmt4(v: &[f64]) -> String {
    v.iter()
        .map(|x| format!("{x:.4}"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// Relative agreement at 4 significant figures (printed eq. 16 precision).
fn sig4(ours: &[f64], printed: &[f64]) -> bool {
    ours.iter().zip(printed).all(|(o, p)| {
        let scale = 10f64.powf(p.abs().log10().floor() - 3.0);
        (o - p).abs() <= 0.5 * scale * 1.0001
    })
}

/// The eq. 16 approximation recomputed about `s0`.
pub fn eq16(s0: f64) -> Result<Zpk> {
    pade_fo_lag(KC, A, B, ALPHA, 4, s0)
}

/// Rows of paper 000.
pub fn rows() -> Result<Vec<Row>> {
    let mut r = Vec::new();
    let (k, t) = neuroarm_motor_from_datasheet();
    r.push(row(
        "000",
        "eq. 13: K = 1/k_e",
        "22.515",
        format!("{k:.4}"),
        st(rounds_to(k, 22.515, 3)),
        "k_e = 215 rpm/V read as speed constant: 215·2π/60 (rad/s)/V.",
    ));
    r.push(row(
        "000",
        "eq. 13: T = j_m r/(k_m k_e)",
        "0.0056409",
        format!("{t:.7}"),
        st(rounds_to(t, 0.0056409, 7)),
        "j_m = 65.2 g·cm² = 6.52e-6 kg·m², r = 1.71 Ω, k_m = 44.5 mNm/A.",
    ));
    let g = plant();
    let c = fo_lag(KC, A, B, ALPHA);
    let l = c.clone().series(g.clone());
    let w = 10.0;
    let mag = l.freq(w).norm();
    let pm = 180.0 + l.freq(w).arg().to_degrees();
    let d = phase_derivatives(&l, w);
    let scale = phase_derivatives(&g, w)[1].abs();
    r.push(row(
        "000",
        "eq. 14 spec: |L(jω_gc)| at ω_gc = 10",
        "1",
        format!("{mag:.5} ({:+.4} dB)", 20.0 * mag.log10()),
        st(rounds_to(mag, 1.0, 3)),
        "Printed parameters evaluated exactly (fractional operator on jω, no approximation). The magnitude \
             constraint of (12) holds only to 0.08 %: the printed (K_c, a, α) lie slightly off the feasible curve \
             (see the μ₁ row and the point recomputed at the printed b below), i.e. the optimizer stopped within a \
             loose tolerance.",
    ));
    r.push(row(
        "000",
        "eq. 14 spec: phase margin at ω = 10",
        "45°",
        format!("{pm:.3}°"),
        st(rounds_to(pm, 45.0, 0)),
        "Meets 45° to the degree; the constraint itself holds only to 0.1°.",
    ));
    r.push(row("000", "eq. 14 spec: μ₁ = dφ/dω at ω_gc", "0", format!("{:.3e} rad·s", d[1]), Status::Mismatch,
        &format!("Not zero: {:.1} % of the plant's own phase slope ({scale:.3e}). The printed optimum satisfies the \
                  equality constraints of (12) only approximately (optimizer tolerance), see the next rows.",
                 100.0 * d[1].abs() / scale)));
    let spec = SoSpec {
        wgc: w,
        pm_deg: 45.0,
        b_max: None,
    };
    let unbounded = symmetrical_optimum(&g, &spec);
    let family: Vec<String> = [2.0, 5.0, 21.7816, 100.0, 1e3, 1e5]
        .iter()
        .filter_map(|&b| {
            feasible_point(&g, &spec, b)
                .ok()
                .map(|p| format!("b={b}: μ₃={:.3e}", p.mu3))
        })
        .collect();
    let (ours, ok) = match &unbounded {
        Err(Error::NoFiniteMinimum(m)) => (format!("no finite minimiser ({m})"), false),
        Err(e) => (format!("error: {e}"), false),
        Ok(dsg) => (format!("b = {:.4}", dsg.lag.b), true),
    };
    r.push(row("000", "problem (12): minimiser of μ₃²", "K_c 6.6517, a 0.0114243, b 21.7816, α 0.503186", ours, st(ok),
        &format!("The three equalities leave a one-parameter curve; parametrised by b, μ₃² falls monotonically as \
                  b → ∞ ({}). The printed point is where the authors' optimizer stopped; it is not a minimum.",
                 family.join("; "))));
    let at_b = feasible_point(&g, &spec, B)?;
    let ok =
        rounds_to(at_b.a, A, 5) && rounds_to(at_b.alpha, ALPHA, 3) && rounds_to(at_b.kc, KC, 2);
    r.push(row("000", "eq. 14 at the printed b = 21.7816: (K_c, a, α) meeting (12)'s constraints exactly",
        "6.6517, 0.0114243, 0.503186", format!("{:.4}, {:.7}, {:.6}", at_b.kc, at_b.a, at_b.alpha), st(ok),
        "Our point on the feasible curve at the same b; the printed a and α differ beyond their printed digits, \
         consistent with the residual μ₁ ≠ 0 above."));
    let bounded = symmetrical_optimum(
        &g,
        &SoSpec {
            b_max: Some(B),
            ..spec
        },
    )?;
    r.push(row(
        "000",
        "(12) with the bound b ≤ 21.7816",
        "—",
        format!(
            "K_c {:.4}, a {:.7}, b {:.4}, α {:.6} (at bound: {})",
            bounded.lag.kc, bounded.lag.a, bounded.lag.b, bounded.lag.alpha, bounded.at_bound
        ),
        Status::NotPrinted,
        "With a bound the minimiser exists and lies on the bound: the bound, not the criterion, \
         sets b.",
    ));
    // eq. 16
    let z2 = eq16(2.0)?;
    let (pz, pp, pg) = EQ16;
    let (oz, op) = (factors(&z2.zeros), factors(&z2.poles));
    let ok = sig4(&oz, &pz) && sig4(&op, &pp) && rounds_to(z2.gain, pg, 5);
    r.push(row("000", "eq. 16: zeros | poles | gain", &format!("{} | {} | {pg}", fmt4(&pz), fmt4(&pp)),
        format!("{} | {} | {:.5}", fmt4(&oz), fmt4(&op), z2.gain), st(ok),
        "Method identified by recomputation: [4/4] Padé approximant of C_opt(s) about the real point s₀ = 2 rad/s \
         (equivalently of (z/z₀)^α in z = (as+1)/(bs+1)); every printed digit is reproduced. About the exact centre \
         1/√(ab) = 2.0047 the factors move by ≤ 0.2 %."));
    let zc = eq16(1.0 / (A * B).sqrt())?;
    r.push(row(
        "000",
        "eq. 16 variant about s₀ = 1/√(ab)",
        "—",
        format!(
            "{} | {} | {:.5}",
            fmt4(&factors(&zc.zeros)),
            fmt4(&factors(&zc.poles)),
            zc.gain
        ),
        Status::NotPrinted,
        "For comparison: the geometric centre of the corner frequencies 1/a and 1/b.",
    ));
    let dc = z2.dc_gain();
    r.push(row("000", "eq. 16 DC gain vs K_c", "(K_c = 6.6517)", format!("{dc:.4}"), Status::NotPrinted,
        "A Padé approximant about s₀ is exact at s₀, not at DC: the rational controller's low-frequency gain is \
         12 % below K_c (still infinite loop gain at DC through the plant's integrator, so no steady-state error)."));
    // ~30 % overshoot and none with prefilter (text of section 4)
    let fine = ApproxOptions {
        lag_center: Some(2.0),
        ..ApproxOptions::accurate()
    };
    let run = |c: &Tf, f: Option<Tf>| -> Result<f64> {
        let resp = simulate(
            &g,
            &Structure::ErrorFeedback {
                c: c.clone(),
                prefilter: f,
            },
            Signals {
                reference: 1.0,
                disturbance: 0.0,
                disturbance_time: 0.0,
            },
            8.0,
            1e-3,
            &fine,
        )?;
        Ok(step_info(&resp.t, &resp.y, 1.0, 0.02)?.overshoot)
    };
    let os_exact = run(&c, None)?;
    let lag_err = approximation_error(&c, &rationalize(&c, &fine)?, 1e-3, 1e3)?;
    let c16 = Tf::Zpk(z2.clone());
    let os16 = run(&c16, None)?;
    let pf = Tf::rational(&[1.0], &[0.5, 1.0])?;
    let os16f = run(&c16, Some(pf))?;
    r.push(row("000", "sec. 4: reference overshoot without prefilter", "≈ 30 %",
        format!("{os_exact:.1} % (C_opt), {os16:.1} % (eq. 16)"), st((os_exact - 30.0).abs() < 5.0 && (os16 - 30.0).abs() < 5.0),
        &format!("Linear loop with the motor model; C_opt simulated through its [10/10] Padé approximant about s₀ = 2 \
                  (measured error on [1e-3, 1e3] rad/s: {:.1e} dB, {:.1e}°).", lag_err.max_mag_db, lag_err.max_phase_deg)));
    r.push(row(
        "000",
        "sec. 4: overshoot with F(s) = 1/(0.5 s + 1)",
        "none",
        format!("{os16f:.2} %"),
        st(os16f < 0.5),
        "Eq. 16 controller, linear loop.",
    ));
    Ok(r)
}

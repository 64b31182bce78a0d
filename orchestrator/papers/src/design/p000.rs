//! Paper 000: FO lag compensator, symmetrical optimum (eqs. 13–16).

use super::judge::literals;
use super::{Exception, Result, Row, Verdict, printed};
use control_math::approx::{ApproxOptions, approximation_error, pade_fo_lag, rationalize};
use control_math::catalog::{fo_lag, integrator_lag, neuroarm_motor_from_datasheet};
use control_math::design::fo_lag::{FoLag, SoSpec, feasible_point, symmetrical_optimum};
use control_math::error::Error;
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
/// Eq. 14 as printed: K_c, a, b, α (the constants above are their values; a test checks it).
pub const EQ14_PRINTED: [&str; 4] = ["6.6517", "0.0114243", "21.7816", "0.503186"];
/// Printed eq. 16 zeros (negated), poles (negated), gain.
pub const EQ16: ([f64; 4], [f64; 4], f64) = (
    [0.3108, 1.434, 5.673, 37.27],
    [0.1076, 0.7055, 2.79, 12.88],
    0.16926,
);
/// Eq. 16 as printed, ascending factors: zeros, poles, then the gain.
pub const EQ16_PRINTED: [&str; 9] = [
    "0.3108", "1.434", "5.673", "37.27", "0.1076", "0.7055", "2.79", "12.88", "0.16926",
];

/// Plant of eq. 13.
pub fn plant() -> Tf {
    integrator_lag(22.515, 0.0056409)
}

/// The specification of sec. 3.1: ω_gc = 10 rad/s, φ*_pm = 45°, b unbounded.
pub fn spec() -> SoSpec {
    SoSpec {
        wgc: 10.0,
        pm_deg: 45.0,
        b_max: None,
    }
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

/// The eq. 16 approximation recomputed about `s0`.
pub fn eq16(s0: f64) -> control_math::error::Result<Zpk> {
    pade_fo_lag(KC, A, B, ALPHA, 4, s0)
}

/// Rows of paper 000.
pub fn rows() -> Result<Vec<Row>> {
    let mut r = motor_rows()?;
    r.extend(spec_rows()?);
    r.push(minimiser_row(&plant(), &spec())?);
    r.extend(bounded_rows()?);
    r.extend(eq16_rows()?);
    r.extend(overshoot_rows()?);
    Ok(r)
}

fn motor_rows() -> Result<Vec<Row>> {
    let (k, t) = neuroarm_motor_from_datasheet();
    let p = printed(&["22.515", "0.0056409"])?;
    Ok(vec![
        Row::judged(
            "000",
            "eq. 13: K = 1/k_e",
            p[0].literal(),
            format!("{k:.4}"),
            &Verdict::judge(&p[0], k),
            "k_e = 215 rpm/V read as speed constant: 215·2π/60 (rad/s)/V.",
        ),
        Row::judged(
            "000",
            "eq. 13: T = j_m r/(k_m k_e)",
            p[1].literal(),
            format!("{t:.7}"),
            &Verdict::judge(&p[1], t),
            "j_m = 65.2 g·cm² = 6.52e-6 kg·m², r = 1.71 Ω, k_m = 44.5 mNm/A.",
        ),
    ])
}

/// The feasible point at the printed b: (K_c, a, α) meeting (12)'s three equalities exactly.
fn at_printed_b() -> Result<(FoLag, Verdict)> {
    let p = printed(&EQ14_PRINTED)?;
    let at_b = feasible_point(&plant(), &spec(), p[2].value())?;
    let v = Verdict::judge_each([(&p[0], at_b.kc), (&p[1], at_b.a), (&p[3], at_b.alpha)]);
    Ok((at_b, v))
}

fn spec_rows() -> Result<Vec<Row>> {
    let g = plant();
    let c = fo_lag(KC, A, B, ALPHA);
    let l = c.series(g.clone());
    let w = spec().wgc;
    let mag = l.freq(w).norm();
    let pm = 180.0 + l.freq(w).arg().to_degrees();
    let d = phase_derivatives(&l, w);
    let plant_slope = phase_derivatives(&g, w)[1];
    let (at_b, at_b_verdict) = at_printed_b()?;
    let p = printed(&["1", "45", "0"])?;
    let off_curve = if at_b_verdict.holds() {
        String::new()
    } else {
        " The printed (K_c, a, α) lie off the curve on which (12)'s equalities hold exactly (the \
         point recomputed at the printed b below), consistent with an optimizer stopped at a loose \
         tolerance."
            .to_owned()
    };
    let p14 = printed(&EQ14_PRINTED)?;
    let mut r = vec![
        Row::judged(
            "000",
            "eq. 12: |L(jω_gc)| = 1 at ω_gc = 10 rad/s, parameters of eq. 14",
            p[0].literal(),
            format!("{mag:.5} ({:+.4} dB)", 20.0 * mag.log10()),
            &Verdict::judge(&p[0], mag),
            &format!(
                "Printed parameters evaluated exactly (fractional operator on jω, no approximation). \
                 The magnitude condition holds to {:.3} %.{off_curve}",
                100.0 * (mag - 1.0).abs()
            ),
        ),
        Row::judged(
            "000",
            "eq. 12: phase margin 180° + φ(ω_gc) = φ*_pm (°), sec. 3.1",
            p[1].literal(),
            format!("{pm:.3}"),
            &Verdict::judge(&p[1], pm),
            &format!(
                "The phase condition itself holds to {:.3}°.",
                (pm - p[1].value()).abs()
            ),
        ),
        Row::judged(
            "000",
            "eq. 12: μ₁ = dφ/dω at ω_gc",
            p[2].literal(),
            format!("{:.3e} rad·s", d[1]),
            &Verdict::cancels(d[1], plant_slope),
            "Flat-phase condition of (12), against the plant's own phase slope that the compensator \
             has to cancel.",
        ),
    ];
    r.push(Row::judged(
        "000",
        "eq. 14 at the printed b = 21.7816: (K_c, a, α) meeting (12)'s equalities exactly",
        &format!(
            "{}, {}, {}",
            p14[0].literal(),
            p14[1].literal(),
            p14[3].literal()
        ),
        format!("{:.4}, {:.7}, {:.6}", at_b.kc, at_b.a, at_b.alpha),
        &at_b_verdict,
        &format!(
            "Our point on the feasible curve at the same b (μ₁ {:.1e}, exactly 0 up to the root \
             finder).",
            at_b.mu1
        ),
    ));
    Ok(r)
}

/// Problem (12) solved without a bound on b. "No finite minimiser" is a finding, compared with
/// the printed point: its b against b → ∞. Any other failure of the optimizer is an error.
pub fn minimiser_row(g: &Tf, spec: &SoSpec) -> Result<Row> {
    let p = printed(&EQ14_PRINTED)?;
    let item = "problem (12): minimiser of μ₃²";
    let lits = format!(
        "K_c {}, a {}, b {}, α {}",
        p[0].literal(),
        p[1].literal(),
        p[2].literal(),
        p[3].literal()
    );
    let (ours, verdict, found) = match symmetrical_optimum(g, spec) {
        Err(Error::NoFiniteMinimum(m)) => (
            format!("no finite minimiser ({m})"),
            Verdict::judge(&p[2], f64::INFINITY),
            false,
        ),
        Err(e) => return Err(e.into()),
        Ok(d) => (
            format!(
                "K_c {:.4}, a {:.7}, b {:.4}, α {:.6}",
                d.lag.kc, d.lag.a, d.lag.b, d.lag.alpha
            ),
            Verdict::judge_each([
                (&p[0], d.lag.kc),
                (&p[1], d.lag.a),
                (&p[2], d.lag.b),
                (&p[3], d.lag.alpha),
            ]),
            true,
        ),
    };
    let bs = [2.0, 5.0, p[2].value(), 100.0, 1e3, 1e5];
    let family: Vec<(f64, f64)> = bs
        .iter()
        .filter_map(|&b| feasible_point(g, spec, b).ok().map(|l| (b, l.mu3)))
        .collect();
    let falls = family.windows(2).all(|w| w[1].1.abs() <= w[0].1.abs());
    let listed = family
        .iter()
        .map(|(b, m)| format!("b={b}: μ₃={m:.3e}"))
        .collect::<Vec<_>>()
        .join("; ");
    let note = match (found, falls) {
        (false, true) => format!(
            "The three equalities leave a one-parameter curve; parametrised by b, μ₃² falls \
             monotonically as b → ∞ ({listed}). The printed point is where the authors' optimizer \
             stopped; it is not a minimum."
        ),
        (false, false) => format!(
            "The three equalities leave a one-parameter curve, on which μ₃² takes its smallest \
             values as b → ∞ ({listed}); the printed point is not a minimum."
        ),
        (true, _) => format!("Along the feasible curve: {listed}."),
    };
    Ok(Row::judged("000", item, &lits, ours, &verdict, &note))
}

fn bounded_rows() -> Result<Vec<Row>> {
    let bounded = symmetrical_optimum(
        &plant(),
        &SoSpec {
            b_max: Some(B),
            ..spec()
        },
    )?;
    let where_ = if bounded.at_bound {
        "With a bound the minimiser exists and lies on the bound: the bound, not the criterion, \
         sets b."
    } else {
        "With a bound the minimiser exists inside the bound."
    };
    Ok(vec![Row::not_printed(
        "000",
        "(12) with the bound b ≤ 21.7816",
        "—",
        format!(
            "K_c {:.4}, a {:.7}, b {:.4}, α {:.6} (at bound: {})",
            bounded.lag.kc, bounded.lag.a, bounded.lag.b, bounded.lag.alpha, bounded.at_bound
        ),
        where_,
    )])
}

fn eq16_rows() -> Result<Vec<Row>> {
    let p = printed(&EQ16_PRINTED)?;
    let z2 = eq16(2.0)?;
    let (oz, op) = (factors(&z2.zeros), factors(&z2.poles));
    let ours: Vec<f64> = oz.iter().chain(&op).copied().chain([z2.gain]).collect();
    let verdict = Verdict::judge_each(p.iter().zip(ours.iter().copied()));
    let centre = 1.0 / (A * B).sqrt();
    let zc = eq16(centre)?;
    let (cz, cp) = (factors(&zc.zeros), factors(&zc.poles));
    let moved = oz
        .iter()
        .chain(&op)
        .zip(cz.iter().chain(&cp))
        .map(|(a, b)| (b - a).abs() / a)
        .fold(0.0, f64::max);
    let reproduced = if verdict.holds() {
        "; every printed digit is reproduced"
    } else {
        ""
    };
    let dc = z2.dc_gain();
    let (dc_share, dc_side) = if dc < KC {
        (100.0 * (1.0 - dc / KC), "below")
    } else {
        (100.0 * (dc / KC - 1.0), "above")
    };
    Ok(vec![
        Row::judged(
            "000",
            "eq. 16: zeros | poles | gain",
            &format!(
                "{} | {} | {}",
                literals(&p[..4]),
                literals(&p[4..8]),
                p[8].literal()
            ),
            format!("{} | {} | {:.5}", fmt4(&oz), fmt4(&op), z2.gain),
            &verdict,
            &format!(
                "Method identified by recomputation: [4/4] Padé approximant of C_opt(s) about the \
                 real point s₀ = 2 rad/s (equivalently of (z/z₀)^α in z = (as+1)/(bs+1)){reproduced}. \
                 About the exact centre 1/√(ab) = {centre:.4} the factors move by ≤ {:.2} %.",
                100.0 * moved
            ),
        ),
        Row::not_printed(
            "000",
            "eq. 16 variant about s₀ = 1/√(ab)",
            "—",
            format!("{} | {} | {:.5}", fmt4(&cz), fmt4(&cp), zc.gain),
            "For comparison: the geometric centre of the corner frequencies 1/a and 1/b.",
        ),
        Row::not_printed(
            "000",
            "eq. 16 DC gain vs K_c",
            "(K_c = 6.6517)",
            format!("{dc:.4}"),
            &format!(
                "A Padé approximant about s₀ is exact at s₀, not at DC: the rational controller's \
                 low-frequency gain is {dc_share:.1} % {dc_side} K_c (still infinite loop gain at DC \
                 through the plant's integrator, so no steady-state error)."
            ),
        ),
    ])
}

fn overshoot_rows() -> Result<Vec<Row>> {
    let g = plant();
    let c = fo_lag(KC, A, B, ALPHA);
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
    let c16 = Tf::Zpk(eq16(2.0)?);
    let os16 = run(&c16, None)?;
    let pf = Tf::rational(&[1.0], &[0.5, 1.0])?;
    let os16f = run(&c16, Some(pf))?;
    let p = printed(&["30"])?;
    Ok(vec![
        Row::judged(
            "000",
            "sec. 4: reference overshoot without prefilter (%), C_opt and eq. 16",
            p[0].literal(),
            format!("{os_exact:.1} (C_opt), {os16:.1} (eq. 16)"),
            &Verdict::judge_each([(&p[0], os_exact), (&p[0], os16)]),
            &format!(
                "Printed as \"large overshoot of 30%\" for C_opt and its approximation (16). Linear \
                 loop with the motor model; C_opt simulated through its [10/10] Padé approximant \
                 about s₀ = 2 (measured error on [1e-3, 1e3] rad/s: {:.1e} dB, {:.1e}°).",
                lag_err.max_mag_db, lag_err.max_phase_deg
            ),
        ),
        Row::judged(
            "000",
            "sec. 4: overshoot with F(s) = 1/(0.5 s + 1)",
            "none",
            format!("{os16f:.2} %"),
            &Verdict::by_exception(Exception::PrintedAbsence, os16f),
            "Printed as \"the simulated step responses show no overshoot\". Eq. 16 controller, \
             linear loop.",
        ),
    ])
}

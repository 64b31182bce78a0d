//! Paper 003: FO-PD and PD for the smart beam (eqs. 8–16).

use super::judge::literals;
use super::{Printed, Result, Row, Verdict, printed};
use control_math::catalog::Controller;
use control_math::design::fopd::{Fopd, fopd_design, fopd_solve};
use control_math::design::pd::{Pd, pd_design, pd_solve};
use control_math::margins::{Band, Margins, margins};
use control_math::poly;
use control_math::tf::{Tf, phase_derivatives};

/// Eq. 16's FO-PD as printed: k_p, k_d, μ.
pub const FOPD_PRINTED: [&str; 3] = ["465.9", "1.65", "0.728"];
/// Eq. 16's PD as printed: k_p, T_d, T_N (`8.7029 · 10^{-4}`).
pub const PD_PRINTED: [&str; 3] = ["9727.8", "0.0177", "8.7029e-4"];
/// Sec. 3.2: ω_cg = 250 rad/s, φ_m = 65.
pub const SPEC_PRINTED: [&str; 2] = ["250", "65"];

/// The beam of eq. 15.
pub fn plant() -> control_math::error::Result<Tf> {
    Tf::rational(&[1.245], &[1.0, 1.14, 9025.0])
}

/// The plant data at ω_cg that the tuning equations take.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Reading {
    /// ω_cg (rad/s).
    pub w: f64,
    /// The phase lead θ = −π + φ_m − ∠G(jω_cg) the controller has to add (rad).
    pub theta: f64,
    /// x = −d∠G/dω at ω_cg.
    pub x: f64,
    /// |G(jω_cg)|.
    pub mag: f64,
}

impl Reading {
    /// The exact data of the eq. 15 plant.
    pub fn exact(g: &Tf, w: f64, pm_deg: f64) -> Reading {
        let d = phase_derivatives(g, w);
        Reading {
            w,
            theta: -std::f64::consts::PI + pm_deg.to_radians() - d[0],
            x: -d[1],
            mag: g.freq(w).norm(),
        }
    }

    /// The data the printed controllers were computed with, as recomputation established: the
    /// phase at ω_cg taken as −180° (θ = φ_m) and |G(jω_cg)| read as −92.7 dB.
    pub fn as_read(g: &Tf, w: f64, pm_deg: f64) -> Reading {
        Reading {
            theta: pm_deg.to_radians(),
            mag: 10f64.powf(-92.7 / 20.0),
            ..Reading::exact(g, w, pm_deg)
        }
    }
}

/// The phase condition of the PD: eq. 12 as printed (`+z`) or as recomputation gives it (`−z`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PhaseEq {
    /// `T_d(ω − zT_Nω²) − T_Nω + z = 0`.
    Printed12,
    /// `T_d(ω − zT_Nω²) − T_Nω − z = 0`.
    Corrected12,
}

/// The flat-phase condition of the PD: eq. 13, or eq. 14 as printed (without the factor
/// `(1 + T_d²ω²)(1 + T_N²ω²)` on x).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FlatEq {
    /// `T_d/(1 + T_d²ω²) − T_N/(1 + T_N²ω²) = x`.
    Eq13,
    /// `T_d²T_Nω² − T_d(1 + T_N²ω²) + T_N + x = 0`.
    Printed14,
}

/// Every real solution of a phase and a flat-phase condition, with k_p from the magnitude
/// condition. In `u = ωT_N`, `v = ωT_d` the phase condition gives `v = (u ∓ z)/(1 − zu)`, and
/// the flat-phase condition, cleared of denominators, a quartic in `u` whose real roots are all
/// the solutions (complex roots are none).
pub fn pd_equations(phase: PhaseEq, flat: FlatEq, r: &Reading) -> Result<Vec<Pd>> {
    let z = r.theta.tan();
    let xi = r.x * r.w;
    let sign = match phase {
        PhaseEq::Printed12 => 1.0,
        PhaseEq::Corrected12 => -1.0,
    };
    let (u, n, d, one_u2) = ([1.0, 0.0], [1.0, -sign * z], [-z, 1.0], [1.0, 0.0, 1.0]);
    let (nn, nd, dd) = (poly::mul(&n, &n), poly::mul(&n, &d), poly::mul(&d, &d));
    let p = match flat {
        FlatEq::Printed14 => poly::add(
            &poly::add(
                &poly::mul(&nn, &u),
                &poly::scale(&poly::mul(&nd, &one_u2), -1.0),
            ),
            &poly::mul(&[1.0, xi], &dd),
        ),
        FlatEq::Eq13 => {
            let sum = poly::add(&dd, &nn);
            poly::add(
                &poly::add(
                    &poly::mul(&nd, &one_u2),
                    &poly::scale(&poly::mul(&u, &sum), -1.0),
                ),
                &poly::scale(&poly::mul(&sum, &one_u2), -xi),
            )
        }
    };
    let w = r.w;
    Ok(poly::roots(&p)?
        .into_iter()
        .filter(|q| q.im.abs() <= 1e-9 * q.re.abs().max(1.0))
        .map(|q| q.re)
        .filter(|&u| (1.0 - z * u).abs() > 1e-12)
        .map(|u| {
            let v = (u - sign * z) / (1.0 - z * u);
            Pd {
                kp: ((u * u + 1.0) / (v * v + 1.0)).sqrt() / r.mag,
                td: v / w,
                tn: u / w,
            }
        })
        .collect())
}

fn pd_verdict(p: &[Printed], sols: &[Pd]) -> Verdict {
    Verdict::any(
        sols.iter()
            .map(|s| Verdict::judge_each([(&p[0], s.kp), (&p[1], s.td), (&p[2], s.tn)])),
    )
}

fn fopd_verdict(p: &[Printed], sols: &[Fopd]) -> Verdict {
    Verdict::any(
        sols.iter()
            .map(|s| Verdict::judge_each([(&p[0], s.kp), (&p[1], s.kd), (&p[2], s.mu)])),
    )
}

fn list_pd(sols: &[Pd], digits: usize) -> String {
    if sols.is_empty() {
        return "no real solution".into();
    }
    sols.iter()
        .map(|x| {
            format!(
                "k_p {:.2}, T_d {:.d$}, T_N {:.e$e}",
                x.kp,
                x.td,
                x.tn,
                d = digits + 1,
                e = digits
            )
        })
        .collect::<Vec<_>>()
        .join("; ")
}

fn list_fopd(sols: &[Fopd]) -> String {
    sols.iter()
        .map(|x| format!("k_p {:.2}, k_d {:.4}, μ {:.5}", x.kp, x.kd, x.mu))
        .collect::<Vec<_>>()
        .join("; ")
}

/// The spec checks of one controller, and its margins for the causes below.
fn spec_check(name: &str, c: &Controller, g: &Tf) -> Result<(Vec<Row>, Margins)> {
    let l = c.tf()?.series(g.clone());
    let m = margins(
        &l,
        Band {
            lo: 1.0,
            hi: 1e5,
            per_decade: 400,
        },
    )?;
    let p = printed(&SPEC_PRINTED)?;
    let w = p[0].value();
    let wgc = m.gain_crossover.unwrap_or(f64::NAN);
    let slope = phase_derivatives(&l, w)[1];
    let slope_g = phase_derivatives(g, w)[1];
    let rows = vec![
        Row::judged(
            "003",
            &format!("eq. 16 {name}: gain crossover (rad/s)"),
            p[0].literal(),
            format!("{wgc:.2}"),
            &Verdict::judge(&p[0], wgc),
            "Root of |L(jω)| = 1.",
        ),
        Row::judged(
            "003",
            &format!("eq. 16 {name}: phase margin (°)"),
            p[1].literal(),
            format!("{:.2}", m.phase_margin_deg),
            &Verdict::judge(&p[1], m.phase_margin_deg),
            "At the refined crossover.",
        ),
        Row::judged(
            "003",
            &format!("eq. 16 {name}: dφ/dω at 250 rad/s"),
            "0",
            format!("{slope:.3e} rad·s (plant: {slope_g:.3e})"),
            &Verdict::cancels(slope, slope_g),
            "Flat-phase condition (eq. 2), against the plant's phase slope that the controller has to \
             cancel.",
        ),
    ];
    Ok((rows, m))
}

/// Rows of paper 003.
pub fn rows() -> Result<Vec<Row>> {
    let g = plant()?;
    let (pf, pp, spec) = (
        printed(&FOPD_PRINTED)?,
        printed(&PD_PRINTED)?,
        printed(&SPEC_PRINTED)?,
    );
    let (w, pm) = (spec[0].value(), spec[1].value());
    let fopd_p = Controller::Fopd {
        kp: pf[0].value(),
        kd: pf[1].value(),
        mu: pf[2].value(),
    };
    let pd_p = Controller::Pd {
        kp: pp[0].value(),
        td: pp[1].value(),
        tn: pp[2].value(),
    };
    let mut r = Vec::new();
    let (rows_f, m_f) = spec_check("FO-PD 465.9(1 + 1.65 s^0.728)", &fopd_p, &g)?;
    let (rows_p, m_p) = spec_check("PD 9727.8(0.0177 s + 1)/(8.7029e-4 s + 1)", &pd_p, &g)?;
    r.extend(rows_f);
    r.extend(rows_p);

    let exact = Reading::exact(&g, w, pm);
    let read = Reading::as_read(&g, w, pm);
    let f = fopd_design(&g, w, pm)?;
    let p = pd_design(&g, w, pm)?;
    let f2 = fopd_solve(w, read.theta, read.x, read.mag, pm)?;
    let p2 = pd_solve(w, read.theta, read.x, read.mag, pm)?;
    let (vf, vp) = (fopd_verdict(&pf, &f), pd_verdict(&pp, &p));
    let (vf2, vp2) = (fopd_verdict(&pf, &f2), pd_verdict(&pp, &p2));
    let explained = vf2.holds() && vp2.holds();
    let next = if explained {
        " The cause of the difference is in the next rows."
    } else {
        ""
    };
    r.push(Row::judged(
        "003",
        "eq. 16 FO-PD from eqs. 8–9 (ω_cg 250, PM 65°)",
        &literals(&pf),
        list_fopd(&f),
        &vf,
        &format!(
            "Eqs. 8–9 solved exactly with the plant's exact phase and gain at 250 rad/s (μ bracketed on \
             (2θ/π, 2], Brent).{next}"
        ),
    ));
    r.push(Row::judged(
        "003",
        "eq. 16 PD from the corrected eqs. 12–13",
        &literals(&pp),
        list_pd(&p, 4),
        &vp,
        &format!(
            "Phase condition with −z (printed eq. 12 has +z), flat-phase eq. 13 (the printed eq. 14 drops \
             the factor (1+T_d²ω²)(1+T_N²ω²) on x); exact plant data.{next}"
        ),
    ));
    let why = cause(&g, &exact, &read, [&m_f, &m_p], explained, w);
    r.push(Row::judged(
        "003",
        "eq. 16 FO-PD with θ = 65°, |G(j250)| = −92.7 dB",
        &literals(&pf),
        list_fopd(&f2),
        &vf2,
        &why,
    ));
    r.push(Row::judged(
        "003",
        "eq. 16 PD with θ = 65°, |G(j250)| = −92.7 dB",
        &literals(&pp),
        list_pd(&p2, 5),
        &vp2,
        &why,
    ));
    r.extend(printed_equation_rows(&pp, &read)?);
    Ok(r)
}

/// The reason for the mismatches of the exact-data designs, from the numbers that make it.
fn cause(
    g: &Tf,
    exact: &Reading,
    read: &Reading,
    m: [&Margins; 2],
    explained: bool,
    w: f64,
) -> String {
    let phase = phase_derivatives(g, w)[0].to_degrees();
    let db = 20.0 * exact.mag.log10();
    // k_p ∝ 1/|G(jω_cg)| in both designs: the magnitude reading alone scales them by this.
    let raised = 100.0 * (exact.mag / read.mag - 1.0);
    let readings = format!(
        "the plant's phase at {w} rad/s taken as exactly −180° (it is {phase:.3}°, so θ = {:.3}° instead of \
         {:.3}°) and |G(j{w})| = −92.7 dB (the exact {db:.3} dB rounded to 0.1 dB, which alone raises both \
         k_p by {raised:.2} %, as k_p ∝ 1/|G|)",
        read.theta.to_degrees(),
        exact.theta.to_degrees(),
    );
    let pm = read.theta.to_degrees();
    if explained {
        format!(
            "Reason for the two mismatches above, established by recomputation: the printed controllers \
             solve the same equations with {readings}. With these two readings every printed digit is \
             reproduced; the consequence is the PM excess of {:.2}° (FO-PD) and {:.2}° (PD) and the \
             crossovers at {:.2} and {:.2} rad/s in the spec checks.",
            m[0].phase_margin_deg - pm,
            m[1].phase_margin_deg - pm,
            m[0].gain_crossover.unwrap_or(f64::NAN),
            m[1].gain_crossover.unwrap_or(f64::NAN),
        )
    } else {
        format!(
            "The same equations solved with {readings} do not reproduce every printed digit: the cause of \
             the mismatches above is not established."
        )
    }
}

/// The printed eqs. 12 and 14, and each with the other corrected, solved with the plant data
/// that reproduce the printed PD through the corrected pair: which printed equation is wrong.
fn printed_equation_rows(pp: &[Printed], read: &Reading) -> Result<Vec<Row>> {
    let cases = [
        (
            "eqs. 12 and 14 as printed",
            PhaseEq::Printed12,
            FlatEq::Printed14,
        ),
        (
            "eq. 12 as printed (+z) with eq. 13",
            PhaseEq::Printed12,
            FlatEq::Eq13,
        ),
        (
            "eq. 12 corrected (−z) with eq. 14 as printed",
            PhaseEq::Corrected12,
            FlatEq::Printed14,
        ),
    ];
    let mut r = Vec::new();
    for (item, phase, flat) in cases {
        let sols = pd_equations(phase, flat, read)?;
        let v = pd_verdict(pp, &sols);
        let outcome = if v.holds() {
            "yield eq. 16's PD"
        } else {
            "do not yield eq. 16's PD"
        };
        r.push(Row::judged(
            "003",
            &format!("{item}, θ = 65°, |G(j250)| = −92.7 dB"),
            &format!("{} (eq. 16)", literals(pp)),
            list_pd(&sols, 4),
            &v,
            &format!(
                "All real solutions of the two equations (a quartic in ωT_N), with the plant readings that \
                 reproduce eq. 16 through the corrected eqs. 12–13: taken this way the equations {outcome}."
            ),
        ));
    }
    Ok(r)
}

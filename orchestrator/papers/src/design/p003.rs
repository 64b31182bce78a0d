//! Paper 003: FO-PD and PD for the smart beam (eqs. 8–16).

use super::{Row, Status, row, st};
use control_math::catalog::Controller;
use control_math::design::fopd::{fopd_design, fopd_solve};
use control_math::design::pd::{pd_design, pd_solve};
use control_math::error::Result;
use control_math::margins::{Band, margins};
use control_math::numeric::all_roots;
use control_math::tf::{Tf, phase_derivatives};

/// The beam of eq. 15.
pub fn plant() -> Result<Tf> {
    Tf::rational(&[1.245], &[1.0, 1.14, 9025.0])
}

fn spec_check(name: &str, c: &Controller, g: &Tf) -> Result<Vec<Row>> {
    let l = c.tf()?.series(g.clone());
    let m = margins(
        &l,
        Band {
            lo: 1.0,
            hi: 1e5,
            per_decade: 400,
        },
    )?;
    let wgc = m.gain_crossover.unwrap_or(f64::NAN);
    let slope = phase_derivatives(&l, 250.0)[1];
    let slope_g = phase_derivatives(g, 250.0)[1];
    Ok(vec![
        row(
            "003",
            &format!("eq. 16 {name}: gain crossover"),
            "250 rad/s",
            format!("{wgc:.2} rad/s"),
            st((wgc - 250.0).abs() < 2.5),
            "Root of |L(jω)| = 1.",
        ),
        row(
            "003",
            &format!("eq. 16 {name}: phase margin"),
            "65°",
            format!("{:.2}°", m.phase_margin_deg),
            st((m.phase_margin_deg - 65.0).abs() < 0.5),
            "At the refined crossover.",
        ),
        row(
            "003",
            &format!("eq. 16 {name}: dφ/dω at 250 rad/s"),
            "0",
            format!(
                "{slope:.3e} rad·s ({:.1} % of the plant's {slope_g:.3e})",
                100.0 * slope / slope_g.abs()
            ),
            st(slope.abs() < 0.05 * slope_g.abs()),
            "Flat-phase condition (eq. 2), judged against the slope it has to cancel.",
        ),
    ])
}

/// Rows of paper 003.
pub fn rows() -> Result<Vec<Row>> {
    let g = plant()?;
    let mut r = Vec::new();
    let fopd_p = Controller::Fopd {
        kp: 465.9,
        kd: 1.65,
        mu: 0.728,
    };
    let pd_p = Controller::Pd {
        kp: 9727.8,
        td: 0.0177,
        tn: 8.7029e-4,
    };
    r.extend(spec_check("FO-PD 465.9(1 + 1.65 s^0.728)", &fopd_p, &g)?);
    r.extend(spec_check(
        "PD 9727.8(0.0177 s + 1)/(8.7029e-4 s + 1)",
        &pd_p,
        &g,
    )?);
    let f = fopd_design(&g, 250.0, 65.0)?;
    let list = f
        .iter()
        .map(|x| format!("k_p {:.1}, k_d {:.4}, μ {:.4}", x.kp, x.kd, x.mu))
        .collect::<Vec<_>>()
        .join("; ");
    let ok = f.iter().any(|x| {
        (x.mu - 0.728).abs() < 0.0005 && (x.kd - 1.65).abs() < 0.005 && (x.kp - 465.9).abs() < 0.05
    });
    r.push(row("003", "eq. 16 FO-PD from eqs. 8–9 (ω_cg 250, PM 65°)", "465.9, 1.65, 0.728", list, st(ok),
        "Eqs. 8–9 solved exactly with the plant's exact phase and gain at 250 rad/s (μ bracketed on (2θ/π, 2], \
         Brent); the cause of the difference is in the next rows."));
    let p = pd_design(&g, 250.0, 65.0)?;
    let list = p
        .iter()
        .map(|x| format!("k_p {:.1}, T_d {:.5}, T_N {:.4e}", x.kp, x.td, x.tn))
        .collect::<Vec<_>>()
        .join("; ");
    let ok = p.iter().any(|x| {
        (x.td - 0.0177).abs() < 5e-5
            && (x.tn - 8.7029e-4).abs() < 5e-9
            && (x.kp - 9727.8).abs() < 0.05
    });
    r.push(row("003", "eq. 16 PD from the corrected eqs. 12–13", "9727.8, 0.0177, 8.7029e-4", list, st(ok),
        "Phase condition with −z (printed eq. 12 has +z), flat-phase eq. 13 (the printed eq. 14 drops the factor \
         (1+T_d²ω²)(1+T_N²ω²) on x); exact plant data, cause of the difference in the next rows."));
    // What the printed numbers were computed with: plant phase taken as −180° (θ = φ_m) and
    // |G(j250)| read as −92.7 dB.
    let d0 = phase_derivatives(&g, 250.0);
    let mag_read = 10f64.powf(-92.7 / 20.0);
    let th = 65f64.to_radians();
    let f2 = fopd_solve(250.0, th, -d0[1], mag_read, 65.0)?;
    let p2 = pd_solve(250.0, th, -d0[1], mag_read, 65.0)?;
    let okf = f2.iter().any(|x| {
        (x.kp - 465.9).abs() < 0.05 && (x.kd - 1.65).abs() < 0.005 && (x.mu - 0.728).abs() < 0.0005
    });
    let okp = p2.iter().any(|x| {
        (x.kp - 9727.8).abs() < 0.05
            && (x.td - 0.0177).abs() < 5e-5
            && (x.tn - 8.7029e-4).abs() < 5e-9
    });
    let fl = f2
        .iter()
        .map(|x| format!("k_p {:.2}, k_d {:.4}, μ {:.5}", x.kp, x.kd, x.mu))
        .collect::<Vec<_>>()
        .join("; ");
    let pl = p2
        .iter()
        .map(|x| format!("k_p {:.2}, T_d {:.6}, T_N {:.5e}", x.kp, x.td, x.tn))
        .collect::<Vec<_>>()
        .join("; ");
    let why = "Reason for the two mismatches above, established by recomputation: the printed controllers solve the \
               same equations with the plant's phase at 250 rad/s taken as exactly −180° (it is −179.695°, so θ = 65° \
               instead of 64.695°) and |G(j250)| = −92.7 dB (the exact −92.660 dB rounded to 0.1 dB; both k_p are \
               0.46 % high by the same factor). With these two readings every printed digit is reproduced; the \
               consequence is the 0.3° PM excess and the crossover above 250 rad/s in the spec checks.";
    r.push(row(
        "003",
        "eq. 16 FO-PD with θ = 65°, |G(j250)| = −92.7 dB",
        "465.9, 1.65, 0.728",
        fl,
        st(okf),
        why,
    ));
    r.push(row(
        "003",
        "eq. 16 PD with θ = 65°, |G(j250)| = −92.7 dB",
        "9727.8, 0.0177, 8.7029e-4",
        pl,
        st(okp),
        why,
    ));
    // The printed equations 12 (+z) and 14, taken literally.
    let d = phase_derivatives(&g, 250.0);
    let w = 250.0;
    let theta = -std::f64::consts::PI + 65f64.to_radians() - d[0];
    let z = theta.tan();
    let x = -d[1];
    let td_printed = |tn: f64| (-z + tn * w) / (w - z * tn * w * w);
    let e14 = |u: f64| {
        let tn = (1.0 / (z * w)) * u.exp();
        let td = td_printed(tn);
        td * td * tn * w * w - td * (1.0 + tn * tn * w * w) + tn + x
    };
    let us: Vec<f64> = (0..=4000)
        .map(|i| (1e-12f64).ln() * (1.0 - i as f64 / 4000.0) - 1e-12)
        .collect();
    let lit: Vec<String> = all_roots(&e14, &us)
        .into_iter()
        .map(|u| (1.0 / (z * w)) * u.exp())
        .filter(|&tn| tn > 0.0 && td_printed(tn) > tn)
        .map(|tn| format!("T_d {:.4e}, T_N {:.4e}", td_printed(tn), tn))
        .collect();
    let lit = if lit.is_empty() {
        "no solution with 0 < T_N < T_d".to_string()
    } else {
        lit.join("; ")
    };
    r.push(row("003", "eqs. 12 and 14 as printed", "(should give eq. 16's PD)", lit, Status::Mismatch,
        "Taken literally the printed equations do not yield the printed PD; the corrected ones do (rows above)."));
    Ok(r)
}

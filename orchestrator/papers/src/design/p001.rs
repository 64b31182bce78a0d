//! Paper 001: λ-tuning (eqs. 25–27).

use super::{Row, Status, num, row, st};
use control_math::approx::ApproxOptions;
use control_math::catalog::Controller;
use control_math::design::lambda::lambda_tuning;
use control_math::error::Result;
use control_math::margins::{Band, margins, ms, noise_gain};
use control_math::metrics::step_info;
use control_math::response::{Signals, Structure, closed_loop, simulate};
use control_math::tf::Tf;

/// Rows of paper 001.
pub fn rows() -> Result<Vec<Row>> {
    let mut r = Vec::new();
    let g = Tf::rational(&[1.0], &[1.0, 0.0, 0.0])?;
    for (lam, printed) in [
        (0.5, [3.0, 4.0, 2.0, 0.125]),
        (0.1, [15.0, 100.0, 250.0, 0.025]),
    ] {
        let p = lambda_tuning(lam)?;
        let ours = [p.kd, p.kp, p.ki, p.tf];
        let ok = ours
            .iter()
            .zip(printed)
            .all(|(o, q)| (o - q).abs() <= 1e-12 * q.abs().max(1.0));
        r.push(row(
            "001",
            &format!("eq. 25, λ = {lam}: k_d, k_p, k_i, T_f"),
            &format!(
                "{}, {}, {}, {}",
                printed[0], printed[1], printed[2], printed[3]
            ),
            format!(
                "{}, {}, {}, {}",
                num(ours[0]),
                num(ours[1]),
                num(ours[2]),
                num(ours[3])
            ),
            st(ok),
            "Eq. 25 evaluated.",
        ));
        let c = Controller::Pid {
            kp: p.kp,
            ki: p.ki,
            kd: p.kd,
            tf: p.tf,
        }
        .tf()?;
        let mn = noise_gain(&c, &g)?;
        r.push(row("001", &format!("eq. 26, λ = {lam}: Mn ≈ k_d/T_f"), &format!("≈ {}", p.kd / p.tf),
            format!("{mn:.6}"), st((mn - p.kd / p.tf).abs() < 1e-9 * mn),
            "Exact limit of |C/(1 + CG)| from leading coefficients; equals k_d/T_f = 6/λ² exactly since G is strictly proper."));
        let l = c.clone().series(g.clone());
        let m = ms(&l, Band::default())?;
        let mg = margins(&l, Band::default())?;
        r.push(row(
            "001",
            &format!("eq. 27, λ = {lam}: Ms (and PM, GM)"),
            "not printed",
            format!(
                "Ms {:.4} at ω {:.4}; PM {:.2}°, GM {:.2} dB",
                m.value, m.omega, mg.phase_margin_deg, mg.gain_margin_db
            ),
            Status::NotPrinted,
            "Ms is the same for every λ: s = p/λ removes λ from L (ω scales as 1/λ).",
        ));
        let (cl, _) = closed_loop(
            &g,
            &Structure::FilteredPid {
                kp: p.kp,
                ki: p.ki,
                kd: p.kd,
                tf: p.tf,
            },
            &ApproxOptions::papers(),
        )?;
        let poles = cl.poles();
        let spread = poles
            .iter()
            .map(|q| (q + 1.0 / lam).norm())
            .fold(0.0, f64::max);
        r.push(row("001", &format!("eqs. 18, 25, λ = {lam}: closed-loop poles"), "all at −1/λ (ζ = 1)",
            format!("within {spread:.1e} of {:.1}", -1.0 / lam), st(spread < 1e-2 / lam),
            "Eigenvalues of the closed-loop state matrix (a fourfold pole is resolved only to ~ε^(1/4))."));
        let sig = Signals {
            reference: 1.0,
            disturbance: 0.0,
            disturbance_time: 0.0,
        };
        let t_end = 30.0 * lam;
        let h = lam / 2000.0;
        let s13 = simulate(
            &g,
            &Structure::FilteredPid {
                kp: p.kp,
                ki: p.ki,
                kd: p.kd,
                tf: p.tf,
            },
            sig,
            t_end,
            h,
            &ApproxOptions::papers(),
        )?;
        let os13 = step_info(&s13.t, &s13.y, 1.0, 0.02)?.overshoot;
        let spar = simulate(
            &g,
            &Structure::ErrorFeedback {
                c: c.clone(),
                prefilter: None,
            },
            sig,
            t_end,
            h,
            &ApproxOptions::papers(),
        )?;
        let ospar = step_info(&spar.t, &spar.y, 1.0, 0.02)?.overshoot;
        r.push(row("001", &format!("sec. IV, λ = {lam}: nominal reference step"), "without overshoot",
            format!("{os13:.3} % (eq. 13 structure); {ospar:.1} % if the same gains act on the error"), st(os13 < 0.05),
            "Eq. 13 gives y/r = (λs/4 + 1)/(λs + 1)⁴, monotone; a parallel PID on the error adds the zeros of k_d s² + k_p s + k_i."));
    }
    Ok(r)
}

//! Paper 001: λ-tuning (eqs. 25–27).

use super::judge::literals;
use super::{Exception, Printed, Result, Row, Verdict, num, printed};
use control_math::approx::ApproxOptions;
use control_math::catalog::Controller;
use control_math::design::lambda::{LambdaPid as Pid, lambda_tuning};
use control_math::margins::{Band, margins, ms, noise_gain};
use control_math::metrics::step_info;
use control_math::response::{Signals, Structure, closed_loop, simulate};
use control_math::tf::Tf;

/// The gains k_d, k_p, k_i, T_f that sec. IV prints for each λ.
pub const SEC4_PRINTED: [(f64, [&str; 4]); 2] = [
    (0.5, ["3", "4", "2", "0.125"]),
    (0.1, ["15", "100", "250", "0.025"]),
];

/// Rows of paper 001.
pub fn rows() -> Result<Vec<Row>> {
    let g = Tf::rational(&[1.0], &[1.0, 0.0, 0.0])?;
    let mut sens = Vec::new();
    for (lam, _) in SEC4_PRINTED {
        let l = pid(&lambda_tuning(lam)?)?.series(g.clone());
        sens.push((lam, ms(&l, Band::default())?.value));
    }
    let mut r = Vec::new();
    for (lam, lits) in SEC4_PRINTED {
        let p = printed(&lits)?;
        let gains = lambda_tuning(lam)?;
        r.push(gains_row(lam, &p, &gains));
        r.push(noise_row(lam, &p, &gains, &g)?);
        r.push(sensitivity_row(lam, &gains, &g, &sens)?);
        r.push(poles_row(lam, &gains, &g)?);
        r.push(step_row(lam, &gains, &g)?);
    }
    Ok(r)
}

fn pid(p: &Pid) -> Result<Tf> {
    Ok(Controller::Pid {
        kp: p.kp,
        ki: p.ki,
        kd: p.kd,
        tf: p.tf,
    }
    .tf()?)
}

fn gains_row(lam: f64, p: &[Printed], g: &Pid) -> Row {
    let ours = [g.kd, g.kp, g.ki, g.tf];
    Row::judged(
        "001",
        &format!("eq. 25, λ = {lam}: k_d, k_p, k_i, T_f (printed in sec. IV)"),
        &literals(p),
        ours.map(num).join(", "),
        &Verdict::judge_each(p.iter().zip(ours)),
        "Eq. 25 evaluated.",
    )
}

/// Eq. 26 prints no number for M_n, only the relation M_n ≈ k_d/T_f: checked at the gains
/// sec. IV prints, as a condition without digits (rule 2).
fn noise_row(lam: f64, p: &[Printed], gains: &Pid, g: &Tf) -> Result<Row> {
    let mn = noise_gain(&pid(gains)?, g)?;
    let (kd, tf) = (&p[0], &p[3]);
    let rhs = kd.value() / tf.value();
    Ok(Row::judged(
        "001",
        &format!("eq. 26, λ = {lam}: M_n ≈ k_d/T_f"),
        &format!(
            "≈ k_d/T_f (eq. 26), k_d = {}, T_f = {} (sec. IV)",
            kd.literal(),
            tf.literal()
        ),
        format!("{mn:.6}"),
        &Verdict::cancels(mn - rhs, rhs),
        "Exact limit of |C/(1 + CG)| from leading coefficients; equals k_d/T_f = 6/λ² exactly since G is \
         strictly proper.",
    ))
}

fn sensitivity_row(lam: f64, gains: &Pid, g: &Tf, sens: &[(f64, f64)]) -> Result<Row> {
    let l = pid(gains)?.series(g.clone());
    let m = ms(&l, Band::default())?;
    let mg = margins(&l, Band::default())?;
    let spread = sens.iter().map(|s| s.1).fold(f64::NEG_INFINITY, f64::max)
        - sens.iter().map(|s| s.1).fold(f64::INFINITY, f64::min);
    Ok(Row::not_printed(
        "001",
        &format!("eq. 27, λ = {lam}: Ms (and PM, GM)"),
        "not printed",
        format!(
            "Ms {:.4} at ω {:.4}; PM {:.2}°, GM {:.2} dB",
            m.value, m.omega, mg.phase_margin_deg, mg.gain_margin_db
        ),
        &format!(
            "Ms is the same for every λ: s = p/λ removes λ from L (ω scales as 1/λ); across the λ of \
             sec. IV it differs by {spread:.1e}."
        ),
    ))
}

fn poles_row(lam: f64, p: &Pid, g: &Tf) -> Result<Row> {
    let (cl, _) = closed_loop(
        g,
        &Structure::FilteredPid {
            kp: p.kp,
            ki: p.ki,
            kd: p.kd,
            tf: p.tf,
        },
        &ApproxOptions::papers(),
    )?;
    let spread = cl
        .poles()
        .iter()
        .map(|q| (q + 1.0 / lam).norm())
        .fold(0.0, f64::max);
    Ok(Row::judged(
        "001",
        &format!("eqs. 18, 25, λ = {lam}: closed-loop poles"),
        "all at −1/λ (ζ = 1)",
        format!("within {spread:.1e} of {:.1}", -1.0 / lam),
        &Verdict::cancels(spread, 1.0 / lam),
        "Eigenvalues of the closed-loop state matrix (a fourfold pole is resolved only to ~ε^(1/4)).",
    ))
}

fn step_row(lam: f64, p: &Pid, g: &Tf) -> Result<Row> {
    let sig = Signals {
        reference: 1.0,
        disturbance: 0.0,
        disturbance_time: 0.0,
    };
    let t_end = 30.0 * lam;
    let h = lam / 2000.0;
    let overshoot = |s: &Structure| -> Result<f64> {
        let run = simulate(g, s, sig, t_end, h, &ApproxOptions::papers())?;
        Ok(step_info(&run.t, &run.y, 1.0, 0.02)?.overshoot)
    };
    let os13 = overshoot(&Structure::FilteredPid {
        kp: p.kp,
        ki: p.ki,
        kd: p.kd,
        tf: p.tf,
    })?;
    let ospar = overshoot(&Structure::ErrorFeedback {
        c: pid(p)?,
        prefilter: None,
    })?;
    Ok(Row::judged(
        "001",
        &format!("sec. IV, λ = {lam}: nominal reference step"),
        "without overshoot",
        format!("{os13:.3} % (eq. 13 structure); {ospar:.1} % if the same gains act on the error"),
        &Verdict::by_exception(Exception::PrintedAbsence, os13),
        "Eq. 13 gives y/r = (λs/4 + 1)/(λs + 1)⁴, monotone; a parallel PID on the error adds the zeros of \
         k_d s² + k_p s + k_i.",
    ))
}

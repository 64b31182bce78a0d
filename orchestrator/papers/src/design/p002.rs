//! Paper 002: optimal PI (Tables 2–3), Maione FOPI (Table 4), Fig. 4 margins.

use super::judge::literals;
use super::{Printed, Result, Row, Verdict, printed};
use control_math::approx::{ApproxOptions, rationalize};
use control_math::catalog::{Controller, integrator_lag};
use control_math::design::maione::{maione_fopi, maione_fopi_flat};
use control_math::design::optimal_pi::{
    PiConstraints, PiEvaluation, PsoOptions, evaluate_pi, optimal_pi,
};
use control_math::error::Error;
use control_math::margins::{Band, Margins, margins};
use control_math::statespace::Ss;
use control_math::tf::Tf;

/// Table 1 (identified; cited).
pub const TABLE1: [(f64, f64); 2] = [(0.3075, 0.1906), (0.3176, 0.1066)];
/// Table 2 constraints, x and y.
pub const TABLE2: [PiConstraints; 2] = [
    PiConstraints {
        q_max: 1.01,
        ms_min: 1.3,
        ms_max: 1.5,
        mp_min: 1.2,
        mp_max: 1.4,
    },
    PiConstraints {
        q_max: 1.01,
        ms_min: 1.4,
        ms_max: 1.6,
        mp_min: 1.2,
        mp_max: 1.4,
    },
];
/// Table 3: K_p, K_i, Q, Ms, Mp.
pub const TABLE3: [[f64; 5]; 2] = [[25.32, 31.1, 1.0, 1.5, 1.31], [31.45, 28.0, 1.0, 1.6, 1.35]];
/// Table 4: K_p, K_i (α = 0.7).
pub const TABLE4: [[f64; 2]; 2] = [[6.0389, 11.9823], [4.9848, 9.7343]];
/// Table 1 as printed: K_x, T_x, K_y, T_y (the constants above are their values; a test checks
/// each table).
pub const TABLE1_PRINTED: [&str; 4] = ["0.3075", "0.1906", "0.3176", "0.1066"];
/// Table 3 as printed, rows x and y: K_p, K_i, Q, M_s, M_p.
pub const TABLE3_PRINTED: [[&str; 5]; 2] = [
    ["25.32", "31.1", "1", "1.5", "1.31"],
    ["31.45", "28", "1", "1.6", "1.35"],
];
/// Table 4 as printed, rows x and y: K_p, K_i.
pub const TABLE4_PRINTED: [[&str; 2]; 2] = [["6.0389", "11.9823"], ["4.9848", "9.7343"]];

/// The x-axis plant implied by Table 4's x row if it was designed, like the y row, for PM = 43°:
/// Maione's rules fix `a²` from α and PM, so `T_i = (K_p/K_i)^{1/α}` gives `T = T_i/a²` and the
/// K_p formula gives K.
pub fn implied_x_plant() -> control_math::error::Result<(f64, f64)> {
    let unit = maione_fopi(1.0, 1.0, 0.7, 43.0)?; // K = T = 1: a², and K_p·K·T_i
    let [kp, ki] = TABLE4[0];
    let ti = (kp / ki).powf(1.0 / 0.7);
    let t = ti / (unit.a * unit.a);
    let k = unit.kp * unit.ti / (kp * ti);
    Ok((k, t))
}

fn fmt_m(m: &Margins) -> String {
    let gm = if m.gain_margin.is_finite() {
        format!("{:.1} dB", m.gain_margin_db)
    } else {
        "∞".into()
    };
    format!(
        "GM {gm}, PM {:.2}°, DM {:.3} s",
        m.phase_margin_deg, m.delay_margin
    )
}

const AXES: [&str; 2] = ["x", "y"];

/// The Table 1 plant of an axis.
fn table1_plant(i: usize) -> Tf {
    let (k, t) = TABLE1[i];
    integrator_lag(k, t)
}

fn evaluate(g: &Tf, kp: f64, ki: f64, cons: &PiConstraints) -> Result<PiEvaluation> {
    Ok(evaluate_pi(
        g,
        &Ss::from_tf(g)?,
        kp,
        ki,
        cons,
        Band::default(),
    )?)
}

/// Rows of paper 002.
pub fn rows() -> Result<Vec<Row>> {
    let mut r = vec![Row::cited(
        "002",
        "Table 1: K_x, T_x, K_y, T_y",
        &literals(&printed(&TABLE1_PRINTED)?),
        "Least-squares identification from crane measurements; not recomputable from the paper.",
    )];
    for i in 0..2 {
        r.push(table3_figures_row(i)?);
    }
    let pso = PsoOptions::default();
    for i in 0..2 {
        r.push(pso_row(i, &pso)?);
    }
    r.push(pso_implied_row(&pso)?);
    for i in 0..2 {
        r.push(table4_row(i)?);
    }
    let flat = maione_fopi_flat(TABLE1[1].0, TABLE1[1].1, 0.7)?;
    r.push(Row::not_printed(
        "002",
        "Maione FOPI, flat-phase variant (y)",
        "—",
        format!(
            "K_p {:.4}, K_i {:.4}, PM {:.2}°",
            flat.kp, flat.ki, flat.pm_deg
        ),
        "a from dφ/dω = 0 at ω_gc: the largest PM this structure reaches for α = 0.7.",
    ));
    r.extend(fig4_rows()?);
    Ok(r)
}

/// Table 3's Q, Ms, Mp of the printed PI on the Table 1 plant.
fn table3_figures_row(i: usize) -> Result<Row> {
    let p = printed(&TABLE3_PRINTED[i])?;
    let (kp, ki) = (p[0].value(), p[1].value());
    let cons = &TABLE2[i];
    let e = evaluate(&table1_plant(i), kp, ki, cons)?;
    let verdict = Verdict::judge_each([(&p[2], e.q), (&p[3], e.ms), (&p[4], e.mp)]);
    let note = if verdict.holds() {
        "Printed PI on the Table 1 plant.".to_string()
    } else {
        let (kx2, tx2) = implied_x_plant()?;
        let e2 = evaluate(&integrator_lag(kx2, tx2), kp, ki, cons)?;
        let limits = if e.violation > 0.0 {
            format!(
                "On Table 1's {} plant the printed PI violates its own Table 2 limits (Ms ≤ {}, Mp ≤ {}; \
                 violation {:.3}).",
                AXES[i], cons.ms_max, cons.mp_max, e.violation
            )
        } else {
            format!(
                "On Table 1's {} plant the printed PI meets Table 2's limits.",
                AXES[i]
            )
        };
        let again = Verdict::judge_each([(&p[2], e2.q), (&p[3], e2.ms), (&p[4], e2.mp)]);
        let conclusion = if again.holds() {
            format!(
                ": Table 3's {} row was computed with a different model than Table 1's",
                AXES[i]
            )
        } else {
            String::new()
        };
        format!(
            "{limits} On the x plant implied by Table 4 (K = {kx2:.4}, T = {tx2:.4}, see below) it gives \
             Q {:.3}, Ms {:.3}, Mp {:.3}{conclusion}.",
            e2.q, e2.ms, e2.mp
        )
    };
    Ok(Row::judged(
        "002",
        &format!(
            "Table 3 {}: Q, Ms, Mp of K_p {}, K_i {}",
            AXES[i],
            p[0].literal(),
            p[1].literal()
        ),
        &literals(&p[2..]),
        format!("{:.4}, {:.4}, {:.4}", e.q, e.ms, e.mp),
        &verdict,
        &note,
    ))
}

/// The swarm's PI on `g` against the printed one. A swarm whose best particle is infeasible is
/// a finding (no solution to compare), any other failure an error.
fn swarm(
    g: &Tf,
    p: &[Printed],
    cons: &PiConstraints,
    pso: &PsoOptions,
) -> Result<(String, Verdict, Option<PiEvaluation>)> {
    Ok(match optimal_pi(g, cons, pso) {
        Ok(e) => (
            format!(
                "K_p {:.2}, K_i {:.2} (IAE {:.4}, Q {:.3}, Ms {:.3}, Mp {:.3})",
                e.kp, e.ki, e.iae, e.q, e.ms, e.mp
            ),
            Verdict::judge_each([(&p[0], e.kp), (&p[1], e.ki)]),
            Some(e),
        ),
        Err(Error::ConstraintNotMet(m)) => (
            format!("no feasible PI found ({m})"),
            Verdict::any([]),
            None,
        ),
        Err(e) => return Err(e.into()),
    })
}

/// What the swarm's result says about the printed PI, from the two evaluations.
fn optimality(ours: Option<&PiEvaluation>, printed_pi: &PiEvaluation) -> String {
    let theirs = if printed_pi.violation > 0.0 {
        format!(
            "The printed PI has IAE {:.4} and violates the limits (violation {:.4}; Q {:.4}, Ms {:.4}, \
             Mp {:.4}).",
            printed_pi.iae, printed_pi.violation, printed_pi.q, printed_pi.ms, printed_pi.mp
        )
    } else {
        format!(
            "The printed PI has IAE {:.4} and meets the limits.",
            printed_pi.iae
        )
    };
    let verdict = match ours {
        Some(e) if e.iae < printed_pi.iae => {
            " Ours meets every limit with a lower IAE: the printed PI is not the optimum of the stated \
             problem on this plant."
        }
        Some(_) => " Ours does not have a lower IAE than the printed PI.",
        None => " The swarm found no feasible PI.",
    };
    format!("{theirs}{verdict}")
}

fn pso_note(pso: &PsoOptions) -> String {
    format!(
        "PSO ({} particles, {} iterations, seed {}) on the IAE of a unit load step with Table 2's limits.",
        pso.particles, pso.iterations, pso.seed
    )
}

fn pso_row(i: usize, pso: &PsoOptions) -> Result<Row> {
    let p = printed(&TABLE3_PRINTED[i][..2])?;
    let g = table1_plant(i);
    let (ours, verdict, found) = swarm(&g, &p, &TABLE2[i], pso)?;
    let printed_pi = evaluate(&g, p[0].value(), p[1].value(), &TABLE2[i])?;
    let mut note = format!(
        "{} {}",
        pso_note(pso),
        optimality(found.as_ref(), &printed_pi)
    );
    if i == 1 {
        note.push_str(
            " Nor is it optimal for the reference-step IAE: a python-control grid search under the same limits \
             (tests/python/reference/p002_pi_objectives.py) finds 0.236 at K_p 38, K_i 10 against its 0.255. \
             The objective or stopping rule behind Table 3 is therefore not the one stated; not established further.",
        );
    }
    Ok(Row::judged(
        "002",
        &format!(
            "Table 3 {}: optimal PI by PSO on the Table 1 plant",
            AXES[i]
        ),
        &format!("K_p {}, K_i {}", p[0].literal(), p[1].literal()),
        ours,
        &verdict,
        &note,
    ))
}

fn pso_implied_row(pso: &PsoOptions) -> Result<Row> {
    let p = printed(&TABLE3_PRINTED[0][..2])?;
    let (kx2, tx2) = implied_x_plant()?;
    let g = integrator_lag(kx2, tx2);
    let (ours, verdict, found) = swarm(&g, &p, &TABLE2[0], pso)?;
    let printed_pi = evaluate(&g, p[0].value(), p[1].value(), &TABLE2[0])?;
    let even = match &found {
        Some(e) if e.iae < printed_pi.iae => {
            " So even on the plant it was computed with, the printed row is not the optimum of the \
             stated problem."
        }
        _ => "",
    };
    Ok(Row::judged(
        "002",
        "Table 3 x: PSO on the implied x plant",
        &format!("K_p {}, K_i {}", p[0].literal(), p[1].literal()),
        ours,
        &verdict,
        &format!(
            "Same swarm on the implied x plant. {}{even}",
            optimality(found.as_ref(), &printed_pi)
        ),
    ))
}

/// The phase margin Maione's PM formula gives for `a² = T_i/T`.
fn pm_of_a2(a2: f64) -> f64 {
    use std::f64::consts::PI;
    let c = 1.0 + (0.35 * PI).cos();
    let s = (0.35 * PI).sin();
    ((s / c).atan() - a2.recip().atan() + 0.15 * PI).to_degrees()
}

fn table4_row(i: usize) -> Result<Row> {
    let p = printed(&TABLE4_PRINTED[i])?;
    let (k, t) = TABLE1[i];
    let d = maione_fopi(k, t, 0.7, 43.0)?;
    let verdict = Verdict::judge_each([(&p[0], d.kp), (&p[1], d.ki)]);
    let note = if verdict.holds() {
        "Maione's rules with α = 0.7 and PM_α = 43° (the paper does not print PM_α; 43° is the value that \
         reproduces this row, and the FOPI PM of Fig. 4)."
            .to_string()
    } else {
        // T_i alone fixes PM (a² = T_i/T); the K_p formula at that PM must then give the printed K_p.
        let ti = (p[0].value() / p[1].value()).powf(1.0 / 0.7);
        let pm = pm_of_a2(ti / t);
        let kp_at_pm = maione_fopi(k, t, 0.7, pm)?.kp;
        let none = if Verdict::judge(&p[0], kp_at_pm).holds() {
            format!(
                "Its T_i = {ti:.4} means PM {pm:.1}°, at which the K_p formula gives {kp_at_pm:.4}."
            )
        } else {
            format!(
                "No PM_α reproduces this row on Table 1's {} plant: its T_i = {ti:.4} would mean PM {pm:.1}°, \
                 for which the K_p formula gives {kp_at_pm:.4}.",
                AXES[i]
            )
        };
        let (kx2, tx2) = implied_x_plant()?;
        format!("{none} With PM 43° the row implies K = {kx2:.4}, T = {tx2:.4}.")
    };
    Ok(Row::judged(
        "002",
        &format!("Table 4 {}: K_p, K_i (α = 0.7)", AXES[i]),
        &literals(&p),
        format!(
            "{:.4}, {:.4} (T_i {:.4}, ω_gc {:.4})",
            d.kp, d.ki, d.ti, d.wgc
        ),
        &verdict,
        &note,
    ))
}

fn fig4_rows() -> Result<Vec<Row>> {
    let band = Band::default();
    let ora = ApproxOptions::papers();
    let fopi = Controller::Fopi {
        kp: TABLE4[0][0],
        ki: TABLE4[0][1],
        alpha: 0.7,
    }
    .tf()?;
    let fopi_ora = rationalize(&fopi, &ora)?;
    let pi = Controller::Pi {
        kp: TABLE3[0][0],
        ki: TABLE3[0][1],
    }
    .tf()?;
    let (kx2, tx2) = implied_x_plant()?;
    let (gx, gi) = (table1_plant(0), integrator_lag(kx2, tx2));
    let mf = |c: &Tf, g: &Tf| margins(&c.clone().series(g.clone()), band);
    let (f_x, f_i, f_ex, f_ex1) = (
        mf(&fopi_ora, &gx)?,
        mf(&fopi_ora, &gi)?,
        mf(&fopi, &gi)?,
        mf(&fopi, &gx)?,
    );
    // Fig. 4's caption: "FOPI: gain margin is 73.3(dB), phase margin is 43°, delay margin is
    // 0.282(s); Optimal PI: phase margin is 46.6 °, delay margin is 0.138(s)."
    let p = printed(&["43", "0.282", "73.3", "46.6", "0.138"])?;
    let pm_dm = |m: &Margins, pm: &Printed, dm: &Printed| {
        Verdict::judge_each([(pm, m.phase_margin_deg), (dm, m.delay_margin)])
    };
    let fopi_v = pm_dm(&f_ex, &p[0], &p[1]);
    let fopi_note = format!(
        "{} The N = 4 approximation moves the PM by {:.1}° (its phase error at ω_gc).",
        if fopi_v.holds() {
            "PM and DM of Fig. 4 are those of the exact fractional loop on the implied x plant."
        } else {
            "The exact fractional loop on the implied x plant does not give Fig. 4's PM and DM."
        },
        f_i.phase_margin_deg - f_ex.phase_margin_deg
    );
    let gm_v = Verdict::judge(&p[2], f_ex.gain_margin_db);
    let pc = f_ex.phase_crossover.unwrap_or(f64::NAN);
    let gm_note = format!(
        "{}The exact loop's phase crosses −180° only at {pc:.0} rad/s, where the fractional integral's lag \
         (∝ ω^-0.7) overtakes the plant's phase lead above −180° (∝ 1/ω); the N = 4 approximation, flat above \
         100 rad/s, {}. The value depends on behaviour far outside the design band; 73.3 dB matches none of \
         the hypotheses tried in tests/python/reference/p002_fopi_gain_margin.py: either Table 4 row on the \
         Table 1 x, y or implied x plant, exact (46.2–77.5 dB), or Oustaloup eq. 6 and the 2N+1-pole variant \
         with N = 4–6 on bands from [0.1, 100] to [1e-3, 1e3] (no crossing, or 85–91 dB).",
        if gm_v.holds() {
            ""
        } else {
            "Not reproduced and cause not established. "
        },
        if f_i.gain_margin.is_finite() {
            "crosses too"
        } else {
            "never crosses"
        }
    );
    let (p_x, p_i) = (mf(&pi, &gx)?, mf(&pi, &gi)?);
    let pi_v = pm_dm(&p_i, &p[3], &p[4]);
    let pi_on_table1 = pm_dm(&p_x, &p[3], &p[4]).holds();
    let pi_note = match (pi_v.holds(), pi_on_table1) {
        (true, false) => {
            "Fig. 4 is consistent with the implied x plant, not with Table 1's x entry."
        }
        (true, true) => "Fig. 4 is consistent with both x plants.",
        (false, true) => {
            "Fig. 4 is consistent with Table 1's x entry, not with the implied x plant."
        }
        (false, false) => "Fig. 4 is consistent with neither x plant.",
    };
    Ok(vec![
        Row::judged(
            "002",
            "Fig. 4 FOPI (Table 4 x): PM (°), DM (s)",
            &format!("{}, {}", p[0].literal(), p[1].literal()),
            format!(
                "exact FOPI, implied x plant: {}; exact, Table 1 x plant: {}; Oustaloup N = 4, implied plant: {}; \
                 N = 4, Table 1 plant: {}",
                fmt_m(&f_ex),
                fmt_m(&f_ex1),
                fmt_m(&f_i),
                fmt_m(&f_x)
            ),
            &fopi_v,
            &fopi_note,
        ),
        Row::judged(
            "002",
            "Fig. 4 FOPI: gain margin (dB)",
            p[2].literal(),
            format!(
                "{:.2} dB at {pc:.1} rad/s (exact loop); {} with the N = 4 approximation",
                f_ex.gain_margin_db,
                if f_i.gain_margin.is_finite() {
                    format!("{:.2} dB", f_i.gain_margin_db)
                } else {
                    "∞".into()
                }
            ),
            &gm_v,
            &gm_note,
        ),
        Row::judged(
            "002",
            "Fig. 4 optimal PI (Table 3 x): PM (°), DM (s)",
            &format!("{}, {}", p[3].literal(), p[4].literal()),
            format!(
                "implied x plant: {}; Table 1 x plant: {}",
                fmt_m(&p_i),
                fmt_m(&p_x)
            ),
            &pi_v,
            pi_note,
        ),
    ])
}

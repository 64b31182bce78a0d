//! Paper 002: optimal PI (Tables 2–3), Maione FOPI (Table 4), Fig. 4 margins.

use super::{Row, Status, rounds_to, row, st};
use control_math::approx::{ApproxOptions, rationalize};
use control_math::catalog::{Controller, integrator_lag};
use control_math::design::maione::{maione_fopi, maione_fopi_flat};
use control_math::design::optimal_pi::{PiConstraints, PsoOptions, evaluate_pi, optimal_pi};
use control_math::error::{Error, Result};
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

/// The x-axis plant implied by Table 4's x row if it was designed, like the y row, for PM = 43°:
/// Maione's rules fix `a²` from α and PM, so `T_i = (K_p/K_i)^{1/α}` gives `T = T_i/a²` and the
/// K_p formula gives K.
pub fn implied_x_plant() -> Result<(f64, f64)> {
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

/// Rows of paper 002.
pub fn rows() -> Result<Vec<Row>> {
    let mut r = Vec::new();
    let band = Band::default();
    r.push(row(
        "002",
        "Table 1: K_x, T_x, K_y, T_y",
        "0.3075, 0.1906, 0.3176, 0.1066",
        "cited".into(),
        Status::Cited,
        "Least-squares identification from crane measurements; not recomputable from the paper.",
    ));
    let axes = ["x", "y"];
    let (kx2, tx2) = implied_x_plant()?;
    for (i, ax) in axes.iter().enumerate() {
        let (k, t) = TABLE1[i];
        let g = integrator_lag(k, t);
        let gs = Ss::from_tf(&g)?;
        let [kp, ki, q, msp, mpp] = TABLE3[i];
        let e = evaluate_pi(&g, &gs, kp, ki, &TABLE2[i], band)?;
        let ok = rounds_to(e.q, q, 2) && rounds_to(e.ms, msp, 1) && rounds_to(e.mp, mpp, 2);
        let note = if ok {
            "Printed PI on the Table 1 plant; agrees at the printed precision.".to_string()
        } else {
            let g2 = integrator_lag(kx2, tx2);
            let e2 = evaluate_pi(&g2, &Ss::from_tf(&g2)?, kp, ki, &TABLE2[i], band)?;
            format!(
                "On Table 1's x plant the printed PI violates its own Table 2 limits (Ms ≤ 1.5, Mp ≤ 1.4). \
                     On the x plant implied by Table 4 (K = {kx2:.4}, T = {tx2:.4}, see below) it gives \
                     Q {:.3}, Ms {:.3}, Mp {:.3}: Table 3's x row was computed with a different x-axis model than Table 1's.",
                e2.q, e2.ms, e2.mp
            )
        };
        r.push(row(
            "002",
            &format!("Table 3 {ax}: Q, Ms, Mp of K_p {kp}, K_i {ki}"),
            &format!("{q}, {msp}, {mpp}"),
            format!("{:.4}, {:.4}, {:.4}", e.q, e.ms, e.mp),
            st(ok),
            &note,
        ));
    }
    // PSO
    let pso = PsoOptions::default();
    for (i, ax) in axes.iter().enumerate() {
        let (k, t) = TABLE1[i];
        let g = integrator_lag(k, t);
        let [kp, ki, ..] = TABLE3[i];
        let res = optimal_pi(&g, &TABLE2[i], &pso);
        let (ours, ok, note) = match &res {
            Ok(e) => (
                format!("K_p {:.2}, K_i {:.2} (IAE {:.4}, Q {:.3}, Ms {:.3}, Mp {:.3})", e.kp, e.ki, e.iae, e.q, e.ms, e.mp),
                (e.kp - kp).abs() / kp < 0.05 && (e.ki - ki).abs() / ki < 0.05,
                "PSO (30 particles, 150 iterations, seed 1) on the IAE of a unit load step with Table 2's limits. \
                 Where ours differs, compare the IAEs: a lower IAE with all limits met means the printed PI is not \
                 the optimum of the stated problem (it was presumably stopped early or solved another objective)."
                    .to_string(),
            ),
            Err(e) => (format!("{e}"), false, "Swarm found no feasible PI.".to_string()),
        };
        let note = if !ok && i == 0 {
            format!(
                "{note} The printed x row is not optimal (not even feasible) for Table 1's x plant, see above."
            )
        } else {
            note
        };
        let printed_iae = evaluate_pi(&g, &Ss::from_tf(&g)?, kp, ki, &TABLE2[i], band)?;
        let mut note = format!(
            "{note} The printed PI's IAE on this plant is {:.4} (violation {:.3}).",
            printed_iae.iae, printed_iae.violation
        );
        if i == 1 {
            note.push_str(
                " Nor is it optimal for the reference-step IAE: a python-control grid search under the same limits \
                 (tests/python/reference/p002_pi_objectives.py) finds 0.236 at K_p 38, K_i 10 against its 0.255. \
                 The objective or stopping rule behind Table 3 is therefore not the one stated; not established further.",
            );
        }
        r.push(row(
            "002",
            &format!("Table 3 {ax}: optimal PI by PSO on the Table 1 plant"),
            &format!("K_p {kp}, K_i {ki}"),
            ours,
            st(ok),
            &note,
        ));
    }
    let g2 = integrator_lag(kx2, tx2);
    let printed_on_implied = evaluate_pi(
        &g2,
        &Ss::from_tf(&g2)?,
        TABLE3[0][0],
        TABLE3[0][1],
        &TABLE2[0],
        band,
    )?;
    let implied_note = format!(
        "Same swarm on the implied x plant. The printed PI there has IAE {:.4} with violation {:.4} (Ms {:.4} just \
         above 1.5): a lower-IAE feasible PI exists, so the printed row is not the optimum of the stated \
         problem even on the plant it was computed with.",
        printed_on_implied.iae, printed_on_implied.violation, printed_on_implied.ms
    );
    if let Ok(e) = optimal_pi(&g2, &TABLE2[0], &pso) {
        r.push(row(
            "002",
            "Table 3 x: PSO on the implied x plant",
            "K_p 25.32, K_i 31.1",
            format!(
                "K_p {:.2}, K_i {:.2} (Q {:.3}, Ms {:.3}, Mp {:.3})",
                e.kp, e.ki, e.q, e.ms, e.mp
            ),
            st((e.kp - 25.32).abs() / 25.32 < 0.05 && (e.ki - 31.1).abs() / 31.1 < 0.05),
            &implied_note,
        ));
    }
    // Table 4
    for (i, ax) in axes.iter().enumerate() {
        let (k, t) = TABLE1[i];
        let d = maione_fopi(k, t, 0.7, 43.0)?;
        let [kp, ki] = TABLE4[i];
        let ok = rounds_to(d.kp, kp, 3) && rounds_to(d.ki, ki, 3);
        let note = if ok {
            "Maione's rules with α = 0.7 and PM_α = 43° (the paper does not print PM_α; 43° is the value that \
             reproduces this row, and the FOPI PM of Fig. 4)."
                .to_string()
        } else {
            let ti = (kp / ki).powf(1.0 / 0.7);
            let a2 = ti / t;
            let pm = ((1.0 + (0.35 * std::f64::consts::PI).cos()).recip()
                * (0.35 * std::f64::consts::PI).sin())
            .atan()
                - a2.recip().atan()
                + 0.15 * std::f64::consts::PI;
            format!(
                "No PM_α reproduces this row on Table 1's x plant: its T_i = {ti:.4} would mean PM {:.1}°, for which \
                     the K_p formula gives {:.4}. With PM 43° the row implies K = {kx2:.4}, T = {tx2:.4}.",
                pm.to_degrees(),
                maione_fopi(k, t, 0.7, pm.to_degrees()).map_or(f64::NAN, |m| m.kp)
            )
        };
        r.push(row(
            "002",
            &format!("Table 4 {ax}: K_p, K_i (α = 0.7)"),
            &format!("{kp}, {ki}"),
            format!(
                "{:.4}, {:.4} (T_i {:.4}, ω_gc {:.4})",
                d.kp, d.ki, d.ti, d.wgc
            ),
            st(ok),
            &note,
        ));
    }
    let flat = maione_fopi_flat(TABLE1[1].0, TABLE1[1].1, 0.7)?;
    r.push(row(
        "002",
        "Maione FOPI, flat-phase variant (y)",
        "—",
        format!(
            "K_p {:.4}, K_i {:.4}, PM {:.2}°",
            flat.kp, flat.ki, flat.pm_deg
        ),
        Status::NotPrinted,
        "a from dφ/dω = 0 at ω_gc: the largest PM this structure reaches for α = 0.7.",
    ));
    // Fig. 4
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
    let (gx, gi) = (
        integrator_lag(TABLE1[0].0, TABLE1[0].1),
        integrator_lag(kx2, tx2),
    );
    let mf = |c: &Tf, g: &Tf| margins(&c.clone().series(g.clone()), band);
    let (f_x, f_i, f_ex, f_ex1) = (
        mf(&fopi_ora, &gx)?,
        mf(&fopi_ora, &gi)?,
        mf(&fopi, &gi)?,
        mf(&fopi, &gx)?,
    );
    let ok = rounds_to(f_ex.phase_margin_deg, 43.0, 0) && rounds_to(f_ex.delay_margin, 0.282, 3);
    r.push(row("002", "Fig. 4 FOPI (Table 4 x): PM, DM", "43°, 0.282 s",
        format!("exact FOPI, implied x plant: {}; exact, Table 1 x plant: {}; Oustaloup N = 4, implied plant: {}; \
                 N = 4, Table 1 plant: {}", fmt_m(&f_ex), fmt_m(&f_ex1), fmt_m(&f_i), fmt_m(&f_x)),
        st(ok), "PM and DM of Fig. 4 are those of the exact fractional loop on the implied x plant. The N = 4 \
         approximation moves the PM by 1.4° (its phase error at ω_gc)."));
    let ok = rounds_to(f_ex.gain_margin_db, 73.3, 1);
    r.push(row("002", "Fig. 4 FOPI: gain margin", "73.3 dB", format!("{:.2} dB at {:.1} rad/s (exact loop); ∞ with the N = 4 \
        approximation", f_ex.gain_margin_db, f_ex.phase_crossover.unwrap_or(f64::NAN)), st(ok),
        "Not reproduced and cause not established. The exact loop's phase crosses −180° only at ≈ 300 rad/s, where \
         the fractional integral's lag (∝ ω^-0.7) overtakes the plant's phase lead above −180° (∝ 1/ω); the N = 4 \
         approximation, flat above 100 rad/s, never crosses. The value depends on behaviour far outside the design band; \
         73.3 dB matches none of the hypotheses tried in tests/python/reference/p002_fopi_gain_margin.py: \
         either Table 4 row on the Table 1 x, y or implied x plant, exact (46.2–77.5 dB), or Oustaloup eq. 6 and the \
         2N+1-pole variant with N = 4–6 on bands from [0.1, 100] to [1e-3, 1e3] (no crossing, or 85–91 dB)."));
    let (p_x, p_i) = (mf(&pi, &gx)?, mf(&pi, &gi)?);
    let ok = rounds_to(p_i.phase_margin_deg, 46.6, 1) && rounds_to(p_i.delay_margin, 0.138, 3);
    r.push(row(
        "002",
        "Fig. 4 optimal PI (Table 3 x): PM, DM",
        "46.6°, 0.138 s",
        format!(
            "implied x plant: {}; Table 1 x plant: {}",
            fmt_m(&p_i),
            fmt_m(&p_x)
        ),
        st(ok),
        "Fig. 4 is consistent with the implied x plant, not with Table 1's x entry.",
    ));
    let _ = Error::Numerical(String::new());
    Ok(r)
}

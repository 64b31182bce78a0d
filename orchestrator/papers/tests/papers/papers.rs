//! The recomputed paper figures that must hold (or must not): guards the reproduction report
//! against silent regressions. Every outcome asserted here is computed by the rule of
//! `design::judge`; a change of model or rule that turns one fails the test. Paper 002's rows
//! run three full swarms and are exercised by `cosim reproduce --design` instead.

#![allow(clippy::unwrap_used)] // helpers outside #[test] fns panic on failure, as a test should

use control_math::design::fo_lag::SoSpec;
use control_math::design::pd::pd_design;
use cosim_papers::design::p003::{FlatEq, PhaseEq, Reading, pd_equations};
use cosim_papers::design::{Outcome, Row, p000, p001, p003};

fn row<'a>(rows: &'a [Row], item: &str) -> &'a Row {
    rows.iter()
        .find(|r| r.item.starts_with(item))
        .unwrap_or_else(|| panic!("no row {item}"))
}

fn outcome(rows: &[Row], item: &str) -> Outcome {
    row(rows, item).status.outcome()
}

#[test]
fn paper_000_eq16_is_reproduced_and_problem_12_has_no_minimiser() {
    let r = p000::rows().unwrap();
    for item in [
        "eq. 13: K",
        "eq. 13: T",
        "eq. 12: |L(jω_gc)|",
        "eq. 12: phase margin",
        "eq. 12: μ₁",
        "eq. 16: zeros",
        "sec. 4: reference overshoot",
        "sec. 4: overshoot with F(s)",
    ] {
        assert_eq!(
            outcome(&r, item),
            Outcome::Match,
            "{item}: {:?}",
            row(&r, item)
        );
    }
    for item in ["problem (12)", "eq. 14 at the printed b"] {
        assert_eq!(
            outcome(&r, item),
            Outcome::Mismatch,
            "{item}: {:?}",
            row(&r, item)
        );
    }
    // The minimiser row is a finding, b → ∞ against the printed b, not a failed computation.
    let m = row(&r, "problem (12)");
    assert!(m.ours.starts_with("no finite minimiser"), "{m:?}");
    assert!(m.note.contains("21.7816 ± 5e-5 excludes ∞"), "{m:?}");
}

/// A failing optimizer is an error of the report, not a row that says *mismatch*.
#[test]
fn paper_000_optimizer_errors_propagate() {
    let bad = SoSpec {
        pm_deg: 200.0,
        ..p000::spec()
    };
    assert!(p000::minimiser_row(&p000::plant(), &bad).is_err());
    // With a bound the minimiser exists, and is compared with the printed point.
    let bounded = SoSpec {
        b_max: Some(p000::B),
        ..p000::spec()
    };
    let r = p000::minimiser_row(&p000::plant(), &bounded).unwrap();
    assert!(r.ours.starts_with("K_c 6.6567"), "{r:?}");
    assert_eq!(r.status.outcome(), Outcome::Mismatch, "{r:?}");
}

#[test]
fn paper_001_figures_all_hold() {
    let r = p001::rows().unwrap();
    assert_eq!(r.len(), 10);
    for x in r
        .iter()
        .filter(|x| x.status.outcome() != Outcome::NotPrinted)
    {
        assert_eq!(x.status.outcome(), Outcome::Match, "{x:?}");
    }
}

#[test]
fn paper_003_figures() {
    let r = p003::rows().unwrap();
    assert_eq!(outcome(&r, "eq. 16 FO-PD with θ = 65°"), Outcome::Match);
    assert_eq!(outcome(&r, "eq. 16 PD with θ = 65°"), Outcome::Match);
    assert_eq!(outcome(&r, "eq. 16 FO-PD from eqs. 8–9"), Outcome::Mismatch);
    assert_eq!(
        outcome(&r, "eq. 16 PD from the corrected"),
        Outcome::Mismatch
    );
    // The printed equations, solved: no real solution at all.
    let lit = row(&r, "eqs. 12 and 14 as printed");
    assert_eq!(lit.status.outcome(), Outcome::Mismatch, "{lit:?}");
    assert_eq!(lit.ours, "no real solution");
    for item in [
        "eq. 12 as printed (+z) with eq. 13",
        "eq. 12 corrected (−z) with eq. 14 as printed",
    ] {
        assert_eq!(outcome(&r, item), Outcome::Mismatch, "{:?}", row(&r, item));
    }
}

/// `pd_equations` against `pd_design` (bracketing on another parametrisation), and every
/// solution of every pair against the equations as the paper writes them in T_d, T_N.
#[test]
fn paper_003_pd_equations_solve_what_they_say() {
    let g = p003::plant().unwrap();
    let exact = Reading::exact(&g, 250.0, 65.0);
    let sols = pd_equations(PhaseEq::Corrected12, FlatEq::Eq13, &exact).unwrap();
    for d in pd_design(&g, 250.0, 65.0).unwrap() {
        assert!(
            sols.iter().any(|s| ((s.tn - d.tn) / d.tn).abs() < 1e-8
                && ((s.td - d.td) / d.td).abs() < 1e-8
                && ((s.kp - d.kp) / d.kp).abs() < 1e-8),
            "{d:?} not among {sols:?}"
        );
    }
    let w = exact.w;
    let z = exact.theta.tan();
    let x = exact.x;
    let mut seen = 0;
    for phase in [PhaseEq::Printed12, PhaseEq::Corrected12] {
        for flat in [FlatEq::Printed14, FlatEq::Eq13] {
            for s in pd_equations(phase, flat, &exact).unwrap() {
                seen += 1;
                let (td, tn) = (s.td, s.tn);
                let sign = if phase == PhaseEq::Printed12 {
                    1.0
                } else {
                    -1.0
                };
                let e12 = td * (w - z * tn * w * w) - tn * w + sign * z;
                let e_flat = match flat {
                    FlatEq::Printed14 => {
                        td * td * tn * w * w - td * (1.0 + tn * tn * w * w) + tn + x
                    }
                    FlatEq::Eq13 => td / (1.0 + td * td * w * w) - tn / (1.0 + tn * tn * w * w) - x,
                };
                assert!(
                    e12.abs() < 1e-9,
                    "{phase:?} {flat:?} eq. 12 residual {e12:e}"
                );
                assert!(
                    e_flat.abs() < 1e-12,
                    "{phase:?} {flat:?} residual {e_flat:e}"
                );
                let mag = s.kp * ((td * td * w * w + 1.0) / (tn * tn * w * w + 1.0)).sqrt();
                assert!(
                    (mag * exact.mag - 1.0).abs() < 1e-12,
                    "magnitude condition {s:?}"
                );
            }
        }
    }
    assert!(seen >= 4, "only {seen} solutions over the four pairs");
}

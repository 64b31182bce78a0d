//! The recomputed paper figures that must hold (or must not): guards the reproduction report
//! against silent regressions. Paper 002's rows run three full swarms and are exercised by
//! `cosim reproduce --design` instead.

#![allow(clippy::unwrap_used)] // helpers outside #[test] fns panic on failure, as a test should

use cosim_papers::design::{Row, Status, p000, p001, p003};

fn status(rows: &[Row], item: &str) -> Status {
    rows.iter()
        .find(|r| r.item.starts_with(item))
        .map(|r| r.status)
        .unwrap_or_else(|| panic!("no row {item}"))
}

#[test]
fn paper_000_eq16_is_reproduced_and_problem_12_has_no_minimiser() {
    let r = p000::rows().unwrap();
    assert_eq!(status(&r, "eq. 13: K"), Status::Match);
    assert_eq!(status(&r, "eq. 13: T"), Status::Match);
    assert_eq!(status(&r, "eq. 16: zeros"), Status::Match);
    assert_eq!(status(&r, "problem (12)"), Status::Mismatch);
    assert_eq!(status(&r, "sec. 4: reference overshoot"), Status::Match);
}

#[test]
fn paper_001_and_003_figures() {
    let r = p001::rows().unwrap();
    assert!(
        r.iter()
            .filter(|x| x.status != Status::NotPrinted)
            .all(|x| x.status == Status::Match)
    );
    let r = p003::rows().unwrap();
    assert_eq!(status(&r, "eq. 16 FO-PD with θ = 65°"), Status::Match);
    assert_eq!(status(&r, "eq. 16 PD with θ = 65°"), Status::Match);
    assert_eq!(status(&r, "eqs. 12 and 14 as printed"), Status::Mismatch);
}

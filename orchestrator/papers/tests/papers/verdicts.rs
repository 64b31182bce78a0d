//! The one tolerance rule of `design::judge`, and the guarantee that every row's status comes
//! out of it: no paper module writes a status down.

#![allow(clippy::unwrap_used)]

use cosim_papers::design::judge::{CANCEL_FRACTION, RULE};
use cosim_papers::design::{Exception, Printed, Verdict, p000, p002};
use std::path::Path;

fn half(lit: &'static str) -> f64 {
    Printed::new(lit).unwrap().half_unit()
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-12 * b.abs()
}

#[test]
fn a_literal_carries_half_a_unit_of_its_last_digit() {
    for (lit, h) in [
        ("22.515", 5e-4),
        ("0.0056409", 5e-8),
        ("8.7029e-4", 5e-9),
        ("1.5", 0.05),
        ("1", 0.5),
        ("250", 0.5),
        ("0", 0.5),
        ("-179.5", 0.05),
    ] {
        assert!(close(half(lit), h), "{lit}: {} against {h}", half(lit));
    }
    for bad in ["", "1.2.3", "1,5", "8.7029·10^-4", "45°", "e5", "1e", "."] {
        assert!(Printed::new(bad).is_err(), "{bad:?} parsed");
    }
}

#[test]
fn rule_1_matches_within_the_printed_precision_only() {
    let p = Printed::new("22.515").unwrap();
    assert!(Verdict::judge(&p, 22.5147).holds());
    assert!(Verdict::judge(&p, 22.5155).holds()); // exactly half a unit: inclusive
    assert!(!Verdict::judge(&p, 22.5156).holds());
    assert!(!Verdict::judge(&p, f64::INFINITY).holds());
    assert!(!Verdict::judge(&p, f64::NAN).holds());
    // An integer is read to its units digit; the looser reading is named where it would match.
    let spec = Printed::new("250").unwrap();
    let v = Verdict::judge(&spec, 250.69);
    assert!(!v.holds());
    assert!(v.remarks()[0].contains("250 ± 5) it would match"), "{v:?}");
    let v = Verdict::judge(&spec, 256.0);
    assert!(
        !v.holds() && !v.remarks()[0].contains("would match"),
        "{v:?}"
    );
}

#[test]
fn rule_2_and_3_and_the_exception() {
    assert!(Verdict::cancels(-0.049, 1.0).holds());
    assert!(Verdict::cancels(0.05, -1.0).holds());
    assert!(!Verdict::cancels(0.051, 1.0).holds());
    assert!(Verdict::cancels(0.0, 1.0).remarks()[0].contains("0.00 %"));
    let (a, b) = (Printed::new("1.5").unwrap(), Printed::new("3").unwrap());
    assert!(Verdict::judge_each([(&a, 1.52), (&b, 3.4)]).holds());
    assert!(!Verdict::judge_each([(&a, 1.52), (&b, 3.6)]).holds());
    assert!(!Verdict::any([]).holds(), "no solution cannot match");
    assert!(Verdict::any([Verdict::judge(&a, 9.0), Verdict::judge(&a, 1.5)]).holds());
    assert!(Verdict::by_exception(Exception::PrintedAbsence, 0.49).holds());
    assert!(!Verdict::by_exception(Exception::PrintedAbsence, 0.5).holds());
}

/// The report's statement names the fraction the code applies, and the exceptions' reasons
/// say the bound they apply.
#[test]
fn the_stated_rule_is_the_applied_rule() {
    assert!(
        RULE.contains(&format!("at most {} %", 100.0 * CANCEL_FRACTION)),
        "{RULE}"
    );
    assert!(Exception::PrintedAbsence.reason().contains("below 0.5 %"));
}

/// The papers' numeric constants, used by the co-simulations, are the printed literals.
#[test]
fn the_constants_are_the_printed_literals() {
    let v = |l: &'static str| Printed::new(l).unwrap().value();
    assert_eq!(
        p000::EQ14_PRINTED.map(v),
        [p000::KC, p000::A, p000::B, p000::ALPHA]
    );
    let (z, p, k) = p000::EQ16;
    let eq16: Vec<f64> = z.iter().chain(&p).copied().chain([k]).collect();
    assert_eq!(p000::EQ16_PRINTED.map(v).to_vec(), eq16);
    let t1: Vec<f64> = p002::TABLE1.iter().flat_map(|&(k, t)| [k, t]).collect();
    assert_eq!(p002::TABLE1_PRINTED.map(v).to_vec(), t1);
    for i in 0..2 {
        assert_eq!(p002::TABLE3_PRINTED[i].map(v), p002::TABLE3[i]);
        assert_eq!(p002::TABLE4_PRINTED[i].map(v), p002::TABLE4[i]);
    }
}

/// No row's status is a literal: outside `judge.rs` the design sources never name an outcome
/// and the paper modules never build a status or a row by hand (the type already forbids
/// `Status(Outcome::Match)` there; this also catches a route around it).
#[test]
fn no_status_is_written_by_hand() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("src/design");
    let mut scanned = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        if !name.ends_with(".rs") {
            continue;
        }
        let src = std::fs::read_to_string(&path).unwrap();
        let forbidden: &[&str] = match name.as_str() {
            // The scan must see the tokens where they are allowed, or it proves nothing.
            "judge.rs" => {
                assert!(src.contains("Outcome::Match") && src.contains("Status(Outcome::"));
                continue;
            }
            "mod.rs" => &["Outcome::", "Status("],
            _ => &["Outcome::", "Status::", "Status(", "Row {", "status:"],
        };
        for token in forbidden {
            // `-> Row {` opens a function that returns a row; any other `Row {` builds one.
            let found = src
                .match_indices(token)
                .any(|(i, _)| !src[..i].ends_with("-> "));
            assert!(
                !found,
                "src/design/{name} contains {token:?}: a row's status must come from \
                 design::judge (Row::judged with a Verdict, Row::cited, Row::not_printed)"
            );
        }
        scanned += 1;
    }
    assert!(scanned >= 5, "scanned {scanned} design modules");
}

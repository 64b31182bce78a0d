//! Design solvers: each meets its own specification (checked through the independent margin
//! code), and each fails with the right error where there is no answer.

#![allow(clippy::unwrap_used)] // helpers outside #[test] fns panic on failure, as a test should

use control_math::catalog::{Controller, integrator_lag};
use control_math::design::fo_lag::{SoSpec, symmetrical_optimum};
use control_math::design::fopd::fopd_design;
use control_math::design::lambda::lambda_tuning;
use control_math::design::maione::maione_fopi;
use control_math::design::optimal_pi::{PiConstraints, PsoOptions, optimal_pi};
use control_math::design::pd::pd_design;
use control_math::margins::{Band, margins};
use control_math::tf::phase_derivatives;
use control_math::{Error, Tf};

fn beam() -> Tf {
    Tf::rational(&[1.245], &[1.0, 1.14, 9025.0]).unwrap()
}

fn check_spec(c: &Controller, g: &Tf, w: f64, pm: f64) {
    let l = c.tf().unwrap().series(g.clone());
    let m = margins(
        &l,
        Band {
            lo: w * 1e-3,
            hi: w * 1e3,
            per_decade: 200,
        },
    )
    .unwrap();
    assert!((m.gain_crossover.unwrap() - w).abs() < 1e-8 * w, "{m:?}");
    assert!((m.phase_margin_deg - pm).abs() < 1e-8);
    assert!(phase_derivatives(&l, w)[1].abs() < 1e-12);
}

#[test]
fn fopd_and_pd_meet_crossover_margin_and_flatness() {
    let f = fopd_design(&beam(), 250.0, 65.0).unwrap()[0];
    check_spec(
        &Controller::Fopd {
            kp: f.kp,
            kd: f.kd,
            mu: f.mu,
        },
        &beam(),
        250.0,
        65.0,
    );
    let p = pd_design(&beam(), 250.0, 65.0).unwrap()[0];
    check_spec(
        &Controller::Pd {
            kp: p.kp,
            td: p.td,
            tn: p.tn,
        },
        &beam(),
        250.0,
        65.0,
    );
}

#[test]
fn fopd_and_pd_fail_without_solution() {
    // below resonance (plant phase ≈ 0) a 65° margin needs lag, which a PD^μ cannot give
    assert!(matches!(
        fopd_design(&beam(), 10.0, 65.0),
        Err(Error::NoSolution(_))
    ));
    // a first-order PD adds < 90°
    assert!(matches!(
        pd_design(&beam(), 250.0, 100.0),
        Err(Error::NoSolution(_))
    ));
    // below resonance the beam needs lag, not lead
    assert!(matches!(
        pd_design(&beam(), 10.0, 5.0),
        Err(Error::NoSolution(_))
    ));
}

#[test]
fn symmetrical_optimum_has_no_finite_minimiser_and_meets_constraints_on_a_bound() {
    let g = integrator_lag(22.515, 0.0056409);
    let spec = SoSpec {
        wgc: 10.0,
        pm_deg: 45.0,
        b_max: None,
    };
    assert!(matches!(
        symmetrical_optimum(&g, &spec),
        Err(Error::NoFiniteMinimum(_))
    ));
    let d = symmetrical_optimum(
        &g,
        &SoSpec {
            b_max: Some(21.7816),
            ..spec
        },
    )
    .unwrap();
    assert!(d.at_bound);
    let c = Controller::FoLag {
        kc: d.lag.kc,
        a: d.lag.a,
        b: d.lag.b,
        alpha: d.lag.alpha,
    };
    let l = c.tf().unwrap().series(g.clone());
    assert!((l.freq(10.0).norm() - 1.0).abs() < 1e-12);
    assert!((180.0 + l.freq(10.0).arg().to_degrees() - 45.0).abs() < 1e-9);
    assert!(phase_derivatives(&l, 10.0)[1].abs() < 1e-12);
    // needs lead: a lag cannot help
    assert!(matches!(
        symmetrical_optimum(
            &g,
            &SoSpec {
                pm_deg: 100.0,
                ..spec
            }
        ),
        Err(Error::NoSolution(_))
    ));
}

#[test]
fn lambda_and_maione_validate_and_fail() {
    assert!(lambda_tuning(-1.0).is_err() && lambda_tuning(f64::NAN).is_err());
    let d = maione_fopi(0.3176, 0.1066, 0.7, 43.0).unwrap();
    let c = Controller::Fopi {
        kp: d.kp,
        ki: d.ki,
        alpha: 0.7,
    };
    check_pm(&c, &integrator_lag(0.3176, 0.1066), d.wgc, 43.0);
    // PM beyond what α = 0.7 reaches (the formula's a² turns negative)
    assert!(matches!(
        maione_fopi(0.3176, 0.1066, 0.7, 80.0),
        Err(Error::NoSolution(_))
    ));
    assert!(maione_fopi(0.3176, 0.1066, 1.2, 43.0).is_err());
}

fn check_pm(c: &Controller, g: &Tf, w: f64, pm: f64) {
    let m = margins(&c.tf().unwrap().series(g.clone()), Band::default()).unwrap();
    assert!((m.gain_crossover.unwrap() - w).abs() < 1e-9 * w);
    assert!((m.phase_margin_deg - pm).abs() < 1e-9);
}

#[test]
fn optimal_pi_is_reproducible_and_reports_infeasibility() {
    let g = integrator_lag(0.3176, 0.1066);
    let cons = PiConstraints {
        q_max: 1.01,
        ms_min: 1.4,
        ms_max: 1.6,
        mp_min: 1.2,
        mp_max: 1.4,
    };
    let o = PsoOptions {
        particles: 8,
        iterations: 12,
        ..PsoOptions::default()
    };
    let a = optimal_pi(&g, &cons, &o).unwrap();
    let b = optimal_pi(&g, &cons, &o).unwrap();
    assert_eq!(a, b, "same seed, same design");
    assert!(a.violation <= 1e-6 && a.q <= 1.01 && a.ms <= 1.6 + 1e-9);
    // Ms below 1 is impossible for any loop with L(∞) = 0
    let impossible = PiConstraints {
        ms_min: 0.5,
        ms_max: 0.9,
        ..cons
    };
    assert!(matches!(
        optimal_pi(&g, &impossible, &o),
        Err(Error::ConstraintNotMet(_))
    ));
}

//! Closed-loop verdicts of fractional loops by the Nyquist criterion on the exact loop: the two
//! stable designs that an eigenvalue test on a wide Oustaloup approximation called unstable
//! (paper 003 eq. 16, paper 002 Table 4), and the same loops pushed past their exact gain and
//! delay margins, which must turn unstable there and not before.
#![allow(clippy::unwrap_used)]

use control_math::Tf;
use control_math::analysis::analyze;
use control_math::catalog::Controller;
use control_math::design::fopd::fopd_design;
use control_math::design::maione::maione_fopi;
use control_math::margins::Band;
use control_math::nyquist::nyquist_stability;
use cosim_papers::design::{p002, p003};

fn crane_y() -> Tf {
    let (k, t) = p002::TABLE1[1];
    Tf::rational(&[k], &[t, 1.0, 0.0]).unwrap()
}

fn band(w: f64) -> Band {
    Band {
        lo: w * 1e-4,
        hi: w * 1e4,
        per_decade: 200,
    }
}

/// The loop's verdict, with the plant's gain scaled by `k` and a delay `tau` added.
fn stable(c: &Controller, g: &Tf, k: f64, tau: f64) -> bool {
    let l = c
        .tf()
        .unwrap()
        .series(g.clone())
        .series(Tf::gain(k))
        .series(Tf::delay(tau).unwrap());
    nyquist_stability(&l).unwrap().stable()
}

fn check_margins(c: &Controller, g: &Tf, w: f64) {
    let r = analyze(c, g, band(w), None).unwrap();
    assert!(r.stable, "nominal verdict: {r:?}");
    assert_eq!(r.stability_method, "Nyquist criterion on the exact loop");
    let gm = r.margins.gain_margin;
    let dm = r.delay_margin.unwrap();
    assert!(dm.is_finite(), "{r:?}");
    if gm.is_finite() {
        // The exact margins bound the stable region within 1 %.
        assert!(stable(c, g, 0.99 * gm, 0.0), "gain ×0.99 GM");
        assert!(!stable(c, g, 1.01 * gm, 0.0), "gain ×1.01 GM");
    } else {
        // The phase never reaches −180°: no gain destabilises the loop.
        for k in [0.01, 100.0] {
            assert!(
                stable(c, g, k, 0.0),
                "gain ×{k} with an infinite gain margin"
            );
        }
    }
    assert!(stable(c, g, 1.0, 0.99 * dm), "delay 0.99 DM");
    assert!(!stable(c, g, 1.0, 1.01 * dm), "delay 1.01 DM");
    // A loop that is unstable already has no delay margin.
    let past = g.clone().series(Tf::delay(1.2 * dm).unwrap());
    let r = analyze(c, &past, band(w), None).unwrap();
    assert!(!r.stable && r.unstable_poles > 0, "{r:?}");
    assert_eq!(r.delay_margin, None);
}

#[test]
fn paper_002_table_4_fopi_is_stable_up_to_its_exact_margins() {
    let (k, t) = p002::TABLE1[1];
    let d = maione_fopi(k, t, 0.7, 43.0).unwrap();
    let c = Controller::Fopi {
        kp: d.kp,
        ki: d.ki,
        alpha: d.alpha,
    };
    check_margins(&c, &crane_y(), d.wgc);
}

#[test]
fn paper_003_fopd_on_the_beam_is_stable_up_to_its_exact_margins() {
    let g = p003::plant().unwrap();
    let f = fopd_design(&g, 250.0, 65.0).unwrap()[0];
    let c = Controller::Fopd {
        kp: f.kp,
        kd: f.kd,
        mu: f.mu,
    };
    check_margins(&c, &g, 250.0);
}

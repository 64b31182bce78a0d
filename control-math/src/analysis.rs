//! One report of a controller–plant pair: margins, sensitivity peaks, Q, noise gain, phase slope
//! at crossover and closed-loop stability — what both `cosim design` and `cosim analyze` print.

use crate::approx::{ApproxOptions, rationalize};
use crate::catalog::Controller;
use crate::error::Result;
use crate::margins::{Band, Margins, Peak, margins, mp, ms, noise_gain, phase_slope, q_measure};
use crate::metrics::{StepInfo, iae, ise, step_info};
use crate::nyquist::nyquist_stability;
use crate::response::{Signals, Structure, closed_loop, simulate};
use crate::tf::Tf;
use serde::Serialize;

/// Loop figures.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct LoopReport {
    /// Gain, phase and delay margins.
    pub margins: Margins,
    /// Ms = max |S|.
    pub ms: Peak,
    /// Mp = max |T|.
    pub mp: Peak,
    /// Paper 002's Q (controllers with an integral gain).
    pub q: Option<Peak>,
    /// Paper 001's noise gain Mn (None if unbounded).
    pub mn: Option<f64>,
    /// dφ/dω at the gain crossover (rad·s).
    pub phase_slope_at_wgc: Option<f64>,
    /// Closed-loop stability: the Nyquist criterion on the exact loop ([`crate::nyquist`]),
    /// sound for fractional orders and delays.
    pub stable: bool,
    /// Closed-loop poles in the right half plane (the Nyquist count).
    pub unstable_poles: usize,
    /// How `stable` was decided.
    pub stability_method: &'static str,
    /// The delay margin of a stable loop (s); `None` when the closed loop is already unstable:
    /// no added delay makes it stable, so it has no delay margin.
    pub delay_margin: Option<f64>,
}

/// Analyses `c` on `g` in the frequency domain on `band`. With `approx`, fractional operators and
/// delays are replaced by that approximation first (to analyse what an implementation runs).
pub fn analyze(
    c: &Controller,
    g: &Tf,
    band: Band,
    approx: Option<&ApproxOptions>,
) -> Result<LoopReport> {
    let mut ct = c.tf()?;
    let mut gt = g.clone();
    if let Some(o) = approx {
        ct = rationalize(&ct, o)?;
        gt = rationalize(&gt, o)?;
    }
    let l = ct.clone().series(gt.clone());
    let m = margins(&l, band)?;
    let slope = m.gain_crossover.map(|w| phase_slope(&l, w).0);
    let q = match c.integral_gain() {
        Some(ki) => Some(q_measure(&ct, &gt, ki, band)?),
        None => None,
    };
    // The Nyquist criterion needs a strictly proper loop and a contour clear of closed-loop
    // poles; where it cannot decide, the poles of the accurate rational approximation do.
    let (stable, unstable_poles, stability_method) = match nyquist_stability(&l) {
        Ok(n) => (
            n.stable(),
            n.closed_loop_rhp_poles,
            "Nyquist criterion on the exact loop",
        ),
        Err(_) => {
            let (cl, _) = closed_loop(
                &gt,
                &Structure::ErrorFeedback {
                    c: ct.clone(),
                    prefilter: None,
                },
                &ApproxOptions::accurate(),
            )?;
            let poles = cl.unstable_pole_count();
            (
                poles == 0,
                poles,
                "closed-loop poles of the accurate rational approximation",
            )
        }
    };
    Ok(LoopReport {
        stable,
        unstable_poles,
        stability_method,
        delay_margin: stable.then_some(m.delay_margin),
        ms: ms(&l, band)?,
        mp: mp(&l, band)?,
        q,
        mn: noise_gain(&ct, &gt).ok(),
        phase_slope_at_wgc: slope,
        margins: m,
    })
}

/// Time-domain figures of the loop: unit reference step and unit load (plant-input) step.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct StepReport {
    /// Simulated horizon (s): 100/ω_gc.
    pub t_end: f64,
    /// Sample step (s): t_end/20000.
    pub h: f64,
    /// Reference-step metrics (final value = closed-loop DC gain).
    pub reference: StepInfo,
    /// ∫|r − y| dt of the reference step.
    pub iae: f64,
    /// ∫(r − y)² dt of the reference step.
    pub ise: f64,
    /// ∫|y| dt after a unit load step (r = 0).
    pub load_iae: f64,
    /// max |y| after a unit load step.
    pub load_peak: f64,
    /// True if fractional operators or delays were replaced by [`ApproxOptions::accurate`].
    pub approximated: bool,
}

/// Simulates the loop around `wgc` (rad/s). PID controllers use paper 001's eq. 13 structure
/// (P and D on the filtered measurement), all others error feedback `u = C(r − y)`.
pub fn step_report(c: &Controller, g: &Tf, wgc: f64) -> Result<StepReport> {
    if !(wgc.is_finite() && wgc > 0.0) {
        return Err(crate::Error::InvalidArgument(
            "step report needs a gain crossover".into(),
        ));
    }
    let structure = match c {
        Controller::Pid { kp, ki, kd, tf } => Structure::FilteredPid {
            kp: *kp,
            ki: *ki,
            kd: *kd,
            tf: *tf,
        },
        _ => Structure::ErrorFeedback {
            c: c.tf()?,
            prefilter: None,
        },
    };
    let t_end = 100.0 / wgc;
    let h = t_end / 20000.0;
    let o = ApproxOptions::accurate();
    let r = simulate(
        g,
        &structure,
        Signals {
            reference: 1.0,
            disturbance: 0.0,
            disturbance_time: 0.0,
        },
        t_end,
        h,
        &o,
    )?;
    let d = simulate(
        g,
        &structure,
        Signals {
            reference: 0.0,
            disturbance: 1.0,
            disturbance_time: 0.0,
        },
        t_end,
        h,
        &o,
    )?;
    // closed-loop DC gain from the loop at a frequency far below the crossover
    let l0 = c.tf()?.series(g.clone()).freq(wgc * 1e-9);
    let y_final = (l0 / (1.0 + l0)).re;
    Ok(StepReport {
        t_end,
        h,
        reference: step_info(&r.t, &r.y, y_final, 0.02)?,
        iae: iae(&r.t, &r.e),
        ise: ise(&r.t, &r.e),
        load_iae: iae(&d.t, &d.y),
        load_peak: d.y.iter().fold(0.0, |m: f64, v| m.max(v.abs())),
        approximated: r.approximated,
    })
}

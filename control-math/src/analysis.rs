//! One report of a controller–plant pair: margins, sensitivity peaks, Q, noise gain, phase slope
//! at crossover and closed-loop stability — what both `cosim design` and `cosim analyze` print.

use crate::approx::{ApproxOptions, rationalize};
use crate::catalog::Controller;
use crate::error::Result;
use crate::margins::{Band, Margins, Peak, margins, mp, ms, noise_gain, phase_slope, q_measure};
use crate::response::{Structure, closed_loop};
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
    /// Closed-loop stability (from the closed-loop poles; irrational loops through the accurate
    /// rational approximation).
    pub stable: bool,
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
    let (cl, _) = closed_loop(
        &gt,
        &Structure::ErrorFeedback {
            c: ct.clone(),
            prefilter: None,
        },
        &ApproxOptions::accurate(),
    )?;
    Ok(LoopReport {
        ms: ms(&l, band)?,
        mp: mp(&l, band)?,
        q,
        mn: noise_gain(&ct, &gt).ok(),
        phase_slope_at_wgc: slope,
        stable: cl.is_stable(),
        margins: m,
    })
}

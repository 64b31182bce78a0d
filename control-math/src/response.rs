//! Time responses of the linear loops: reference steps and input (load) disturbance steps.
//!
//! Rational loops are simulated exactly (state space + matrix exponential, see
//! [`crate::statespace`]). A loop with fractional operators or delays is first rationalised
//! ([`crate::approx::rationalize`]); with [`ApproxOptions::accurate`] (Oustaloup N = 70 on
//! [1e-7, 1e7] rad/s, Padé orders 10) the controller's frequency response is within 1e-4 dB and
//! 0.05° of the exact one over 1e-4…1e4 rad/s (1e-5 dB, 1e-3° over 1e-2…1e2) (measured by `approximation_error`; the tests assert
//! it), which puts the time-response error far below the metrics' resolution. The response
//! records which approximation was used.

use crate::approx::{ApproxOptions, rationalize};
use crate::error::{Error, Result};
use crate::statespace::{Ss, close_loop, error_feedback, pid_filtered_measurement};
use crate::tf::Tf;
use serde::Serialize;

/// How the controller sees reference and measurement.
#[derive(Clone, Debug, PartialEq)]
pub enum Structure {
    /// `u = C(F r − y)`; `F = 1` without prefilter.
    ErrorFeedback {
        /// Controller C(s).
        c: Tf,
        /// Optional reference prefilter F(s) (paper 000 uses `1/(0.5 s + 1)`).
        prefilter: Option<Tf>,
    },
    /// Paper 001 eq. 13: P and D on the filtered measurement, I on the error.
    FilteredPid {
        /// k_p.
        kp: f64,
        /// k_i.
        ki: f64,
        /// k_d.
        kd: f64,
        /// T_f.
        tf: f64,
    },
}

/// Test signals applied from rest.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Signals {
    /// Reference step amplitude (applied at t = 0).
    pub reference: f64,
    /// Input-disturbance step amplitude (added to the plant input).
    pub disturbance: f64,
    /// Time the disturbance starts (s); rounded to the sample grid.
    pub disturbance_time: f64,
}

/// A simulated response.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Response {
    /// Sample times.
    pub t: Vec<f64>,
    /// Plant output.
    pub y: Vec<f64>,
    /// Controller output.
    pub u: Vec<f64>,
    /// Control error r − y.
    pub e: Vec<f64>,
    /// True if a rational approximation of a fractional operator or delay was used.
    pub approximated: bool,
}

fn realise(tf: &Tf, o: &ApproxOptions) -> Result<(Ss, bool)> {
    if tf.is_rational() {
        Ok((Ss::from_tf(tf)?, false))
    } else {
        Ok((Ss::from_tf(&rationalize(tf, o)?)?, true))
    }
}

/// Closed-loop state space with inputs `[r, d]`, outputs `[y, u]`, and whether an approximation
/// was needed.
pub fn closed_loop(plant: &Tf, s: &Structure, o: &ApproxOptions) -> Result<(Ss, bool)> {
    let (g, ag) = realise(plant, o)?;
    let (k, ak) = match s {
        Structure::ErrorFeedback { c, prefilter } => {
            let (cs, ac) = realise(c, o)?;
            let (fs, af) = match prefilter {
                Some(f) => {
                    let (fs, af) = realise(f, o)?;
                    (Some(fs), af)
                }
                None => (None, false),
            };
            (error_feedback(&cs, fs.as_ref()), ac || af)
        }
        Structure::FilteredPid { kp, ki, kd, tf } => {
            (pid_filtered_measurement(*kp, *ki, *kd, *tf)?, false)
        }
    };
    Ok((close_loop(&g, &k)?, ag || ak))
}

/// Simulates the loop for `t_end` seconds at step `h`. Err if the closed loop is unstable.
pub fn simulate(
    plant: &Tf,
    s: &Structure,
    sig: Signals,
    t_end: f64,
    h: f64,
    o: &ApproxOptions,
) -> Result<Response> {
    let (cl, approximated) = closed_loop(plant, s, o)?;
    if !cl.is_stable() {
        return Err(Error::Unstable(
            "closed-loop poles in the right half plane".into(),
        ));
    }
    let k_d = (sig.disturbance_time / h).round();
    let input = move |t: f64| {
        let d = if (t / h).round() >= k_d {
            sig.disturbance
        } else {
            0.0
        };
        vec![sig.reference, d]
    };
    let (t, out) = cl.simulate(t_end, h, &input)?;
    let y = out[0].clone();
    let e = y.iter().map(|v| sig.reference - v).collect();
    Ok(Response {
        t,
        y,
        u: out[1].clone(),
        e,
        approximated,
    })
}

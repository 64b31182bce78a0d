//! Output limits and anti-windup of every controller with `limit`, through the C API.
//!
//! One scenario for all: the measurement stays at 0 and the reference is a large step `e_on` that
//! saturates the output, reversed to `e_rev` at `t_rev`. Each controller declares its policy:
//!
//! - `Clip` (pd, fopd): the output is the unchanged law clamped, and nothing else changes (their
//!   state is a filter of the error, not an integral, so there is nothing to wind up). Checked bit
//!   for bit against `clamp(output with limit off)`, and the instant the output leaves the limit
//!   against an analytic step response.
//! - `AntiWindup` (pi, pid, fo_lag, fopi): the integral-like states freeze while the output is
//!   saturated and would be driven further out, so after the reversal the output leaves the
//!   limit within the predicted time (the next communication points), strictly earlier than with
//!   limit off, where the states kept charging.
//!
//! Always: with limit on the output never leaves [u_min, u_max]; with limit off, any u_min/u_max
//! change nothing (bit for bit), and where an analytic law exists the output follows it.

use crate::common;

use common::Fmu;
use controller_fmu::capi::fmi2SetBoolean;
use controller_fmu::fmi2::*;

/// How a controller treats the output limit.
#[derive(Debug, Clone, Copy)]
enum Policy {
    /// Pure clamp of the unchanged law; the output leaves the limit at `leave` s after the
    /// start (an analytic prediction, checked to `tolerance` s).
    Clip { leave: f64, tolerance: f64 },
    /// Conditional integration; with limit on, the output leaves the limit at most `within` s
    /// after the reversal.
    AntiWindup { within: f64 },
}

#[derive(Debug, Clone, Copy)]
struct Case {
    id: &'static str,
    params: &'static [(&'static str, f64)],
    u_min: f64,
    u_max: f64,
    e_on: f64,
    e_rev: f64,
    t_rev: f64,
    h: f64,
    stop: f64,
    policy: Policy,
    /// Analytic output with limit off at time t (inputs held since the previous sample).
    linear: Option<fn(f64) -> f64>,
}

impl Case {
    /// Unit error reversed to −1, ±1 limits, 10 ms steps, anti-windup leaving within one step:
    /// what most cases share.
    const fn unit(id: &'static str, t_rev: f64, stop: f64) -> Case {
        Case {
            id,
            params: &[],
            u_min: -1.0,
            u_max: 1.0,
            e_on: 1.0,
            e_rev: -1.0,
            t_rev,
            h: 0.01,
            stop,
            policy: Policy::AntiWindup { within: 0.01 },
            linear: None,
        }
    }
}

/// Outputs after every step, at t = h, 2h, …, with limit on or off and the case's u_min/u_max
/// (`bounds = false` leaves the declared defaults).
fn run(case: &Case, limit: bool, bounds: bool) -> Vec<f64> {
    let f = Fmu::new(case.id);
    for (name, value) in case.params {
        assert_eq!(f.set(name, *value), FMI2_OK, "{}.{name}", case.id);
    }
    if bounds {
        assert_eq!(f.set("u_min", case.u_min), FMI2_OK);
        assert_eq!(f.set("u_max", case.u_max), FMI2_OK);
    }
    let vr = f.vr("limit");
    let on = i32::from(limit);
    assert_eq!(unsafe { fmi2SetBoolean(f.c, &vr, 1, &on) }, FMI2_OK);
    f.init();
    let steps = (case.stop / case.h).round() as usize;
    let mut u = Vec::with_capacity(steps);
    for k in 0..steps {
        let t = k as f64 * case.h;
        let r = if t < case.t_rev - 1e-9 {
            case.e_on
        } else {
            case.e_rev
        };
        assert_eq!(f.set("r", r), FMI2_OK);
        assert_eq!(f.step(t, case.h), FMI2_OK, "{:?}", f.log.take());
        u.push(f.get("u"));
    }
    u
}

/// Time of the first sample at or after `from` (s) strictly inside the upper limit.
fn leaves(u: &[f64], case: &Case, from: f64) -> Option<f64> {
    let first = (from / case.h).round() as usize;
    (first..u.len())
        .find(|&k| u[k] < case.u_max)
        .map(|k| (k + 1) as f64 * case.h)
}

fn check(case: &Case) {
    let id = case.id;
    let on = run(case, true, true);
    let off = run(case, false, true);
    // Limit off: u_min/u_max are inert, and the law is the analytic one where there is one.
    assert_eq!(
        off.iter().map(|x| x.to_bits()).collect::<Vec<_>>(),
        run(case, false, false)
            .iter()
            .map(|x| x.to_bits())
            .collect::<Vec<_>>(),
        "{id}: limits matter with limit off"
    );
    if let Some(law) = case.linear {
        for (k, u) in off.iter().enumerate() {
            let want = law((k + 1) as f64 * case.h);
            assert!(
                (u - want).abs() <= 1e-9 * want.abs().max(1.0),
                "{id}: limit off at step {k}: {u} vs the linear law's {want}"
            );
        }
    }
    // Limit on: never outside, and really saturated before the reversal (else this is vacuous).
    assert!(
        on.iter().all(|u| (case.u_min..=case.u_max).contains(u)),
        "{id}: output left [u_min, u_max]"
    );
    let k_rev = (case.t_rev / case.h).round() as usize;
    assert!(
        on[..k_rev].contains(&case.u_max),
        "{id}: never saturated before the reversal"
    );
    match case.policy {
        Policy::Clip { leave, tolerance } => {
            for (k, (a, b)) in on.iter().zip(&off).enumerate() {
                assert_eq!(
                    a.to_bits(),
                    b.clamp(case.u_min, case.u_max).to_bits(),
                    "{id}: step {k} is not the clamped law"
                );
            }
            let t = leaves(&on, case, 0.0).unwrap_or(f64::INFINITY);
            eprintln!("{id}: leaves the limit at {t:.6} s, predicted {leave:.6} s");
            assert!(
                (t - leave).abs() <= tolerance,
                "{id}: leaves the limit at {t} s, predicted {leave} s"
            );
        }
        Policy::AntiWindup { within } => {
            assert_eq!(
                on[k_rev - 2],
                case.u_max,
                "{id}: not saturated up to the reversal"
            );
            let t_on = leaves(&on, case, case.t_rev).unwrap_or(f64::INFINITY);
            let t_off = leaves(&off, case, case.t_rev).unwrap_or(f64::INFINITY);
            eprintln!(
                "{id}: leaves the limit {:.3} s after the reversal with limit on, {:.3} s with limit off",
                t_on - case.t_rev,
                t_off - case.t_rev
            );
            assert!(
                t_on <= case.t_rev + within + 1e-9,
                "{id}: with anti-windup the output leaves the limit at {t_on} s, later than \
                 {within} s after the reversal at {} s",
                case.t_rev
            );
            assert!(
                t_on < t_off,
                "{id}: leaves at {t_on} s with limit on, {t_off} s with limit off"
            );
        }
    }
}

/// `pi`: u = Kp e + Ki ∫e. With e = ±1, Kp = 0.5, Ki = 1, u_max = 1 it saturates at t = 0.5 s;
/// frozen there (±one step of growth), the reversed error takes u inside at once (the
/// proportional part flips by 2 Kp = 1). Limit off, ∫e = 3 at the reversal and u = −0.5 + (3 −
/// (t − 3)) stays above 1 until t = 4.5 s.
#[test]
fn pi() {
    check(&Case {
        params: &[("Kp", 0.5), ("Ki", 1.0)],
        linear: Some(|t| {
            if t <= 3.0 + 1e-9 {
                0.5 + t
            } else {
                -0.5 + 3.0 - (t - 3.0)
            }
        }),
        ..Case::unit("pi", 3.0, 6.0)
    });
}

/// `pid` (eq. 13) with y = 0: the filter state stays 0, so u = ki ∫r, P and D on the measurement
/// add nothing. With ki = 2, r = ±1, u_max = 1: saturates at 0.5 s, the integral frozen at
/// 0.5 (+ at most h·1), so after the reversal u = 2 (I − (t − 3)) is inside within 2 steps.
/// Limit off: I = 3 at the reversal, inside only after t = 5.5 s.
#[test]
fn pid() {
    check(&Case {
        policy: Policy::AntiWindup { within: 0.02 },
        linear: Some(|t| {
            if t <= 3.0 + 1e-9 {
                2.0 * t
            } else {
                2.0 * (3.0 - (t - 3.0))
            }
        }),
        ..Case::unit("pid", 3.0, 7.0)
    });
}

/// `fo_lag` (no prefilter): the compensator's output rises from its high-frequency gain 0.169 to
/// u_max = 2 V within the first seconds and, limit off, keeps charging towards the DC gain 5.85;
/// frozen at the limit, the reversed error takes u inside at once through the feedthrough
/// (2 × 0.169 V below the limit).
#[test]
fn fo_lag() {
    check(&Case {
        params: &[("tau_f", 0.0)],
        u_min: -2.0,
        u_max: 2.0,
        ..Case::unit("fo_lag", 10.0, 14.0)
    });
}

/// `fopi`: u = Kp e + Ki s^−α e saturates at u_max = 10 with e = 1 (Kp = 6.04); frozen there,
/// the reversal subtracts 2 Kp = 12 at once.
#[test]
fn fopi() {
    check(&Case {
        u_min: -10.0,
        u_max: 10.0,
        ..Case::unit("fopi", 5.0, 8.0)
    });
}

/// `pd` (eq. 16 of 003) on a step e = 3e-4 V around u_bias = 5 V: u = 5 + kp e (1 + (Td/TN − 1)
/// e^(−t/TN)) starts near 64 V and decays to 7.92 V, leaving the 10 V limit at
/// t = TN ln(kp e (Td/TN − 1) / (5 − kp e)).
#[test]
fn pd() {
    const KP: f64 = 9727.8;
    const TD: f64 = 0.0177;
    const TN: f64 = 8.7029e-4;
    const E: f64 = 3e-4;
    let leave = TN * (KP * E * (TD / TN - 1.0) / (5.0 - KP * E)).ln();
    check(&Case {
        id: "pd",
        params: &[("u_bias", 5.0)],
        u_min: 0.0,
        u_max: 10.0,
        e_on: E,
        e_rev: -E,
        t_rev: 0.01,
        h: 1e-5,
        stop: 0.02,
        // The first sample inside comes at most one step after the crossing.
        policy: Policy::Clip {
            leave: leave + 0.5e-5,
            tolerance: 0.5e-5,
        },
        linear: Some(|t| {
            // u = u_bias + kp (g e + x), TN x' = (1 − g) e − x, g = Td/TN: exact for a held e.
            let g = TD / TN;
            let lag =
                |e: f64, x0: f64, dt: f64| (1.0 - g) * e + (x0 - (1.0 - g) * e) * (-dt / TN).exp();
            let (e, x) = if t <= 0.01 + 1e-12 {
                (E, lag(E, 0.0, t))
            } else {
                (-E, lag(-E, lag(E, 0.0, 0.01), t - 0.01))
            };
            5.0 + KP * (g * e + x)
        }),
    });
}

/// `fopd` (Grünwald–Letnikov, the default method) on a step e = 5 mV around u_bias = 5 V:
/// u = 5 + kp e (1 + kd t^−μ/Γ(1 − μ)) decays towards 7.33 V and leaves the 10 V limit where that
/// equals 10: t = (kp e kd / (Γ(1 − μ) (5 − kp e)))^(1/μ) ≈ 0.318 s. The GL sum is within 0.5 % of
/// t^−μ/Γ(1 − μ) there, which moves the crossing by less than 1 %.
#[test]
fn fopd() {
    const KP: f64 = 465.9;
    const KD: f64 = 1.65;
    const MU: f64 = 0.728;
    // scipy.special.gamma(1 - 0.728)
    const GAMMA_1_MINUS_MU: f64 = 3.316_681_791_325_239_5;
    const E: f64 = 5e-3;
    let leave = (KP * E * KD / (GAMMA_1_MINUS_MU * (5.0 - KP * E))).powf(1.0 / MU);
    check(&Case {
        id: "fopd",
        params: &[("u_bias", 5.0)],
        u_min: 0.0,
        u_max: 10.0,
        e_on: E,
        e_rev: -E,
        t_rev: 0.6,
        h: 1e-3,
        stop: 0.8,
        policy: Policy::Clip {
            leave,
            tolerance: 0.01 * leave,
        },
        linear: None,
    });
}

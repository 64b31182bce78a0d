//! The papers' design methods. Each solver returns `Err` — no solution, no finite minimiser,
//! constraint not met — rather than a number that does not meet its own specification.

pub mod fo_lag;
pub mod fopd;
pub mod lambda;
pub mod maione;
pub mod optimal_pi;
pub mod pd;

/// Wraps an angle (rad) to (−π, π].
pub(crate) fn wrap_pi(x: f64) -> f64 {
    let y = x.rem_euclid(2.0 * std::f64::consts::PI);
    if y > std::f64::consts::PI {
        y - 2.0 * std::f64::consts::PI
    } else {
        y
    }
}

//! λ-tuning of the PID with noise filter for the double integrator (paper 001, eq. 25).
//!
//! With `G = 1/s²` and `C = (k_d s² + k_p s + k_i)/(s(T_f s + 1))`, eq. 25 places all four
//! closed-loop poles at `−1/λ`: `T_f s⁴ + s³ + k_d s² + k_p s + k_i = (T_f)(s + 1/λ)⁴`. Substituting
//! `s = p/λ` removes λ from `L`, so Ms does not depend on λ, while the noise gain (eq. 26) is
//! exactly `k_d/T_f = 6/λ²` (the "≈" of eq. 26 is an equality here because G is strictly proper).

use crate::error::{Error, Result};
use serde::Serialize;

/// PID gains from eq. 25.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct LambdaPid {
    /// Closed-loop time constant λ (s).
    pub lambda: f64,
    /// Proportional gain `1/λ²`.
    pub kp: f64,
    /// Integral gain `1/(4λ³)`.
    pub ki: f64,
    /// Derivative gain `3/(2λ)`.
    pub kd: f64,
    /// Filter time constant `λ/4`.
    pub tf: f64,
}

/// Eq. 25; Err unless λ is finite and positive.
pub fn lambda_tuning(lambda: f64) -> Result<LambdaPid> {
    if !(lambda.is_finite() && lambda > 0.0) {
        return Err(Error::InvalidArgument(format!(
            "λ must be finite and > 0, got {lambda}"
        )));
    }
    Ok(LambdaPid {
        lambda,
        kp: 1.0 / (lambda * lambda),
        ki: 1.0 / (4.0 * lambda.powi(3)),
        kd: 3.0 / (2.0 * lambda),
        tf: lambda / 4.0,
    })
}

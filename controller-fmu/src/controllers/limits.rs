//! Output limits with conditional-integration anti-windup, shared by the controllers with an
//! integrator.
//!
//! Off by default: the papers analyse the linear loops. When on, the output is clamped to
//! `[u_min, u_max]` and the integrator is frozen for a step whenever the output is saturated and
//! the error would drive it further into saturation (the clamping scheme of Åström & Hägglund,
//! "Advanced PID Control", §3.5). It needs no extra tuning constant and never lets the integrator
//! run away while the actuator is at its limit.

/// Limit settings read from the value array.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limits {
    /// Whether limiting is on.
    pub on: bool,
    /// Lower output bound.
    pub min: f64,
    /// Upper output bound.
    pub max: f64,
}

impl Limits {
    /// Checks that the bounds are ordered when limiting is on.
    pub fn validate(&self) -> Result<(), String> {
        if self.on && self.min > self.max {
            return Err(format!("u_min = {} > u_max = {}", self.min, self.max));
        }
        Ok(())
    }

    /// The clamped output.
    pub fn clamp(&self, u: f64) -> f64 {
        if self.on {
            u.clamp(self.min, self.max)
        } else {
            u
        }
    }

    /// Whether the integrator must hold: the unclamped output `u` is beyond a bound and the
    /// integrator's contribution `du` (sign of its rate of change of u) pushes further out.
    pub fn hold_integrator(&self, u: f64, du: f64) -> bool {
        self.on && ((u > self.max && du > 0.0) || (u < self.min && du < 0.0))
    }
}

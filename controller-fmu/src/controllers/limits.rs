//! Output limits with conditional-integration anti-windup, shared by every SISO controller.
//!
//! Off by default: the papers analyse the linear loops. When on, the output is clamped to
//! `[u_min, u_max]` and the integrator is frozen for a step whenever the output is saturated and
//! the error would drive it further into saturation (the clamping scheme of Åström & Hägglund,
//! "Advanced PID Control", §3.5). It needs no extra tuning constant and never lets the integrator
//! run away while the actuator is at its limit.
//!
//! The three variables (`limit`, `u_min`, `u_max`) are declared by [`variables`] and read back by
//! [`Limits::read`], so their order is defined in one place.

use fmi2_export::ModelError;

use crate::variables::Variable;

/// Limit settings read from the value array. The default is off, which is also what an
/// unconfigured controller does (its output is the linear law's).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Limits {
    /// Whether limiting is on.
    pub on: bool,
    /// Lower output bound.
    pub min: f64,
    /// Upper output bound.
    pub max: f64,
}

/// The actuator range a controller declares: defaults and wording of `u_min` and `u_max`.
/// Controllers for the same actuator share one (so their FMUs describe it identically).
#[derive(Debug, Clone, Copy)]
pub struct OutputRange {
    /// Unit of the bounds (the unit of `u`).
    pub unit: &'static str,
    /// Default lower bound.
    pub min: f64,
    /// Description of `u_min`.
    pub min_description: &'static str,
    /// Default upper bound.
    pub max: f64,
    /// Description of `u_max`.
    pub max_description: &'static str,
}

/// What a controller says about its limit variables: the range, and what `limit` does to its law
/// (which states it freezes, if any).
#[derive(Debug, Clone, Copy)]
pub struct LimitSpec {
    /// Description of the `limit` switch.
    pub flag: &'static str,
    /// The bounds.
    pub range: OutputRange,
}

/// The variables `limit`, `u_min`, `u_max` at value references `first`, `first + 1`, `first + 2`:
/// the layout [`Limits::read`] expects. `limit` is off by default so the FMUs run the papers'
/// linear laws unless asked otherwise.
pub const fn variables(first: usize, spec: LimitSpec) -> [Variable; 3] {
    let r = spec.range;
    [
        Variable::boolean("limit", first as u32, false, true, spec.flag),
        Variable::tunable("u_min", first as u32 + 1, r.min, r.unit, r.min_description),
        Variable::tunable("u_max", first as u32 + 2, r.max, r.unit, r.max_description),
    ]
}

/// The operating-point offset `u_bias` at value reference `vr`, for laws that act around a
/// non-zero actuator command; it is added before limiting, so the bounds stay absolute.
pub const fn bias_variable(vr: usize, unit: &'static str) -> Variable {
    Variable::tunable(
        "u_bias",
        vr as u32,
        0.0,
        unit,
        "Operating-point offset added to u before limiting",
    )
}

impl Limits {
    /// The settings from the value array, with the variables of [`variables`] starting at `first`.
    pub fn read(v: &[f64], first: usize) -> Limits {
        Limits {
            on: v[first] != 0.0,
            min: v[first + 1],
            max: v[first + 2],
        }
    }

    /// Checks that the bounds are ordered when limiting is on.
    pub fn validate(&self) -> Result<(), ModelError> {
        if self.on && self.min > self.max {
            return Err(ModelError::Unordered {
                low: "u_min",
                low_value: self.min,
                high: "u_max",
                high_value: self.max,
            });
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

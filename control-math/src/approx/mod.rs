//! Rational approximations of fractional operators and delays. Pure functions (no state, no I/O)
//! so run-time code — the controller FMUs — can build the same approximations as the design tools.

pub mod oustaloup;
pub mod pade;
mod rationalize;

pub use oustaloup::{Oustaloup, oustaloup};
pub use pade::{pade_delay, pade_fo_lag, pade_from_taylor};
pub use rationalize::{ApproxError, ApproxOptions, approximation_error, rationalize};

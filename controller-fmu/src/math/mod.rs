//! Run-time numerics of the controllers: dense matrices, exact ZOH discretization, and the
//! fractional-order approximations. Kept inside this crate (no dependencies) so the FMU binary
//! stays small and self-contained.

pub mod fractional;
pub mod lti;
pub mod matrix;
pub mod poly;

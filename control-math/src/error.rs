//! One error type for the crate: every solver and constructor reports *why* it has no answer
//! instead of returning a number that looks like one.

/// Errors of control-math.
#[derive(Debug, thiserror::Error, Clone, PartialEq)]
pub enum Error {
    /// An argument is outside the domain where the method is defined.
    #[error("invalid argument: {0}")]
    InvalidArgument(String),
    /// The equations of a design method have no solution for this plant and specification.
    #[error("no solution: {0}")]
    NoSolution(String),
    /// An optimisation problem has no finite minimiser (its infimum is approached at a boundary).
    #[error("no finite minimiser: {0}")]
    NoFiniteMinimum(String),
    /// An optimiser finished but its best point violates a constraint.
    #[error("constraint not met: {0}")]
    ConstraintNotMet(String),
    /// A closed loop is unstable where a stable one is required.
    #[error("closed loop is unstable: {0}")]
    Unstable(String),
    /// A numerical procedure failed (singular matrix, non-finite value, optimiser error).
    #[error("numerical failure: {0}")]
    Numerical(String),
}

/// Crate-wide result alias.
pub type Result<T> = std::result::Result<T, Error>;

/// Maps an `argmin` error (anyhow-based) into ours, keeping its message.
pub(crate) fn from_argmin(context: &str, err: argmin::core::Error) -> Error {
    Error::Numerical(format!("{context}: {err}"))
}

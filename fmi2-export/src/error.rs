//! Why a model refused a call: the one error type of the [`Model`](crate::model::Model)
//! interface, shared by every FMU family.
//!
//! Each variant carries the data of the failure (the parameter and its value, the lengths of a
//! state that does not fit, the physics engine's own error); its `Display` is the reason the C
//! layer logs after the function name and its context ("parameters rejected: …", "step from t =
//! … failed: …"), so the wording here is what a user of an FMU reads.

use std::borrow::Cow;
use std::sync::Arc;

use crate::variables::Violation;

/// An error a family's own code reports, kept as the value it returned (a design method's
/// error, the physics engine's), so its type and its source chain survive the export layer.
pub type Cause = Arc<dyn std::error::Error + Send + Sync + 'static>;

/// Why a model (or the description it was declared with) rejected a call.
#[derive(Debug, Clone, thiserror::Error)]
#[non_exhaustive]
pub enum ModelError {
    /// A parameter value outside what the law accepts; `rule` says what it must be
    /// ("must be > 0"), after the name and the value.
    #[error("{name} = {value} {rule}")]
    BadParameter {
        /// The parameter's name.
        name: Cow<'static, str>,
        /// The value it was given.
        value: f64,
        /// The rule it breaks.
        rule: Cow<'static, str>,
    },

    /// Two bounds in the wrong order (`u_min = 2 > u_max = 1`).
    #[error("{low} = {low_value} > {high} = {high_value}")]
    Unordered {
        /// The lower bound's name.
        low: &'static str,
        /// Its value.
        low_value: f64,
        /// The upper bound's name.
        high: &'static str,
        /// Its value.
        high_value: f64,
    },

    /// A state given to a model without dynamic state (a static law, a signal source).
    #[error("{model} has no state, got {got} values")]
    NoState {
        /// The model, as the message names it ("the sum").
        model: &'static str,
        /// The length of the state given.
        got: usize,
    },

    /// A state of the wrong length for a model with a fixed number of states.
    #[error("{model} state has {expected} value{}, got {got}", if *expected == 1 { "" } else { "s" })]
    StateLength {
        /// The model, as the message names it ("PI").
        model: &'static str,
        /// The number of values the model keeps.
        expected: usize,
        /// The number of values given.
        got: usize,
    },

    /// A state vector of the wrong length for a state-space block.
    #[error("state has {got} entries, expected {expected}")]
    StateEntries {
        /// The block's order.
        expected: usize,
        /// The length given.
        got: usize,
    },

    /// A sample history of the wrong length in a state.
    #[error("{model} history has {got} samples, expected {expected}")]
    HistoryLength {
        /// The model, as the message names it ("FOPD").
        model: &'static str,
        /// The memory length the parameters give.
        expected: usize,
        /// The number of samples given.
        got: usize,
    },

    /// A state that lacks a part the model needs; the text says which.
    #[error("{0}")]
    MalformedState(&'static str),

    /// A call that needs the configured model came before [`Model::configure`]; the text says
    /// what is missing.
    ///
    /// [`Model::configure`]: crate::model::Model::configure
    #[error("{0}")]
    NotConfigured(&'static str),

    /// A communication step that differs from the first one, for a model that needs a fixed
    /// step (`canHandleVariableCommunicationStepSize="false"`).
    #[error(
        "communicationStepSize = {h} differs from the first step {first}; this FMU needs a fixed step (canHandleVariableCommunicationStepSize=\"false\")"
    )]
    StepSizeChanged {
        /// The step asked for.
        h: f64,
        /// The first step, which fixed it.
        first: f64,
    },

    /// The exact discretization at a step size failed.
    #[error("the discretization at h = {h} failed: {cause}")]
    Discretization {
        /// The step size.
        h: f64,
        /// Why (the design library's error).
        cause: Cause,
    },

    /// A model's state became NaN or infinite; the text names whose ("controller").
    #[error("the {0} state became non-finite")]
    NonFiniteState(&'static str),

    /// A broken invariant of the model's own code (a bug, reported instead of a panic).
    #[error("internal: {0}")]
    Internal(&'static str),

    /// The realization or approximation of a law failed (the design library's error, or a
    /// family's check of an approximation).
    #[error(transparent)]
    Numerics(Cause),

    /// The physics engine refused the model, a state or a step (the engine's error).
    #[error(transparent)]
    Physics(Cause),

    /// An override (a packaged start value) names a variable the model does not have.
    #[error("`{model}` has no variable `{name}`")]
    UnknownVariable {
        /// The model's identifier.
        model: String,
        /// The name given.
        name: String,
    },

    /// An override names a variable that is not a parameter.
    #[error("`{name}` is not a parameter")]
    NotAParameter {
        /// The variable's name.
        name: String,
    },

    /// An override breaks its variable's declared checks (finite, within `[min, max]`).
    #[error("`{name}`: {violation}")]
    OutOfBounds {
        /// The parameter's name.
        name: String,
        /// The rule the value breaks.
        violation: Violation,
    },

    /// An override that the variable's type cannot hold (a fraction for an Integer).
    #[error("`{name}` = {value} is not a valid {kind} value")]
    WrongKind {
        /// The parameter's name.
        name: String,
        /// The value given.
        value: f64,
        /// The type's XML name ("Integer").
        kind: &'static str,
    },
}

impl ModelError {
    /// [`ModelError::BadParameter`] with a fixed rule.
    pub fn bad_parameter(name: &'static str, value: f64, rule: &'static str) -> Self {
        ModelError::BadParameter {
            name: Cow::Borrowed(name),
            value,
            rule: Cow::Borrowed(rule),
        }
    }

    /// [`ModelError::Physics`] for the engine's error `e`.
    pub fn physics(e: impl std::error::Error + Send + Sync + 'static) -> Self {
        ModelError::Physics(Arc::new(e))
    }

    /// [`ModelError::Numerics`] for the design library's error `e`.
    pub fn numerics(e: impl std::error::Error + Send + Sync + 'static) -> Self {
        ModelError::Numerics(Arc::new(e))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn messages_are_the_logged_reasons() {
        let cases: [(ModelError, &str); 6] = [
            (
                ModelError::bad_parameter("TN", 0.0, "must be > 0"),
                "TN = 0 must be > 0",
            ),
            (
                ModelError::StateLength {
                    model: "PI",
                    expected: 1,
                    got: 3,
                },
                "PI state has 1 value, got 3",
            ),
            (
                ModelError::NoState {
                    model: "the sum",
                    got: 2,
                },
                "the sum has no state, got 2 values",
            ),
            (
                ModelError::Unordered {
                    low: "u_min",
                    low_value: 2.0,
                    high: "u_max",
                    high_value: 1.5,
                },
                "u_min = 2 > u_max = 1.5",
            ),
            (
                ModelError::Internal("no discretization"),
                "internal: no discretization",
            ),
            (
                ModelError::OutOfBounds {
                    name: "Kp".into(),
                    violation: Violation::BelowMin {
                        value: -1.0,
                        min: 0.0,
                    },
                },
                "`Kp`: -1 is below min = 0",
            ),
        ];
        for (e, text) in cases {
            assert_eq!(e.to_string(), text);
        }
    }
}

//! The one declaration of a model's interface.
//!
//! Everything the outside world sees is derived from a `[Variable]` table: the value lookup of
//! the C API, the settability rules, `modelDescription.xml` and the GUID. Declaring a variable
//! twice (once in code, once in XML) is how exporters drift out of sync; here there is no second
//! place to forget. The `const` constructors build the static tables of the controllers; the
//! text fields are [`Cow`] so that a plant can build the same table at run time from its model
//! file.

use std::borrow::Cow;

pub use fmi2_abi::{Causality, Initial, Variability, XmlName};

/// The FMI base type of a variable.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// `fmi2Real`.
    Real,
    /// `fmi2Integer` (stored exactly as `f64` in the value array).
    Integer,
    /// `fmi2Boolean` (stored as 0.0 / 1.0).
    Boolean,
}

impl Kind {
    /// The XML element name.
    pub fn xml(self) -> &'static str {
        match self {
            Kind::Real => "Real",
            Kind::Integer => "Integer",
            Kind::Boolean => "Boolean",
        }
    }

    /// Whether `value` is representable in this type (an exact `i32` for Integer, 0 or 1 for
    /// Boolean).
    pub fn holds(self, value: f64) -> bool {
        match self {
            Kind::Real => true,
            Kind::Integer => value.fract() == 0.0 && value.abs() <= f64::from(i32::MAX),
            Kind::Boolean => value == 0.0 || value == 1.0,
        }
    }
}

/// One scalar variable. The position in the controller's table is its value reference (checked
/// by a test over the registry), so a lookup from the C API is one bounds check.
#[derive(Debug, Clone, PartialEq)]
pub struct Variable {
    /// FMI name (structured naming convention; plain identifiers here).
    pub name: Cow<'static, str>,
    /// Value reference; equal to the position in the table.
    pub vr: u32,
    /// Base type.
    pub kind: Kind,
    /// Causality.
    pub causality: Causality,
    /// Variability.
    pub variability: Variability,
    /// Start value (required for inputs and parameters, forbidden for calculated ones).
    pub start: Option<f64>,
    /// Unit name; must be one of [`crate::units::UNITS`] (checked when the description is built).
    pub unit: Option<Cow<'static, str>>,
    /// Inclusive lower bound enforced by the setters.
    pub min: Option<f64>,
    /// Inclusive upper bound enforced by the setters.
    pub max: Option<f64>,
    /// Human-readable description, including the paper's symbol and equation.
    pub description: Cow<'static, str>,
}

impl Variable {
    /// The one constructor every kind below specializes (a full literal: `const` code cannot
    /// drop the text fields that a struct update would replace).
    #[allow(clippy::too_many_arguments)]
    const fn base(
        name: &'static str,
        vr: u32,
        kind: Kind,
        causality: Causality,
        variability: Variability,
        start: Option<f64>,
        unit: Option<&'static str>,
        description: &'static str,
    ) -> Self {
        Variable {
            name: Cow::Borrowed(name),
            vr,
            kind,
            causality,
            variability,
            start,
            unit: match unit {
                Some(u) => Some(Cow::Borrowed(u)),
                None => None,
            },
            min: None,
            max: None,
            description: Cow::Borrowed(description),
        }
    }

    /// A Real input with start value 0 (the master should set it before the first step).
    pub const fn input(
        name: &'static str,
        vr: u32,
        unit: &'static str,
        description: &'static str,
    ) -> Self {
        use Causality::Input;
        Self::base(
            name,
            vr,
            Kind::Real,
            Input,
            Variability::Continuous,
            Some(0.0),
            Some(unit),
            description,
        )
    }

    /// A Real output.
    pub const fn output(
        name: &'static str,
        vr: u32,
        unit: &'static str,
        description: &'static str,
    ) -> Self {
        use Causality::Output;
        Self::base(
            name,
            vr,
            Kind::Real,
            Output,
            Variability::Continuous,
            None,
            Some(unit),
            description,
        )
    }

    /// A tunable Real parameter.
    pub const fn tunable(
        name: &'static str,
        vr: u32,
        start: f64,
        unit: &'static str,
        description: &'static str,
    ) -> Self {
        use Causality::Parameter;
        Self::base(
            name,
            vr,
            Kind::Real,
            Parameter,
            Variability::Tunable,
            Some(start),
            Some(unit),
            description,
        )
    }

    /// A fixed Real parameter (structural: changes the realization, so only before initialization).
    pub const fn fixed(
        name: &'static str,
        vr: u32,
        start: f64,
        unit: &'static str,
        description: &'static str,
    ) -> Self {
        use Causality::Parameter;
        Self::base(
            name,
            vr,
            Kind::Real,
            Parameter,
            Variability::Fixed,
            Some(start),
            Some(unit),
            description,
        )
    }

    /// A fixed Integer parameter.
    pub const fn fixed_integer(
        name: &'static str,
        vr: u32,
        start: i32,
        description: &'static str,
    ) -> Self {
        use Causality::Parameter;
        Self::base(
            name,
            vr,
            Kind::Integer,
            Parameter,
            Variability::Fixed,
            Some(start as f64),
            None,
            description,
        )
    }

    /// A Boolean parameter (tunable or fixed).
    pub const fn boolean(
        name: &'static str,
        vr: u32,
        start: bool,
        tunable: bool,
        description: &'static str,
    ) -> Self {
        let variability = if tunable {
            Variability::Tunable
        } else {
            Variability::Fixed
        };
        let start = Some(if start { 1.0 } else { 0.0 });
        Self::base(
            name,
            vr,
            Kind::Boolean,
            Causality::Parameter,
            variability,
            start,
            None,
            description,
        )
    }

    /// A read-only Real calculated parameter (derived from other parameters).
    pub const fn calculated(
        name: &'static str,
        vr: u32,
        unit: &'static str,
        description: &'static str,
    ) -> Self {
        use Causality::CalculatedParameter;
        Self::base(
            name,
            vr,
            Kind::Real,
            CalculatedParameter,
            Variability::Tunable,
            None,
            Some(unit),
            description,
        )
    }

    /// The same variable without a unit (a gain whose unit depends on another parameter, such as
    /// a fractional order).
    pub const fn without_unit(mut self) -> Self {
        std::mem::forget(self.unit.take());
        self
    }

    /// The same variable with bounds.
    pub const fn range(mut self, min: Option<f64>, max: Option<f64>) -> Self {
        self.min = min;
        self.max = max;
        self
    }

    /// A variable built at run time (names, units and descriptions read from a model file):
    /// the same rules as the `const` constructors, with owned text.
    #[allow(clippy::too_many_arguments)]
    pub fn owned(
        name: String,
        vr: u32,
        kind: Kind,
        causality: Causality,
        variability: Variability,
        start: Option<f64>,
        unit: Option<String>,
        description: String,
    ) -> Self {
        Variable {
            name: Cow::Owned(name),
            vr,
            kind,
            causality,
            variability,
            start,
            unit: unit.map(Cow::Owned),
            min: None,
            max: None,
            description: Cow::Owned(description),
        }
    }

    /// `initial`, derived from causality rather than declared by hand, so that every variable
    /// lands on a legal combination of the FMI 2.0 table (none for inputs and the independent
    /// variable).
    pub fn initial(&self) -> Option<Initial> {
        match self.causality {
            Causality::Input | Causality::Independent => None,
            Causality::Parameter => Some(Initial::Exact),
            Causality::CalculatedParameter | Causality::Output | Causality::Local => {
                Some(Initial::Calculated)
            }
        }
    }

    /// Whether a setter may write this variable in the given phase.
    ///
    /// FMI 2.0 §4.2.4: fixed parameters before initialization ends; tunable parameters and
    /// inputs also between steps; never outputs, locals or calculated parameters.
    pub fn settable(&self, initialized: bool) -> bool {
        match self.causality {
            Causality::Input => true,
            Causality::Parameter => !initialized || self.variability == Variability::Tunable,
            _ => false,
        }
    }

    /// Checks a candidate value against type, finiteness and bounds; the error names the rule.
    pub fn check(&self, value: f64) -> Result<(), Violation> {
        if !value.is_finite() {
            return Err(Violation::NotFinite { value });
        }
        if let Some(min) = self.min
            && value < min
        {
            return Err(Violation::BelowMin { value, min });
        }
        if let Some(max) = self.max
            && value > max
        {
            return Err(Violation::AboveMax { value, max });
        }
        Ok(())
    }
}

/// The declared rule a value breaks ([`Variable::check`]).
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum Violation {
    /// NaN or infinite.
    #[error("{value} is not a finite number")]
    NotFinite {
        /// The value given.
        value: f64,
    },
    /// Below the declared `min`.
    #[error("{value} is below min = {min}")]
    BelowMin {
        /// The value given.
        value: f64,
        /// The declared minimum.
        min: f64,
    },
    /// Above the declared `max`.
    #[error("{value} is above max = {max}")]
    AboveMax {
        /// The value given.
        value: f64,
        /// The declared maximum.
        max: f64,
    },
}

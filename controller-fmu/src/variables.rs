//! The one declaration of a controller's interface.
//!
//! Everything the outside world sees is derived from a `&'static [Variable]` table: the value
//! lookup of the C API, the settability rules, `modelDescription.xml` and the GUID. Declaring a
//! variable twice (once in code, once in XML) is how exporters drift out of sync; here there is no
//! second place to forget.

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
}

/// One scalar variable. The position in the controller's table is its value reference (checked
/// by a test over the registry), so a lookup from the C API is one bounds check.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Variable {
    /// FMI name (structured naming convention; plain identifiers here).
    pub name: &'static str,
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
    /// Unit name; must be one of [`crate::units::UNITS`].
    pub unit: Option<&'static str>,
    /// Inclusive lower bound enforced by the setters.
    pub min: Option<f64>,
    /// Inclusive upper bound enforced by the setters.
    pub max: Option<f64>,
    /// Human-readable description, including the paper's symbol and equation.
    pub description: &'static str,
}

impl Variable {
    /// The one constructor every kind below specializes: a Real continuous variable without
    /// start, unit or bounds.
    const fn real(
        name: &'static str,
        vr: u32,
        causality: Causality,
        description: &'static str,
    ) -> Self {
        Variable {
            name,
            vr,
            kind: Kind::Real,
            causality,
            variability: Variability::Continuous,
            start: None,
            unit: None,
            min: None,
            max: None,
            description,
        }
    }

    /// A Real input with start value 0 (the master should set it before the first step).
    pub const fn input(
        name: &'static str,
        vr: u32,
        unit: &'static str,
        description: &'static str,
    ) -> Self {
        Variable {
            start: Some(0.0),
            unit: Some(unit),
            ..Self::real(name, vr, Causality::Input, description)
        }
    }

    /// A Real output.
    pub const fn output(
        name: &'static str,
        vr: u32,
        unit: &'static str,
        description: &'static str,
    ) -> Self {
        Variable {
            unit: Some(unit),
            ..Self::real(name, vr, Causality::Output, description)
        }
    }

    /// A tunable Real parameter.
    pub const fn tunable(
        name: &'static str,
        vr: u32,
        start: f64,
        unit: &'static str,
        description: &'static str,
    ) -> Self {
        Variable {
            variability: Variability::Tunable,
            start: Some(start),
            unit: Some(unit),
            ..Self::real(name, vr, Causality::Parameter, description)
        }
    }

    /// A fixed Real parameter (structural: changes the realization, so only before initialization).
    pub const fn fixed(
        name: &'static str,
        vr: u32,
        start: f64,
        unit: &'static str,
        description: &'static str,
    ) -> Self {
        Variable {
            variability: Variability::Fixed,
            ..Variable::tunable(name, vr, start, unit, description)
        }
    }

    /// A fixed Integer parameter.
    pub const fn fixed_integer(
        name: &'static str,
        vr: u32,
        start: i32,
        description: &'static str,
    ) -> Self {
        Variable {
            kind: Kind::Integer,
            variability: Variability::Fixed,
            start: Some(start as f64),
            ..Self::real(name, vr, Causality::Parameter, description)
        }
    }

    /// A Boolean parameter (tunable or fixed).
    pub const fn boolean(
        name: &'static str,
        vr: u32,
        start: bool,
        tunable: bool,
        description: &'static str,
    ) -> Self {
        Variable {
            kind: Kind::Boolean,
            variability: if tunable {
                Variability::Tunable
            } else {
                Variability::Fixed
            },
            start: Some(if start { 1.0 } else { 0.0 }),
            ..Self::real(name, vr, Causality::Parameter, description)
        }
    }

    /// A read-only Real calculated parameter (derived from other parameters).
    pub const fn calculated(
        name: &'static str,
        vr: u32,
        unit: &'static str,
        description: &'static str,
    ) -> Self {
        Variable {
            variability: Variability::Tunable,
            unit: Some(unit),
            ..Self::real(name, vr, Causality::CalculatedParameter, description)
        }
    }

    /// The same variable with bounds.
    pub const fn range(self, min: Option<f64>, max: Option<f64>) -> Self {
        Variable { min, max, ..self }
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
    pub fn check(&self, value: f64) -> Result<(), String> {
        if !value.is_finite() {
            return Err(format!("{value} is not a finite number"));
        }
        if let Some(min) = self.min
            && value < min
        {
            return Err(format!("{value} is below min = {min}"));
        }
        if let Some(max) = self.max
            && value > max
        {
            return Err(format!("{value} is above max = {max}"));
        }
        Ok(())
    }
}

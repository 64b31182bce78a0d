//! The modelDescription.xml attribute values of a `<ScalarVariable>` (FMI 2.0 §2.2.7), with
//! their exact XML spellings, shared by the writer (exporter) and the reader (importer).

/// An enumerated XML attribute: every value and its spelling, from one table.
pub trait XmlName: Sized + Copy + PartialEq + 'static {
    /// Every value, in the order of the standard.
    const ALL: &'static [Self];

    /// The attribute value as written in modelDescription.xml.
    fn xml(self) -> &'static str;

    /// The value with this exact (case-sensitive) spelling, `None` for anything else.
    fn from_xml(text: &str) -> Option<Self> {
        Self::ALL.iter().copied().find(|v| v.xml() == text)
    }
}

/// One enum per attribute, its spellings and its XSD default (where the schema has one) in a
/// single declaration, so the parsing direction cannot forget a value the writing one knows.
macro_rules! xml_enum {
    (
        $(#[$doc:meta])* $enum:ident {
            $($(#[$vdoc:meta])* $variant:ident = $xml:literal,)*
        }
        $(default = $default:ident;)?
    ) => {
        $(#[$doc])*
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
        pub enum $enum {
            $($(#[$vdoc])* $variant,)*
        }

        $(
            impl Default for $enum {
                /// The XSD default, the value of an absent attribute.
                fn default() -> Self {
                    Self::$default
                }
            }
        )?

        impl XmlName for $enum {
            const ALL: &'static [Self] = &[$(Self::$variant),*];

            fn xml(self) -> &'static str {
                match self {
                    $(Self::$variant => $xml,)*
                }
            }
        }

        impl std::fmt::Display for $enum {
            fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str(self.xml())
            }
        }
    };
}

xml_enum! {
    /// `causality`: how a variable is visible from outside the FMU. The XSD default (an absent
    /// attribute) is `local`.
    Causality {
        /// Set from outside before (and, if tunable, during) the simulation.
        Parameter = "parameter",
        /// Derived from parameters by the FMU; read-only.
        CalculatedParameter = "calculatedParameter",
        /// Set by the master at communication points.
        Input = "input",
        /// Computed by the FMU; may be connected to other models.
        Output = "output",
        /// Internal, exposed for inspection; read-only.
        Local = "local",
        /// The independent variable (time); at most one per FMU.
        Independent = "independent",
    }
    default = Local;
}

xml_enum! {
    /// `variability`: when a variable's value may change. The XSD default (an absent attribute)
    /// is `continuous`, which is legal only for Real variables.
    Variability {
        /// Never changes.
        Constant = "constant",
        /// Changes only before initialization ends.
        Fixed = "fixed",
        /// May also change between steps, at event instants.
        Tunable = "tunable",
        /// Changes only at events (in Co-Simulation: at communication points).
        Discrete = "discrete",
        /// May change at any time (Real variables only).
        Continuous = "continuous",
    }
    default = Continuous;
}

xml_enum! {
    /// `initial`: how the start value is used during initialization. It has no single default;
    /// the standard derives it from causality and variability.
    Initial {
        /// The start value is the value.
        Exact = "exact",
        /// The start value is a guess the FMU may improve during initialization.
        Approx = "approx",
        /// The FMU computes the value during initialization; no start value is declared.
        Calculated = "calculated",
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The spellings of the FMI 2.0 XSD (fmi2ScalarVariable.xsd), written out independently of
    /// the enums.
    #[test]
    fn spellings_are_those_of_the_schema_and_round_trip() {
        fn check<T: XmlName + std::fmt::Debug>(schema: &[&str]) {
            let ours: Vec<&str> = T::ALL.iter().map(|v| v.xml()).collect();
            assert_eq!(ours, schema);
            for v in T::ALL {
                assert_eq!(T::from_xml(v.xml()), Some(*v));
            }
            assert_eq!(T::from_xml(""), None);
            assert_eq!(T::from_xml(&schema[0].to_uppercase()), None);
        }
        check::<Causality>(&[
            "parameter",
            "calculatedParameter",
            "input",
            "output",
            "local",
            "independent",
        ]);
        check::<Variability>(&["constant", "fixed", "tunable", "discrete", "continuous"]);
        check::<Initial>(&["exact", "approx", "calculated"]);
    }

    #[test]
    fn defaults_are_those_of_the_schema() {
        assert_eq!(Causality::default(), Causality::Local);
        assert_eq!(Variability::default(), Variability::Continuous);
        assert_eq!(
            Causality::CalculatedParameter.to_string(),
            "calculatedParameter"
        );
    }
}

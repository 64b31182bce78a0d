//! The units the FMUs use, with their SI base-unit exponents for `<UnitDefinitions>`.
//!
//! Importers convert between units only through the `<BaseUnit>` exponents, so each unit a variable
//! names must be defined here: the controllers' registry test checks their static tables, and a
//! plant whose model file names an unknown unit fails to build its description. Only the units a
//! model actually uses are written into its modelDescription. The plants' model files write
//! products with `*` (`N*m`), the controllers with `.` (`N.m`): both spellings are defined, with
//! the same exponents, so each FMU shows its signals exactly as its source names them.

/// A unit: name plus exponents of kg, m, s, A, K, mol, cd, rad (the FMI 2.0 `BaseUnit` attributes).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Unit {
    /// The name variables refer to.
    pub name: &'static str,
    /// Exponents in the order kg, m, s, A, K, mol, cd, rad.
    pub exponents: [i8; 8],
}

const fn u(name: &'static str, exponents: [i8; 8]) -> Unit {
    Unit { name, exponents }
}

/// Every unit a model may use. `1` is dimensionless (normalized PWM, ratios).
pub const UNITS: &[Unit] = &[
    u("1", [0, 0, 0, 0, 0, 0, 0, 0]),
    u("s", [0, 0, 1, 0, 0, 0, 0, 0]),
    u("m", [0, 1, 0, 0, 0, 0, 0, 0]),
    u("rad", [0, 0, 0, 0, 0, 0, 0, 1]),
    u("rad/s", [0, 0, -1, 0, 0, 0, 0, 1]),
    u("rad/s2", [0, 0, -2, 0, 0, 0, 0, 1]),
    u("V", [1, 2, -3, -1, 0, 0, 0, 0]),
    u("V/rad", [1, 2, -3, -1, 0, 0, 0, -1]),
    u("N", [1, 1, -2, 0, 0, 0, 0, 0]),
    u("N.m", [1, 2, -2, 0, 0, 0, 0, 0]),
    u("N*m", [1, 2, -2, 0, 0, 0, 0, 0]),
    u("m/s", [0, 1, -1, 0, 0, 0, 0, 0]),
    u("kg", [1, 0, 0, 0, 0, 0, 0, 0]),
    u("kg.m2", [1, 2, 0, 0, 0, 0, 0, 0]),
    u("m/s2", [0, 1, -2, 0, 0, 0, 0, 0]),
    u("1/m", [0, -1, 0, 0, 0, 0, 0, 0]),
    u("1/(m.s)", [0, -1, -1, 0, 0, 0, 0, 0]),
    u("N/m", [1, 0, -2, 0, 0, 0, 0, 0]),
    u("1/s", [0, 0, -1, 0, 0, 0, 0, 0]),
    u("Hz", [0, 0, -1, 0, 0, 0, 0, 0]),
    u("1/s2", [0, 0, -2, 0, 0, 0, 0, 0]),
    u("1/s3", [0, 0, -3, 0, 0, 0, 0, 0]),
];

/// Looks a unit up by name.
pub fn find(name: &str) -> Option<&'static Unit> {
    UNITS.iter().find(|unit| unit.name == name)
}

/// The `<Unit>` element for one unit.
pub fn xml(unit: &Unit) -> String {
    const NAMES: [&str; 8] = ["kg", "m", "s", "A", "K", "mol", "cd", "rad"];
    let attrs: String = NAMES
        .iter()
        .zip(unit.exponents)
        .filter(|(_, e)| *e != 0)
        .map(|(n, e)| format!(" {n}=\"{e}\""))
        .collect();
    if attrs.is_empty() {
        format!("    <Unit name=\"{}\"/>\n", unit.name)
    } else {
        format!(
            "    <Unit name=\"{}\">\n      <BaseUnit{attrs}/>\n    </Unit>\n",
            unit.name
        )
    }
}

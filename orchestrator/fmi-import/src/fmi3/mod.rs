//! FMI 3.0 Co-Simulation import: the C types ([`abi`]), the description ([`description`]),
//! the binary ([`library`]) and one instance ([`instance`]). Everything version-neutral (the
//! archive, the log sink, the step outcome, the neutral `ModelDescription`) is the FMI 2 code's.

pub mod abi;
pub mod description;
pub mod instance;
pub mod library;

pub use instance::Instance3;
pub use library::Library3;

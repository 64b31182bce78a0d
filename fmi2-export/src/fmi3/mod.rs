//! FMI 3.0 Co-Simulation over the same models, instances and snapshots as the FMI 2 layer.
//!
//! - [`description`]: the FMI 3 `modelDescription.xml` and `instantiationToken` from the same
//!   [`crate::model::ModelInfo`];
//! - [`legality`]: the one FMI 3 legal-call table, with the Step Mode rule;
//! - [`capi`]: the 75 `fmi3*` functions, exported by a family's cdylib through
//!   [`crate::export_fmi3!`] beside the `fmi2*` ones.

pub mod capi;
pub mod description;
mod export;
pub mod legality;

/// The FMI 3.0 C types.
pub use fmi3_abi as abi;

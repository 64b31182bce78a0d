//! The papers' controllers as FMI 2.0 Co-Simulation FMUs, on the `fmi2-export` layer.
//!
//! A controller is a [`controller::Controller`] plus a static [`controller::ControllerInfo`]
//! holding its variable table; [`registry::CONTROLLERS`] lists them. From that one declaration
//! the export layer derives the C API ([`capi`], exported here by [`fmi2_export::export_fmi2!`]),
//! `modelDescription.xml` and the GUID, the documentation and the `.fmu` archive ([`package`]).
//! The shared library exports the `fmi2*` symbols once and serves every controller, choosing by
//! GUID at `fmi2Instantiate`.

#![cfg_attr(
    not(test),
    deny(clippy::unwrap_used, clippy::expect_used, clippy::panic, clippy::todo)
)]

pub mod controllers;
pub mod math;
pub mod package;
pub mod registry;

/// What a controller implements: the export layer's model interface, under the names this
/// family's code reads best with.
pub mod controller {
    pub use fmi2_export::model::{Factory, Model as Controller, ModelInfo as ControllerInfo};

    /// `generationTool` of every controller FMU's `modelDescription.xml`.
    pub const GENERATION_TOOL: &str = "controller-fmu";
}

pub use fmi2_export::{
    description, instance, logging, reference, resources, snapshot, units, variables,
};

/// The FMI 2.0 C types (re-exported so that Rust code driving this crate's C API, such as tests
/// and benchmarks, needs no second dependency).
pub use fmi2_export::fmi2;

fmi2_export::export_fmi2!(crate::registry::Controllers);
fmi2_export::export_fmi3!(crate::registry::Controllers);

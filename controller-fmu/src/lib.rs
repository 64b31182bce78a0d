//! FMI 2.0 Co-Simulation export layer and the papers' controllers.
//!
//! A controller is a [`controller::Controller`] plus a static [`controller::ControllerInfo`]
//! holding its variable table; [`registry::CONTROLLERS`] lists them. From that one declaration
//! come the C API ([`capi`]), `modelDescription.xml` and the GUID ([`description`]) and the
//! `.fmu` archive ([`package`]). The shared library exports the `fmi2*` symbols once and serves
//! every controller, choosing by GUID at `fmi2Instantiate`.

#![cfg_attr(
    not(test),
    deny(clippy::unwrap_used, clippy::expect_used, clippy::panic, clippy::todo)
)]

pub mod capi;
pub mod controller;
pub mod controllers;
pub mod description;
pub mod instance;
pub mod logging;
pub mod math;
pub mod package;
pub mod reference;
pub mod registry;
pub mod resources;
pub mod snapshot;
pub mod units;
pub mod variables;

/// The FMI 2.0 C types, from the crate the importer uses too, so both sides of the C API are
/// written against one set of declarations; re-exported so that Rust code driving this crate's
/// C API (tests, benchmarks, design tools) needs no second dependency.
pub use fmi2_abi as fmi2;

//! The FMI 2.0 Co-Simulation export layer every FMU family of this workspace is built on.
//!
//! A family (the controllers, the MuJoCo plants) supplies models: a [`model::Model`] (the
//! behaviour) and a [`model::ModelInfo`] (the variable table and experiment defaults), and a
//! [`model::Family`] that finds the model a master asks for by GUID. Everything FMI-specific is
//! here, once:
//!
//! - [`fmi3`]: the same models as FMI 3.0 Co-Simulation FMUs (description, token, legal-call
//!   table, the `fmi3*` functions exported through [`export_fmi3!`]);
//! - [`capi`]: the `fmi2*` functions, exported by the family's cdylib through
//!   [`export_fmi2!`]: pointer checks, panic containment, logging;
//! - [`legality`]: the one table of which call is legal in which phase, checked in one place;
//! - [`instance`]: the state machine around a model (settability, bounds, time, snapshots);
//! - [`variables`], [`units`], [`description`]: the variable table, `modelDescription.xml` and
//!   the GUID derived from it;
//! - [`snapshot`]: the versioned, checked FMU-state byte format;
//! - [`error`]: [`ModelError`], why a model refused a call; [`phase`]: the instance's phases;
//! - [`logging`], [`resources`]: the master's logger, `fmuResourceLocation`;
//! - [`reference`], [`package`], [`packager`]: the variable documentation, the `.fmu` archive and
//!   the packager command every family ships.

#![cfg_attr(
    not(test),
    deny(clippy::unwrap_used, clippy::expect_used, clippy::panic, clippy::todo)
)]

pub mod capi;
pub mod capture;
pub mod description;
pub mod error;
mod export;
pub mod fmi3;
pub mod instance;
mod key;
pub mod legality;
pub mod logging;
pub mod model;
pub mod package;
pub mod packager;
pub mod phase;
mod pointers;
pub mod reference;
pub mod resources;
pub mod snapshot;
mod state_calls;
pub mod units;
pub mod variables;

/// The FMI 2.0 C types, from the crate the importer uses too, so both sides of the C API are
/// written against one set of declarations.
pub use fmi2_abi as fmi2;

pub use error::ModelError;

//! The MuJoCo plants as FMI 2.0 Co-Simulation FMUs, on the `fmi2-export` layer.
//!
//! Each plant FMU wraps one model file of `models/` through the plant API (`mujoco-plant`): its
//! inputs are the model's actuators, its outputs the sensors, its parameters the plant API's
//! perturbations ([`layout`]). [`registry::PLANTS`] lists them; one shared library serves all
//! of them and picks the plant at `fmi2Instantiate` by the GUID of the description it rebuilds
//! from the model file in the FMU's `resources/` ([`registry::Plants`]). The archive carries
//! MuJoCo's own library next to this one ([`package`]), so it runs anywhere.

#![cfg_attr(
    not(test),
    deny(clippy::unwrap_used, clippy::expect_used, clippy::panic, clippy::todo)
)]

pub mod layout;
pub mod model;
pub mod package;
pub mod registry;

pub use fmi2_export::fmi2;

fmi2_export::export_fmi2!(crate::registry::Plants);
fmi2_export::export_fmi3!(crate::registry::Plants);

//! The hook through which an FMU runs somewhere else than in this process. The core knows one
//! host, `local`; a component whose [`Hosting::host`] names another is handed to the
//! [`ComponentHosts`] the caller gave the engine ([`super::Engine::from_system_hosted`]),
//! which returns a [`Component`] that the engine steps like any other. Nothing here knows how
//! or where that component runs.

use std::sync::Arc;

use fmi_import::Fmu;

use super::component::{Component, ComponentError};
use super::fmu::FmuSetup;
use crate::system::model::Hosting;

/// An FMU to host, with everything its host needs to make it the component the engine would
/// have made in-process ([`super::fmu_component`] of `setup`).
#[derive(Debug)]
pub struct HostedFmu<'a> {
    /// The FMU as the engine loaded it (for its path and model description).
    pub fmu: &'a Arc<Fmu>,
    pub hosting: &'a Hosting,
    pub setup: FmuSetup<'a>,
}

/// Makes components of the hosts it knows. Given to the engine by whoever owns the process
/// (`cosim run`, a sweep), so that the core itself starts nothing.
pub trait ComponentHosts: Send + Sync + std::fmt::Debug {
    /// The component of `fmu` on `fmu.hosting.host`, ready for the initialization passes: in
    /// initialization mode, its parameters set. An unknown host is an error naming it and the
    /// hosts there are.
    fn host(&self, fmu: &HostedFmu<'_>) -> Result<Box<dyn Component>, ComponentError>;
}

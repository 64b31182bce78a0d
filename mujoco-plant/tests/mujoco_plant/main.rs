//! The integration tests of this crate, in one test binary (one link instead of 5): one
//! module per concern.

mod api;
mod beam;
mod common;
mod crane;
mod neuroarm;
mod perturbations;

//! The integration tests of this crate, in one test binary (one link instead of 8): one
//! module per concern.

mod behaviour;
mod catalog;
mod common;
mod descriptions;
mod fmi3;
mod frequency;
mod fuzz;
mod limits;
mod sources;
mod state_machine;

//! The integration tests of this crate, in one test binary (one link instead of 5): one
//! module per concern.

mod common;
mod physics;
mod state;
mod stepping;
mod threads;
mod variables;

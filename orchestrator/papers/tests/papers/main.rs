//! The integration tests of this crate, in one test binary (one link instead of 3): one
//! module per concern.

mod papers;
mod stability;
mod verdicts;

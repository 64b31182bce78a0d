//! The integration tests of this crate, in one test binary (one link instead of 2): one
//! module per concern.

mod papers;
mod stability;

//! The integration tests of this crate, in one test binary (one link instead of 9): one
//! module per concern.

mod cli;
mod memory;
mod monte_carlo;
mod recording;
mod reproduce;
mod ssp_export;
mod ssp_run;
mod study;
mod sweep;
mod watch;

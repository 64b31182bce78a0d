//! The papers' controllers, one file each, plus the shared pieces.

pub mod computed_torque;
pub mod fo_lag;
pub mod fopd;
pub mod fopi;
pub mod limits;
pub mod linear;
pub mod pd;
pub mod pi;
pub mod pid;
pub mod siso;

//! The papers' controllers, one file each.

pub mod limits;
pub mod pi;

//! Control mathematics for the co-simulation toolkit: rational and fractional-order transfer
//! functions on `s = jω`, margins and sensitivity peaks refined by root finding, exact time
//! responses of rational loops, rational approximations of fractional operators (Oustaloup,
//! Padé), step metrics, and the design methods of the four papers.
//!
//! Everything here is pure (no I/O; the Bode plots are drawn by `cosim-outputs`), so the run-time controllers can reuse the
//! approximations and the command line can reuse the designs.

pub mod analysis;
pub mod approx;
pub mod catalog;
pub mod design;
pub mod error;
pub mod freq;
pub mod jet;
pub mod margins;
pub mod metrics;
pub mod numeric;
pub mod nyquist;
pub mod poly;
pub mod response;
pub mod statespace;
pub mod tf;
pub mod waveform;
pub mod zpk;

pub use error::{Error, Result};
pub use tf::Tf;

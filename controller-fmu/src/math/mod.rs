//! Run-time numerics of the controllers. The approximations (Oustaloup, Padé) and the
//! state-space algebra are control-math's, the same code the design tools tune and analyse with,
//! so an FMU steps exactly the law that was designed; this module adds only what run time needs
//! on top: the FMUs' parameter checks and messages, the cached exact-ZOH block that steps without
//! allocating, and the Grünwald–Letnikov weights (a discrete form control-math has no use for).

pub mod fractional;
pub mod lti;

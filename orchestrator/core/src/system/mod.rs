//! Systems: what the engine runs, in three steps kept apart.
//!
//! 1. [`model`]: the typed description — components (FMUs, native MuJoCo plants, sources),
//!    connections between typed ports, additive disturbances, the experiment. Readers make one:
//!    `cosim-scenario` of a TOML scenario (and of a system built in code), `cosim-ssp` of an
//!    SSP file. [`plant`] holds a native plant's section, perturbations and loads.
//! 2. [`wiring`]: resolving the connections against the components' interfaces — types, units,
//!    the bus layout, unconnected inputs, the Gauss–Seidel order, algebraic loops. Pure.
//! 3. [`crate::engine::Engine`]: instantiates the components and steps them.
//!
//! Naming: every port is `<component>.<variable>`, which is also its CSV column. The legacy
//! form maps onto it without renaming anything: the native plant is the component `plant`, the
//! references are the outputs of one source component `ref`, a controller is a component of its
//! name.

pub mod model;
pub mod plant;
pub mod wiring;

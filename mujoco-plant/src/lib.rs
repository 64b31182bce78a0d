//! Plant API over MuJoCo for co-simulation.
//!
//! A [`Plant`] wraps one MJCF model: its actuators are the named inputs, its sensors the named
//! outputs, each with a unit declared in the model file (see [`SignalInfo`] and the
//! `models/README.md` of the repository). A plant advances by communication steps of a whole
//! number of MuJoCo steps, and its outputs always describe the state at the end of the step.
//!
//! Robustness studies need no edited copies of the model files: the builder applies
//! [`Perturbation`]s (link mass scaling, added point masses, actuator gain errors, Coulomb
//! friction, gravity off) and input delays, and [`Disturbance`]s (step or impulse loads on a
//! joint or body at a given time) act as physical forces. [`PlantState`] snapshots restore a
//! plant bit-identically. A step that MuJoCo flags (instability, bad state) is an error, never a
//! silent reset.
//!
//! ```no_run
//! # fn main() -> Result<(), mujoco_plant::PlantError> {
//! let mut crane = mujoco_plant::Plant::builder("models/crane3d.xml").comm_step(0.01).build()?;
//! let ux = crane.input_index("ux")?;
//! let x = crane.output_index("x")?;
//! crane.set_input(ux, 0.5);
//! for _ in 0..100 {
//!     crane.step()?;
//! }
//! println!("x after 1 s: {} {}", crane.output_values()[x], crane.outputs()[x].unit);
//! # Ok(())
//! # }
//! ```

mod builder;
mod check;
mod delay;
mod disturbance;
mod error;
mod names;
mod perturb;
mod plant;
mod scene;
mod signals;
mod state;
mod warnings;

pub use builder::PlantBuilder;
pub use disturbance::Disturbance;
pub use error::PlantError;
pub use perturb::Perturbation;
pub use plant::{Plant, ScalarJoint};
pub use scene::{POSE_LEN, Scene, SceneGeom, Shape};
pub use signals::SignalInfo;
pub use state::PlantState;
pub use warnings::keep_mujoco_log_out_of_the_working_directory;

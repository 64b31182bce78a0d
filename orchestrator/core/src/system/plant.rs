//! A native MuJoCo plant as a system holds it: the model file and the perturbations of a
//! robustness study, applied without editing the MJCF. Scenario files spell it `[plant]`
//! (hence the serde derives, which name the TOML keys); SSP annotations and code build it too.

use std::collections::BTreeMap;
use std::path::PathBuf;

use serde::Deserialize;

fn yes() -> bool {
    true
}

/// The plant and the perturbations of a robustness study, applied without editing the MJCF.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlantSection {
    /// MJCF model file.
    pub model: PathBuf,
    /// Body name → factor on its mass and inertia (paper 001's +10/20/30 % links).
    #[serde(default)]
    pub mass_scale: BTreeMap<String, f64>,
    /// Actuator name → factor on its gain (paper 002's gain errors ×2/×4/×8).
    #[serde(default)]
    pub gain_scale: BTreeMap<String, f64>,
    /// Plant input → delay in communication steps (`"*"` for every input).
    #[serde(default)]
    pub input_delay: BTreeMap<String, usize>,
    /// Joint name → Coulomb friction [N or N·m] (paper 002's dead zone; off in the models).
    #[serde(default)]
    pub friction: BTreeMap<String, f64>,
    /// Joint name → armature [kg or kg·m²] (the crane drives' reflected inertia, which sets
    /// paper 002's time constant T = (m + armature)/b).
    #[serde(default)]
    pub armature: BTreeMap<String, f64>,
    /// `false` switches the model's gravity off (the papers' linear models have none: paper
    /// 000's decoupled motors, for example).
    #[serde(default = "yes")]
    pub gravity: bool,
    /// Point masses attached to bodies (paper 003's 2 g tip mass).
    #[serde(default)]
    pub point_mass: Vec<PointMass>,
    /// Loads on joints or bodies: steps and impulses (paper 001's load step, paper 003's hit).
    #[serde(default)]
    pub load: Vec<Load>,
    /// Joint name → initial position [rad or m] (paper 001's q0 = (0, 0, π/4)).
    #[serde(default)]
    pub initial_position: BTreeMap<String, f64>,
    /// Joint name → initial velocity [rad/s or m/s].
    #[serde(default)]
    pub initial_velocity: BTreeMap<String, f64>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PointMass {
    pub body: String,
    /// [kg]
    pub mass: f64,
    /// Position in the body frame [m].
    #[serde(default)]
    pub pos: [f64; 3],
}

/// A load acting on the plant as a physical force (not through an actuator).
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum Load {
    /// Generalized force `value` (N or N·m) on `joint` from `time` on.
    JointStep {
        joint: String,
        time: f64,
        value: f64,
    },
    /// Generalized impulse (N·s or N·m·s) on `joint` at `time`.
    JointImpulse {
        joint: String,
        time: f64,
        impulse: f64,
    },
    /// Force (N) and torque (N·m), world frame, on `body` from `time` on.
    BodyStep {
        body: String,
        time: f64,
        #[serde(default)]
        force: [f64; 3],
        #[serde(default)]
        torque: [f64; 3],
    },
    /// Impulse (N·s) and angular impulse (N·m·s), world frame, on `body` at `time`.
    BodyImpulse {
        body: String,
        time: f64,
        #[serde(default)]
        impulse: [f64; 3],
        #[serde(default)]
        angular_impulse: [f64; 3],
    },
}

impl Load {
    /// When the load starts.
    pub fn time(&self) -> f64 {
        match self {
            Load::JointStep { time, .. }
            | Load::JointImpulse { time, .. }
            | Load::BodyStep { time, .. }
            | Load::BodyImpulse { time, .. } => *time,
        }
    }

    /// "joint_step on q1" and the like.
    pub fn describe(&self) -> String {
        match self {
            Load::JointStep { joint, .. } => format!("joint_step on {joint}"),
            Load::JointImpulse { joint, .. } => format!("joint_impulse on {joint}"),
            Load::BodyStep { body, .. } => format!("body_step on {body}"),
            Load::BodyImpulse { body, .. } => format!("body_impulse on {body}"),
        }
    }
}

impl PlantSection {
    /// The nominal plant of an MJCF model: no perturbation, no load, gravity on.
    pub fn new(model: impl Into<PathBuf>) -> Self {
        Self {
            model: model.into(),
            mass_scale: BTreeMap::new(),
            gain_scale: BTreeMap::new(),
            input_delay: BTreeMap::new(),
            friction: BTreeMap::new(),
            armature: BTreeMap::new(),
            gravity: true,
            point_mass: Vec::new(),
            load: Vec::new(),
            initial_position: BTreeMap::new(),
            initial_velocity: BTreeMap::new(),
        }
    }
}

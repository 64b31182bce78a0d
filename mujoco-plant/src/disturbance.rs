//! External disturbances: step or impulse loads on a joint or a body, scheduled in time.
//!
//! They are applied through MuJoCo's `qfrc_applied` / `xfrc_applied`, i.e. as physical forces,
//! not by adding to the control input, so they also act where no actuator is (the coil-2 hit of
//! paper 003 lands on the beam, the load step of paper 001 on joint 1 behind its controller).

use mujoco_rs::prelude::{MjData, MjModel, MjtObjBase as mjtObj};

use crate::check::{finite, unknown};
use crate::error::PlantError;
use crate::names;

/// A scheduled load on a joint or a body.
#[derive(Debug, Clone, PartialEq)]
pub struct Disturbance {
    target: Target,
    timing: Timing,
    /// Joint: `[value, 0, 0, 0, 0, 0]`; body: force (world frame, N) then torque (N·m).
    load: [f64; 6],
}

#[derive(Debug, Clone, PartialEq)]
enum Target {
    Joint(String),
    Body(String),
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Timing {
    /// On from `at` for ever.
    Step { at: f64 },
    /// The load is an impulse (N·s, N·m·s) delivered within the one MuJoCo step that starts
    /// nearest `at`, as a force of impulse / timestep: the momentum change is exact whatever
    /// the timestep.
    Impulse { at: f64 },
}

impl Disturbance {
    /// A generalized force `value` (N on a slide joint, N·m on a hinge) on `joint` from time
    /// `at` on: paper 001's unit load step on joint 1.
    pub fn joint_step(joint: impl Into<String>, at: f64, value: f64) -> Self {
        Self {
            target: Target::Joint(joint.into()),
            timing: Timing::Step { at },
            load: [value, 0.0, 0.0, 0.0, 0.0, 0.0],
        }
    }

    /// A generalized impulse `impulse` (N·s or N·m·s) on `joint` at time `at`.
    pub fn joint_impulse(joint: impl Into<String>, at: f64, impulse: f64) -> Self {
        Self {
            target: Target::Joint(joint.into()),
            timing: Timing::Impulse { at },
            load: [impulse, 0.0, 0.0, 0.0, 0.0, 0.0],
        }
    }

    /// A force (N) and torque (N·m), world frame, at the centre of mass of `body` from `at` on.
    pub fn body_step(body: impl Into<String>, at: f64, force: [f64; 3], torque: [f64; 3]) -> Self {
        Self {
            target: Target::Body(body.into()),
            timing: Timing::Step { at },
            load: concat(force, torque),
        }
    }

    /// An impulse (N·s) and angular impulse (N·m·s), world frame, at the centre of mass of
    /// `body` at time `at`: e.g. the coil-2 hit of paper 003 on body `magnet2`.
    pub fn body_impulse(
        body: impl Into<String>,
        at: f64,
        impulse: [f64; 3],
        angular_impulse: [f64; 3],
    ) -> Self {
        Self {
            target: Target::Body(body.into()),
            timing: Timing::Impulse { at },
            load: concat(impulse, angular_impulse),
        }
    }

    /// Resolves names against the model.
    pub(crate) fn resolve(
        &self,
        path: &std::path::Path,
        model: &MjModel,
    ) -> Result<Resolved, PlantError> {
        let at = match self.timing {
            Timing::Step { at } | Timing::Impulse { at } => at,
        };
        finite("disturbance time", at)?;
        for v in self.load {
            finite("disturbance load", v)?;
        }
        let slot = match &self.target {
            Target::Joint(name) => {
                let id = names::id(model, mjtObj::mjOBJ_JOINT, name)
                    .filter(|&id| model.jnt_type()[id] as u32 >= 2)
                    .ok_or_else(|| {
                        unknown(
                            path,
                            model,
                            "hinge or slide joint",
                            mjtObj::mjOBJ_JOINT,
                            name,
                        )
                    })?;
                Slot::Dof(model.jnt_dofadr()[id] as usize)
            }
            Target::Body(name) => Slot::Body(
                names::id(model, mjtObj::mjOBJ_BODY, name)
                    .filter(|&id| id > 0)
                    .ok_or_else(|| unknown(path, model, "body", mjtObj::mjOBJ_BODY, name))?,
            ),
        };
        Ok(Resolved {
            slot,
            timing: self.timing,
            load: self.load,
        })
    }
}

fn concat(a: [f64; 3], b: [f64; 3]) -> [f64; 6] {
    [a[0], a[1], a[2], b[0], b[1], b[2]]
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Slot {
    Dof(usize),
    Body(usize),
}

/// A disturbance with its model addresses.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Resolved {
    slot: Slot,
    timing: Timing,
    load: [f64; 6],
}

/// Writes the loads active during the MuJoCo step that starts at `t` into `qfrc_applied` /
/// `xfrc_applied`. Every targeted entry is rewritten each step, so loads switch off exactly.
pub(crate) fn apply(resolved: &[Resolved], data: &mut MjData<Box<MjModel>>, t: f64, dt: f64) {
    for r in resolved {
        match r.slot {
            Slot::Dof(dof) => data.qfrc_applied_mut()[dof] = 0.0,
            Slot::Body(body) => data.xfrc_applied_mut()[body] = [0.0; 6],
        }
    }
    for r in resolved {
        let scale = match r.timing {
            // Half a step of slack absorbs the rounding of accumulated time.
            Timing::Step { at } if t >= at - 0.5 * dt => 1.0,
            Timing::Impulse { at } if t >= at - 0.5 * dt && t < at + 0.5 * dt => 1.0 / dt,
            _ => continue,
        };
        match r.slot {
            Slot::Dof(dof) => data.qfrc_applied_mut()[dof] += scale * r.load[0],
            Slot::Body(body) => {
                for (f, l) in data.xfrc_applied_mut()[body].iter_mut().zip(r.load) {
                    *f += scale * l;
                }
            }
        }
    }
}

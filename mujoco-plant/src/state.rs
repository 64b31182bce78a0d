//! Whole-plant snapshots: MuJoCo's integration state plus the plant's own (held inputs, delay
//! pipelines, time), so a restored plant continues bit-identically. Used for what-if branches
//! and FMI-style get/set state in the orchestrator.

use mujoco_rs::mujoco_c::mjtState;

use crate::PlantError;
use crate::delay::InputDelay;
use crate::plant::Plant;

/// Everything MuJoCo needs to continue a simulation exactly (`mjSTATE_INTEGRATION`: time,
/// positions, velocities, activations, warm start, controls and applied forces).
const SPEC: u32 = mjtState::mjSTATE_INTEGRATION as u32;

/// A snapshot taken by [`Plant::save_state`].
#[derive(Debug, Clone, PartialEq)]
pub struct PlantState {
    pub(crate) mujoco: Box<[f64]>,
    pub(crate) inputs: Vec<f64>,
    pub(crate) delay: InputDelay,
    pub(crate) signature: u64,
}

impl Plant {
    /// Snapshot of the current state.
    pub fn save_state(&self) -> PlantState {
        PlantState {
            mujoco: self.data().state(SPEC),
            inputs: self.input_values().to_vec(),
            delay: self.delay_line().clone(),
            signature: self.model().signature(),
        }
    }

    /// Returns to a snapshot of this plant (or of one built the same way) and clears a failure.
    ///
    /// # Errors
    /// [`PlantError::StateMismatch`] when the snapshot comes from a different model.
    pub fn restore_state(&mut self, state: &PlantState) -> Result<(), PlantError> {
        if state.signature != self.model().signature() || state.inputs.len() != self.inputs().len()
        {
            return Err(PlantError::StateMismatch {
                reason: "the model signature or the number of inputs differs".to_owned(),
            });
        }
        self.restore_parts(&state.mujoco, SPEC, &state.inputs, &state.delay)
            .map_err(|e| PlantError::StateMismatch {
                reason: e.to_string(),
            })
    }
}

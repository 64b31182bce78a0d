//! Whole-plant snapshots: MuJoCo's integration state plus the plant's own (held inputs, delay
//! pipelines, time), so a restored plant continues bit-identically. Used for what-if branches
//! and FMI-style get/set state in the orchestrator.

use mujoco_rs::mujoco_c::mjtState;

use crate::delay::InputDelay;
use crate::error::PlantError;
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

impl PlantState {
    /// The snapshot as one flat vector of numbers, for containers that store states as `f64`s
    /// (the plant FMUs' versioned FMU-state format). Layout: the model signature's bits, then
    /// MuJoCo's state, the held inputs and each input's delay pipeline, each preceded by its
    /// length. [`from_f64s`](Self::from_f64s) reads it back exactly.
    pub fn to_f64s(&self) -> Vec<f64> {
        let mut v = vec![f64::from_bits(self.signature), self.mujoco.len() as f64];
        v.extend_from_slice(&self.mujoco);
        v.push(self.inputs.len() as f64);
        v.extend_from_slice(&self.inputs);
        for q in self.delay.queues() {
            v.push(q.len() as f64);
            v.extend(q.iter().copied());
        }
        v
    }

    /// Reads what [`to_f64s`](Self::to_f64s) wrote.
    ///
    /// # Errors
    /// [`PlantError::StateMismatch`] when the vector is truncated, has trailing values or a
    /// length field that is not a whole number.
    pub fn from_f64s(v: &[f64]) -> Result<Self, PlantError> {
        let bad = |why: &str| PlantError::StateMismatch {
            reason: format!("flat plant state: {why}"),
        };
        let mut rest = v;
        let mut take = |n: usize| -> Result<&[f64], PlantError> {
            if rest.len() < n {
                return Err(bad("truncated"));
            }
            let (head, tail) = rest.split_at(n);
            rest = tail;
            Ok(head)
        };
        let signature = take(1)?[0].to_bits();
        let len = |x: f64| -> Result<usize, PlantError> {
            if x.fract() == 0.0 && (0.0..=1e9).contains(&x) {
                Ok(x as usize)
            } else {
                Err(bad("a length is not a whole number"))
            }
        };
        let n = len(take(1)?[0])?;
        let mujoco: Box<[f64]> = take(n)?.into();
        let m = len(take(1)?[0])?;
        let inputs = take(m)?.to_vec();
        let mut queues = Vec::with_capacity(m);
        for _ in 0..m {
            let k = len(take(1)?[0])?;
            queues.push(take(k)?.iter().copied().collect());
        }
        if !rest.is_empty() {
            return Err(bad("trailing values"));
        }
        Ok(Self {
            mujoco,
            inputs,
            delay: InputDelay::from_queues(queues),
            signature,
        })
    }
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

//! Input transport delay of a whole number of communication steps, per input.
//!
//! Delay margins (paper 002 tests 0.05-0.25 s) are a plant property in a co-simulation: the
//! controller should not need to know about them.

use std::collections::VecDeque;

/// One FIFO per input; an empty FIFO means no delay.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct InputDelay {
    queues: Vec<VecDeque<f64>>,
}

impl InputDelay {
    /// `steps[i]` steps of delay on input i, the pipeline initially full of zeros (the
    /// actuators saw zero before t = 0).
    pub(crate) fn new(steps: &[usize]) -> Self {
        Self {
            queues: steps
                .iter()
                .map(|&k| VecDeque::from(vec![0.0; k]))
                .collect(),
        }
    }

    /// Pushes the commanded values and writes the ones to apply now into `applied`.
    pub(crate) fn shift(&mut self, commanded: &[f64], applied: &mut [f64]) {
        for ((q, &c), a) in self.queues.iter_mut().zip(commanded).zip(applied) {
            *a = match q.pop_front() {
                Some(old) => {
                    q.push_back(c);
                    old
                }
                None => c,
            };
        }
    }

    /// The pipelines, oldest value first (for flat snapshots).
    pub(crate) fn queues(&self) -> impl Iterator<Item = &VecDeque<f64>> {
        self.queues.iter()
    }

    /// Pipelines as [`queues`](Self::queues) returned them.
    pub(crate) fn from_queues(queues: Vec<VecDeque<f64>>) -> Self {
        Self { queues }
    }

    /// Empties the pipelines back to zeros.
    pub(crate) fn clear(&mut self) {
        for q in &mut self.queues {
            q.iter_mut().for_each(|v| *v = 0.0);
        }
    }
}

//! Time: the communication points and the length of each step.

use crate::system::model::Algorithm;

/// The communication points and steps. Gauss–Seidel: `t_k = start + k·h`, a step of m base
/// steps is `m·h`. Jacobi, as libcosim counts time: in integer nanoseconds, `t_k = (start_ns +
/// k·h_ns) / 1e9` and a step from `t_k` is `t_{k+m} − t_k` (its `to_double_time_point` and
/// `to_double_duration`), so that `t_k + h_k` is exactly `t_{k+1}`. For a step that is a whole
/// number of nanoseconds (`h_ns = round(h·1e9)`), these are libcosim's doubles bit for bit.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Clock {
    start: f64,
    h: f64,
    /// Jacobi: (start, h) in nanoseconds.
    ns: Option<(i128, i128)>,
}

impl Clock {
    pub(crate) fn new(algorithm: Algorithm, start: f64, h: f64) -> Self {
        let ns = (algorithm == Algorithm::Jacobi)
            .then(|| ((start * 1e9).round() as i128, (h * 1e9).round() as i128));
        Self { start, h, ns }
    }

    #[inline]
    pub(crate) fn at(&self, k: u64) -> f64 {
        match self.ns {
            None => self.start + k as f64 * self.h,
            Some((start, h)) => (start + i128::from(k) * h) as f64 / 1e9,
        }
    }

    /// The step of `m` base steps from `t_k`.
    #[inline]
    pub(crate) fn span(&self, k: u64, m: u64) -> f64 {
        match self.ns {
            None if m == 1 => self.h,
            None => m as f64 * self.h,
            Some(_) => self.at(k + m) - self.at(k),
        }
    }
}

//! Which component call the loop is in, readable from another thread. A third-party FMU that
//! hangs in `fmi2DoStep` blocks the loop where nothing in it can notice; a watchdog thread reads
//! this tracker and tells a call that does not return from a run that is merely slow. The loop
//! pays a few relaxed atomic stores per call and reads no clock.

use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};

/// A component call the engine makes while it steps.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u8)]
pub enum Call {
    SetInputs = 1,
    DoStep = 2,
    GetOutputs = 3,
    Terminate = 4,
}

impl Call {
    fn from_code(code: u64) -> Option<Self> {
        Some(match code {
            1 => Self::SetInputs,
            2 => Self::DoStep,
            3 => Self::GetOutputs,
            4 => Self::Terminate,
            _ => return None,
        })
    }

    /// The FMI 2.0 function(s) behind the call, for an FMU.
    pub fn fmi2_name(self) -> &'static str {
        match self {
            Self::SetInputs => "fmi2SetReal/Integer/Boolean (its inputs)",
            Self::DoStep => "fmi2DoStep",
            Self::GetOutputs => "fmi2GetReal/Integer/Boolean (its outputs)",
            Self::Terminate => "fmi2Terminate",
        }
    }

    /// The call in words, for a component that is not an FMU.
    pub fn name(self) -> &'static str {
        match self {
            Self::SetInputs => "setting its inputs",
            Self::DoStep => "its step",
            Self::GetOutputs => "reading its outputs",
            Self::Terminate => "terminating",
        }
    }
}

/// What the loop was doing when the tracker was read.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InCall {
    /// The component, by its index in stepping order ([`super::Engine::stepping_order`]).
    pub unit: usize,
    pub call: Call,
    /// The communication point the step in progress started from.
    pub time: f64,
}

/// The tracker's last change: a sequence number that moves at every call and what the loop is
/// in (`None`: between calls).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Reading {
    pub seq: u64,
    pub call: Option<InCall>,
}

#[derive(Debug, Default)]
struct Slots {
    seq: AtomicU64,
    /// 0 between calls, else `(unit + 1) << 8 | call`.
    current: AtomicU64,
    time: AtomicU64,
}

/// Shared by the engine (the only writer) and whoever watches it; clones share it.
#[derive(Debug, Clone, Default)]
pub struct CallTracker(Arc<Slots>);

impl CallTracker {
    /// The step in progress starts from `t`.
    #[inline]
    pub(crate) fn at(&self, t: f64) {
        self.0.time.store(t.to_bits(), Ordering::Relaxed);
    }

    #[inline]
    pub(crate) fn enter(&self, unit: usize, call: Call) {
        self.set(((unit as u64 + 1) << 8) | call as u64);
    }

    /// Between calls (the observers record, the pacer waits, the run ended).
    #[inline]
    pub(crate) fn idle(&self) {
        self.set(0);
    }

    #[inline]
    fn set(&self, current: u64) {
        self.0.current.store(current, Ordering::Relaxed);
        // One writer: a load and a store, no read-modify-write.
        let seq = self.0.seq.load(Ordering::Relaxed).wrapping_add(1);
        self.0.seq.store(seq, Ordering::Release);
    }

    /// What the loop is in now. Two readings with the same `seq` some time apart saw the loop
    /// in the same call all along.
    pub fn read(&self) -> Reading {
        let seq = self.0.seq.load(Ordering::Acquire);
        let current = self.0.current.load(Ordering::Relaxed);
        let time = f64::from_bits(self.0.time.load(Ordering::Relaxed));
        let call = Call::from_code(current & 0xff).map(|call| InCall {
            unit: usize::try_from((current >> 8).saturating_sub(1)).unwrap_or(usize::MAX),
            call,
            time,
        });
        Reading { seq, call }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_reading_names_the_call_and_moves_with_every_change() {
        let t = CallTracker::default();
        let idle = t.read();
        assert_eq!(idle.call, None);
        t.at(1.5);
        t.enter(3, Call::DoStep);
        let r = t.clone().read();
        assert_eq!(
            r.call,
            Some(InCall {
                unit: 3,
                call: Call::DoStep,
                time: 1.5
            })
        );
        assert_ne!(r.seq, idle.seq);
        t.idle();
        assert_eq!(t.read().call, None);
        assert_ne!(t.read().seq, r.seq);
    }
}

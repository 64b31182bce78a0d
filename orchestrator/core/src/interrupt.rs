//! Stopping a run from outside: a flag the engine reads at every communication point, set by
//! SIGINT or SIGTERM (or by a caller). The first signal asks the run to stop at the next
//! communication point and write its results; a second one exits at once with 128 + the signal
//! number (what was flushed of the CSV stays valid).

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

pub use signal_hook::consts::{SIGINT, SIGTERM};

/// A shared stop request; clones share it. `requested()` is one relaxed atomic load.
#[derive(Debug, Clone, Default)]
pub struct StopFlag {
    signal: Arc<AtomicUsize>,
    armed: Arc<AtomicBool>,
}

impl StopFlag {
    pub fn new() -> Self {
        Self::default()
    }

    /// Asks the run to stop, as if `signal` had arrived.
    pub fn request(&self, signal: i32) {
        self.signal.store(
            usize::try_from(signal).unwrap_or(1).max(1),
            Ordering::SeqCst,
        );
        self.armed.store(true, Ordering::SeqCst);
    }

    /// The signal that asked for the stop, if one did.
    pub fn requested(&self) -> Option<i32> {
        match self.signal.load(Ordering::Relaxed) {
            0 => None,
            s => i32::try_from(s).ok(),
        }
    }

    /// Makes SIGINT and SIGTERM set this flag; a second one of them exits the process at once
    /// with status 128 + its number.
    pub fn on_signals(&self) -> std::io::Result<()> {
        for signal in [SIGINT, SIGTERM] {
            // The shutdown action must come first: it looks at the flag before the others set it.
            signal_hook::flag::register_conditional_shutdown(
                signal,
                exit_status(signal),
                Arc::clone(&self.armed),
            )?;
            signal_hook::flag::register_usize(
                signal,
                Arc::clone(&self.signal),
                usize::try_from(signal).unwrap_or(1),
            )?;
            signal_hook::flag::register(signal, Arc::clone(&self.armed))?;
        }
        Ok(())
    }
}

/// The exit status of a process stopped by `signal`, by the shell's convention: 128 + number
/// (130 for SIGINT, 143 for SIGTERM).
pub fn exit_status(signal: i32) -> i32 {
    128 + signal
}

/// `SIGINT`, `SIGTERM`, or `signal <n>`.
pub fn signal_name(signal: i32) -> String {
    match signal {
        SIGINT => "SIGINT".into(),
        SIGTERM => "SIGTERM".into(),
        n => format!("signal {n}"),
    }
}

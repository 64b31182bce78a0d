//! Long calls (a sweep, a whole run with its files) on a thread of their own while the calling
//! thread, with the GIL released, takes it back every [`POLL`] to run Python's signal
//! handlers: an exception they raise (Ctrl-C's `KeyboardInterrupt`) requests a stop, which
//! the work sees at its next communication point.

use std::time::Duration;

use cosim_core::interrupt::StopFlag;
use pyo3::prelude::*;

/// How often the waiting thread looks at Python's signal handlers.
const POLL: Duration = Duration::from_millis(50);

/// The signal number a stop from Python is recorded under (SIGINT's, as Ctrl-C sends it).
const SIGINT: i32 = 2;

/// Runs `work` on a scoped thread, the GIL released; returns its result and the exception
/// Python's signal handlers raised meanwhile, if any (after which `stop` was requested).
pub fn polling_signals<T: Send>(
    py: Python<'_>,
    stop: &StopFlag,
    work: impl FnOnce() -> T + Send,
) -> (Option<T>, Option<PyErr>) {
    py.detach(|| {
        std::thread::scope(|scope| {
            let worker = scope.spawn(work);
            let mut raised = None;
            while !worker.is_finished() {
                std::thread::sleep(POLL);
                if raised.is_none()
                    && let Some(e) = Python::attach(|py| py.check_signals().err())
                {
                    stop.request(SIGINT);
                    raised = Some(e);
                }
            }
            // A panic in the work is reported as a missing result.
            (worker.join().ok(), raised)
        })
    })
}

//! The FMUs' log messages as records of Python's `logging`, on the logger
//! `cosim.fmu.<component>`: fmi-import forwards every message instead of printing it to stderr
//! (`fmi_import::logger::forward_messages`, switched on when the module is imported), and each
//! call into the native module hands over what was logged meanwhile, with the GIL held.

use fmi_import::logger::take_forwarded;
use pyo3::prelude::*;

/// `logging`'s level for an FMI status (OK … Pending: 0 … 5).
fn level(status: i32) -> i32 {
    match status {
        1 | 2 => 30, // Warning, Discard: WARNING
        3 => 40,     // Error: ERROR
        4 => 50,     // Fatal: CRITICAL
        _ => 20,     // OK, Pending: INFO
    }
}

/// Logs the messages forwarded since the last call. A failure of Python's logging (a handler
/// that raises) is not the caller's failure: it is reported as logging reports its own.
pub fn emit(py: Python<'_>) {
    let messages = take_forwarded();
    if messages.is_empty() {
        return;
    }
    let result = (|| -> PyResult<()> {
        let logging = py.import("logging")?;
        for m in messages {
            let logger =
                logging.call_method1("getLogger", (format!("cosim.fmu.{}", m.instance),))?;
            let category = &m.message.category;
            logger.call_method1(
                "log",
                (
                    level(m.message.status),
                    "%s: %s",
                    category,
                    &m.message.message,
                ),
            )?;
        }
        Ok(())
    })();
    if let Err(e) = result {
        e.write_unraisable(py, None);
    }
}

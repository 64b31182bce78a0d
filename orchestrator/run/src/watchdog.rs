//! A stop request the run loop cannot answer: a component's call blocks (an FMU that hangs in
//! `fmi2DoStep`), so the loop never reaches the communication point where it would stop, and a
//! SIGTERM or Ctrl-C would be ignored until SIGKILL. The watchdog waits for the stop request;
//! if the loop has not ended `grace` after it, it makes every row recorded so far reach
//! `signals.csv`, writes `run.json` with the state `interrupted` and why, and ends the process
//! with 128 + the signal's number, as an interrupted run exits. What is not written then: the
//! metrics, `plot.svg`, the end of `run.mcap` (their observers live on the blocked thread).
//!
//! Armed only where the caller owns the process (`cosim run`): a library run stopped by a
//! caller's [`StopFlag::request`] is never ended this way unless it asked for it.

use std::path::PathBuf;
use std::sync::{Arc, Condvar, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use cosim_core::interrupt::{StopFlag, exit_status, signal_name};
use cosim_outputs::rows::FlushSlot;

use crate::{RunJson, RunState, write_run_json};

/// How long the watchdog waits for the CSV writer to write what was pushed.
const FLUSH_TIMEOUT: Duration = Duration::from_secs(1);

/// What the watchdog needs to complete the recording without the loop.
#[derive(Debug)]
pub(crate) struct Blocked {
    pub run_json: PathBuf,
    pub meta: serde_json::Value,
    pub csv: FlushSlot,
    /// The run's start time and base step: the time of row k is `start + k·step`.
    pub start: f64,
    pub step: f64,
}

/// The watchdog thread; [`Watchdog::disarm`] once the loop has ended.
#[derive(Debug)]
pub(crate) struct Watchdog {
    ended: Arc<(Mutex<bool>, Condvar)>,
    thread: Option<JoinHandle<()>>,
}

impl Watchdog {
    pub(crate) fn start(stop: StopFlag, grace: Duration, blocked: Blocked) -> std::io::Result<Self> {
        let ended = Arc::new((Mutex::new(false), Condvar::new()));
        let shared = Arc::clone(&ended);
        let started = Instant::now();
        let thread = std::thread::Builder::new()
            .name("cosim-watchdog".into())
            .spawn(move || watch(&stop, grace, &blocked, &shared, started))?;
        Ok(Self {
            ended,
            thread: Some(thread),
        })
    }

    /// The loop ended by itself: the watchdog ends without doing anything.
    pub(crate) fn disarm(mut self) {
        self.end();
    }

    fn end(&mut self) {
        let (lock, cv) = &*self.ended;
        *lock.lock().unwrap_or_else(std::sync::PoisonError::into_inner) = true;
        cv.notify_all();
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

impl Drop for Watchdog {
    fn drop(&mut self) {
        self.end();
    }
}

/// How often the watchdog looks at the stop flag (a signal handler cannot wake it).
const POLL: Duration = Duration::from_millis(50);

fn watch(
    stop: &StopFlag,
    grace: Duration,
    blocked: &Blocked,
    ended: &(Mutex<bool>, Condvar),
    started: Instant,
) {
    let (lock, cv) = ended;
    let wait = |g, d| match cv.wait_timeout(g, d) {
        Ok((g, _)) => g,
        Err(p) => p.into_inner().0,
    };
    let mut done = lock.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
    let signal = loop {
        if *done {
            return;
        }
        if let Some(s) = stop.requested() {
            break s;
        }
        done = wait(done, POLL);
    };
    let deadline = Instant::now() + grace;
    while !*done {
        let left = deadline.saturating_duration_since(Instant::now());
        if left.is_zero() {
            break;
        }
        done = wait(done, left);
    }
    if *done {
        return;
    }
    // The lock stays held: should the loop end after all, it waits in `disarm` for the exit.
    let message = complete(blocked, signal, grace, started.elapsed());
    eprintln!("\ncosim: {message}");
    // SAFETY: _exit takes no pointers. It does not run exit handlers or destructors, which
    // could wait on the blocked thread; every file above is written by then.
    unsafe { libc::_exit(exit_status(signal)) }
}

/// Flushes the CSV and writes `run.json`; returns what happened, for stderr.
fn complete(blocked: &Blocked, signal: i32, grace: Duration, wall: Duration) -> String {
    let (whole, rows) = blocked
        .csv
        .get()
        .map_or((true, 0), |f| f.flush(FLUSH_TIMEOUT));
    let at = |k: u64| blocked.start + k as f64 * blocked.step;
    let holds = match rows {
        0 => "signals.csv holds no row".to_string(),
        n => format!(
            "signals.csv holds the {n} rows up to t = {} s{}",
            at(n - 1),
            if whole { "" } else { " written before the writer stalled" }
        ),
    };
    let error = format!(
        "{} arrived while a component's call blocked the run (stepping from t = {} s): the \
         loop did not reach the next communication point within {} s, so the run was ended \
         there; {holds}; the metrics, plot.svg and the end of run.mcap were not written",
        signal_name(signal),
        at(rows),
        grace.as_secs_f64()
    );
    let run = RunJson {
        meta: &blocked.meta,
        metrics: None,
        outcome: RunState::Ended {
            error: Some(error.clone()),
            rows,
            signal: Some(signal_name(signal)),
            state: "interrupted",
            wall_time_s: wall.as_secs_f64(),
        },
        profile: None,
    };
    match write_run_json(&blocked.run_json, &run) {
        Ok(()) => error,
        Err(e) => format!("{error}; {e}"),
    }
}

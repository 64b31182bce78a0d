//! A run loop that cannot answer: a component's call blocks (an FMU that hangs in
//! `fmi2DoStep`), so the loop never reaches the communication point where it would stop or
//! fail, a SIGTERM or Ctrl-C would be ignored until SIGKILL, and a run without a signal would
//! never end. The watchdog thread ends such a run from outside, in two cases:
//!
//! - **a stop request** the loop has not answered `grace` after it: `run.json` says
//!   `interrupted` and why, and the process exits with 128 + the signal's number, as an
//!   interrupted run does;
//! - **a call** that has not returned after the call timeout ([`CallWatch`], read from the
//!   engine's [`CallTracker`]): `run.json` says `fmu-hung` and names the component, the call,
//!   the time and the option, and the process exits with 1, as a failed run does.
//!
//! Either way every row recorded so far reaches `signals.csv` first. What is not written then:
//! the metrics, `plot.svg`, the end of `run.mcap` (their observers live on the blocked thread).
//! An FMU's call cannot be cancelled in-process (FMI has no such call, and its thread holds
//! the FMU's state), so the process ends with `_exit`.
//!
//! Armed only where the caller owns the process (`cosim run`): a library run is never ended
//! this way unless it asked for it ([`crate::RunOptions::stop_grace`],
//! [`crate::RunOptions::call_timeout`]).

use std::path::PathBuf;
use std::sync::{Arc, Condvar, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use cosim_core::engine::ComponentInfo;
use cosim_core::engine::calls::{CallTracker, InCall, Reading};
use cosim_core::interrupt::{StopFlag, exit_status, signal_name};
use cosim_outputs::rows::FlushSlot;

use crate::{RunJson, RunState, write_run_json};

/// How long the watchdog waits for the CSV writer to write what was pushed.
const FLUSH_TIMEOUT: Duration = Duration::from_secs(1);

/// How often the watchdog looks at the stop flag and the call tracker (a signal handler cannot
/// wake it, and the loop must not pay for waking it).
const POLL: Duration = Duration::from_millis(50);

/// When a stop request is still unanswered this long after it, the watchdog says that the loop
/// is blocked and when it will end the run (so a user, or a test, knows a second signal is
/// now the way to end it at once).
const NOTICE_AFTER: Duration = Duration::from_millis(500);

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

/// The calls to watch: the engine's tracker, the timeout, and the components in stepping order
/// (their names, kinds and files, for the message).
#[derive(Debug)]
pub(crate) struct CallWatch {
    pub tracker: CallTracker,
    pub timeout: Duration,
    pub units: Vec<ComponentInfo>,
}

/// The watchdog thread; [`Watchdog::disarm`] once the loop has ended.
#[derive(Debug)]
pub(crate) struct Watchdog {
    ended: Arc<(Mutex<bool>, Condvar)>,
    thread: Option<JoinHandle<()>>,
}

/// What the watchdog watches for.
#[derive(Debug)]
pub(crate) struct Watch {
    /// The stop request, and how long the loop has to answer it.
    pub stop: Option<(StopFlag, Duration)>,
    pub calls: Option<CallWatch>,
}

impl Watchdog {
    pub(crate) fn start(watch: Watch, blocked: Blocked) -> std::io::Result<Self> {
        let ended = Arc::new((Mutex::new(false), Condvar::new()));
        let shared = Arc::clone(&ended);
        let started = Instant::now();
        let thread = std::thread::Builder::new()
            .name("cosim-watchdog".into())
            .spawn(move || watch_loop(&watch, &blocked, &shared, started))?;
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
        *lock
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner) = true;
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

/// Why the watchdog ended the run.
enum Verdict {
    /// A stop request (this signal) the loop did not answer within the grace.
    Unanswered { signal: i32, grace: Duration },
    /// A call that did not return within the timeout.
    Hung { call: InCall, timeout: Duration },
}

/// Tracks the calls' readings: the same sequence number since `since` means the same call.
struct CallClock {
    last: Reading,
    since: Instant,
}

impl CallClock {
    /// The call that has not returned for `timeout`, if the loop is stuck in one.
    fn hung(&mut self, now: Reading, timeout: Duration) -> Option<InCall> {
        if now.seq != self.last.seq {
            self.last = now;
            self.since = Instant::now();
            return None;
        }
        now.call.filter(|_| self.since.elapsed() >= timeout)
    }
}

fn watch_loop(watch: &Watch, blocked: &Blocked, ended: &(Mutex<bool>, Condvar), started: Instant) {
    let (lock, cv) = ended;
    let mut done = lock
        .lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner);
    // The stop request: its signal, when it was seen, whether the notice went out.
    let mut request: Option<(i32, Instant, bool)> = None;
    let mut calls = watch.calls.as_ref().map(|w| {
        (
            w,
            CallClock {
                last: w.tracker.read(),
                since: Instant::now(),
            },
        )
    });
    let verdict = loop {
        if *done {
            return;
        }
        if let Some((stop, grace)) = &watch.stop {
            match &mut request {
                None => request = stop.requested().map(|s| (s, Instant::now(), false)),
                Some((signal, seen, _)) if seen.elapsed() >= *grace => {
                    break Verdict::Unanswered {
                        signal: *signal,
                        grace: *grace,
                    };
                }
                Some((signal, seen, noticed)) if !*noticed && seen.elapsed() >= NOTICE_AFTER => {
                    *noticed = true;
                    eprintln!(
                        "cosim: {}: the run has not stopped, a component's call blocks it; it \
                         ends in {:.1} s with what was recorded (a second signal ends it at once)",
                        signal_name(*signal),
                        grace.saturating_sub(seen.elapsed()).as_secs_f64()
                    );
                }
                Some(_) => {}
            }
        }
        if let Some((w, clock)) = calls.as_mut()
            && let Some(call) = clock.hung(w.tracker.read(), w.timeout)
        {
            break Verdict::Hung {
                call,
                timeout: w.timeout,
            };
        }
        done = match cv.wait_timeout(done, POLL) {
            Ok((g, _)) => g,
            Err(p) => p.into_inner().0,
        };
    };
    // The lock stays held: should the loop end after all, it waits in `disarm` for the exit.
    let units = watch.calls.as_ref().map_or(&[][..], |w| &w.units[..]);
    let (message, status) = complete(blocked, &verdict, units, started.elapsed());
    eprintln!("\ncosim: {message}");
    // SAFETY: _exit takes no pointers. It does not run exit handlers or destructors, which
    // could wait on the blocked thread; every file above is written by then.
    unsafe { libc::_exit(status) }
}

/// What the recording holds, for the messages.
fn holds(blocked: &Blocked, whole: bool, rows: u64) -> String {
    match rows {
        0 => "signals.csv holds no row".to_string(),
        n => format!(
            "signals.csv holds the {n} rows up to t = {} s{}",
            blocked.start + (n - 1) as f64 * blocked.step,
            if whole {
                ""
            } else {
                " written before the writer stalled"
            }
        ),
    }
}

/// `component 'bad' (FMU misbehave.fmu)`, and the call's name for its kind.
fn who(units: &[ComponentInfo], call: &InCall) -> (String, &'static str) {
    match units.get(call.unit) {
        Some(u) => {
            let file = u
                .path
                .as_deref()
                .map_or_else(String::new, |p| format!(", {p}"));
            let name = if u.kind == "fmu" {
                call.call.fmi2_name()
            } else {
                call.call.name()
            };
            (format!("component '{}' ({}{file})", u.name, u.kind), name)
        }
        None => (format!("component #{}", call.unit), call.call.name()),
    }
}

/// Flushes the CSV and writes `run.json`; returns what happened, for stderr, and the exit
/// status.
fn complete(
    blocked: &Blocked,
    verdict: &Verdict,
    units: &[ComponentInfo],
    wall: Duration,
) -> (String, i32) {
    let (whole, rows) = blocked
        .csv
        .get()
        .map_or((true, 0), |f| f.flush(FLUSH_TIMEOUT));
    let holds = holds(blocked, whole, rows);
    let lost = "the metrics, plot.svg and the end of run.mcap were not written";
    let (error, state, signal, status) = match verdict {
        Verdict::Unanswered { signal, grace } => (
            format!(
                "{} arrived while a component's call blocked the run (stepping from t = {} s): \
                 the loop did not reach the next communication point within {} s, so the run \
                 was ended there; {holds}; {lost}",
                signal_name(*signal),
                blocked.start + rows as f64 * blocked.step,
                grace.as_secs_f64()
            ),
            "interrupted",
            Some(signal_name(*signal)),
            exit_status(*signal),
        ),
        Verdict::Hung { call, timeout } => {
            let (component, function) = who(units, call);
            (
                format!(
                    "{component} hangs: {function} in the step from t = {} s has not returned \
                     within the call timeout of {} s, so the run was ended there; {holds}; \
                     {lost}; fix: the FMU, or a longer timeout if it is merely slow \
                     (cosim run --call-timeout SECONDS)",
                    call.time,
                    timeout.as_secs_f64()
                ),
                "fmu-hung",
                None,
                1,
            )
        }
    };
    let run = RunJson {
        meta: &blocked.meta,
        metrics: None,
        outcome: RunState::Ended {
            error: Some(error.clone()),
            note: None,
            rows,
            signal,
            state,
            terminated_by: None,
            wall_time_s: wall.as_secs_f64(),
            recoveries: Default::default(),
        },
        profile: None,
    };
    let message = match write_run_json(&blocked.run_json, &run) {
        Ok(()) => error,
        Err(e) => format!("{error}; {e}"),
    };
    (message, status)
}

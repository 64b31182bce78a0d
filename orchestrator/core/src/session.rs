//! A run driven step by step: the library entry point under `cosim run`, the Python package
//! and anything else that steps a system.
//!
//! ```text
//! let mut session = Session::new(engine);
//! session.observe(&mut csv).record();       // outputs; rows in memory
//! session.start()?;
//! session.step(100)?;                       // 100 communication steps
//! session.set("pi_x.Kp", 30.0)?;            // a tunable parameter
//! session.override_input("pi_x.y", 0.0)?;   // holds until released
//! let snap = session.snapshot()?;           // whole-system state
//! session.advance_to(5.0)?;
//! session.restore(&snap)?;                  // back, to the bit
//! let ended = session.finish()?;            // last row, observers finished
//! ```
//!
//! The observers get exactly what [`Engine::run`] gives them: `start`, one `step` per row and
//! `finish` once, however the run ends (an error from any call ends it: the observers are
//! finished with the failure at once, and the session refuses further steps).

use crate::engine::snapshot::Snapshot;
use crate::engine::{Ended, Engine, EngineError};
use crate::interrupt::StopFlag;
use crate::observer::{Columns, Observer};

type Result<T, E = EngineError> = std::result::Result<T, E>;

/// Where a session is.
#[derive(Debug, Clone, PartialEq)]
enum State {
    Ready,
    Running,
    /// Ended: finished, interrupted, or failed with this message.
    Ended(Option<String>),
}

/// An engine with its observers, stepped on request.
pub struct Session<'o> {
    engine: Engine,
    observers: Vec<&'o mut dyn Observer>,
    rows: Option<Columns>,
    state: State,
}

impl std::fmt::Debug for Session<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Session")
            .field("engine", &self.engine)
            .field("observers", &self.observers.len())
            .field("state", &self.state)
            .finish_non_exhaustive()
    }
}

impl<'o> Session<'o> {
    /// A session over a ready engine ([`Engine::from_system`]).
    pub fn new(engine: Engine) -> Self {
        Self {
            engine,
            observers: Vec::new(),
            rows: None,
            state: State::Ready,
        }
    }

    /// Adds an observer (before [`Session::start`]); it gets every row from the first on.
    pub fn observe(&mut self, observer: &'o mut dyn Observer) -> &mut Self {
        self.observers.push(observer);
        self
    }

    /// Keeps every row in memory, column-major ([`Session::rows`]); memory grows with the run.
    pub fn record(&mut self) -> &mut Self {
        self.rows.get_or_insert_with(Columns::default);
        self
    }

    /// The engine, for what it reports (signals, components, steps, stepping order).
    pub fn engine(&self) -> &Engine {
        &self.engine
    }

    /// The engine, to change how it runs (profiling).
    pub fn engine_mut(&mut self) -> &mut Engine {
        &mut self.engine
    }

    /// The rows recorded in memory, when [`Session::record`] asked for them.
    pub fn rows(&self) -> Option<&Columns> {
        self.rows.as_ref()
    }

    /// The communication point the next step starts from.
    pub fn point(&self) -> u64 {
        self.engine.point()
    }

    /// The time of that point.
    pub fn time(&self) -> f64 {
        self.engine.time_at(self.engine.point())
    }

    /// The communication point nearest time `t` (0 before the start; may lie past the stop).
    pub fn point_of(&self, t: f64) -> u64 {
        let h = self.engine.step_size();
        ((t - self.engine.time_at(0)) / h).round().max(0.0) as u64
    }

    /// Whether the run stands at its stop time (only [`Session::finish`] is left).
    pub fn at_stop(&self) -> bool {
        self.engine.point() >= self.engine.steps()
    }

    /// Whether the run has ended (finished, interrupted or failed): no step, no snapshot.
    pub fn ended(&self) -> bool {
        matches!(self.state, State::Ended(_))
    }

    /// The row that [`Session::finish`] would record now, without ending the run: a caller
    /// that keeps the system alive at its stop time (to read it, snapshot it, go back) shows
    /// the run's last row with it ([`Engine::current_row`]).
    pub fn current_row(&mut self) -> &[f64] {
        self.engine.current_row()
    }

    /// Runs `f` with the observers (and the in-memory rows) as the engine takes them. On an
    /// error the session ends; unless `f` finishes the observers itself (`closes`), they are
    /// finished with the failure here.
    fn with_observers<T>(
        &mut self,
        closes: bool,
        f: impl FnOnce(&mut Engine, &mut [&mut dyn Observer]) -> Result<T>,
    ) -> Result<T> {
        if let State::Ended(failure) = &self.state {
            return Err(EngineError::Invalid {
                context: "session".into(),
                message: match failure {
                    Some(e) => format!("the run has failed ({e}): build a new session"),
                    None => "the run has ended: build a new session".into(),
                },
            });
        }
        let mut list: Vec<&mut dyn Observer> =
            self.observers.iter_mut().map(|o| &mut **o as _).collect();
        if let Some(rows) = self.rows.as_mut() {
            list.push(rows);
        }
        match f(&mut self.engine, &mut list) {
            Ok(v) => Ok(v),
            Err(e) => {
                self.state = State::Ended(Some(e.to_string()));
                if !closes {
                    // The run's error is the one to report; an observer's own failure to
                    // finish adds nothing to it.
                    let _ = self.engine.notify(
                        &mut list,
                        &crate::observer::Outcome::Failed {
                            error: e.to_string(),
                        },
                    );
                }
                Err(e)
            }
        }
    }

    /// Hands the observers the bus layout; the first step may follow.
    pub fn start(&mut self) -> Result<()> {
        if self.state == State::Running {
            return Ok(());
        }
        self.with_observers(false, |e, o| e.start(o))?;
        self.state = State::Running;
        Ok(())
    }

    /// Up to `n` communication steps (fewer at the stop time, or where an FMU ended the
    /// simulation); returns how many were made.
    /// Each records its row first, then moves to the next point.
    pub fn step(&mut self, n: u64) -> Result<u64> {
        self.start()?;
        let left = self.engine.steps() - self.engine.point();
        let n = n.min(left);
        self.with_observers(false, |e, o| {
            let mut made = 0;
            // An FMU that ends the simulation moves the stop time to where it did.
            while made < n && e.point() < e.steps() {
                e.step(o)?;
                made += 1;
            }
            Ok(made)
        })
    }

    /// Steps until the next step would start after `t` (within half a step): the session then
    /// stands at the point nearest `t`, or at the stop time.
    pub fn advance_to(&mut self, t: f64) -> Result<u64> {
        let target = self.point_of(t);
        let point = self.engine.point();
        if target < point {
            return Err(EngineError::Invalid {
                context: format!("advance_to({t})"),
                message: format!(
                    "the session is at t = {} s already: restore a snapshot to go back",
                    self.time()
                ),
            });
        }
        self.step(target - point)
    }

    /// Runs to the stop time or until `stop` is requested, then finishes: what `cosim run`
    /// does, with the same observers and rows as [`Engine::run_until`].
    pub fn run(&mut self, stop: &StopFlag) -> Result<Ended> {
        self.start()?;
        let result = self.with_observers(true, |e, o| e.run_started(o, stop));
        if result.is_ok() {
            self.state = State::Ended(None);
        }
        result
    }

    /// Records the current point as the last row, terminates the components and finishes the
    /// observers.
    pub fn finish(&mut self) -> Result<Ended> {
        self.start()?;
        let result = self.with_observers(true, |e, o| {
            let end = e.end(o, None);
            e.close(o, end)
        });
        if result.is_ok() {
            self.state = State::Ended(None);
        }
        result
    }

    /// A signal's value or a component variable's, by name ([`Engine::get`]).
    pub fn get(&mut self, name: &str) -> Result<f64> {
        self.engine.get(name)
    }

    /// Sets an unconnected input or a tunable parameter by name ([`Engine::set`]).
    pub fn set(&mut self, name: &str, value: f64) -> Result<()> {
        self.engine.set(name, value)
    }

    /// Holds an input at `value` until [`Session::release`] ([`Engine::hold_input`]).
    pub fn override_input(&mut self, name: &str, value: f64) -> Result<()> {
        self.engine.hold_input(name, value)
    }

    /// Gives a held input back to its connections.
    pub fn release(&mut self, name: &str) -> Result<()> {
        self.engine.release_input(name)
    }

    /// The whole system's state now ([`Engine::snapshot`]).
    pub fn snapshot(&mut self) -> Result<Snapshot> {
        self.engine.snapshot()
    }

    /// Back to a snapshot; the rows kept in memory from its point on are dropped, so that
    /// [`Session::rows`] shows the run as it now is.
    pub fn restore(&mut self, snapshot: &Snapshot) -> Result<()> {
        self.engine.restore(snapshot)?;
        if let Some(rows) = self.rows.as_mut() {
            rows.truncate_at(snapshot.point());
        }
        Ok(())
    }

    /// The engine back, after the run (for its profile, its components).
    pub fn into_engine(self) -> Engine {
        self.engine
    }
}

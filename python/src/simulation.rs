//! `Simulation` and `Snapshot`: a `cosim_core::Session` stepped from Python. The session sits
//! in a `Mutex` that every call only *tries* to take, so a second thread gets `BusyError`
//! instead of waiting; stepping runs with the GIL released, in slices of ~50 ms of wall time
//! between which Python's signal handlers run (Ctrl-C stops a run at a communication point).

use std::mem::ManuallyDrop;
use std::sync::{Arc, Mutex, MutexGuard, PoisonError, TryLockError};
use std::time::{Duration, Instant};

use cosim_core::engine::snapshot::Snapshot as CoreSnapshot;
use cosim_core::observer::{Observer, Outcome};
use cosim_core::system::model::System as CoreSystem;
use cosim_core::{Engine, EngineError, FmuCache, Session};
use cosim_outputs::metrics::MetricsRecorder;
use cosim_run::Job;
use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::PyBytes;

use crate::errors::{Either, Error, Kind, guard, guard_py};

/// Wall time stepped between two looks at Python's signal handlers.
const SLICE: Duration = Duration::from_millis(50);
/// Steps per call into the session within a slice (each call gathers the observers once).
const CHUNK: u64 = 64;

/// A session the binding owns, with the observers it hands the rows to (telemetry). It is
/// `Send`: its engine is (every component is `Send`), and so is every observer it owns.
struct Owned {
    /// Borrows the observers below for `'static`: it is dropped first (`Drop`), while they
    /// are still alive.
    session: ManuallyDrop<Session<'static>>,
    /// Each made by `Box::into_raw`, freed in `Drop` after the session; nothing but the
    /// session touches them meanwhile.
    observers: Vec<*mut (dyn Observer + Send)>,
}

// SAFETY: the session is `Send` but for its list of observer references, which point at the
// `Send` observers this `Owned` owns alone (the raw pointers); the engine and the recorded
// columns are `Send` (checked below).
unsafe impl Send for Owned {}

const _: () = {
    const fn send<T: Send>() {}
    send::<Engine>();
    send::<cosim_core::observer::Columns>();
    send::<cosim_live::telemetry::Telemetry>();
};

impl Drop for Owned {
    fn drop(&mut self) {
        // SAFETY: dropped once, here, and not used after.
        unsafe { ManuallyDrop::drop(&mut self.session) };
        for o in self.observers.drain(..) {
            // SAFETY: made by `Box::into_raw` in `Owned::attach`; the session that borrowed it is
            // gone.
            drop(unsafe { Box::from_raw(o) });
        }
    }
}

impl Owned {
    fn new(engine: Engine, record: bool) -> Self {
        let mut session = Session::new(engine);
        if record {
            session.record();
        }
        Self {
            session: ManuallyDrop::new(session),
            observers: Vec::new(),
        }
    }

    /// Hands the rows to `observers` too (before the first step).
    fn attach(&mut self, observers: Vec<Box<dyn Observer + Send>>) {
        for o in observers {
            let o = Box::into_raw(o);
            self.observers.push(o);
            // SAFETY: the allocation lives until `Drop`, after the session is dropped, and
            // only the session uses it.
            self.session.observe(unsafe { &mut *o });
        }
    }

    /// Runs `f` on the session with the GIL released.
    fn detached<T: Send>(
        &mut self,
        py: Python<'_>,
        f: impl FnOnce(&mut Session<'static>) -> T + Send,
    ) -> T {
        let owned = self;
        py.detach(move || {
            // The whole `Owned` crosses (it is `Send`), not the session inside it.
            let owned = owned;
            f(&mut owned.session)
        })
    }
}

/// What `instantiate` asked for beyond the rows: profiling, telemetry (the job's
/// `[telemetry]`, when enabled), and the metrics of the job's `[[metrics]]` (those `cosim run`
/// writes in run.json).
#[derive(Debug, Clone)]
pub struct Extras {
    pub profile: bool,
    /// The run as `cosim run` would make it: its name, metadata, telemetry and metrics.
    pub job: Job,
}

impl Extras {
    /// A session of `engine` made as asked: profiled, recording when `record`.
    fn session(&self, mut engine: Engine, record: bool) -> Owned {
        engine.set_profiling(self.profile);
        Owned::new(engine, record)
    }

    /// Hands the session's rows to `cosim run`'s Zenoh telemetry (with its metadata) when the
    /// job's `[telemetry]` is enabled.
    fn attach(&self, owned: &mut Owned) -> Result<(), Error> {
        let job = &self.job;
        if job.telemetry.enabled {
            let engine = owned.session.engine();
            let names: Vec<String> = engine.signals().iter().map(|s| s.name.clone()).collect();
            let meta = cosim_run::run_metadata(job, engine).to_string();
            let t =
                cosim_live::telemetry::Telemetry::start(&job.telemetry, &job.name, &names, meta)
                    .map_err(|e| Error::new(Kind::Cosim, format!("telemetry: {e}")))?;
            owned.attach(vec![Box::new(t)]);
        }
        Ok(())
    }
}

/// What `instantiate(record=…, every=…)` asked to keep: the Python result applies it.
#[derive(Debug, Clone)]
pub struct Record {
    /// Glob patterns of the signals kept (`None`: nothing is recorded).
    patterns: Option<Vec<String>>,
    every: usize,
}

/// `record=`: a pattern, a list of them, or `None`.
#[derive(Debug, FromPyObject)]
pub enum RecordArg {
    One(String),
    Many(Vec<String>),
}

impl Record {
    pub fn new(record: Option<RecordArg>, every: usize) -> PyResult<Self> {
        if every == 0 {
            return Err(pyo3::exceptions::PyValueError::new_err(
                "every = 0: fix: keep every row (1) or every n-th (n > 1)",
            ));
        }
        Ok(Self {
            patterns: record.map(|r| match r {
                RecordArg::One(p) => vec![p],
                RecordArg::Many(p) => p,
            }),
            every,
        })
    }
}

struct Inner {
    session: Owned,
    system: CoreSystem,
    cache: FmuCache,
    /// An SSP's extracted archive, kept while the instances read from it.
    _opened: Option<Arc<cosim_ssp::read::Opened>>,
    debug_logging: bool,
    record: Record,
    extras: Extras,
    closed: bool,
}

impl Inner {
    fn open(&mut self) -> Result<&mut Self, Error> {
        if self.closed {
            return Err(Error::new(
                Kind::State,
                "the simulation is closed: fix: instantiate the system again",
            ));
        }
        Ok(self)
    }

    /// Steps to communication point `target` (at most the stop), in slices with the GIL
    /// released; Python's signal handlers run between slices, and an exception they raise
    /// (KeyboardInterrupt) ends the call at the point reached.
    fn advance(&mut self, py: Python<'_>, target: u64) -> Result<(), Either> {
        let target = target.min(self.session.session.engine().steps());
        loop {
            let left = target.saturating_sub(self.session.session.point());
            if left == 0 {
                return Ok(());
            }
            self.session
                .detached(py, |s| step_for_a_slice(s, left))
                .map_err(|e| Error::engine(&e, Kind::State))?;
            crate::fmu_log::emit(py);
            py.check_signals()?;
        }
    }

    fn result(&mut self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        let session = &mut *self.session.session;
        let signals = session.engine().signals().to_vec();
        let names: Vec<&str> = signals.iter().map(|s| s.name.as_str()).collect();
        let units: Vec<&str> = signals.iter().map(|s| s.unit.as_str()).collect();
        // At the stop time of a run that goes on (not finished), the last row is the one
        // `finish` would record.
        let last = (session.at_stop() && !session.ended() && session.rows().is_some())
            .then(|| session.current_row().to_vec());
        let mut columns = Vec::with_capacity(signals.len());
        if let Some(rows) = session.rows() {
            for (j, c) in rows.columns.iter().enumerate() {
                let mut v = Vec::with_capacity(c.len() + 1);
                v.extend_from_slice(c);
                v.extend(last.as_ref().map(|row| row[j]));
                columns.push(PyArray1::from_vec(py, v));
            }
        }
        let metrics = match self.metrics(last.as_deref()) {
            Some(json) => Some(py.import("json")?.call_method1("loads", (json,))?),
            None => None,
        };
        let class = py.import("cosim._result")?.getattr("Result")?;
        Ok(class
            .call1((
                names,
                units,
                columns,
                self.record.patterns.clone(),
                self.record.every,
                metrics,
            ))?
            .unbind())
    }

    /// The metrics of the scenario's `[[metrics]]` over the rows recorded so far (and `last`,
    /// the row at the stop time), as JSON: the rows handed to `cosim run`'s own recorder, so
    /// they are the metrics `cosim run` writes in run.json for the same rows. `None` without
    /// `[[metrics]]`, rows, or a spill file.
    fn metrics(&self, last: Option<&[f64]>) -> Option<String> {
        let session = &self.session.session;
        let rows = session.rows()?;
        let specs = &self.extras.job.metrics;
        if specs.is_empty() {
            return None;
        }
        let mut recorder = MetricsRecorder::new(specs.clone(), std::env::temp_dir());
        recorder.start(session.engine().signals()).ok()?;
        let mut row = vec![0.0; rows.columns.len()];
        for k in 0..rows.rows() {
            for (v, c) in row.iter_mut().zip(&rows.columns) {
                *v = c[k];
            }
            recorder.step(k as u64, &row).ok()?;
        }
        if let Some(last) = last {
            recorder.step(rows.rows() as u64, last).ok()?;
        }
        recorder.finish(&Outcome::Finished).ok()?;
        serde_json::to_string(recorder.metrics()).ok()
    }
}

/// Steps up to `left` steps, returning after ~[`SLICE`] of wall time.
fn step_for_a_slice(session: &mut Session<'static>, mut left: u64) -> Result<(), EngineError> {
    let started = Instant::now();
    while left > 0 {
        let made = session.step(left.min(CHUNK))?;
        if made == 0 {
            break;
        }
        left -= made;
        if started.elapsed() >= SLICE {
            break;
        }
    }
    Ok(())
}

/// A running instance of a system, stepped from Python.
#[pyclass(module = "cosim._native")]
pub struct Simulation {
    inner: Mutex<Inner>,
}

impl std::fmt::Debug for Simulation {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("Simulation")
    }
}

impl Simulation {
    /// The system instantiated from `cache`'s FMUs; `opened` is an SSP's extracted archive,
    /// kept while the instances read from it.
    pub fn new(
        py: Python<'_>,
        core: CoreSystem,
        cache: FmuCache,
        opened: Option<Arc<cosim_ssp::read::Opened>>,
        record: Record,
        debug_logging: bool,
        extras: Extras,
    ) -> PyResult<Self> {
        guard(py, || {
            let engine = py
                .detach(|| Engine::from_system_cached(&core, debug_logging, &cache))
                .map_err(|e| Error::engine(&e, Kind::Scenario))?;
            let mut session = extras.session(engine, record.patterns.is_some());
            extras.attach(&mut session)?;
            Ok(Self {
                inner: Mutex::new(Inner {
                    session,
                    system: core,
                    cache,
                    _opened: opened,
                    debug_logging,
                    record,
                    extras,
                    closed: false,
                }),
            })
        })
    }

    /// The session, unless another thread is in it (`BusyError`).
    fn lock(&self) -> Result<MutexGuard<'_, Inner>, Error> {
        match self.inner.try_lock() {
            Ok(g) => Ok(g),
            // A panic caught in a call left the session as it was at a communication point.
            Err(TryLockError::Poisoned(p)) => Ok(PoisonError::into_inner(p)),
            Err(TryLockError::WouldBlock) => Err(Error::new(
                Kind::Busy,
                "the simulation is busy in another thread (step or run): fix: wait for that \
                 call to return, or give each thread its own Simulation",
            )),
        }
    }
}

#[pymethods]
impl Simulation {
    /// The time of the current communication point [s].
    #[getter]
    fn time(&self, py: Python<'_>) -> PyResult<f64> {
        guard(py, || Ok(self.lock()?.session.session.time()))
    }

    /// The current communication point (0 at the start).
    #[getter]
    fn step_index(&self, py: Python<'_>) -> PyResult<u64> {
        guard(py, || Ok(self.lock()?.session.session.point()))
    }

    /// The end time [s].
    #[getter]
    fn stop_time(&self, py: Python<'_>) -> PyResult<f64> {
        guard(py, || Ok(self.lock()?.system.experiment.stop))
    }

    /// The bus's signals (the CSV's columns), in order.
    #[getter]
    fn signals(&self, py: Python<'_>) -> PyResult<Vec<String>> {
        guard(py, || {
            let g = self.lock()?;
            let signals = g.session.session.engine().signals();
            Ok(signals.iter().map(|s| s.name.clone()).collect())
        })
    }

    /// The stepping components, in stepping order.
    #[getter]
    fn stepping_order(&self, py: Python<'_>) -> PyResult<Vec<String>> {
        guard(py, || {
            Ok(self
                .lock()?
                .session
                .session
                .engine()
                .stepping_order()
                .to_vec())
        })
    }

    /// Advances `n` communication steps (fewer at the stop time); returns the new time.
    #[pyo3(signature = (n = 1))]
    fn step(&self, py: Python<'_>, n: u64) -> PyResult<f64> {
        guard_py(py, || {
            let mut g = self.lock()?;
            let inner = g.open()?;
            let target = inner.session.session.point().saturating_add(n);
            inner.advance(py, target)?;
            Ok(inner.session.session.time())
        })
    }

    /// Runs to `until` (the nearest communication point) or to the stop time, without ending
    /// the run: `get`, `snapshot` and `restore` still work until `close`. Returns the result.
    #[pyo3(signature = (until = None))]
    fn run(&self, py: Python<'_>, until: Option<f64>) -> PyResult<Py<PyAny>> {
        guard_py(py, || {
            let mut g = self.lock()?;
            let inner = g.open()?;
            let session = &mut *inner.session.session;
            let target = match until {
                Some(t) => {
                    let target = session.point_of(t);
                    if target < session.point() {
                        // The session's own refusal, with its message.
                        session
                            .advance_to(t)
                            .map_err(|e| Error::engine(&e, Kind::State))?;
                    }
                    target
                }
                None => session.engine().steps(),
            };
            inner.advance(py, target)?;
            Ok(inner.result(py)?)
        })
    }

    /// A signal's or a component variable's value, by name (`plant.x`, `pi_x.Kp`).
    fn get(&self, py: Python<'_>, name: &str) -> PyResult<f64> {
        guard(py, || {
            let mut g = self.lock()?;
            g.session
                .session
                .get(name)
                .map_err(|e| Error::engine(&e, Kind::State))
        })
    }

    /// Sets an unconnected input or a tunable parameter (a connected input: `override`).
    fn set(&self, py: Python<'_>, name: &str, value: f64) -> PyResult<()> {
        guard(py, || {
            let mut g = self.lock()?;
            g.open()?
                .session
                .session
                .set(name, value)
                .map_err(|e| Error::engine(&e, Kind::Wiring))
        })
    }

    /// Holds an input at `value`, whatever feeds it, until `release`.
    #[pyo3(name = "override")]
    fn override_input(&self, py: Python<'_>, name: &str, value: f64) -> PyResult<()> {
        guard(py, || {
            let mut g = self.lock()?;
            g.open()?
                .session
                .session
                .override_input(name, value)
                .map_err(|e| Error::engine(&e, Kind::Wiring))
        })
    }

    /// Gives a held input back to its connections.
    fn release(&self, py: Python<'_>, name: &str) -> PyResult<()> {
        guard(py, || {
            let mut g = self.lock()?;
            g.open()?
                .session
                .session
                .release(name)
                .map_err(|e| Error::engine(&e, Kind::Wiring))
        })
    }

    /// The whole system's state now.
    fn snapshot(&self, py: Python<'_>) -> PyResult<Snapshot> {
        guard(py, || {
            let mut g = self.lock()?;
            let inner = g.open()?;
            let time = inner.session.session.time();
            let snapshot = inner
                .session
                .detached(py, |s| s.snapshot())
                .map_err(|e| Error::state(&e))?;
            Ok(Snapshot {
                snapshot,
                time: Some(time),
            })
        })
    }

    /// Back to a snapshot of this system; the rows recorded from its point on are dropped.
    fn restore(&self, py: Python<'_>, snapshot: &Snapshot) -> PyResult<()> {
        guard(py, || {
            let mut g = self.lock()?;
            let snapshot = &snapshot.snapshot;
            g.open()?
                .session
                .detached(py, |s| s.restore(snapshot))
                .map_err(|e| Error::state(&e))
        })
    }

    /// Back to the start time: fresh instances from the FMUs already loaded.
    fn reset(&self, py: Python<'_>) -> PyResult<()> {
        guard(py, || {
            let mut g = self.lock()?;
            let inner = g.open()?;
            let (system, cache, debug) = (&inner.system, &inner.cache, inner.debug_logging);
            let engine = py
                .detach(|| Engine::from_system_cached(system, debug, cache))
                .map_err(|e| Error::engine(&e, Kind::Scenario))?;
            let fresh = inner
                .extras
                .session(engine, inner.record.patterns.is_some());
            // The old run goes first: its telemetry leaves the port the new one listens on.
            drop(std::mem::replace(&mut inner.session, fresh));
            inner.extras.attach(&mut inner.session)
        })
    }

    /// Where the stepping time went (each FMU's `fmi2DoStep` calls, the recording), as
    /// run.json's `profile`; `None` unless instantiated with `profile=True`.
    fn profile(&self, py: Python<'_>) -> PyResult<Option<Py<PyAny>>> {
        let json = guard(py, || {
            let g = self.lock()?;
            g.session
                .session
                .engine()
                .profile()
                .map(|p| serde_json::to_string(&p))
                .transpose()
                .map_err(|e| Error::new(Kind::Cosim, e.to_string()))
        })?;
        json.map(|j| Ok(py.import("json")?.call_method1("loads", (j,))?.unbind()))
            .transpose()
    }

    /// The rows recorded so far (with the row at the stop time once the run stands there).
    fn result(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        guard_py(py, || Ok(self.lock()?.result(py)?))
    }

    /// Ends the run: the last row is recorded, the components terminated. Idempotent.
    fn close(&self, py: Python<'_>) -> PyResult<()> {
        guard(py, || {
            let mut g = self.lock()?;
            if g.closed {
                return Ok(());
            }
            g.closed = true;
            if g.session.session.ended() {
                return Ok(());
            }
            g.session
                .detached(py, |s| s.finish())
                .map(|_| ())
                .map_err(|e| Error::engine(&e, Kind::State))
        })
    }

    fn __enter__(slf: Py<Self>) -> Py<Self> {
        slf
    }

    #[pyo3(signature = (*_exc))]
    fn __exit__(&self, py: Python<'_>, _exc: &Bound<'_, pyo3::types::PyTuple>) -> PyResult<bool> {
        self.close(py)?;
        Ok(false)
    }
}

/// A whole system's state at one communication point.
#[pyclass(module = "cosim._native", frozen)]
#[derive(Debug)]
pub struct Snapshot {
    snapshot: CoreSnapshot,
    time: Option<f64>,
}

#[pymethods]
impl Snapshot {
    /// The communication point it was taken at.
    #[getter]
    fn point(&self) -> u64 {
        self.snapshot.point()
    }

    /// The time it was taken at [s] (`None` for one read from bytes).
    #[getter]
    fn time(&self) -> Option<f64> {
        self.time
    }

    /// The versioned byte form (every FMU must declare `canSerializeFMUstate`).
    fn __bytes__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyBytes>> {
        let bytes = guard(py, || {
            self.snapshot
                .to_bytes()
                .map_err(|e| Error::new(Kind::State, e.to_string()))
        })?;
        Ok(PyBytes::new(py, &bytes))
    }

    /// A snapshot from its byte form.
    #[staticmethod]
    fn from_bytes(py: Python<'_>, data: &[u8]) -> PyResult<Self> {
        guard(py, || {
            CoreSnapshot::from_bytes(data)
                .map(|snapshot| Self {
                    snapshot,
                    time: None,
                })
                .map_err(|e| Error::new(Kind::State, e.to_string()))
        })
    }

    fn __repr__(&self) -> String {
        match self.time {
            Some(t) => format!("Snapshot(point={}, time={t})", self.snapshot.point()),
            None => format!("Snapshot(point={})", self.snapshot.point()),
        }
    }
}

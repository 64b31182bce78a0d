//! Recording is pluggable: the engine hands every communication point to a list of observers
//! through one interface, as libcosim's observers do. The CSV writer ([`cosim_outputs::csv::CsvWriter`]),
//! the step-response metrics ([`cosim_outputs::metrics::MetricsRecorder`]), the plot decimator
//! ([`cosim_outputs::plot::PlotRecorder`]), the Zenoh telemetry ([`cosim_live::telemetry::Telemetry`]), the
//! progress bar, the real-time pacing and the MCAP writer ([`cosim_outputs::mcap::McapRecorder`]) are
//! observers; so is the in-memory [`Recording`] that tests use.
//!
//! Life cycle of one run ([`crate::engine::Engine::run`]): `start` once with the bus layout,
//! `step` once per communication point (k = 0, 1, …, with the bus values in the order of the
//! signals given to `start`), then `finish` once however the run ends — finished, interrupted
//! or failed, also when a `start` or a `step` failed. An observer's error stops the run.

use std::time::Duration;

use crate::system::model::Signal;

/// Why an observer could not record.
#[derive(Debug, thiserror::Error)]
pub enum RecordingError {
    /// Reading or writing a file (the path and what was being done are in `what`).
    #[error("{what}: {source}")]
    Io {
        what: String,
        #[source]
        source: std::io::Error,
    },
    /// A background writer stopped without saying why (it panicked).
    #[error("{0}")]
    Writer(String),
}

impl RecordingError {
    pub fn io(what: impl Into<String>, source: std::io::Error) -> Self {
        Self::Io {
            what: what.into(),
            source,
        }
    }
}

/// How a run ended, as observers are told in [`Observer::finish`].
#[derive(Debug, Clone, PartialEq)]
pub enum Outcome {
    /// It reached its stop time.
    Finished,
    /// A stop was requested (SIGINT, SIGTERM): it ended at a communication point before its
    /// stop time, and that point is the last one recorded.
    Interrupted { signal: i32 },
    /// An FMU ended the simulation before the stop time (FMI's terminate): the run ended at the
    /// start of the step it ended, and that point is the last one recorded.
    Terminated(FmuEnd),
    /// An FMU, the plant or an observer failed; the points before the failure were recorded.
    Failed { error: String },
}

impl Outcome {
    /// The outcome of a run's result: its end, or its error.
    pub fn of<E: std::fmt::Display>(result: &Result<Ended, E>) -> Self {
        match result {
            Ok(end) => Self::from(end.clone()),
            Err(e) => Self::Failed {
                error: e.to_string(),
            },
        }
    }

    /// `finished`, `interrupted`, `terminated` or `failed`: the `state` of `run.json` and of
    /// the telemetry status.
    pub fn state(&self) -> &'static str {
        match self {
            Self::Finished => "finished",
            Self::Interrupted { .. } => "interrupted",
            Self::Terminated(_) => "terminated",
            Self::Failed { .. } => "failed",
        }
    }

    /// A sentence for the user about an end that is neither the stop time nor an error.
    pub fn note(&self) -> Option<String> {
        match self {
            Self::Terminated(end) => Some(end.to_string()),
            _ => None,
        }
    }
}

/// A run that did not fail ended in one of these ways.
#[derive(Debug, Clone, PartialEq)]
pub enum Ended {
    Finished,
    Interrupted { signal: i32 },
    Terminated(FmuEnd),
}

impl From<Ended> for Outcome {
    fn from(end: Ended) -> Self {
        match end {
            Ended::Finished => Self::Finished,
            Ended::Interrupted { signal } => Self::Interrupted { signal },
            Ended::Terminated(end) => Self::Terminated(end),
        }
    }
}

/// An FMU's end of the simulation (FMI 2.0: fmi2Discard, then fmi2Terminated; FMI 3.0:
/// `terminateSimulation`), with where the run stopped.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct FmuEnd {
    /// The component (the FMU instance) that ended it.
    pub component: String,
    /// The communication point the run ended at: the start of the step the FMU ended, which
    /// is the last row recorded.
    pub time: f64,
    /// What the FMU logged about it.
    pub reason: String,
    /// How far into that step the FMU got (`fmi2LastSuccessfulTime`), when it says.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub last_successful_time: Option<f64>,
}

impl std::fmt::Display for FmuEnd {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "terminated by the FMU '{}' at t = {} s: {}",
            self.component, self.time, self.reason
        )?;
        match self.last_successful_time {
            Some(last) if last > self.time => write!(
                f,
                " (it got to t = {last} s within the step; the run records communication points \
                 only, so its last row is at t = {} s)",
                self.time
            ),
            _ => Ok(()),
        }
    }
}

/// Receives every communication point of a run. See the module documentation for the order of
/// the calls.
pub trait Observer {
    /// Before the first step: the signals of the bus, in the order of the values of `step`.
    fn start(&mut self, _signals: &[Signal]) -> Result<(), RecordingError> {
        Ok(())
    }

    /// One communication point: `step` = k (t = k·h), `values` = the bus.
    fn step(&mut self, step: u64, values: &[f64]) -> Result<(), RecordingError>;

    /// Whether this observer draws the native plant ([`scene`](Self::scene) and
    /// [`pose`](Self::pose)): the engine gathers the plant's poses only when one does.
    fn wants_scene(&self) -> bool {
        false
    }

    /// After `start`, before the first `step`, when the system has a native MuJoCo plant and
    /// [`wants_scene`](Self::wants_scene): the plant's bodies and geoms.
    fn scene(&mut self, _scene: &mujoco_plant::Scene) -> Result<(), RecordingError> {
        Ok(())
    }

    /// Right after each `step`, as for [`scene`](Self::scene): the plant's joint positions and
    /// body poses at that point.
    fn pose(&mut self, _step: u64, _pose: &Pose) -> Result<(), RecordingError> {
        Ok(())
    }

    /// The run ended; called once, also after a failed `start` or `step` (of this observer or
    /// another), so an observer must accept `finish` without `start`.
    fn finish(&mut self, _outcome: &Outcome) -> Result<(), RecordingError> {
        Ok(())
    }
}

/// A native plant's kinematic state at one communication point.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Pose {
    /// Joint positions (MuJoCo's `qpos`).
    pub qpos: Vec<f64>,
    /// Per body, world frame: x y z, then the quaternion w x y z
    /// ([`mujoco_plant::POSE_LEN`] numbers; `world` first).
    pub bodies: Vec<f64>,
}

/// Every row in memory, row-major: for short runs and tests. Memory grows with the run; the
/// `cosim` command streams to disk instead ([`cosim_outputs::csv::CsvWriter`]).
#[derive(Debug, Clone, Default)]
pub struct Recording {
    pub signals: Vec<Signal>,
    pub data: Vec<f64>,
}

impl Recording {
    pub fn rows(&self) -> usize {
        self.data.len().checked_div(self.signals.len()).unwrap_or(0)
    }

    pub fn column(&self, name: &str) -> Option<Vec<f64>> {
        let j = self.signals.iter().position(|s| s.name == name)?;
        Some(
            self.data
                .chunks_exact(self.signals.len())
                .map(|row| row[j])
                .collect(),
        )
    }
}

impl Observer for Recording {
    fn start(&mut self, signals: &[Signal]) -> Result<(), RecordingError> {
        self.signals = signals.to_vec();
        self.data.clear();
        Ok(())
    }

    fn step(&mut self, _step: u64, values: &[f64]) -> Result<(), RecordingError> {
        self.data.extend_from_slice(values);
        Ok(())
    }
}

/// Calls a closure with every point (progress reporting, ad-hoc checks).
pub struct FnObserver<F: FnMut(u64, &[f64])>(pub F);

impl<F: FnMut(u64, &[f64])> std::fmt::Debug for FnObserver<F> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("FnObserver")
    }
}

impl<F: FnMut(u64, &[f64])> Observer for FnObserver<F> {
    fn step(&mut self, step: u64, values: &[f64]) -> Result<(), RecordingError> {
        (self.0)(step, values);
        Ok(())
    }
}

/// Paces a run: point k is not handed on before `k·period` of wall time has passed since the
/// first. Sleeps in slices of at most 50 ms so that a stop request is not kept waiting.
#[derive(Debug)]
pub struct Pacer {
    period: Duration,
    stop: crate::interrupt::StopFlag,
    started: Option<std::time::Instant>,
}

impl Pacer {
    /// `period`: wall time per communication step (the step divided by the real-time factor).
    pub fn new(period: Duration, stop: crate::interrupt::StopFlag) -> Self {
        Self {
            period,
            stop,
            started: None,
        }
    }
}

impl Observer for Pacer {
    fn step(&mut self, step: u64, _values: &[f64]) -> Result<(), RecordingError> {
        let now = std::time::Instant::now();
        let started = *self.started.get_or_insert(now);
        let Ok(offset) = Duration::try_from_secs_f64(self.period.as_secs_f64() * step as f64)
        else {
            return Ok(());
        };
        let due = started + offset;
        while let Some(wait) = due.checked_duration_since(std::time::Instant::now()) {
            if self.stop.requested().is_some() {
                break;
            }
            std::thread::sleep(wait.min(Duration::from_millis(50)));
        }
        Ok(())
    }
}

/// Every row in memory, column-major: one vector per signal, plus the communication point of
/// each row. What [`crate::session::Session::rows`] hands out.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Columns {
    pub signals: Vec<Signal>,
    /// The communication point (k) of each row.
    pub points: Vec<u64>,
    /// One vector per signal, in the order of `signals`.
    pub columns: Vec<Vec<f64>>,
}

impl Columns {
    /// The number of rows.
    pub fn rows(&self) -> usize {
        self.points.len()
    }

    /// The values of one signal, by name.
    pub fn column(&self, name: &str) -> Option<&[f64]> {
        let j = self.signals.iter().position(|s| s.name == name)?;
        Some(&self.columns[j])
    }

    /// Drops the rows from communication point `point` on (after a restore to that point).
    pub fn truncate_at(&mut self, point: u64) {
        let keep = self.points.partition_point(|&k| k < point);
        self.points.truncate(keep);
        for c in &mut self.columns {
            c.truncate(keep);
        }
    }
}

impl Observer for Columns {
    fn start(&mut self, signals: &[Signal]) -> Result<(), RecordingError> {
        self.signals = signals.to_vec();
        self.points.clear();
        self.columns = vec![Vec::new(); signals.len()];
        Ok(())
    }

    fn step(&mut self, step: u64, values: &[f64]) -> Result<(), RecordingError> {
        self.points.push(step);
        for (c, v) in self.columns.iter_mut().zip(values) {
            c.push(*v);
        }
        Ok(())
    }
}

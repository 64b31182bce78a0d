//! One complete run of a scenario: engine, observers (CSV, metrics, plot, telemetry, progress,
//! pacing), and the results on disk. Shared by `cosim run` and `cosim sweep`.
//!
//! The results folder holds, from the start of the run: `run.json` with the state `running`,
//! and `signals.csv`, streamed as the run goes ([`cosim_outputs::csv`] says how often it is flushed).
//! When the run ends — finished, failed, or interrupted by a stop request — the CSV is
//! completed, the metrics of what ran are computed, `plot.svg` is drawn and `run.json` is
//! rewritten with the outcome. Memory does not grow with the run's length.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::{Duration, Instant};

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

use cosim_core::engine::{
    ComponentHosts, ComponentInfo, Ended, Engine, EngineError, FmuEnd, Profile, Recording, Signal,
};
use cosim_core::interrupt::{StopFlag, signal_name};
use cosim_core::observer::{Observer, Outcome, Pacer, RecordingError};
use cosim_core::system::model::{Algorithm, ComponentKind, System};
use cosim_core::{FmuCache, Session};
use cosim_live::foxglove::FoxgloveLive;
#[cfg(feature = "zenoh")]
use cosim_live::telemetry::{Telemetry, TelemetryError};
#[cfg(not(feature = "zenoh"))]
mod no_zenoh;
use cosim_outputs::channels::RunChannels;
use cosim_outputs::csv::CsvWriter;
use cosim_outputs::mcap::McapRecorder;
use cosim_outputs::metrics::MetricSpec;
use cosim_outputs::metrics::{MetricsRecorder, StepMetrics, metric_specs, step_metrics};
use cosim_outputs::plot::{Curve, Panel, PlotRecorder};
use cosim_scenario::{Scenario, TelemetrySection};
#[cfg(not(feature = "zenoh"))]
use no_zenoh::{Telemetry, close_telemetry, start_telemetry};

pub mod size;
mod watchdog;

/// Why a run could not start, or its results could not be written. A run that started and
/// then failed is not one of these: its error is [`RunReport::outcome`], next to what it
/// recorded.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    #[error("--realtime {factor}: the factor must be a positive number (1 = real time)")]
    Realtime { factor: f64 },
    #[error("--realtime {factor}: too slow for a step of {step} s (use a larger factor)")]
    RealtimeTooSlow { factor: f64, step: f64 },
    #[error("cannot create the results folder '{}'", path.display())]
    ResultsFolder {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error(transparent)]
    Size(#[from] size::SizeError),
    #[error("cannot start the watchdog of the stop request and the call timeout")]
    Watchdog(#[source] std::io::Error),
    #[error("cannot write '{}'", path.display())]
    Write {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error(transparent)]
    Engine(#[from] EngineError),
    #[cfg(feature = "zenoh")]
    #[error(transparent)]
    Telemetry(#[from] TelemetryError),
    #[error(transparent)]
    Foxglove(#[from] cosim_live::foxglove::FoxgloveError),
    /// A results file written at the end (`run.mcap`) could not be completed.
    #[error(transparent)]
    Recording(#[from] RecordingError),
}

/// What one run runs: a system with its name, telemetry and metrics. A scenario makes one
/// ([`Job::from_scenario`]); so does an SSP file (`cosim run system.ssp`), without metrics.
#[derive(Debug, Clone)]
pub struct Job {
    /// The results folder's default name and the telemetry key.
    pub name: String,
    pub description: String,
    pub system: System,
    pub telemetry: TelemetrySection,
    pub metrics: Vec<MetricSpec>,
    /// What the run came from (`run.json`'s `source`).
    pub source: Source,
    /// Write `run.mcap` ([`cosim_outputs::mcap`]).
    pub mcap: bool,
}

impl Job {
    pub fn from_scenario(scenario: &Scenario) -> Self {
        Self {
            name: scenario.name.clone(),
            description: scenario.description.clone(),
            system: scenario.system(),
            telemetry: scenario.telemetry.clone(),
            metrics: metric_specs(scenario),
            source: Source::Scenario,
            mcap: scenario.run.mcap,
        }
    }
}

/// Where a job's system came from (`run.json`'s `source`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Source {
    /// A scenario file ([`Job::from_scenario`]).
    Scenario,
    /// An SSP archive (`cosim run system.ssp`).
    Ssp,
}

/// How to run (what the scenario file does not say).
#[derive(Debug, Clone)]
pub struct RunOptions {
    pub out_dir: PathBuf,
    /// Pass the FMUs' debug log messages to stderr.
    pub debug_logging: bool,
    /// Simulated seconds per wall-clock second (None: as fast as possible).
    pub realtime: Option<f64>,
    /// Wait this long for a telemetry subscriber before stepping.
    pub wait_for_subscriber: Duration,
    pub progress: bool,
    /// Stop at the next communication point once this is requested (`cosim run` sets it from
    /// SIGINT and SIGTERM).
    pub stop: StopFlag,
    /// Print notices (the unconnected inputs) to stderr once, before the run.
    pub notices: bool,
    /// Time every FMU's `fmi2DoStep` and the recording ([`RunReport::profile`], `run.json`'s
    /// `profile`). Off, stepping does not read the clock.
    pub profile: bool,
    /// Serve the run live over the Foxglove WebSocket protocol on this `HOST:PORT`.
    pub foxglove: Option<String>,
    /// Rows per second of wall time served live at most (0: every row).
    pub foxglove_rate: f64,
    /// Loaded FMUs to take from (and add to): clones share one cache, so the runs of a sweep
    /// unpack and load each FMU once.
    pub fmus: FmuCache,
    /// When the loop has not stopped this long after a stop request (a component's call
    /// blocks), write what was recorded, `run.json` with why, and end the process
    /// (`watchdog`); `None`: wait for the loop, however long. For callers that own the process.
    pub stop_grace: Option<Duration>,
    /// When one component's call has not returned after this long (an FMU that hangs), write
    /// what was recorded, `run.json` with the state `fmu-hung` naming the call, and end the
    /// process with 1 (`watchdog`); `None`: no limit. For callers that own the process.
    pub call_timeout: Option<Duration>,
    /// Refuse a run whose estimated output ([`size::SizeEstimate`]) exceeds the free space of
    /// the results folder's file system.
    pub size_check: bool,
    /// Where FMUs whose `host` is not `local` run (`cosim run` gives child processes);
    /// `None`: such an FMU is an error before the run.
    pub hosts: Option<Arc<dyn ComponentHosts>>,
}

impl RunOptions {
    /// Into `out_dir`, as fast as possible, quietly, not stoppable from outside.
    pub fn new(out_dir: impl Into<PathBuf>) -> Self {
        Self {
            out_dir: out_dir.into(),
            debug_logging: false,
            realtime: None,
            wait_for_subscriber: Duration::ZERO,
            progress: false,
            stop: StopFlag::default(),
            notices: false,
            profile: false,
            foxglove: None,
            foxglove_rate: cosim_live::foxglove::DEFAULT_RATE,
            fmus: FmuCache::new(),
            stop_grace: None,
            call_timeout: None,
            size_check: true,
            hosts: None,
        }
    }
}

/// What a run produced. `outcome` is how the run ended: `Ok` when it finished or was
/// interrupted, `Err` with the run's own error (a failing FMU, an unstable plant, a full disk);
/// the files hold what was recorded up to then.
#[derive(Debug)]
pub struct RunReport {
    pub metrics: Vec<StepMetrics>,
    pub outcome: Result<Ended, EngineError>,
    /// Rows recorded (communication points t = 0, h, 2h, …).
    pub rows: u64,
    pub wall: Duration,
    pub steps: u64,
    pub step: f64,
    pub csv: PathBuf,
    pub run_json: PathBuf,
    pub plot: PathBuf,
    /// `run.mcap`, when the job writes one.
    pub mcap: Option<PathBuf>,
    /// Where the stepping time went, when [`RunOptions::profile`] was set.
    pub profile: Option<Profile>,
    /// What the live Foxglove server did, when [`RunOptions::foxglove`] was set.
    pub foxglove: Option<cosim_live::foxglove::LiveReport>,
    plot_data: PlotRecorder,
}

impl RunReport {
    /// Simulated seconds.
    pub fn simulated(&self) -> f64 {
        self.rows.saturating_sub(1) as f64 * self.step
    }

    /// The signal that interrupted the run, if one did.
    pub fn interrupted(&self) -> Option<i32> {
        match self.outcome {
            Ok(Ended::Interrupted { signal }) => Some(signal),
            _ => None,
        }
    }

    /// The FMU's end of the simulation, if one ended the run before its stop time.
    pub fn terminated(&self) -> Option<&FmuEnd> {
        match &self.outcome {
            Ok(Ended::Terminated(end)) => Some(end),
            _ => None,
        }
    }

    /// A plotted signal (the measured ones, their references, the plant inputs), decimated to
    /// the plot's resolution (every bucket's minimum and maximum).
    pub fn curve(&self, name: &str) -> Option<Curve> {
        self.plot_data.curve(name)
    }
}

/// Advances the progress bar.
struct Progress(ProgressBar);

impl Observer for Progress {
    fn step(&mut self, step: u64, _values: &[f64]) -> Result<(), RecordingError> {
        if step.is_multiple_of(64) {
            self.0.set_position(step);
        }
        Ok(())
    }

    fn finish(&mut self, _outcome: &Outcome) -> Result<(), RecordingError> {
        self.0.finish_and_clear();
        Ok(())
    }
}

/// Writes `run.json` through a temporary file and a rename, so that a process killed meanwhile
/// leaves the old or the new file, never half of one.
fn write_run_json(path: &Path, run: &RunJson) -> Result<(), RunError> {
    let tmp = path.with_extension("json.tmp");
    // A `Value` always serializes: its keys are strings.
    let text = serde_json::to_string_pretty(&canonical(run)).unwrap_or_default();
    std::fs::write(&tmp, text)
        .and_then(|()| std::fs::rename(&tmp, path))
        .map_err(|source| RunError::Write {
            path: path.to_path_buf(),
            source,
        })
}

/// Runs the scenario and writes `signals.csv`, `run.json` and `plot.svg` into `out_dir`.
/// Errors before the first step (bad files, FMUs that do not load) are returned as `Err`.
pub fn execute(scenario: &Scenario, opts: &RunOptions) -> Result<RunReport, RunError> {
    execute_job(&Job::from_scenario(scenario), opts)
}

/// Runs a job (see [`execute`]): checks the options, readies the engine, says in `run.json`
/// that the run is running, starts the observers, steps, and completes the results.
pub fn execute_job(job: &Job, opts: &RunOptions) -> Result<RunReport, RunError> {
    if let Some(f) = opts.realtime
        && !(f.is_finite() && f > 0.0)
    {
        return Err(RunError::Realtime { factor: f });
    }
    std::fs::create_dir_all(&opts.out_dir).map_err(|source| RunError::ResultsFolder {
        path: opts.out_dir.clone(),
        source,
    })?;
    let mut engine = Engine::from_system_hosted(
        &job.system,
        opts.debug_logging,
        &opts.fmus,
        opts.hosts.as_deref(),
    )?;
    if opts.notices {
        note_unconnected(job, &engine);
        note_text_ports(&engine);
    }
    let estimate = estimate_size(job, &engine);
    if opts.notices {
        eprintln!("cosim: {}: {estimate}", job.name);
    }
    if opts.size_check {
        size::check(estimate, &opts.out_dir)?;
    }
    // Owned: the engine steps (mutably) while the metadata is still to be written.
    let meta = canonical(&RunMeta::new(job, &engine));
    let run_json = opts.out_dir.join("run.json");
    write_run_json(&run_json, &RunJson::running(&meta))?;

    // One deadline for every subscriber waited for (Zenoh's, then a Foxglove client's).
    let deadline = Instant::now() + opts.wait_for_subscriber;
    let telemetry = start_telemetry(job, opts, &engine, &meta, deadline)?;
    let live = start_foxglove(job, opts, &engine, deadline)?;
    let mut rec = Recorders::new(job, opts, &engine, &meta, telemetry, live)?;
    let csv_flush = rec.csv.flush_slot();

    let mut observers: Vec<&mut dyn Observer> = vec![
        &mut rec.csv,
        &mut rec.metrics,
        &mut rec.plotter,
        &mut rec.progress,
    ];
    if let Some(t) = rec.telemetry.as_mut() {
        observers.push(t);
    }
    if let Some(m) = rec.mcap.as_mut() {
        observers.push(m);
    }
    if let Some(l) = rec.live.as_mut() {
        observers.push(l);
    }
    if let Some(p) = rec.pacer.as_mut() {
        observers.push(p);
    }
    let watchdog = start_watchdog(job, opts, &engine, &run_json, &meta, csv_flush)?;
    engine.set_profiling(opts.profile);
    let mut session = Session::new(engine);
    for o in observers {
        session.observe(o);
    }
    let started = Instant::now();
    let outcome = session.run(&opts.stop);
    let wall = started.elapsed();
    if let Some(w) = watchdog {
        w.disarm();
    }
    let engine = session.into_engine();
    finish_run(&meta, run_json, &engine, rec, outcome, wall)
}

/// The watchdog of a blocked loop, when the options ask for one (`cosim run` does).
fn start_watchdog(
    job: &Job,
    opts: &RunOptions,
    engine: &Engine,
    run_json: &Path,
    meta: &serde_json::Value,
    csv: cosim_outputs::rows::FlushSlot,
) -> Result<Option<watchdog::Watchdog>, RunError> {
    if opts.stop_grace.is_none() && opts.call_timeout.is_none() {
        return Ok(None);
    }
    let calls = opts.call_timeout.map(|timeout| watchdog::CallWatch {
        tracker: engine.calls(),
        timeout,
        units: engine
            .stepping_order()
            .iter()
            .filter_map(|n| engine.components().iter().find(|c| &c.name == n).cloned())
            .collect(),
    });
    let watch = watchdog::Watch {
        stop: opts.stop_grace.map(|g| (opts.stop.clone(), g)),
        calls,
    };
    let blocked = watchdog::Blocked {
        run_json: run_json.to_path_buf(),
        meta: meta.clone(),
        csv,
        start: job.system.experiment.start,
        step: engine.step_size(),
    };
    watchdog::Watchdog::start(watch, blocked)
        .map(Some)
        .map_err(RunError::Watchdog)
}

/// What the run will write: its steps from the experiment (not the engine's count, which an
/// absurd stop time saturates) and a row of the engine's signals.
fn estimate_size(job: &Job, engine: &Engine) -> size::SizeEstimate {
    let e = &job.system.experiment;
    let steps = ((e.stop - e.start) / e.step).round().max(0.0);
    size::SizeEstimate::new(steps, engine.signals().len(), job.mcap)
}

/// Says once, before the run, which inputs no connection feeds: they keep their start values
/// (an FMU's) or are 0 (a native plant's), which is seldom what the system meant.
fn note_unconnected(job: &Job, engine: &Engine) {
    let unconnected = engine.unconnected();
    if unconnected.is_empty() {
        return;
    }
    let names: Vec<String> = unconnected.iter().map(|p| p.to_string()).collect();
    let native = job.system.components.iter().any(|c| {
        matches!(c.kind, ComponentKind::NativePlant(_))
            && unconnected.iter().any(|p| p.component == c.id)
    });
    eprintln!(
        "cosim: note: unconnected inputs keep their start values{}: {}",
        if native {
            " (native plant inputs: 0)"
        } else {
            ""
        },
        names.join(", ")
    );
}

/// Says once, before the run, which FMU ports carry text (String): the bus carries numbers,
/// so they are neither recorded nor connected, and the user should not look for their columns.
fn note_text_ports(engine: &Engine) {
    let text = engine.text_ports();
    if !text.is_empty() {
        let names: Vec<String> = text.iter().map(ToString::to_string).collect();
        eprintln!(
            "cosim: note: String ports are not recorded (they carry text; inputs keep their start \
             values): {}",
            names.join(", ")
        );
    }
}

/// Starts publishing over Zenoh when the job asks for it, and waits for a subscriber until
/// `deadline`: a watcher started with the run sees it from its first step. None by then is a
/// warning, not an error (nor is a stop request, which ends the wait).
#[cfg(feature = "zenoh")]
fn start_telemetry(
    job: &Job,
    opts: &RunOptions,
    engine: &Engine,
    meta: &serde_json::Value,
    deadline: Instant,
) -> Result<Option<Telemetry>, RunError> {
    if !job.telemetry.enabled {
        return Ok(None);
    }
    let names: Vec<String> = engine.signals().iter().map(|s| s.name.clone()).collect();
    let t = Telemetry::start(&job.telemetry, &job.name, &names, meta.to_string())?;
    if !opts.wait_for_subscriber.is_zero()
        && !t.wait_for_subscriber_until(
            deadline.saturating_duration_since(Instant::now()),
            &opts.stop,
        )
        && opts.stop.requested().is_none()
    {
        eprintln!(
            "cosim: warning: no telemetry subscriber after {} s; running anyway",
            opts.wait_for_subscriber.as_secs_f64()
        );
    }
    Ok(Some(t))
}

/// Serves the run live over the Foxglove WebSocket protocol when asked (`--foxglove`), says
/// where (and when that is off loopback, that anyone on the network can watch), and waits for a
/// subscriber until `deadline`.
fn start_foxglove(
    job: &Job,
    opts: &RunOptions,
    engine: &Engine,
    deadline: Instant,
) -> Result<Option<FoxgloveLive>, RunError> {
    let Some(address) = &opts.foxglove else {
        return Ok(None);
    };
    let scene = engine.scene();
    let channels = RunChannels::new(
        engine.signals(),
        scene.as_ref().map(|(s, _)| s),
        scene.as_ref().map_or(0, |(_, nq)| *nq),
    );
    let live = FoxgloveLive::bind(address, &job.name, channels, opts.foxglove_rate)?;
    if opts.notices {
        eprintln!(
            "cosim: Foxglove WebSocket server on ws://{} (Foxglove: Open connection → \
             Foxglove WebSocket; PlotJuggler: the Foxglove WebSocket source)",
            live.address()
        );
        if !live.address().ip().is_loopback() {
            eprintln!(
                "cosim: warning: the Foxglove server listens off loopback, unencrypted: \
                 anyone on that network can watch this run"
            );
        }
    }
    if !opts.wait_for_subscriber.is_zero() {
        while !live.has_subscribers()
            && Instant::now() < deadline
            && opts.stop.requested().is_none()
        {
            std::thread::sleep(Duration::from_millis(20));
        }
    }
    Ok(Some(live))
}

/// Every observer of a run, by name: the engine gets them as one list, and after the run each
/// is asked what it recorded.
struct Recorders {
    csv: CsvWriter,
    csv_path: PathBuf,
    metrics: MetricsRecorder,
    plotter: PlotRecorder,
    plot_path: PathBuf,
    progress: Progress,
    telemetry: Option<Telemetry>,
    mcap: Option<McapRecorder>,
    live: Option<FoxgloveLive>,
    pacer: Option<Pacer>,
}

impl Recorders {
    /// The standard outputs into `opts.out_dir`, beside the live ones already started. A pace
    /// the clock cannot express (`--realtime` too small for the step) fails here, before the
    /// first step.
    fn new(
        job: &Job,
        opts: &RunOptions,
        engine: &Engine,
        meta: &serde_json::Value,
        telemetry: Option<Telemetry>,
        live: Option<FoxgloveLive>,
    ) -> Result<Self, RunError> {
        let csv_path = opts.out_dir.join("signals.csv");
        let plot_path = opts.out_dir.join("plot.svg");
        let csv = CsvWriter::new(&csv_path);
        let metrics = MetricsRecorder::new(job.metrics.clone(), &opts.out_dir);
        let plotter = PlotRecorder::new(plot_panels(&job.metrics, engine), &plot_path);
        let progress = Progress(progress_bar(engine.steps(), opts.progress));
        let mcap = job
            .mcap
            .then(|| McapRecorder::new(opts.out_dir.join("run.mcap"), meta));
        let pacer = match opts.realtime {
            Some(f) => Some(Pacer::new(
                Duration::try_from_secs_f64(engine.step_size() / f).map_err(|_| {
                    RunError::RealtimeTooSlow {
                        factor: f,
                        step: engine.step_size(),
                    }
                })?,
                opts.stop.clone(),
            )),
            None => None,
        };
        Ok(Self {
            csv,
            csv_path,
            metrics,
            plotter,
            plot_path,
            progress,
            telemetry,
            mcap,
            live,
            pacer,
        })
    }
}

/// Completes the results once the engine stopped, in this order: `run.mcap` is closed before
/// the final `run.json` is written (a recording that could not be completed is an error, and
/// `run.json` then still says `running`), then the telemetry's last status and the Foxglove
/// clients' goodbye go out.
fn finish_run(
    meta: &serde_json::Value,
    run_json: PathBuf,
    engine: &Engine,
    rec: Recorders,
    outcome: Result<Ended, EngineError>,
    wall: Duration,
) -> Result<RunReport, RunError> {
    if let Some(w) = rec.plotter.warning() {
        eprintln!("cosim: warning: {w}");
    }
    let rows = rec.csv.rows();
    let metrics = rec.metrics.metrics().to_vec();
    let state = outcome_state(&outcome);
    let recoveries = engine.recoveries();
    for (name, n) in &recoveries {
        eprintln!("cosim: component '{name}' was restored after a fault {n} time(s)");
    }
    let mcap = match rec.mcap {
        Some(mut m) => match m.close(&metrics, state) {
            Ok(()) => Some(m.path().to_path_buf()),
            // The run failed already (a full disk fails both files): its own error is the one
            // run.json and the caller report.
            Err(e) if outcome.is_err() => {
                eprintln!("cosim: warning: {e}");
                None
            }
            Err(e) => return Err(e.into()),
        },
        None => None,
    };
    let profile = engine.profile();
    write_run_json(
        &run_json,
        &RunJson {
            meta,
            metrics: Some(&metrics),
            outcome: RunState::ended(&outcome, state, rows, wall).with_recoveries(recoveries),
            profile: profile.as_ref(),
        },
    )?;
    if let Some(t) = rec.telemetry {
        close_telemetry(t, state, &metrics, rows)?;
    }
    let foxglove = rec
        .live
        .map(|l| l.close(&metrics, state, Duration::from_secs(2)));
    Ok(RunReport {
        metrics,
        outcome,
        rows,
        wall,
        steps: engine.steps(),
        step: engine.step_size(),
        csv: rec.csv_path,
        run_json,
        plot: rec.plot_path,
        mcap,
        profile,
        foxglove,
        plot_data: rec.plotter,
    })
}

/// `run.json`'s `state`: `fmu-crashed` or `fmu-hung` for a hosted FMU lost, else the
/// outcome's own (`finished`, `failed`, …).
fn outcome_state(outcome: &Result<Ended, EngineError>) -> &'static str {
    match outcome.as_ref().err().and_then(EngineError::fault) {
        Some(fault) => fault.state(),
        None => Outcome::of(outcome).state(),
    }
}

/// Flushes the telemetry, warns of the frames it could not publish, puts the run's last status
/// and closes the session.
#[cfg(feature = "zenoh")]
fn close_telemetry(
    mut t: Telemetry,
    state: &str,
    metrics: &[StepMetrics],
    rows: u64,
) -> Result<(), RunError> {
    t.flush();
    let dropped = t.dropped();
    if dropped > 0 {
        eprintln!(
            "cosim: warning: telemetry: {dropped} of {rows} frames were not published (the \
             publishing thread lagged); signals.csv has every row"
        );
    }
    t.status(&serde_json::json!({
        "state": state, "metrics": metrics, "rows": rows, "dropped_frames": dropped
    }));
    t.close()?;
    Ok(())
}

/// What `run.json`'s keys hold, in the form they were always written in: serde_json's `Value`
/// (its map a `BTreeMap`, the crate built without `preserve_order`) sorts the keys at every
/// level, ours and those of the core's and the outputs' types alike. Readers compare these files
/// byte for byte.
fn canonical(value: &impl serde::Serialize) -> serde_json::Value {
    // Our types always serialize: their keys are strings.
    serde_json::to_value(value).unwrap_or_default()
}

/// The metadata `cosim run` publishes on `<prefix>/<run>/meta` (and writes at the head of
/// `run.json`): for a host that publishes a run of its own over the same telemetry (the Python
/// package's `instantiate(telemetry=…)`), so that `cosim watch` reads it alike.
pub fn run_metadata(job: &Job, engine: &Engine) -> serde_json::Value {
    canonical(&RunMeta::new(job, engine))
}

/// `run.json` before the run steps: the system as the engine made it ready. It is also the
/// telemetry's and `run.mcap`'s metadata.
#[derive(Debug, serde::Serialize)]
struct RunMeta<'a> {
    algorithm: Algorithm,
    components: &'a [ComponentInfo],
    description: &'a str,
    frame: Frame,
    name: &'a str,
    signals: &'a [Signal],
    source: Source,
    step: f64,
    stepping_order: &'a [String],
    stop_time: f64,
}

/// How a telemetry frame is laid out.
#[derive(Debug, serde::Serialize)]
struct Frame {
    encoding: &'static str,
    layout: &'static str,
}

impl<'a> RunMeta<'a> {
    fn new(job: &'a Job, engine: &'a Engine) -> Self {
        Self {
            algorithm: engine.algorithm(),
            components: engine.components(),
            description: &job.description,
            frame: Frame {
                encoding: cosim_live::FRAME_SCHEMA,
                layout: "u64 LE step index, then f64 LE per signal in `signals` order",
            },
            name: &job.name,
            signals: engine.signals(),
            source: job.source,
            step: engine.step_size(),
            stepping_order: engine.stepping_order(),
            stop_time: job.system.experiment.stop,
        }
    }
}

/// `run.json`: the metadata, how the run ended (or that it is running) and what it measured.
#[derive(Debug, serde::Serialize)]
struct RunJson<'a> {
    /// [`RunMeta`], in its canonical form.
    #[serde(flatten)]
    meta: &'a serde_json::Value,
    /// Absent while running.
    #[serde(skip_serializing_if = "Option::is_none")]
    metrics: Option<&'a [StepMetrics]>,
    outcome: RunState,
    #[serde(skip_serializing_if = "Option::is_none")]
    profile: Option<&'a Profile>,
}

impl<'a> RunJson<'a> {
    fn running(meta: &'a serde_json::Value) -> Self {
        Self {
            meta,
            metrics: None,
            outcome: RunState::Running { state: "running" },
            profile: None,
        }
    }
}

/// `run.json`'s `outcome`.
#[derive(Debug, serde::Serialize)]
#[serde(untagged)]
enum RunState {
    Running {
        state: &'static str,
    },
    Ended {
        /// The run's error, `null` when it finished or was interrupted.
        error: Option<String>,
        rows: u64,
        /// What the user should know of an end that is neither the stop time nor an error
        /// (an FMU ended the simulation).
        #[serde(skip_serializing_if = "Option::is_none")]
        note: Option<String>,
        /// The signal's name (`SIGINT`, …) when one interrupted the run.
        #[serde(skip_serializing_if = "Option::is_none")]
        signal: Option<String>,
        state: &'static str,
        /// The FMU that ended the simulation, when one did: its name, the time, its reason.
        #[serde(skip_serializing_if = "Option::is_none")]
        terminated_by: Option<FmuEnd>,
        wall_time_s: f64,
        /// Hosted components restored after a fault (`on_fault = "restore"`), with how often.
        #[serde(skip_serializing_if = "BTreeMap::is_empty")]
        recoveries: BTreeMap<String, u32>,
    },
}

impl RunState {
    fn ended(
        outcome: &Result<Ended, EngineError>,
        state: &'static str,
        rows: u64,
        wall: Duration,
    ) -> Self {
        Self::Ended {
            error: outcome.as_ref().err().map(ToString::to_string),
            note: Outcome::of(outcome).note(),
            rows,
            signal: match outcome {
                Ok(Ended::Interrupted { signal }) => Some(signal_name(*signal)),
                _ => None,
            },
            state,
            terminated_by: match outcome {
                Ok(Ended::Terminated(end)) => Some(end.clone()),
                _ => None,
            },
            wall_time_s: wall.as_secs_f64(),
            recoveries: BTreeMap::new(),
        }
    }

    fn with_recoveries(mut self, counts: Vec<(String, u32)>) -> Self {
        if let Self::Ended { recoveries, .. } = &mut self {
            recoveries.extend(counts);
        }
        self
    }
}

/// The results folder: the option, else `run.output_dir`, else `results/<name>`.
pub fn default_out_dir(scenario: &Scenario, explicit: Option<&Path>) -> PathBuf {
    explicit
        .map(Path::to_path_buf)
        .or_else(|| scenario.run.output_dir.clone())
        .unwrap_or_else(|| Path::new("results").join(&scenario.name))
}

fn progress_bar(steps: u64, visible: bool) -> ProgressBar {
    let bar = ProgressBar::new(steps);
    if !visible {
        bar.set_draw_target(ProgressDrawTarget::hidden());
    } else if let Ok(style) =
        ProgressStyle::with_template("{spinner} [{bar:40}] {pos}/{len} steps ({eta} left)")
    {
        bar.set_style(style.progress_chars("=> "));
    }
    bar
}

/// Step metrics of every `[[metrics]]` entry of an in-memory recording (what `execute` computes
/// while streaming, from the same definitions); the step time is the reference's start time.
pub fn compute_metrics(scenario: &Scenario, recording: &Recording) -> Vec<StepMetrics> {
    let Some(t) = recording.column("time") else {
        return Vec::new();
    };
    metric_specs(scenario)
        .into_iter()
        .filter_map(|m| {
            let y = recording.column(&m.signal)?;
            let r = recording.column(&m.reference)?;
            if !m.is_own_window() && t.last().is_none_or(|&end| end < m.step_time) {
                return None; // a disturbance after the record's end
            }
            let n = t.iter().take_while(|&&ti| m.holds(ti)).count();
            let mut s = step_metrics(&t[..n], &y[..n], &r[..n], m.step_time, m.reference_steps)?;
            s.unit = unit_of(&recording.signals, &m.signal);
            s.window_end = m.window_end;
            s.event = m.event;
            s.signal = m.signal;
            s.reference = m.reference;
            Some(s)
        })
        .collect()
}

fn unit_of(signals: &[Signal], name: &str) -> String {
    signals
        .iter()
        .find(|x| x.name == name)
        .map(|x| x.unit.clone())
        .unwrap_or_default()
}

fn plot_panels(metrics: &[MetricSpec], engine: &Engine) -> Vec<Panel> {
    let mut panels: Vec<Panel> = metrics
        .iter()
        .filter(|m| m.is_own_window())
        .map(|m| Panel {
            title: format!("{} and {}", m.signal, m.reference),
            signals: vec![m.reference.clone(), m.signal.clone()],
        })
        .collect();
    let inputs: Vec<String> = engine.applied_inputs().map(|s| s.name.clone()).collect();
    if !inputs.is_empty() {
        panels.push(Panel {
            title: "inputs (as applied)".into(),
            signals: inputs,
        });
    }
    if panels.is_empty() {
        // No metrics and no applied inputs (a system of FMUs only): every signal.
        panels.push(Panel {
            title: "signals".into(),
            signals: engine.signals()[1..]
                .iter()
                .map(|s| s.name.clone())
                .collect(),
        });
    }
    panels
}

#[cfg(test)]
mod tests {
    use super::*;
    use cosim_core::engine::StepTime;

    /// `run.json` as it was assembled before it had types: `json!` objects, keys sorted.
    fn by_json_macro(
        meta: &RunMeta,
        end: Option<(&RunState, &[StepMetrics], Option<&Profile>)>,
    ) -> serde_json::Value {
        let mut v = serde_json::json!({
            "name": meta.name,
            "description": meta.description,
            "source": meta.source,
            "step": meta.step,
            "stop_time": meta.stop_time,
            "algorithm": meta.algorithm,
            "components": meta.components,
            "stepping_order": meta.stepping_order,
            "signals": meta.signals,
            "frame": {
                "encoding": cosim_live::FRAME_SCHEMA,
                "layout": "u64 LE step index, then f64 LE per signal in `signals` order",
            },
        });
        match end {
            None => v["outcome"] = serde_json::json!({ "state": "running" }),
            Some((
                RunState::Ended {
                    error,
                    note,
                    rows,
                    signal,
                    state,
                    terminated_by,
                    wall_time_s,
                    ..
                },
                metrics,
                profile,
            )) => {
                v["metrics"] = serde_json::json!(metrics);
                v["outcome"] = serde_json::json!({
                    "state": state,
                    "error": error,
                    "rows": rows,
                    "wall_time_s": wall_time_s,
                });
                if let Some(s) = signal {
                    v["outcome"]["signal"] = s.clone().into();
                }
                if let Some(n) = note {
                    v["outcome"]["note"] = n.clone().into();
                }
                if let Some(t) = terminated_by {
                    v["outcome"]["terminated_by"] = serde_json::json!({
                        "component": t.component,
                        "time": t.time,
                        "reason": t.reason,
                        "last_successful_time": t.last_successful_time,
                    });
                }
                if let Some(p) = profile {
                    v["profile"] = serde_json::json!(p);
                }
            }
            Some((RunState::Running { .. }, ..)) => unreachable!(),
        }
        v
    }

    /// The typed `run.json` is the same bytes as the `json!` one, running and ended, with and
    /// without the optional keys.
    #[test]
    fn run_json_bytes_are_those_of_the_json_macro() {
        let components = [
            ComponentInfo {
                name: "plant".into(),
                kind: "plant",
                path: Some("models/crane.xml".into()),
                step_multiple: None,
                substeps: Some(10),
            },
            ComponentInfo {
                name: "pi".into(),
                kind: "fmu",
                path: Some("target/fmu/pi.fmu".into()),
                step_multiple: Some(1),
                substeps: None,
            },
        ];
        let signals = [Signal {
            name: "time".into(),
            unit: "s".into(),
            description: "simulated time".into(),
        }];
        let order = ["pi".to_string(), "plant".to_string()];
        let meta = RunMeta {
            algorithm: Algorithm::Jacobi,
            components: &components,
            description: "a \"quoted\" description",
            frame: Frame {
                encoding: cosim_live::FRAME_SCHEMA,
                layout: "u64 LE step index, then f64 LE per signal in `signals` order",
            },
            name: "crane_pi",
            signals: &signals,
            source: Source::Ssp,
            step: 0.01,
            stepping_order: &order,
            stop_time: 1e-7,
        };
        let metrics = [StepMetrics {
            signal: "y".into(),
            reference: "r".into(),
            unit: "m".into(),
            event: "reference step".into(),
            step_time: 0.5,
            window_end: None,
            final_reference: 1.0,
            final_value: 0.999_999_999_999_9,
            overshoot_percent: 12.3,
            rise_time: Some(0.1),
            settling_time: None,
            iae: 1e-300,
            ise: f64::NAN,
            steady_state_error: -0.0,
            peak_deviation: 3.0,
            deviation_settling_time: Some(2.0),
        }];
        let profile = Profile {
            do_step: vec![(
                "pi".into(),
                StepTime {
                    total: Duration::from_micros(1234),
                    calls: 100,
                },
            )],
            do_step_total: Duration::from_micros(1234),
            recording: Duration::from_nanos(5),
            clock_overhead: Duration::from_nanos(20),
        };
        let pretty = |v: &serde_json::Value| serde_json::to_string_pretty(v).unwrap_or_default();
        let meta_json = canonical(&meta);
        let running = RunJson::running(&meta_json);
        assert_eq!(
            pretty(&canonical(&running)),
            pretty(&by_json_macro(&meta, None))
        );
        assert_eq!(canonical(&meta).to_string(), {
            let mut v = by_json_macro(&meta, None);
            v.as_object_mut().map(|o| o.remove("outcome"));
            v.to_string()
        });
        let outcomes = [
            (Ok(Ended::Finished), "finished"),
            (Ok(Ended::Interrupted { signal: 2 }), "interrupted"),
            (
                Ok(Ended::Terminated(FmuEnd {
                    component: "ramp".into(),
                    time: 3.0,
                    reason: "the end of the track".into(),
                    last_successful_time: Some(3.0),
                })),
                "terminated",
            ),
            (
                Err(EngineError::Invalid {
                    context: "t = 0.1 s".into(),
                    message: "unstable".into(),
                }),
                "failed",
            ),
        ];
        for (outcome, state) in &outcomes {
            assert_eq!(Outcome::of(outcome).state(), *state);
            for profile in [None, Some(&profile)] {
                let outcome = RunState::ended(outcome, state, 101, Duration::from_millis(1500));
                let expected = pretty(&by_json_macro(&meta, Some((&outcome, &metrics, profile))));
                let run = RunJson {
                    meta: &meta_json,
                    metrics: Some(&metrics),
                    outcome,
                    profile,
                };
                assert_eq!(pretty(&canonical(&run)), expected);
            }
        }
    }
}

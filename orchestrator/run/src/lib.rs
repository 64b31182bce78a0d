//! One complete run of a scenario: engine, observers (CSV, metrics, plot, telemetry, progress,
//! pacing), and the results on disk. Shared by `cosim run` and `cosim sweep`.
//!
//! The results folder holds, from the start of the run: `run.json` with the state `running`,
//! and `signals.csv`, streamed as the run goes ([`cosim_outputs::csv`] says how often it is flushed).
//! When the run ends — finished, failed, or interrupted by a stop request — the CSV is
//! completed, the metrics of what ran are computed, `plot.svg` is drawn and `run.json` is
//! rewritten with the outcome. Memory does not grow with the run's length.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

use cosim_core::engine::{Ended, Engine, EngineError, Profile, Recording, Signal};
use cosim_core::interrupt::{StopFlag, signal_name};
use cosim_core::observer::{Observer, Outcome, Pacer, RecordingError};
use cosim_core::system::model::System;
use cosim_live::foxglove::FoxgloveLive;
use cosim_live::telemetry::{Telemetry, TelemetryError};
use cosim_outputs::channels::RunChannels;
use cosim_outputs::csv::CsvWriter;
use cosim_outputs::mcap::McapRecorder;
use cosim_outputs::metrics::MetricSpec;
use cosim_outputs::metrics::{MetricsRecorder, StepMetrics, metric_specs, step_metrics};
use cosim_outputs::plot::{Curve, Panel, PlotRecorder};
use cosim_scenario::{Scenario, TelemetrySection};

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
    #[error("cannot write '{}'", path.display())]
    Write {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error(transparent)]
    Engine(#[from] EngineError),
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
    /// What the run came from (`run.json`'s `source`): `scenario` or `ssp`.
    pub source: &'static str,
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
            source: "scenario",
            mcap: scenario.run.mcap,
        }
    }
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
fn write_run_json(path: &Path, value: &serde_json::Value) -> Result<(), RunError> {
    let tmp = path.with_extension("json.tmp");
    // A `Value` always serializes: its keys are strings.
    let text = serde_json::to_string_pretty(value).unwrap_or_default();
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

/// Runs a job (see [`execute`]).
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
    let mut engine = Engine::from_system(&job.system, opts.debug_logging)?;
    if opts.notices && !engine.unconnected().is_empty() {
        let names: Vec<String> = engine.unconnected().iter().map(|p| p.to_string()).collect();
        let native = engine.components().iter().any(|c| {
            c.kind == "plant" && engine.unconnected().iter().any(|p| p.component.0 == c.name)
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
    let meta = run_metadata(job, &engine);
    let run_json = opts.out_dir.join("run.json");
    let mut summary = meta.clone();
    summary["outcome"] = serde_json::json!({ "state": "running" });
    write_run_json(&run_json, &summary)?;

    // One deadline for every subscriber waited for (Zenoh's, then a Foxglove client's).
    let deadline = Instant::now() + opts.wait_for_subscriber;
    let mut telemetry = if job.telemetry.enabled {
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
        Some(t)
    } else {
        None
    };

    let mut live = match &opts.foxglove {
        Some(address) => {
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
            Some(live)
        }
        None => None,
    };

    let csv = opts.out_dir.join("signals.csv");
    let plot = opts.out_dir.join("plot.svg");
    let mut csv_writer = CsvWriter::new(&csv);
    let mut metrics = MetricsRecorder::new(job.metrics.clone(), &opts.out_dir);
    let mut plotter = PlotRecorder::new(plot_panels(&job.metrics, &engine), &plot);
    let mut progress = Progress(progress_bar(engine.steps(), opts.progress));
    let mut mcap = job
        .mcap
        .then(|| McapRecorder::new(opts.out_dir.join("run.mcap"), &meta));
    let mut pacer = match opts.realtime {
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
    let mut observers: Vec<&mut dyn Observer> =
        vec![&mut csv_writer, &mut metrics, &mut plotter, &mut progress];
    if let Some(t) = telemetry.as_mut() {
        observers.push(t);
    }
    if let Some(m) = mcap.as_mut() {
        observers.push(m);
    }
    if let Some(l) = live.as_mut() {
        observers.push(l);
    }
    if let Some(p) = pacer.as_mut() {
        observers.push(p);
    }
    engine.set_profiling(opts.profile);
    let started = Instant::now();
    let outcome = engine.run_until(&mut observers, &opts.stop);
    let wall = started.elapsed();
    drop(observers);
    if let Some(w) = plotter.warning() {
        eprintln!("cosim: warning: {w}");
    }

    let rows = csv_writer.rows();
    let metrics = metrics.metrics().to_vec();
    let state = match &outcome {
        Ok(end) => Outcome::from(*end).state(),
        Err(_) => "failed",
    };
    summary["metrics"] = serde_json::json!(metrics);
    summary["outcome"] = serde_json::json!({
        "state": state,
        "error": outcome.as_ref().err().map(ToString::to_string),
        "rows": rows,
        "wall_time_s": wall.as_secs_f64(),
    });
    if let Ok(Ended::Interrupted { signal }) = outcome {
        summary["outcome"]["signal"] = signal_name(signal).into();
    }
    let mcap_path = match mcap.as_mut() {
        Some(m) => {
            m.close(&metrics, state)?;
            Some(m.path().to_path_buf())
        }
        None => None,
    };
    let profile = engine.profile();
    if let Some(p) = &profile {
        summary["profile"] = serde_json::json!(p);
    }
    write_run_json(&run_json, &summary)?;
    if let Some(t) = telemetry {
        t.status(&serde_json::json!({ "state": state, "metrics": metrics, "rows": rows }));
        t.close()?;
    }
    let foxglove = live.map(|l| l.close(&metrics, state, Duration::from_secs(2)));
    Ok(RunReport {
        metrics,
        outcome,
        rows,
        wall,
        steps: engine.steps(),
        step: engine.step_size(),
        csv,
        run_json,
        plot,
        mcap: mcap_path,
        profile,
        foxglove,
        plot_data: plotter,
    })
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

fn run_metadata(job: &Job, engine: &Engine) -> serde_json::Value {
    serde_json::json!({
        "name": job.name,
        "description": job.description,
        "source": job.source,
        "step": engine.step_size(),
        "stop_time": job.system.experiment.stop,
        "algorithm": engine.algorithm(),
        "components": engine.components(),
        "stepping_order": engine.stepping_order(),
        "signals": engine.signals(),
        "frame": {
            "encoding": cosim_live::telemetry::FRAME_SCHEMA,
            "layout": "u64 LE step index, then f64 LE per signal in `signals` order",
        },
    })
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

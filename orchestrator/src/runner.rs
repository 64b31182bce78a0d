//! One complete run of a scenario: engine, telemetry, progress, and the results on disk.
//! Shared by `cosim run` and `cosim sweep`.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use anyhow::{Context, Result, bail};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

use crate::engine::{Engine, Recording, write_csv};
use crate::metrics::{StepMetrics, step_metrics};
use crate::plot::{Panel, plot_svg};
use crate::scenario::{Scenario, Waveform};
use crate::telemetry::Telemetry;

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
}

/// What a run produced. `outcome` is the run's own error (a failing FMU, an unstable plant):
/// the files hold what was recorded up to it.
#[derive(Debug)]
pub struct RunReport {
    pub recording: Recording,
    pub metrics: Vec<StepMetrics>,
    pub outcome: Result<()>,
    pub wall: Duration,
    pub steps: u64,
    pub step: f64,
    pub csv: PathBuf,
    pub run_json: PathBuf,
    pub plot: PathBuf,
}

impl RunReport {
    /// Simulated seconds.
    pub fn simulated(&self) -> f64 {
        self.recording.rows().saturating_sub(1) as f64 * self.step
    }
}

/// Runs the scenario and writes `signals.csv`, `run.json` and `plot.svg` into `out_dir`.
/// Errors before the first step (bad files, FMUs that do not load) are returned as `Err`.
pub fn execute(scenario: &Scenario, opts: &RunOptions) -> Result<RunReport> {
    if let Some(f) = opts.realtime
        && !(f.is_finite() && f > 0.0)
    {
        bail!("--realtime {f}: the factor must be a positive number (1 = real time)");
    }
    std::fs::create_dir_all(&opts.out_dir).with_context(|| {
        format!(
            "cannot create the results folder '{}'",
            opts.out_dir.display()
        )
    })?;
    let mut engine = Engine::new(scenario, opts.debug_logging)?;
    let meta = run_metadata(scenario, &engine);

    let mut telemetry = if scenario.telemetry.enabled {
        let names: Vec<String> = engine.signals().iter().map(|s| s.name.clone()).collect();
        let t = Telemetry::start(
            &scenario.telemetry,
            &scenario.name,
            &names,
            meta.to_string(),
        )?;
        if !opts.wait_for_subscriber.is_zero() && !t.wait_for_subscriber(opts.wait_for_subscriber) {
            eprintln!(
                "cosim: warning: no telemetry subscriber after {} s; running anyway",
                opts.wait_for_subscriber.as_secs_f64()
            );
        }
        Some(t)
    } else {
        None
    };

    let progress = progress_bar(engine.steps(), opts.progress);
    let started = Instant::now();
    let pace = opts.realtime.map(|f| engine.step_size() / f);
    let mut recording = Recording::default();
    let outcome = engine.run(&mut recording, &mut |k, row| {
        if let Some(t) = telemetry.as_mut() {
            t.publish(k, row);
        }
        if k % 64 == 0 {
            progress.set_position(k);
        }
        if let Some(dt) = pace {
            let due = started + Duration::from_secs_f64(dt * k as f64);
            if let Some(wait) = due.checked_duration_since(Instant::now()) {
                std::thread::sleep(wait);
            }
        }
    });
    progress.finish_and_clear();
    let wall = started.elapsed();

    // Whatever happened, write what was recorded.
    let csv = opts.out_dir.join("signals.csv");
    write_csv(&recording, &csv)?;
    let metrics = compute_metrics(scenario, &recording);
    let plot = opts.out_dir.join("plot.svg");
    if let Err(e) = plot_svg(&recording, &plot_panels(scenario, &engine), &plot) {
        eprintln!("cosim: warning: {e:#}");
    }
    let state = if outcome.is_ok() {
        "finished"
    } else {
        "failed"
    };
    let mut summary = meta;
    summary["metrics"] = serde_json::to_value(&metrics)?;
    summary["outcome"] = serde_json::json!({
        "state": state,
        "error": outcome.as_ref().err().map(|e| format!("{e:#}")),
        "rows": recording.rows(),
        "wall_time_s": wall.as_secs_f64(),
    });
    let run_json = opts.out_dir.join("run.json");
    std::fs::write(&run_json, serde_json::to_string_pretty(&summary)?)
        .with_context(|| format!("cannot write '{}'", run_json.display()))?;
    if let Some(t) = telemetry {
        t.status(
            &serde_json::json!({ "state": state, "metrics": metrics, "rows": recording.rows() }),
        );
        t.close()?;
    }
    Ok(RunReport {
        recording,
        metrics,
        outcome,
        wall,
        steps: engine.steps(),
        step: engine.step_size(),
        csv,
        run_json,
        plot,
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

fn run_metadata(scenario: &Scenario, engine: &Engine) -> serde_json::Value {
    serde_json::json!({
        "name": scenario.name,
        "description": scenario.description,
        "step": engine.step_size(),
        "stop_time": scenario.run.stop_time,
        "plant": scenario.plant.model.display().to_string(),
        "substeps": engine.plant().substeps(),
        "controllers": scenario.controllers.iter().map(|c| serde_json::json!({
            "name": c.name, "fmu": c.fmu.display().to_string(), "parameters": c.parameters,
        })).collect::<Vec<_>>(),
        "signals": engine.signals(),
        "frame": {
            "encoding": crate::telemetry::FRAME_SCHEMA,
            "layout": "u64 LE step index, then f64 LE per signal in `signals` order",
        },
    })
}

/// Step metrics of every `[[metrics]]` entry; the step time is the reference's start time.
pub fn compute_metrics(scenario: &Scenario, recording: &Recording) -> Vec<StepMetrics> {
    let Some(t) = recording.column("time") else {
        return Vec::new();
    };
    scenario
        .metrics
        .iter()
        .filter_map(|m| {
            let y = recording.column(&m.signal)?;
            let r = recording.column(&m.reference)?;
            let reference = scenario
                .references
                .iter()
                .find(|rf| format!("ref.{}", rf.name) == m.reference);
            let step_time = m
                .from
                .unwrap_or_else(|| reference.map(|rf| rf.signal.start_time()).unwrap_or(0.0));
            let steps = reference.is_some_and(|rf| !matches!(rf.signal, Waveform::Constant { .. }));
            let mut s = step_metrics(&t, &y, &r, step_time, steps)?;
            s.signal = m.signal.clone();
            s.reference = m.reference.clone();
            s.unit = recording
                .signals
                .iter()
                .find(|x| x.name == m.signal)
                .map(|x| x.unit.clone())
                .unwrap_or_default();
            Some(s)
        })
        .collect()
}

fn plot_panels(scenario: &Scenario, engine: &Engine) -> Vec<Panel> {
    let mut panels: Vec<Panel> = scenario
        .metrics
        .iter()
        .map(|m| Panel {
            title: format!("{} and {}", m.signal, m.reference),
            signals: vec![m.reference.clone(), m.signal.clone()],
        })
        .collect();
    let inputs: Vec<String> = engine
        .plant()
        .inputs()
        .iter()
        .map(|i| format!("plant.{}", i.name))
        .collect();
    panels.push(Panel {
        title: "plant inputs (as applied)".into(),
        signals: inputs,
    });
    panels
}

//! `cosim run SCENARIO`: one co-simulation run, with results on disk and telemetry on Zenoh.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use anyhow::{Context, Result};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

use crate::engine::{Engine, Recording, write_csv};
use crate::metrics::{StepMetrics, step_metrics};
use crate::plot::{Panel, plot_svg};
use crate::scenario::Scenario;
use crate::telemetry::Telemetry;

pub const LONG_ABOUT: &str = "\
Runs a scenario: loads the MuJoCo plant and the controller FMUs it names, steps them together at
the communication step, and writes to the results folder:
  signals.csv   every signal per communication point; header `name [unit]`
  run.json      scenario, signals with units, step-response metrics, outcome
  plot.svg      measured signals with their references, and the plant inputs
It prints overshoot, 10-90 % rise time, 2 % settling time and IAE for each [[metrics]] entry.

SCENARIO FORMAT (TOML; paths relative to the scenario file):
  name = \"crane_pi\"
  [run]          stop_time = 10.0, step = 0.01, output_dir = \"../results/crane_pi\"
  [plant]        model = \"../models/crane3d.xml\"
  [[controller]] name = \"pi_x\", fmu = \"../target/fmu/pi.fmu\"
                 parameters = { Kp = 25.32, Ki = 31.1 }
                 inputs  = { r = \"ref.x\", y = \"plant.x\" }   # FMU input  = signal
                 outputs = { u = \"plant.ux\" }                 # FMU output -> plant input
  [[reference]]  name = \"x\", unit = \"m\", signal = { kind = \"step\", time = 0.5, final = 0.27 }
  [[disturbance]] target = \"plant.ux\", signal = { kind = \"step\", time = 3.0, final = 0.3 }
  [[metrics]]    signal = \"plant.x\", reference = \"ref.x\"
  [telemetry]    enabled = true, mode = \"peer\", listen = [\"tcp/127.0.0.1:7447\"],
                 connect = [], multicast_scouting = false, prefix = \"cosim\", per_signal = false
Waveform kinds: constant {value}, step {time, initial, final}, pulse {time, duration, amplitude},
sine {time, amplitude, frequency [Hz], phase, offset}, ramp {time, slope, final}.
Signals: time, ref.<name>, plant.<output>, plant.<input> (as applied), <controller>.<output>.

TELEMETRY (Zenoh, while the run goes on; see README \"Watching telemetry\"):
  cosim/<name>/meta     JSON metadata (signals, units); also answered to queries
  cosim/<name>/frame    little-endian u64 step index + one f64 per signal, in meta order
  cosim/<name>/status   JSON {\"state\": \"running\" | \"finished\" | \"failed\"}";

/// Arguments of `cosim run`.
#[derive(Debug, clap::Args)]
#[command(after_help = "Examples:\n  \
        cosim run scenarios/crane_pi.toml\n  \
        cosim run scenarios/crane_pi.toml --out /tmp/r --stop-time 5 --no-telemetry\n  \
        cosim run scenarios/crane_pi.toml --listen tcp/127.0.0.1:7500 --wait-for-subscriber 5")]
pub struct Args {
    /// The scenario file (TOML).
    pub scenario: PathBuf,
    /// Results folder (overrides run.output_dir; default results/<name>).
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// End time in seconds (overrides run.stop_time).
    #[arg(long, value_name = "SECONDS")]
    pub stop_time: Option<f64>,
    /// Do not open a Zenoh session.
    #[arg(long)]
    pub no_telemetry: bool,
    /// Zenoh endpoint to listen on, e.g. tcp/127.0.0.1:7447 (repeatable; overrides telemetry.listen).
    #[arg(long, value_name = "ENDPOINT")]
    pub listen: Vec<String>,
    /// Zenoh endpoint to connect to, e.g. a router's tcp/10.0.0.2:7447 (repeatable).
    #[arg(long, value_name = "ENDPOINT")]
    pub connect: Vec<String>,
    /// Before stepping, wait up to this many seconds for a subscriber of the frame key.
    #[arg(long, value_name = "SECONDS", default_value_t = 0.0)]
    pub wait_for_subscriber: f64,
    /// Pace the run: simulated time advances FACTOR times as fast as wall-clock time
    /// (1 = real time; useful while watching the telemetry).
    #[arg(long, value_name = "FACTOR")]
    pub realtime: Option<f64>,
    /// Pass the FMUs' debug log messages to stderr.
    #[arg(short, long)]
    pub verbose: bool,
    /// No progress bar and no summary (errors are still printed).
    #[arg(short, long)]
    pub quiet: bool,
}

pub fn run(args: Args) -> Result<()> {
    let mut scenario = Scenario::load(&args.scenario)?;
    if let Some(t) = args.stop_time {
        scenario.run.stop_time = t;
        scenario.validate(&args.scenario)?;
    }
    if args.no_telemetry {
        scenario.telemetry.enabled = false;
    }
    if !args.listen.is_empty() {
        scenario.telemetry.listen = args.listen.clone();
    }
    if !args.connect.is_empty() {
        scenario.telemetry.connect = args.connect.clone();
    }
    let out_dir = args
        .out
        .clone()
        .or_else(|| scenario.run.output_dir.clone())
        .unwrap_or_else(|| Path::new("results").join(&scenario.name));
    std::fs::create_dir_all(&out_dir)
        .with_context(|| format!("cannot create the results folder '{}'", out_dir.display()))?;

    let mut engine = Engine::new(&scenario, args.verbose)
        .with_context(|| format!("scenario '{}'", args.scenario.display()))?;
    let signal_names: Vec<String> = engine.signals().iter().map(|s| s.name.clone()).collect();
    let meta = run_metadata(&scenario, &engine);

    let mut telemetry = if scenario.telemetry.enabled {
        let t = Telemetry::start(
            &scenario.telemetry,
            &scenario.name,
            &signal_names,
            meta.to_string(),
        )?;
        if args.wait_for_subscriber > 0.0
            && !t.wait_for_subscriber(Duration::from_secs_f64(args.wait_for_subscriber))
        {
            eprintln!(
                "cosim: warning: no telemetry subscriber after {} s; running anyway",
                args.wait_for_subscriber
            );
        }
        Some(t)
    } else {
        None
    };

    if let Some(f) = args.realtime
        && !(f.is_finite() && f > 0.0)
    {
        anyhow::bail!("--realtime {f}: the factor must be a positive number (1 = real time)");
    }
    let progress = progress_bar(engine.steps(), args.quiet);
    let started = Instant::now();
    let pace = args.realtime.map(|f| engine.step_size() / f);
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
    let csv = out_dir.join("signals.csv");
    write_csv(&recording, &csv)?;
    let metrics = compute_metrics(&scenario, &recording);
    let panels = plot_panels(&scenario, &engine);
    let plot = out_dir.join("plot.svg");
    if let Err(e) = plot_svg(&recording, &panels, &plot) {
        eprintln!("cosim: warning: {e:#}");
    }
    let state = if outcome.is_ok() {
        "finished"
    } else {
        "failed"
    };
    let mut summary = meta.clone();
    summary["metrics"] = serde_json::to_value(&metrics)?;
    summary["outcome"] = serde_json::json!({
        "state": state,
        "error": outcome.as_ref().err().map(|e| format!("{e:#}")),
        "rows": recording.rows(),
        "wall_time_s": wall.as_secs_f64(),
    });
    let run_json = out_dir.join("run.json");
    std::fs::write(&run_json, serde_json::to_string_pretty(&summary)?)
        .with_context(|| format!("cannot write '{}'", run_json.display()))?;
    if let Some(t) = telemetry {
        t.status(
            &serde_json::json!({ "state": state, "metrics": metrics, "rows": recording.rows() }),
        );
        t.close()?;
    }
    outcome?;

    if !args.quiet {
        let simulated = recording.rows().saturating_sub(1) as f64 * engine.step_size();
        println!(
            "{}: {simulated} s simulated in {:.3} s ({:.0}× real time), {} steps of {} s",
            scenario.name,
            wall.as_secs_f64(),
            simulated / wall.as_secs_f64().max(1e-9),
            engine.steps(),
            engine.step_size()
        );
        for m in &metrics {
            print_metrics(m);
        }
        println!(
            "results: {}  ({}, {}, {})",
            out_dir.display(),
            csv.display(),
            run_json.display(),
            plot.display()
        );
    }
    Ok(())
}

fn progress_bar(steps: u64, quiet: bool) -> ProgressBar {
    let bar = ProgressBar::new(steps);
    if quiet {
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
        "frame": { "encoding": crate::telemetry::FRAME_SCHEMA, "layout": "u64 LE step index, then f64 LE per signal in `signals` order" },
    })
}

fn compute_metrics(scenario: &Scenario, recording: &Recording) -> Vec<StepMetrics> {
    let Some(t) = recording.column("time") else {
        return Vec::new();
    };
    scenario
        .metrics
        .iter()
        .filter_map(|m| {
            let y = recording.column(&m.signal)?;
            let r = recording.column(&m.reference)?;
            let step_time = scenario
                .references
                .iter()
                .find(|rf| format!("ref.{}", rf.name) == m.reference)
                .map(|rf| rf.signal.start_time())
                .unwrap_or(0.0);
            let mut s = step_metrics(&t, &y, &r, step_time)?;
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

fn print_metrics(m: &StepMetrics) {
    let fmt_opt = |v: Option<f64>| {
        v.map(|x| format!("{x:.3} s"))
            .unwrap_or_else(|| "not reached".into())
    };
    println!(
        "  {} vs {}: final {:.4} {} (target {:.4}), overshoot {:.1} %, rise {}, settling (2 %) {}, IAE {:.4} {}·s",
        m.signal,
        m.reference,
        m.final_value,
        m.unit,
        m.final_reference,
        m.overshoot_percent,
        fmt_opt(m.rise_time),
        fmt_opt(m.settling_time),
        m.iae,
        m.unit
    );
}

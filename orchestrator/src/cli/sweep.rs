//! `cosim sweep`: the same scenario over a grid of overridden keys, run in parallel, with a
//! summary table of the step metrics and an overlay plot.

use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

use anyhow::{Context, Result, anyhow, bail};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

use crate::interrupt::{StopFlag, exit_status, signal_name};
use crate::metrics::StepMetrics;
use crate::overrides::{Override, parse_sweep};
use crate::plot::{Curve, plot_overlay};
use crate::runner::{RunOptions, default_out_dir, execute};
use crate::scenario::Scenario;

/// Arguments of `cosim sweep`.
#[derive(Debug, clap::Args)]
#[command(
    long_about = "Runs a scenario once per combination of the --set values (their Cartesian \
        product), in parallel, with telemetry off. Each run writes its own folder run-<i>/ \
        (signals.csv, run.json, plot.svg); the sweep folder gets sweep.csv (one row per run: \
        the swept values, the outcome and the step metrics of every [[metrics]] entry) and \
        sweep.svg (the first measured signal of every run, overlaid). SIGINT or SIGTERM stops \
        the runs going at their next communication point (they keep what ran), starts no \
        more, writes the summary and exits with 130 or 143.\n\n\
        KEY is a dotted path into the scenario: tables by key, arrays of tables ([[controller]], \
        [[reference]], [[disturbance]] ...) by their name/target or index, e.g. \
        controller.pi_x.parameters.Kp, reference.x.signal.final, plant.gain_scale.<actuator>, \
        plant.mass_scale.<body>, plant.input_delay.<input>, run.step. VALUES are TOML values \
        separated by commas.",
    after_help = "Examples:\n  \
        cosim sweep scenarios/crane_pi.toml --set plant.gain_scale.ux=1,2,4,8\n  \
        cosim sweep scenarios/crane_pi.toml --set controller.pi_x.parameters.Kp=10,25.32 \\\n      \
            --set controller.pi_x.parameters.Ki=15,31.1 --jobs 2"
)]
pub struct Args {
    /// The scenario file (TOML).
    pub scenario: PathBuf,
    /// KEY=V1,V2,… (repeatable; the runs are the Cartesian product).
    #[arg(long, value_name = "KEY=VALUES", required = true)]
    pub set: Vec<String>,
    /// Parallel runs (default: the number of cores).
    #[arg(long, short)]
    pub jobs: Option<usize>,
    /// Sweep folder (default results/<name>-sweep).
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// No progress bar and no table.
    #[arg(short, long)]
    pub quiet: bool,
}

struct Outcome {
    values: Vec<toml::Value>,
    metrics: Vec<StepMetrics>,
    /// How the run ended when it did not finish: `failed: …`, `interrupted by …`, `not run: …`.
    error: Option<String>,
    curve: Option<Curve>,
}

pub fn run(args: Args) -> Result<ExitCode> {
    let axes: Vec<(String, Vec<toml::Value>)> = args
        .set
        .iter()
        .map(|s| parse_sweep(s))
        .collect::<Result<_, _>>()?;
    let combos = cartesian(&axes);
    // Fail early, once, on a bad key or value: check every combination parses and validates.
    let base = Scenario::load(&args.scenario)?;
    let sweep_dir = args.out.clone().unwrap_or_else(|| {
        let d = default_out_dir(&base, None);
        d.with_file_name(format!("{}-sweep", base.name))
    });
    let scenarios: Vec<Scenario> = combos
        .iter()
        .map(|values| {
            let overrides: Vec<Override> = axes
                .iter()
                .zip(values)
                .map(|((path, _), v)| Override {
                    path: path.clone(),
                    value: v.clone(),
                })
                .collect();
            let mut s = Scenario::load_with(&args.scenario, &overrides)?;
            s.telemetry.enabled = false;
            Ok(s)
        })
        .collect::<Result<_>>()?;
    std::fs::create_dir_all(&sweep_dir)
        .with_context(|| format!("cannot create '{}'", sweep_dir.display()))?;

    let jobs = args
        .jobs
        .unwrap_or_else(|| {
            std::thread::available_parallelism()
                .map(|n| n.get())
                .unwrap_or(1)
        })
        .max(1);
    let progress = ProgressBar::new(scenarios.len() as u64);
    if args.quiet {
        progress.set_draw_target(ProgressDrawTarget::hidden());
    } else if let Ok(style) =
        ProgressStyle::with_template("{spinner} [{bar:40}] {pos}/{len} runs ({eta} left)")
    {
        progress.set_style(style.progress_chars("=> "));
    }
    let stop = StopFlag::new();
    stop.on_signals()
        .context("cannot install the SIGINT/SIGTERM handlers")?;
    let started = Instant::now();
    let next = AtomicUsize::new(0);
    let results: Vec<Mutex<Option<Outcome>>> = scenarios.iter().map(|_| Mutex::new(None)).collect();
    let first_metric = base.metrics.first().map(|m| m.signal.clone());
    std::thread::scope(|scope| {
        for _ in 0..jobs.min(scenarios.len()) {
            scope.spawn(|| {
                loop {
                    let i = next.fetch_add(1, Ordering::Relaxed);
                    let Some(scenario) = scenarios.get(i) else {
                        break;
                    };
                    if let Some(signal) = stop.requested() {
                        let error = format!("not run: {}", signal_name(signal));
                        if let Ok(mut slot) = results[i].lock() {
                            *slot = Some(Outcome {
                                values: combos[i].clone(),
                                metrics: Vec::new(),
                                error: Some(error),
                                curve: None,
                            });
                        }
                        continue;
                    }
                    let opts = RunOptions {
                        stop: stop.clone(),
                        ..RunOptions::new(sweep_dir.join(format!("run-{i}")))
                    };
                    let outcome = match execute(scenario, &opts) {
                        Ok(report) => Outcome {
                            values: combos[i].clone(),
                            curve: first_metric.as_ref().and_then(|name| {
                                Some(Curve {
                                    label: label(&axes, &combos[i]),
                                    ..report.curve(name)?
                                })
                            }),
                            error: match (&report.outcome, report.interrupted()) {
                                (Err(e), _) => Some(format!("failed: {e:#}")),
                                (Ok(_), Some(signal)) => Some(format!(
                                    "interrupted by {} at t = {} s",
                                    signal_name(signal),
                                    report.simulated()
                                )),
                                (Ok(_), None) => None,
                            },
                            metrics: report.metrics,
                        },
                        Err(e) => Outcome {
                            values: combos[i].clone(),
                            metrics: Vec::new(),
                            error: Some(format!("failed: {e:#}")),
                            curve: None,
                        },
                    };
                    if let Ok(mut slot) = results[i].lock() {
                        *slot = Some(outcome);
                    }
                    progress.inc(1);
                }
            });
        }
    });
    progress.finish_and_clear();
    let outcomes: Vec<Outcome> = results
        .into_iter()
        .map(|m| {
            m.into_inner()
                .ok()
                .flatten()
                .ok_or_else(|| anyhow!("a sweep worker panicked"))
        })
        .collect::<Result<_>>()?;

    let csv = sweep_dir.join("sweep.csv");
    write_summary(&csv, &axes, &base, &outcomes)?;
    let svg = sweep_dir.join("sweep.svg");
    let curves: Vec<Curve> = outcomes.iter().filter_map(|o| o.curve.clone()).collect();
    if let (Some(name), false) = (&first_metric, curves.is_empty()) {
        plot_overlay(&curves, &format!("{name} across the sweep"), &svg)?;
    }
    if !args.quiet {
        println!(
            "{}: {} runs on {jobs} threads in {:.2} s",
            base.name,
            outcomes.len(),
            started.elapsed().as_secs_f64()
        );
        for (i, o) in outcomes.iter().enumerate() {
            let what = match (&o.error, o.metrics.first()) {
                (Some(e), _) => e.clone(),
                (None, Some(m)) => format!(
                    "{}: final {:.4}, overshoot {:.1} %, settling {}, IAE {:.4}",
                    m.signal,
                    m.final_value,
                    m.overshoot_percent,
                    m.settling_time
                        .map(|s| format!("{s:.3} s"))
                        .unwrap_or_else(|| "not reached".into()),
                    m.iae
                ),
                (None, None) => "finished".into(),
            };
            println!("  run-{i} {}: {what}", label(&axes, &o.values));
        }
        println!(
            "results: {} ({}, {})",
            sweep_dir.display(),
            csv.display(),
            svg.display()
        );
    }
    if let Some(signal) = stop.requested() {
        eprintln!(
            "cosim: sweep interrupted by {}; the summary is in {}",
            signal_name(signal),
            csv.display()
        );
        return Ok(ExitCode::from(
            u8::try_from(exit_status(signal)).unwrap_or(1),
        ));
    }
    let failed = outcomes.iter().filter(|o| o.error.is_some()).count();
    if failed > 0 {
        bail!(
            "{failed} of {} runs failed (see {})",
            outcomes.len(),
            csv.display()
        );
    }
    Ok(ExitCode::SUCCESS)
}

fn cartesian(axes: &[(String, Vec<toml::Value>)]) -> Vec<Vec<toml::Value>> {
    axes.iter().fold(vec![Vec::new()], |acc, (_, values)| {
        acc.iter()
            .flat_map(|prefix| {
                values.iter().map(move |v| {
                    let mut p = prefix.clone();
                    p.push(v.clone());
                    p
                })
            })
            .collect()
    })
}

fn label(axes: &[(String, Vec<toml::Value>)], values: &[toml::Value]) -> String {
    axes.iter()
        .zip(values)
        .map(|((path, _), v)| format!("{}={v}", path.rsplit('.').next().unwrap_or(path)))
        .collect::<Vec<_>>()
        .join(" ")
}

fn write_summary(
    path: &std::path::Path,
    axes: &[(String, Vec<toml::Value>)],
    base: &Scenario,
    outcomes: &[Outcome],
) -> Result<()> {
    let mut header: Vec<String> = vec!["run".into()];
    header.extend(axes.iter().map(|(p, _)| p.clone()));
    header.push("outcome".into());
    for m in &base.metrics {
        for field in [
            "final",
            "overshoot [%]",
            "rise [s]",
            "settling [s]",
            "IAE",
            "ISE",
            "peak deviation",
            "deviation settling [s]",
        ] {
            header.push(format!("{} {field}", m.signal));
        }
    }
    let mut text = header.join(",") + "\n";
    let opt = |v: Option<f64>| v.map(|x| x.to_string()).unwrap_or_default();
    for (i, o) in outcomes.iter().enumerate() {
        let mut row: Vec<String> = vec![format!("run-{i}")];
        row.extend(o.values.iter().map(|v| csv_field(&v.to_string())));
        row.push(csv_field(o.error.as_deref().unwrap_or("finished")));
        for (j, _) in base.metrics.iter().enumerate() {
            match o.metrics.get(j) {
                Some(m) => row.extend([
                    m.final_value.to_string(),
                    m.overshoot_percent.to_string(),
                    opt(m.rise_time),
                    opt(m.settling_time),
                    m.iae.to_string(),
                    m.ise.to_string(),
                    m.peak_deviation.to_string(),
                    opt(m.deviation_settling_time),
                ]),
                None => row.extend(std::iter::repeat_n(String::new(), 8)),
            }
        }
        text += &(row.join(",") + "\n");
    }
    std::fs::write(path, text).with_context(|| format!("cannot write '{}'", path.display()))
}

fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

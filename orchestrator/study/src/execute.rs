//! Executing a shard of a plan: every run into its own folder `<out>/<id>/`, whose
//! `result.json` is written last and atomically. That file is what a resumed shard skips
//! and what a merge reads; a folder without it is a run cut off mid-way, redone from the
//! start. A run's failure (an unstable plant, a failing FMU) is its result, never the
//! shard's: outcomes are data.

use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{SystemTime, UNIX_EPOCH};

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

use super::StudyError;
use super::plan::{Overrides, Plan, PlannedRun, write_atomically};
use super::shard::Shard;
use crate::allocator::release_freed_memory;
use cosim_core::engine::EngineError;
use cosim_core::interrupt::StopFlag;
use cosim_outputs::metrics::StepMetrics;
use cosim_outputs::plot::per_pixel_column;
use cosim_run::{RunOptions, execute};
use cosim_scenario::Scenario;

/// The name of a run's result file.
pub const RESULT: &str = "result.json";
/// Points kept of the measured signal per run (two per column: its minimum and maximum), for
/// the envelope plot: fine enough for a figure, small enough for 10 000 runs.
pub const CURVE_COLUMNS: u32 = 200;

/// How a run ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum RunOutcome {
    Finished,
    /// MuJoCo flagged the state, or it became non-finite.
    Unstable,
    /// An FMU call failed.
    FmuFailed,
    /// A hosted FMU crashed (its host process died).
    FmuCrashed,
    /// A hosted FMU's call did not return within its `call_timeout`.
    FmuHung,
    /// Any other error (a scenario the run could not load, a full disk).
    Failed,
}

impl RunOutcome {
    pub fn name(self) -> &'static str {
        match self {
            Self::Finished => "finished",
            Self::Unstable => "unstable",
            Self::FmuFailed => "fmu-failed",
            Self::FmuCrashed => "fmu-crashed",
            Self::FmuHung => "fmu-hung",
            Self::Failed => "failed",
        }
    }

    pub(crate) fn of(error: &EngineError) -> Self {
        use mujoco_plant::PlantError;
        match error {
            EngineError::Plant {
                error: PlantError::Simulation { .. } | PlantError::Diverged { .. },
                ..
            } => Self::Unstable,
            EngineError::Fmi { .. } => Self::FmuFailed,
            EngineError::Lost {
                fault: cosim_core::engine::Fault::Crashed,
                ..
            } => Self::FmuCrashed,
            EngineError::Lost {
                fault: cosim_core::engine::Fault::Hung,
                ..
            } => Self::FmuHung,
            _ => Self::Failed,
        }
    }
}

/// The metrics of one `[[metrics]]` entry, as the summary's columns: non-finite values and
/// figures never reached are `None`.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct MetricRow {
    pub signal: String,
    pub unit: String,
    pub values: Vec<Option<f64>>,
}

/// The summary's metric fields, in [`MetricRow::values`] order.
pub const FIELDS: [&str; 8] = [
    "final",
    "overshoot [%]",
    "rise [s]",
    "settling [s]",
    "IAE",
    "ISE",
    "peak deviation",
    "deviation settling [s]",
];

impl MetricRow {
    pub(crate) fn of(m: &StepMetrics) -> Self {
        let finite = |x: f64| x.is_finite().then_some(x);
        let values = [
            Some(m.final_value),
            Some(m.overshoot_percent),
            m.rise_time,
            m.settling_time,
            Some(m.iae),
            Some(m.ise),
            Some(m.peak_deviation),
            m.deviation_settling_time,
        ]
        .into_iter()
        .map(|v| v.and_then(finite))
        .collect();
        Self {
            signal: m.label(),
            unit: m.unit.clone(),
            values,
        }
    }
}

/// A measured signal of a run, reduced to [`CURVE_COLUMNS`] columns, in single precision
/// (for plots: a 10 000-run study's results stay some 10 kB per signal and run).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct StoredCurve {
    pub signal: String,
    pub t: Vec<f32>,
    pub y: Vec<f32>,
}

/// One run's `result.json`.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RunResult {
    pub plan_sha256: String,
    pub id: String,
    /// The shard that ran it, `I/N`.
    pub shard: String,
    pub overrides: Overrides,
    pub outcome: RunOutcome,
    /// Why it did not finish.
    pub reason: Option<String>,
    pub metrics: Vec<MetricRow>,
    /// Communication points recorded.
    pub rows: u64,
    /// Wall-clock seconds of the run's loop.
    pub wall_s: f64,
    /// When the run started (ns since the Unix epoch): a resumed shard leaves it unchanged.
    pub started_unix_ns: u64,
    /// Every `[[metrics]]` signal, in their order.
    pub curves: Vec<StoredCurve>,
}

impl RunResult {
    /// Reads a result file.
    pub fn load(path: &Path) -> Result<Self, StudyError> {
        let text = std::fs::read_to_string(path).map_err(|source| StudyError::Read {
            path: path.to_path_buf(),
            source,
        })?;
        serde_json::from_str(&text).map_err(|e| StudyError::BadResult {
            path: path.to_path_buf(),
            message: e.to_string(),
        })
    }
}

/// How a shard is run.
#[derive(Debug, Clone)]
pub struct ShardOptions {
    /// Runs in parallel.
    pub jobs: usize,
    /// Keep each run's `signals.csv` and `plot.svg` (off: only `result.json` and `run.json`
    /// stay, for studies of thousands of runs).
    pub keep_run_files: bool,
    pub progress: bool,
    /// Stops the runs going at their next communication point and starts no more.
    pub stop: StopFlag,
    /// Where FMUs whose `host` is not `local` run ([`RunOptions::hosts`]).
    pub hosts: Option<std::sync::Arc<dyn cosim_core::engine::ComponentHosts>>,
}

/// What a shard did.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct ShardReport {
    /// Runs executed now (finished or not).
    pub ran: usize,
    /// Runs whose result was already there (a resumed shard).
    pub skipped: usize,
    /// Runs executed now that did not finish.
    pub failed: usize,
    /// Runs cut off or not started because a stop was requested (no result: redone on
    /// resume).
    pub interrupted: usize,
}

/// Runs the plan's runs of `shard` into `out` (see the module documentation). `scenario` is
/// the checked scenario file ([`Plan::check_scenario`]). A process that runs large shards
/// calls [`crate::allocator::prepare_for_many_runs`] first, as `cosim sweep` does.
pub fn run_shard(
    plan: &Plan,
    scenario: &Path,
    shard: Shard,
    out: &Path,
    opts: &ShardOptions,
) -> Result<ShardReport, StudyError> {
    std::fs::create_dir_all(out).map_err(|source| StudyError::Write {
        path: out.to_path_buf(),
        source,
    })?;
    claim_folder(plan, out)?;
    // Pass 1: what is done, what is left (a folder without its result is a run cut off
    // mid-way: cleared, to be redone from the start).
    let mut report = ShardReport::default();
    let mut todo = 0;
    plan.each_run(|k, run| {
        if !shard.holds(k) {
            return Ok(());
        }
        let folder = out.join(&run.id);
        let done = RunResult::load(&folder.join(RESULT))
            .is_ok_and(|r| r.plan_sha256 == plan.plan_sha256 && r.id == run.id);
        if done {
            report.skipped += 1;
        } else {
            todo += 1;
            if folder.exists() {
                std::fs::remove_dir_all(&folder).map_err(|source| StudyError::Write {
                    path: folder.clone(),
                    source,
                })?;
            }
        }
        Ok(())
    })?;

    let progress = ProgressBar::new(todo as u64);
    if !opts.progress {
        progress.set_draw_target(ProgressDrawTarget::hidden());
    } else if let Ok(style) =
        ProgressStyle::with_template("{spinner} [{bar:40}] {pos}/{len} runs ({eta} left)")
    {
        progress.set_style(style.progress_chars("=> "));
    }
    // Pass 2: the runs left, streamed from the plan to the workers through a short queue (a
    // shard of any size holds a few runs at a time).
    let jobs = opts.jobs.max(1).min(todo);
    let (send, receive) = std::sync::mpsc::sync_channel::<PlannedRun>(2 * jobs.max(1));
    let receive = Mutex::new(receive);
    // A shard's own error (a result that cannot be written) stops it starting more runs.
    let abort = AtomicBool::new(false);
    let tally = Mutex::new(report);
    let first_error: Mutex<Option<StudyError>> = Mutex::new(None);
    let count_interrupted = || {
        if let Ok(mut t) = tally.lock() {
            t.interrupted += 1;
        }
    };
    // Every run instantiates the FMUs fresh, from files unpacked and loaded once per shard.
    let fmus = cosim_core::FmuCache::new();
    let fed = std::thread::scope(|scope| {
        for _ in 0..jobs {
            scope.spawn(|| {
                loop {
                    // The queue's lock only for the taking, not for the run.
                    let next = match receive.lock() {
                        Ok(r) => r.recv().ok(),
                        Err(_) => None,
                    };
                    let Some(run) = next else { break };
                    if abort.load(Ordering::Relaxed) {
                        continue;
                    }
                    if opts.stop.requested().is_some() {
                        count_interrupted();
                        continue;
                    }
                    let done =
                        execute_one(plan, scenario, shard, &run, &out.join(&run.id), opts, &fmus);
                    release_freed_memory();
                    if let Ok(mut t) = tally.lock() {
                        match &done {
                            Ok(Some(outcome)) => {
                                t.ran += 1;
                                t.failed += usize::from(*outcome != RunOutcome::Finished);
                            }
                            Ok(None) => t.interrupted += 1,
                            Err(_) => {}
                        }
                    }
                    if let Err(e) = done
                        && let Ok(mut slot) = first_error.lock()
                    {
                        slot.get_or_insert(e);
                        abort.store(true, Ordering::Relaxed);
                    }
                    progress.inc(1);
                }
            });
        }
        let fed = plan.each_run(|k, run| {
            if !shard.holds(k) || out.join(&run.id).join(RESULT).exists() {
                return Ok(());
            }
            if abort.load(Ordering::Relaxed) {
                return Ok(());
            }
            if opts.stop.requested().is_some() {
                count_interrupted();
                return Ok(());
            }
            send.send(run).map_err(|_| StudyError::Worker)
        });
        drop(send);
        fed
    });
    progress.finish_and_clear();
    if let Some(e) = first_error.into_inner().ok().flatten() {
        return Err(e);
    }
    fed?;
    tally.into_inner().map_err(|_| StudyError::Worker)
}

/// Writes `plan.json` into the folder, or checks that the one there is this plan's.
fn claim_folder(plan: &Plan, out: &Path) -> Result<(), StudyError> {
    let path = out.join("plan.json");
    if path.exists() {
        let there = Plan::load(&path)?;
        if there.plan_sha256 != plan.plan_sha256 {
            return Err(StudyError::ForeignFolder {
                folder: out.to_path_buf(),
            });
        }
        return Ok(());
    }
    plan.write(&path)
}

/// One run; `Ok(None)` when a stop request cut it off (no result is written).
fn execute_one(
    plan: &Plan,
    scenario_path: &Path,
    shard: Shard,
    run: &PlannedRun,
    folder: &Path,
    opts: &ShardOptions,
    fmus: &cosim_core::FmuCache,
) -> Result<Option<RunOutcome>, StudyError> {
    let started_unix_ns = SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0, |d| u64::try_from(d.as_nanos()).unwrap_or(u64::MAX));
    let mut result = RunResult {
        plan_sha256: plan.plan_sha256.clone(),
        id: run.id.clone(),
        shard: shard.to_string(),
        overrides: run.overrides.clone(),
        outcome: RunOutcome::Finished,
        reason: None,
        metrics: Vec::new(),
        rows: 0,
        wall_s: 0.0,
        started_unix_ns,
        curves: Vec::new(),
    };
    match Scenario::load_with(scenario_path, &run.overrides()) {
        Err(e) => {
            result.outcome = RunOutcome::Failed;
            result.reason = Some(e.to_string());
        }
        Ok(mut scenario) => {
            scenario.telemetry.enabled = false;
            // A study's runs are read through their results, not watched: no run.mcap.
            scenario.run.mcap = false;
            let run_opts = RunOptions {
                stop: opts.stop.clone(),
                fmus: fmus.clone(),
                hosts: opts.hosts.clone(),
                ..RunOptions::new(folder)
            };
            match execute(&scenario, &run_opts) {
                Err(e) => {
                    result.outcome = match &e {
                        cosim_run::RunError::Engine(e) => RunOutcome::of(e),
                        _ => RunOutcome::Failed,
                    };
                    result.reason = Some(e.to_string());
                }
                Ok(report) => {
                    if report.interrupted().is_some() {
                        return Ok(None);
                    }
                    if let Err(e) = &report.outcome {
                        result.outcome = RunOutcome::of(e);
                        result.reason = Some(e.to_string());
                    }
                    // Finished, but earlier than planned: the metrics cover what ran.
                    if let Some(end) = report.terminated() {
                        result.reason = Some(end.to_string());
                    }
                    result.metrics = report.metrics.iter().map(MetricRow::of).collect();
                    result.rows = report.rows;
                    result.wall_s = report.wall.as_secs_f64();
                    result.curves = scenario
                        .metrics
                        .iter()
                        .filter_map(|m| {
                            let c = report.curve(&m.signal)?;
                            let t1 = c.t.last().copied()?;
                            let (t, y) = per_pixel_column(&c.t, &c.y, 0.0, t1, CURVE_COLUMNS)
                                .into_iter()
                                .filter(|(t, y)| t.is_finite() && y.is_finite())
                                .map(|(t, y)| (t as f32, y as f32))
                                .unzip();
                            Some(StoredCurve {
                                signal: m.signal.clone(),
                                t,
                                y,
                            })
                        })
                        .collect();
                    if !opts.keep_run_files {
                        for f in [&report.csv, &report.plot] {
                            // Absent already is as good as removed.
                            let _ = std::fs::remove_file(f);
                        }
                    }
                }
            }
        }
    }
    std::fs::create_dir_all(folder).map_err(|source| StudyError::Write {
        path: folder.to_path_buf(),
        source,
    })?;
    let text = serde_json::to_string(&result).unwrap_or_default();
    write_atomically(&folder.join(RESULT), text.as_bytes())?;
    Ok(Some(result.outcome))
}

/// The result files in a shard's folder, read lazily (a folder may hold 10 000 runs).
pub fn result_files(
    dir: &Path,
) -> Result<impl Iterator<Item = Result<PathBuf, StudyError>> + '_, StudyError> {
    let read = |source| StudyError::Read {
        path: dir.to_path_buf(),
        source,
    };
    let entries = std::fs::read_dir(dir).map_err(read)?;
    Ok(entries.filter_map(move |e| match e {
        Err(source) => Some(Err(read(source))),
        Ok(e) => {
            let p = e.path().join(RESULT);
            p.is_file().then_some(Ok(p))
        }
    }))
}

//! A sweep in memory: the runs of a plan on scoped threads of this process, each run's outcome,
//! metrics and (when asked) rows handed back, nothing written to disk but the metrics' spill
//! files. What the Python package's `cosim.sweep` runs. A run here is a run of
//! [`crate::execute::run_shard`]: the scenario loaded with the run's overrides, telemetry off,
//! the metrics of the scenario's `[[metrics]]` computed by the same recorder, an error its
//! outcome; so its table equals `cosim sweep`'s `sweep.csv` for the same plan.

use std::path::Path;
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

use cosim_core::interrupt::StopFlag;
use cosim_core::observer::{Columns, Ended};
use cosim_core::{Engine, FmuCache, InstancePool, Session};
use cosim_outputs::metrics::{MetricsRecorder, metric_specs};
use cosim_scenario::Scenario;

use crate::StudyError;
use crate::allocator::release_freed_memory;
use crate::execute::{MetricRow, RunOutcome};
use crate::plan::{Plan, PlannedRun};

/// How the runs of a sweep share loaded FMUs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Reuse {
    /// Each FMU file is unpacked and loaded once; every run instantiates it fresh (no
    /// `fmi2Reset`, which not every FMU survives).
    Library,
    /// As `Library`, and the instances are kept between runs and reset through `fmi2Reset`
    /// (opt-in: an FMU whose reset fails is instantiated fresh instead, and the sweep says so
    /// in [`MemorySweep::notes`]).
    Instance,
    /// Every run unpacks and loads its FMUs anew.
    None,
}

/// The runs of a sweep in memory, and what it has to say about them.
#[derive(Debug, Clone)]
pub struct MemorySweep {
    /// In plan order.
    pub runs: Vec<MemoryRun>,
    /// With [`Reuse::Instance`], one line per FMU that was instantiated fresh instead of
    /// reset, and why.
    pub notes: Vec<String>,
}

/// How a sweep in memory runs.
#[derive(Debug, Clone)]
pub struct MemoryOptions {
    /// Runs in parallel (at least one).
    pub jobs: usize,
    pub reuse: Reuse,
    /// Keep every run's rows ([`MemoryRun::columns`]).
    pub record: bool,
    /// Stops the runs going at their next communication point and starts no more.
    pub stop: StopFlag,
}

/// One run's result.
#[derive(Debug, Clone)]
pub struct MemoryRun {
    pub run: PlannedRun,
    pub outcome: RunOutcome,
    /// Why it did not finish.
    pub reason: Option<String>,
    pub metrics: Vec<MetricRow>,
    /// Communication points recorded.
    pub rows: u64,
    /// Wall-clock seconds of the run (instantiation and loop).
    pub wall_s: f64,
    /// The rows, when [`MemoryOptions::record`] asked for them.
    pub columns: Option<Columns>,
}

/// Runs every run of `plan` and returns the results in plan order. A stop request leaves the
/// runs it cut off or kept from starting out (the caller sees fewer results than runs).
pub fn sweep_in_memory(plan: &Plan, opts: &MemoryOptions) -> Result<MemorySweep, StudyError> {
    let mut runs = Vec::new();
    plan.each_run(|_, run| {
        runs.push(run);
        Ok(())
    })?;
    let spill = tempfile::tempdir().map_err(|source| StudyError::Write {
        path: std::env::temp_dir(),
        source,
    })?;
    let next = AtomicUsize::new(0);
    let done: Vec<Mutex<Option<MemoryRun>>> = runs.iter().map(|_| Mutex::new(None)).collect();
    let shared = FmuCache::new();
    let pool = (opts.reuse == Reuse::Instance).then(InstancePool::new);
    let workers = opts.jobs.max(1).min(runs.len());
    std::thread::scope(|scope| {
        for _ in 0..workers {
            scope.spawn(|| {
                loop {
                    let i = next.fetch_add(1, Ordering::Relaxed);
                    let Some(run) = runs.get(i) else { break };
                    if opts.stop.requested().is_some() {
                        break;
                    }
                    let cache = match opts.reuse {
                        Reuse::Library | Reuse::Instance => shared.clone(),
                        Reuse::None => FmuCache::new(),
                    };
                    let result = run_one(
                        &plan.scenario,
                        run,
                        (&cache, pool.as_ref()),
                        opts,
                        spill.path(),
                    );
                    release_freed_memory();
                    if let (Some(result), Some(Ok(mut slot))) =
                        (result, done.get(i).map(Mutex::lock))
                    {
                        *slot = Some(result);
                    }
                }
            });
        }
    });
    let runs = done
        .into_iter()
        .map(|slot| slot.into_inner().map_err(|_| StudyError::Worker))
        .filter_map(Result::transpose)
        .collect::<Result<_, _>>()?;
    Ok(MemorySweep {
        runs,
        notes: pool.map(|p| p.fallbacks()).unwrap_or_default(),
    })
}

/// One run; `None` when a stop request cut it off.
fn run_one(
    scenario_path: &Path,
    run: &PlannedRun,
    (cache, pool): (&FmuCache, Option<&InstancePool>),
    opts: &MemoryOptions,
    spill_dir: &Path,
) -> Option<MemoryRun> {
    let started = Instant::now();
    let mut result = MemoryRun {
        run: run.clone(),
        outcome: RunOutcome::Finished,
        reason: None,
        metrics: Vec::new(),
        rows: 0,
        wall_s: 0.0,
        columns: None,
    };
    let scenario = match Scenario::load_with(scenario_path, &run.overrides()) {
        Ok(s) => s,
        Err(e) => {
            result.outcome = RunOutcome::Failed;
            result.reason = Some(e.to_string());
            return Some(result);
        }
    };
    let system = scenario.system();
    let built = match pool {
        Some(pool) => Engine::from_system_reusing(&system, cache, pool),
        None => Engine::from_system_cached(&system, false, cache),
    };
    let engine = match built {
        Ok(e) => e,
        Err(e) => {
            result.outcome = RunOutcome::of(&e);
            result.reason = Some(e.to_string());
            return Some(result);
        }
    };
    let mut metrics = MetricsRecorder::new(metric_specs(&scenario), spill_dir);
    let mut session = Session::new(engine);
    session.observe(&mut metrics);
    if opts.record {
        session.record();
    }
    let ended = session.run(&opts.stop);
    result.rows = session.point() + 1;
    let clean = matches!(ended, Ok(Ended::Finished));
    match ended {
        Ok(Ended::Interrupted { .. }) => return None,
        Ok(Ended::Finished) => {}
        // Finished, but earlier than planned (as `execute` reports it): the metrics cover what
        // ran, and the reason says who ended it.
        Ok(Ended::Terminated(end)) => result.reason = Some(end.to_string()),
        Err(e) => {
            result.outcome = RunOutcome::of(&e);
            result.reason = Some(e.to_string());
        }
    }
    result.columns = session.rows().cloned();
    if let Some(c) = &result.columns {
        result.rows = c.rows() as u64;
    }
    // Only the instances of a run that finished cleanly are reset for another: after an
    // error an FMU may be in no state to reset.
    match pool {
        Some(pool) if clean => {
            for (fmu, instance) in session.into_engine().into_fmu_instances() {
                pool.put(&fmu, instance);
            }
        }
        _ => drop(session),
    }
    result.metrics = metrics.metrics().iter().map(MetricRow::of).collect();
    result.wall_s = started.elapsed().as_secs_f64();
    Some(result)
}

//! Robustness studies: a sweep as a plan that any executor runs, shard by shard, with results
//! identical to a local run.
//!
//! 1. [`design`]: what varies (a grid, seeded random samples, a Latin hypercube).
//! 2. [`plan`]: the design expanded into runs, with the scenario's content hash.
//! 3. [`shard`] and [`execute`]: one process runs shard `I/N` of the plan, resumably, each
//!    run's outcome (finished, unstable, FMU failed) recorded as data.
//! 4. [`merge`]: the shards' results combined into `sweep.csv`, the summary and the plots.
//!
//! `cosim sweep plan | run | merge` expose the steps; `cosim sweep SCENARIO …` chains them on
//! the local cores, and a Slurm array, a Kubernetes Indexed Job or a Dask cluster
//! (`clients/python/cosim_dask.py`) runs the middle step at scale.

pub mod allocator;
pub mod design;
pub mod execute;
pub mod memory;
pub mod merge;
pub mod plan;
pub mod shard;
pub mod stats;

use std::path::PathBuf;

/// Errors of planning, running and merging a study. Each names the file and the fix.
#[derive(Debug, thiserror::Error)]
pub enum StudyError {
    #[error(transparent)]
    Design(#[from] design::DesignError),
    #[error(transparent)]
    Shard(#[from] shard::ShardError),
    #[error("cannot read '{}'", path.display())]
    Read {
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
    #[error("{id}: {message}")]
    Run { id: String, message: String },
    #[error("'{}' is not a usable sweep plan: {message}; make one with `cosim sweep plan`", path.display())]
    BadPlan { path: PathBuf, message: String },
    #[error(
        "'{}': the scenario '{}' has changed since the plan was made (its SHA-256 differs): \
         make a new plan with `cosim sweep plan`, or restore the scenario",
        plan.display(),
        scenario.display()
    )]
    ScenarioChanged { plan: PathBuf, scenario: PathBuf },
    #[error(
        "'{}' holds the runs of another plan: give this plan its own --out folder",
        folder.display()
    )]
    ForeignFolder { folder: PathBuf },
    #[error("'{}' is damaged ({message}): delete its run folder and run its shard again", path.display())]
    BadResult { path: PathBuf, message: String },
    #[error(
        "'{}' holds no plan.json, so it is not the folder of a `cosim sweep run`",
        folder.display()
    )]
    NotShard { folder: PathBuf },
    #[error("give the folders of the shards to merge")]
    NoShards,
    #[error("cannot merge: {problems}")]
    Merge { problems: String },
    #[error(transparent)]
    Plot(#[from] cosim_outputs::plot::PlotError),
    #[error("a sweep worker panicked")]
    Worker,
}

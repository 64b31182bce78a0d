//! `cosim sweep`: robustness studies as plans. `plan` writes the runs, `run` executes a shard
//! of them (on this machine, a Slurm array task, a Kubernetes Indexed Job or a Dask worker),
//! `merge` combines the shards; `cosim sweep SCENARIO …` does all three on the local cores.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::{Context, Result};

use cosim_core::interrupt::{StopFlag, exit_status, signal_name};
use cosim_run::default_out_dir;
use cosim_scenario::Scenario;
use cosim_study::StudyError;
use cosim_study::design::Design;
use cosim_study::execute::{FIELDS, ShardOptions, run_shard};
use cosim_study::merge::{MergeReport, label, merge};
use cosim_study::plan::Plan;
use cosim_study::shard::Shard;

/// Arguments of `cosim sweep`.
#[derive(Debug, clap::Args)]
#[command(
    args_conflicts_with_subcommands = true,
    subcommand_negates_reqs = true,
    long_about = "Runs a scenario many times with overridden keys: a grid (--set KEY=V1,V2,…, \
        every combination) and/or seeded random samples (--sample KEY=DISTRIBUTION, --runs N, \
        --seed S, --lhs). Random designs also run the scenario without random perturbation (run `nominal`, with the \
        --set values; one per grid point). Runs go \
        in parallel with telemetry off, each into its own folder <out>/<id>/ (result.json, \
        run.json, signals.csv, plot.svg). The sweep folder gets plan.json, sweep.csv (one row \
        per run: the values, the outcome and its reason, the metrics of every [[metrics]] \
        entry, the wall time), summary.csv and summary.md (per metric: min, 5/50/95 % \
        percentiles, max, failure rate; the worst runs), envelope.svg (the band of the first \
        measured signal over the runs, the nominal run on top) and, for up to 24 runs, \
        sweep.svg (every run overlaid).\n\n\
        A run that goes unstable or whose FMU fails is a result (outcome unstable, fmu-failed, \
        failed), never the end of the sweep. SIGINT or SIGTERM stops the runs going at their \
        next communication point, writes the summary of what ran and exits with 130 or 143; \
        --resume continues it.\n\n\
        On a cluster, split the steps: `cosim sweep plan` writes the plan, `cosim sweep run \
        plan.json --shard I/N` runs one shard (I/N also from a Slurm array or a Kubernetes \
        Indexed Job), `cosim sweep merge` combines the shard folders into the same result as a \
        local sweep.\n\n\
        KEY is a dotted path into the scenario: tables by key, arrays of tables \
        ([[controller]], [[reference]], [[disturbance]] ...) by their name/target or index, \
        e.g. controller.pi_x.parameters.Kp, reference.x.signal.final, \
        plant.gain_scale.<actuator>, plant.mass_scale.<body>, plant.input_delay.<input> \
        (communication steps), run.step. DISTRIBUTION is uniform(a,b), normal(mu,sigma), loguniform(a,b), randint(a,b) (whole \
        numbers a…b, for Integer keys) or choice(v1,v2,…). VALUES are TOML values separated by \
        commas.",
    after_help = "Examples:\n  \
        cosim sweep scenarios/crane_pi.toml --set plant.gain_scale.ux=1,2,4,8\n  \
        cosim sweep scenarios/crane_pi.toml --sample plant.gain_scale.ux=loguniform(1,8) \\\n      \
            --sample plant.input_delay.ux=randint(0,20) --runs 200 --seed 1\n  \
        cosim sweep plan scenarios/neuroarm_pid.toml --sample plant.mass_scale.link1=uniform(0.7,1.3) \\\n      \
            --runs 200 --lhs -o plan.json\n  \
        cosim sweep run plan.json --shard 0/4 --out shards/0\n  \
        cosim sweep merge shards/* -o result"
)]
pub struct Args {
    #[command(subcommand)]
    pub step: Option<Step>,
    #[command(flatten)]
    pub local: LocalArgs,
}

/// The steps of a sweep, for running them apart.
#[derive(Debug, clap::Subcommand)]
pub enum Step {
    /// Writes the deterministic list of runs (ids, overrides, the scenario's hash).
    Plan(PlanArgs),
    /// Runs one shard of a plan, resumably (finished runs are skipped).
    Run(RunArgs),
    /// Combines shard folders into sweep.csv, the summary and the plots.
    Merge(MergeArgs),
}

/// What varies.
#[derive(Debug, clap::Args)]
pub struct DesignArgs {
    /// KEY=V1,V2,… (repeatable; every combination runs).
    #[arg(long, value_name = "KEY=VALUES")]
    pub set: Vec<String>,
    /// KEY=DISTRIBUTION (repeatable), e.g. plant.gain_scale.ux=uniform(0.5,2).
    #[arg(long, value_name = "KEY=DIST")]
    pub sample: Vec<String>,
    /// Random runs (per grid point) [default: 100 with --sample].
    #[arg(long, value_name = "N")]
    pub runs: Option<usize>,
    /// Seed of the random design: the same seed gives the same runs.
    #[arg(long, value_name = "S", default_value_t = 0)]
    pub seed: u64,
    /// Latin-hypercube sampling: every key's range cut into N strata, one run in each.
    #[arg(long)]
    pub lhs: bool,
}

impl DesignArgs {
    fn design(&self) -> Result<Design> {
        Ok(Design::parse(
            &self.set,
            &self.sample,
            self.runs,
            self.seed,
            self.lhs,
        )?)
    }
}

/// `cosim sweep SCENARIO …`: plan, run on the local cores, merge.
#[derive(Debug, clap::Args)]
pub struct LocalArgs {
    /// The scenario file (TOML).
    #[arg(required = true)]
    pub scenario: Option<PathBuf>,
    #[command(flatten)]
    pub design: DesignArgs,
    #[command(flatten)]
    pub exec: ExecArgs,
    /// Sweep folder (default results/<name>-sweep).
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Continue an interrupted sweep in its folder (same plan), skipping finished runs.
    #[arg(long)]
    pub resume: bool,
}

/// How runs execute.
#[derive(Debug, clap::Args)]
pub struct ExecArgs {
    /// Parallel runs (default: the number of cores).
    #[arg(long, short)]
    pub jobs: Option<usize>,
    /// Keep only each run's result.json and run.json (not signals.csv and plot.svg): for
    /// studies of thousands of runs.
    #[arg(long)]
    pub summary_only: bool,
    /// No progress bar and no table.
    #[arg(short, long)]
    pub quiet: bool,
}

impl ExecArgs {
    fn options(&self, stop: &StopFlag) -> anyhow::Result<ShardOptions> {
        Ok(ShardOptions {
            jobs: self
                .jobs
                .unwrap_or_else(|| {
                    std::thread::available_parallelism()
                        .map(|n| n.get())
                        .unwrap_or(1)
                })
                .max(1),
            keep_run_files: !self.summary_only,
            progress: !self.quiet,
            stop: stop.clone(),
            hosts: Some(crate::process_hosts()?),
        })
    }
}

/// `cosim sweep plan`.
#[derive(Debug, clap::Args)]
pub struct PlanArgs {
    /// The scenario file (TOML).
    pub scenario: PathBuf,
    #[command(flatten)]
    pub design: DesignArgs,
    /// The plan file to write.
    #[arg(short, long, value_name = "plan.json")]
    pub out: PathBuf,
}

/// `cosim sweep run`.
#[derive(Debug, clap::Args)]
#[command(
    after_help = "The shard, when --shard is not given: a Slurm array task's \
    SLURM_ARRAY_TASK_ID (less SLURM_ARRAY_TASK_MIN) of SLURM_ARRAY_TASK_COUNT, or a Kubernetes \
    Indexed Job's JOB_COMPLETION_INDEX of --shards N; else every run."
)]
pub struct RunArgs {
    /// The plan file (`cosim sweep plan`).
    pub plan: PathBuf,
    /// I/N: the runs at positions k with k mod N = I.
    #[arg(long, value_name = "I/N")]
    pub shard: Option<String>,
    /// N, when I comes from JOB_COMPLETION_INDEX.
    #[arg(long, value_name = "N")]
    pub shards: Option<usize>,
    /// The shard's folder (shards may share one).
    #[arg(short, long, value_name = "DIR")]
    pub out: PathBuf,
    /// The scenario at another path than the plan's (a copy on this machine); its content
    /// must be the planned one.
    #[arg(long, value_name = "FILE")]
    pub scenario: Option<PathBuf>,
    #[command(flatten)]
    pub exec: ExecArgs,
}

/// `cosim sweep merge`.
#[derive(Debug, clap::Args)]
pub struct MergeArgs {
    /// The shards' folders.
    #[arg(required = true)]
    pub dirs: Vec<PathBuf>,
    /// The result folder.
    #[arg(short, long, value_name = "DIR")]
    pub out: PathBuf,
    /// No table.
    #[arg(short, long)]
    pub quiet: bool,
}

pub fn run(args: Args) -> Result<ExitCode> {
    // Before anything is allocated: a sweep's steps run or merge thousands of runs in this
    // process.
    cosim_study::allocator::prepare_for_many_runs();
    match args.step {
        Some(Step::Plan(a)) => plan(a),
        Some(Step::Run(a)) => run_step(a),
        Some(Step::Merge(a)) => merge_step(a),
        None => local(args.local),
    }
}

fn plan(args: PlanArgs) -> Result<ExitCode> {
    let plan = Plan::make(&args.scenario, args.design.design()?)
        .with_context(|| format!("scenario '{}'", args.scenario.display()))?;
    plan.write(&args.out)?;
    println!(
        "{}: {} runs of {} varying {}",
        args.out.display(),
        plan.len,
        args.scenario.display(),
        plan.keys.join(", ")
    );
    Ok(ExitCode::SUCCESS)
}

fn stop_flag() -> Result<StopFlag> {
    let stop = StopFlag::new();
    stop.on_signals()
        .context("cannot install the SIGINT/SIGTERM handlers")?;
    Ok(stop)
}

fn interrupted(stop: &StopFlag, what: &str) -> Option<ExitCode> {
    let signal = stop.requested()?;
    eprintln!("cosim: {what} interrupted by {}", signal_name(signal));
    Some(ExitCode::from(
        u8::try_from(exit_status(signal)).unwrap_or(1),
    ))
}

fn run_step(args: RunArgs) -> Result<ExitCode> {
    let plan = Plan::load(&args.plan)?;
    let scenario = plan.check_scenario(&args.plan, args.scenario.as_deref())?;
    let shard = Shard::resolve(args.shard.as_deref(), args.shards, |k| {
        std::env::var(k).ok()
    })?;
    let stop = stop_flag()?;
    let started = std::time::Instant::now();
    let report = run_shard(
        &plan,
        &scenario,
        shard,
        &args.out,
        &args.exec.options(&stop)?,
    )?;
    if !args.exec.quiet {
        println!(
            "shard {shard} of {}: {} runs in {:.2} s ({} done before, skipped; {} did not \
             finish) in {}",
            args.plan.display(),
            report.ran,
            started.elapsed().as_secs_f64(),
            report.skipped,
            report.failed,
            args.out.display()
        );
    }
    Ok(interrupted(&stop, &format!("shard {shard}")).unwrap_or(ExitCode::SUCCESS))
}

fn merge_step(args: MergeArgs) -> Result<ExitCode> {
    let report = merge(&args.dirs, &args.out, false)?;
    if !args.quiet {
        print_report(&report, &args.out);
    }
    Ok(ExitCode::SUCCESS)
}

fn local(args: LocalArgs) -> Result<ExitCode> {
    let Some(scenario) = args.scenario else {
        anyhow::bail!("give the scenario file: cosim sweep SCENARIO --set KEY=V1,V2");
    };
    let base = Scenario::load(&scenario)?;
    let sweep_dir = args.out.clone().unwrap_or_else(|| {
        let d = default_out_dir(&base, None);
        d.with_file_name(format!("{}-sweep", base.name))
    });
    let plan = Plan::make(&scenario, args.design.design()?)
        .with_context(|| format!("scenario '{}'", scenario.display()))?;
    if !args.resume {
        clear_previous(&sweep_dir)?;
    }
    let stop = stop_flag()?;
    let opts = args.exec.options(&stop)?;
    let started = std::time::Instant::now();
    run_shard(&plan, &plan.scenario, Shard::ALL, &sweep_dir, &opts)?;
    let elapsed = started.elapsed().as_secs_f64();
    let report = merge(
        std::slice::from_ref(&sweep_dir),
        &sweep_dir,
        stop.requested().is_some(),
    )?;
    if !args.exec.quiet {
        println!(
            "{}: {} runs on {} threads in {elapsed:.2} s",
            base.name, report.runs, opts.jobs
        );
        print_report(&report, &sweep_dir);
    }
    Ok(interrupted(&stop, "sweep").unwrap_or(ExitCode::SUCCESS))
}

/// Removes the runs of the sweep last written into `dir` (its plan.json names them), so a new
/// sweep starts clean; other files in the folder stay.
fn clear_previous(dir: &Path) -> Result<()> {
    let plan_file = dir.join("plan.json");
    let Ok(old) = Plan::load(&plan_file) else {
        // No plan (or not one we can read): remove the result folders of run ids we would
        // write, nothing else.
        return Ok(());
    };
    old.each_run(|_, run| {
        let folder = dir.join(&run.id);
        if folder.is_dir() {
            std::fs::remove_dir_all(&folder).map_err(|source| StudyError::Write {
                path: folder,
                source,
            })?;
        }
        Ok(())
    })?;
    std::fs::remove_file(&plan_file)
        .with_context(|| format!("cannot remove '{}'", plan_file.display()))?;
    Ok(())
}

fn print_report(report: &MergeReport, dir: &Path) {
    for r in &report.table {
        let what = match (&r.reason, &r.first_metric) {
            (Some(e), _) => format!("{}: {e}", r.outcome),
            (None, Some((signal, v))) => {
                let f = |i: usize| v[i].map_or_else(|| "–".into(), |x| format!("{x:.4}"));
                format!(
                    "{signal}: final {}, overshoot {} %, settling {}, IAE {}",
                    f(0),
                    v[1].map_or_else(|| "–".into(), |x| format!("{x:.1}")),
                    v[3].map_or_else(|| "not reached".into(), |s| format!("{s:.3} s")),
                    f(4)
                )
            }
            (None, None) => r.outcome.clone(),
        };
        println!("  {} {}: {what}", r.id, label(&r.overrides));
    }
    let counts: Vec<String> = report
        .outcomes
        .iter()
        .map(|(o, n)| format!("{n} {o}"))
        .collect();
    println!(
        "outcomes: {} of {} runs ({} metric fields each); results: {} ({}, {}{})",
        counts.join(", "),
        report.runs,
        FIELDS.len(),
        dir.display(),
        report.csv.display(),
        report.summary.display(),
        report
            .envelope
            .as_ref()
            .map_or_else(String::new, |e| format!(", {}", e.display()))
    );
}

//! `cosim reproduce --monte-carlo`: the Monte Carlo robustness studies of papers 001 and 002
//! ([`studies`]), run as `cosim sweep`s into `docs/monte-carlo/<study>/` (the sweep's summary,
//! envelope and a table of every run, [`runs`]), and `docs/monte-carlo.md` computed from those
//! tables ([`report`]).
//!
//! The whole regeneration is 600 runs. What keeps the committed page current without them is
//! split in three, each cheap: the page must equal the one rendered from the committed tables
//! ([`render_committed`]); each study's plan, made from today's scenario, must list the
//! committed table's runs with their parameters; and a shard of each plan, rerun
//! ([`rerun_shard`]), must give the committed rows of its runs.

pub mod report;
pub mod runs;
pub mod studies;

use std::path::{Path, PathBuf};

use anyhow::{Context, bail};
use cosim_core::interrupt::StopFlag;
use cosim_scenario::Scenario;
use cosim_study::execute::{ShardOptions, run_shard};
use cosim_study::merge::merge;
use cosim_study::plan::Plan;
use cosim_study::shard::Shard;
use mujoco_plant::Plant;

use report::{Arm, Part};
use runs::{RUNS, Table};
use studies::{CRANE_FOPI, CRANE_PI, NEUROARM_MASSES, STUDIES, Study};

/// The files of a study's sweep that are kept beside its table.
const KEPT: [&str; 3] = ["summary.md", "summary.csv", "envelope.svg"];

/// The folder of the studies' files beside the page: `docs/monte-carlo.md` → `docs/monte-carlo`.
pub fn folder_of(page: &Path) -> PathBuf {
    page.with_extension("")
}

/// Runs `shard` of the study's plan into `dir` on `jobs` threads; returns the plan and the
/// rows of the shard's runs.
pub fn rerun_shard(
    repo: &Path,
    study: &Study,
    shard: Shard,
    dir: &Path,
    jobs: usize,
) -> anyhow::Result<(Plan, Table)> {
    let plan = study
        .plan(repo)
        .with_context(|| format!("study {}", study.name))?;
    let options = ShardOptions {
        jobs,
        keep_run_files: false,
        progress: false,
        stop: StopFlag::new(),
        hosts: None,
    };
    run_shard(&plan, &plan.scenario, shard, dir, &options)?;
    let table = Table::collect(&plan, dir)?;
    Ok((plan, table))
}

/// Runs every study in full and writes the page `page` and its folder (see the module
/// documentation).
pub fn regenerate(repo: &Path, page: &Path, jobs: usize) -> anyhow::Result<()> {
    let work = tempfile::tempdir().context("a temporary folder for the sweeps")?;
    let folder = folder_of(page);
    let mut parts = Vec::new();
    for study in STUDIES {
        eprintln!("monte-carlo: {}", study.command());
        let dir = work.path().join(study.name);
        let (plan, table) = rerun_shard(repo, &study, Shard::ALL, &dir, jobs)?;
        merge(std::slice::from_ref(&dir), &dir, false)?;
        let kept = folder.join(study.name);
        std::fs::create_dir_all(&kept)
            .with_context(|| format!("cannot create '{}'", kept.display()))?;
        for file in KEPT {
            std::fs::copy(dir.join(file), kept.join(file))
                .with_context(|| format!("cannot write '{}'", kept.join(file).display()))?;
        }
        write(&kept.join(RUNS), &table.to_csv())?;
        parts.push(part(study, &plan, table)?);
    }
    write(page, &render(repo, &parts)?)
}

fn write(path: &Path, text: &str) -> anyhow::Result<()> {
    std::fs::write(path, text).with_context(|| format!("cannot write '{}'", path.display()))
}

/// The page rendered from the committed tables in `folder` and today's plans.
pub fn render_committed(repo: &Path, folder: &Path) -> anyhow::Result<String> {
    let parts = STUDIES
        .iter()
        .map(|study| {
            let plan = study
                .plan(repo)
                .with_context(|| format!("study {}", study.name))?;
            let table = Table::read(&folder.join(study.name).join(RUNS))?;
            part(*study, &plan, table)
        })
        .collect::<anyhow::Result<Vec<_>>>()?;
    render(repo, &parts)
}

fn render(repo: &Path, parts: &[Part]) -> anyhow::Result<String> {
    let find = |s: &Study| {
        parts
            .iter()
            .find(|p| p.study.name == s.name)
            .with_context(|| format!("no study {}", s.name))
    };
    let arm = find(&NEUROARM_MASSES)?;
    report::render(
        arm,
        &arm_at_reference(repo, arm)?,
        find(&CRANE_PI)?,
        find(&CRANE_FOPI)?,
    )
}

/// A study's table with what the page takes from its plan and scenario (the hashes, the stop
/// time and step, the references' final values).
fn part(study: Study, plan: &Plan, table: Table) -> anyhow::Result<Part> {
    let scenario = nominal_scenario(plan)?;
    let references = table
        .signals
        .iter()
        .map(|s| reference_at_end(&scenario, s))
        .collect::<anyhow::Result<_>>()?;
    Ok(Part {
        study,
        scenario_sha256: plan.scenario_sha256.clone(),
        plan_sha256: plan.plan_sha256.clone(),
        table,
        references,
        stop_time: scenario.run.stop_time,
        step: scenario.run.step,
    })
}

/// The scenario as the plan's nominal run has it (its `--set` values applied).
fn nominal_scenario(plan: &Plan) -> anyhow::Result<Scenario> {
    let mut nominal = None;
    plan.each_run(|_, run| {
        if nominal.is_none() {
            nominal = Some(run);
        }
        Ok(())
    })?;
    let run = nominal.context("an empty plan")?;
    Ok(Scenario::load_with(&plan.scenario, &run.overrides())?)
}

/// The value at the stop time of the reference a measured signal is judged against.
fn reference_at_end(scenario: &Scenario, signal: &str) -> anyhow::Result<f64> {
    let metric = scenario
        .metrics
        .iter()
        .find(|m| m.signal == signal)
        .with_context(|| format!("{}: no [[metrics]] of {signal}", scenario.name))?;
    let name = metric
        .reference
        .strip_prefix("ref.")
        .unwrap_or(&metric.reference);
    let reference = scenario
        .references
        .iter()
        .find(|r| r.name == name)
        .with_context(|| format!("{}: no reference {name}", scenario.name))?;
    Ok(reference.signal.value(scenario.run.stop_time))
}

/// Paper 001's arm (the scenario's plant model, nominal) at the reference pose.
fn arm_at_reference(repo: &Path, p: &Part) -> anyhow::Result<Arm> {
    let scenario = Scenario::load(repo.join(p.study.scenario))?;
    let model = scenario
        .plant
        .as_ref()
        .map(|plant| plant.model.clone())
        .context("the NeuroArm scenario has no [plant]")?;
    let mut plant = Plant::builder(&model).build()?;
    // Every joint of the arm is a hinge, so the degrees of freedom are the joints, in order.
    let names: Vec<String> = plant.scalar_joints().into_iter().map(|j| j.name).collect();
    let nv = plant.bias_forces().len();
    if names.len() != nv {
        bail!(
            "'{}': {nv} degrees of freedom but {} hinge and slide joints",
            model.display(),
            names.len()
        );
    }
    let mut joints = [0usize; 3];
    for (j, slot) in joints.iter_mut().enumerate() {
        let (joint, signal) = (format!("q{}", j + 1), format!("plant.q{}", j + 1));
        plant.set_joint_position(&joint, p.references[p.table.signal(&signal)?])?;
        *slot = names
            .iter()
            .position(|n| *n == joint)
            .with_context(|| format!("'{}' has no joint {joint}", model.display()))?;
    }
    let m = plant.mass_matrix();
    let tuning = control_math::design::lambda::lambda_tuning(ARM_LAMBDA)?;
    Ok(Arm {
        inertia: joints.map(|d| m[d * nv + d]),
        gravity: joints.map(|d| plant.bias_forces()[d]),
        kp: tuning.kp,
        lambda: tuning.lambda,
    })
}

/// The λ of `scenarios/neuroarm_pid.toml`'s PIDs (the pid FMU's defaults, paper 001's eq. 25).
const ARM_LAMBDA: f64 = 0.5;

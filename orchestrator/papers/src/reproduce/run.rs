//! One co-simulation of an experiment: a scenario of `scenarios/` with the figure's variation as
//! overrides, run in-process through the core's [`Session`] (the engine, not a `cosim` child),
//! its rows kept in memory: no results folder, no telemetry, no recording. The rows are the ones
//! `cosim run` would write to `signals.csv` (which holds shortest-round-trip values, so the
//! numbers are the same to the bit).

use std::cell::RefCell;
use std::path::Path;

use super::ReproduceError;
use cosim_core::interrupt::StopFlag;
use cosim_core::{Engine, Session};
use cosim_scenario::Scenario;
use cosim_scenario::overrides::Override;

thread_local! {
    /// The `cosim run` command of every co-simulation this thread ran, in order (each paper's
    /// experiments run on a thread of their own; the report lists them).
    static COMMANDS: RefCell<Vec<String>> = const { RefCell::new(Vec::new()) };
}

/// The commands run on this thread since the last call, without repeats.
pub(super) fn take_commands() -> Vec<String> {
    let all = COMMANDS.with(|c| std::mem::take(&mut *c.borrow_mut()));
    let mut seen = std::collections::HashSet::new();
    all.into_iter().filter(|c| seen.insert(c.clone())).collect()
}

/// The `cosim run` command line of a scenario with overrides.
fn command(file: &str, overrides: &[Override]) -> String {
    let mut c = format!("cosim run scenarios/{file}");
    for o in overrides {
        c += &format!(" --set '{}={}'", o.path, o.value);
    }
    c
}

/// An override `path = value`.
pub(super) fn set(path: &str, value: impl Into<toml::Value>) -> Override {
    Override {
        path: path.into(),
        value: value.into(),
    }
}

/// Sampled signals of one run: time and the requested columns, in the order asked for.
#[derive(Debug, Clone, Default)]
pub(super) struct Trace {
    pub t: Vec<f64>,
    pub columns: Vec<Vec<f64>>,
}

impl Trace {
    /// Column `k` with the time axis, as an owned curve.
    pub fn curve(&self, k: usize) -> (Vec<f64>, Vec<f64>) {
        (self.t.clone(), self.columns[k].clone())
    }
}

/// Runs `scenarios/<file>` with `overrides` and returns the signals named in `columns`
/// (signal names without their unit, as `plant.q1`). `what` names the experiment in errors.
pub(super) fn run_scenario(
    repo: &Path,
    file: &str,
    overrides: &[Override],
    columns: &[&str],
    what: &str,
) -> Result<Trace, ReproduceError> {
    let fail = |message: String| ReproduceError::Run {
        what: what.to_string(),
        message,
    };
    COMMANDS.with(|c| c.borrow_mut().push(command(file, overrides)));
    let path = repo.join("scenarios").join(file);
    let scenario = Scenario::load_with(&path, overrides).map_err(|e| fail(e.to_string()))?;
    let engine = Engine::from_system(&scenario.system(), false).map_err(|e| fail(e.to_string()))?;
    let mut session = Session::new(engine);
    session.record();
    session
        .run(&StopFlag::default())
        .map_err(|e| fail(e.to_string()))?;
    let rows = session
        .rows()
        .ok_or_else(|| fail("the session kept no rows".into()))?;
    let column = |name: &str| {
        rows.column(name)
            .map(<[f64]>::to_vec)
            .ok_or_else(|| fail(format!("the run has no signal '{name}'")))
    };
    Ok(Trace {
        t: column("time")?,
        columns: columns
            .iter()
            .map(|c| column(c))
            .collect::<Result<_, _>>()?,
    })
}

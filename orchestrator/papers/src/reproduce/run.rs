//! One co-simulation of an experiment: a scenario of `scenarios/` with the figure's variation as
//! overrides, run in-process (the engine, not a `cosim` child) into a temporary folder, with
//! telemetry and the MCAP recording off; the signals the figure needs are read back from its
//! `signals.csv`.

use std::cell::RefCell;
use std::path::Path;

use super::ReproduceError;
use cosim_run::{RunOptions, execute};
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
    let mut scenario = Scenario::load_with(&path, overrides).map_err(|e| fail(e.to_string()))?;
    scenario.telemetry.enabled = false;
    scenario.run.mcap = false;
    let dir = tempfile::tempdir().map_err(|e| fail(e.to_string()))?;
    let report =
        execute(&scenario, &RunOptions::new(dir.path())).map_err(|e| fail(e.to_string()))?;
    report.outcome.map_err(|e| fail(e.to_string()))?;
    let (names, rows) =
        cosim_outputs::csv::read_rows(&report.csv).map_err(|e| fail(e.to_string()))?;
    let find = |name: &str| {
        names
            .iter()
            .position(|n| n.split(" [").next() == Some(name))
            .ok_or_else(|| fail(format!("signals.csv has no column '{name}'")))
    };
    let jt = find("time")?;
    let js: Vec<usize> = columns.iter().map(|c| find(c)).collect::<Result<_, _>>()?;
    let mut trace = Trace {
        t: Vec::new(),
        columns: vec![Vec::new(); js.len()],
    };
    for row in rows {
        let row = row.map_err(|e| fail(e.to_string()))?;
        trace.t.push(row[jt]);
        for (col, &j) in trace.columns.iter_mut().zip(&js) {
            col.push(row[j]);
        }
    }
    Ok(trace)
}

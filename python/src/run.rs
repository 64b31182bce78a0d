//! `cosim.run_scenario`: `cosim run` in this process. The file is loaded as the command loads
//! it (`cosim_ssp::load`), telemetry off, and `cosim_run::execute_job` writes the same results
//! folder (`signals.csv`, `run.json`, `plot.svg`, `run.mcap`), with the GIL released.

use std::path::PathBuf;

use cosim_core::interrupt::StopFlag;
use cosim_run::{Job, RunError, RunOptions, Source, execute_job};
use cosim_scenario::TelemetrySection;
use cosim_ssp::load::{Loaded, Options};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::errors::{Either, Error, Kind, guard_py};
use crate::system::override_texts;
use crate::wait::polling_signals;

/// The job `cosim run --no-telemetry` makes of a loaded file.
fn job(loaded: &Loaded, mcap: bool, path: &std::path::Path) -> Job {
    match loaded {
        Loaded::Scenario(scenario) => {
            let mut job = Job::from_scenario(scenario);
            job.telemetry.enabled = false;
            job.mcap = mcap && scenario.run.mcap;
            job
        }
        Loaded::Ssp { system, name, .. } => Job {
            description: format!("SSP {}", path.display()),
            name: name.clone(),
            system: system.clone(),
            telemetry: TelemetrySection {
                enabled: false,
                ..TelemetrySection::default()
            },
            metrics: Vec::new(),
            source: Source::Ssp,
            mcap,
        },
    }
}

fn run_error(e: &RunError) -> Error {
    match e {
        RunError::Engine(e) => Error::engine(e, Kind::Cosim),
        other => Error::new(Kind::Cosim, other.to_string()),
    }
}

/// Runs a scenario or SSP file into `out_dir` as `cosim run FILE --no-telemetry --out OUT_DIR`
/// does (`mcap=False`: as with `--no-mcap`); returns what `cosim._result.RunReport` holds. A
/// run that fails raises its error after its files are written.
#[pyfunction]
#[pyo3(signature = (path, out_dir, *, set = None, mcap = true))]
pub fn run_scenario(
    py: Python<'_>,
    path: PathBuf,
    out_dir: PathBuf,
    set: Option<Bound<'_, PyDict>>,
    mcap: bool,
) -> PyResult<Py<PyAny>> {
    let set = override_texts(set.as_ref())?;
    guard_py(py, || {
        let options = Options {
            set: crate::system::parse_overrides(&set)?,
            ..Options::default()
        };
        let loaded = py
            .detach(|| cosim_ssp::load::load(&path, &options))
            .map_err(|e| Error::new(Kind::Scenario, e.to_string()))?;
        let job = job(&loaded, mcap, &path);
        let opts = RunOptions {
            stop: StopFlag::new(),
            ..RunOptions::new(&out_dir)
        };
        let (report, interrupted) = polling_signals(py, &opts.stop, || execute_job(&job, &opts));
        drop(loaded);
        if let Some(e) = interrupted {
            return Err(Either::Python(e));
        }
        let report = report
            .ok_or_else(|| Error::new(Kind::Cosim, "internal error: the run panicked"))?
            .map_err(|e| run_error(&e))?;
        if let Err(e) = &report.outcome {
            return Err(Error::engine(e, Kind::Cosim).into());
        }
        let metrics = serde_json::to_string(&report.metrics)
            .map_err(|e| Error::new(Kind::Cosim, e.to_string()))?;
        let d = PyDict::new(py);
        d.set_item("csv", &report.csv)?;
        d.set_item("run_json", &report.run_json)?;
        d.set_item("plot", &report.plot)?;
        d.set_item("mcap", report.mcap.as_ref())?;
        d.set_item(
            "metrics",
            py.import("json")?.call_method1("loads", (metrics,))?,
        )?;
        d.set_item("rows", report.rows)?;
        d.set_item("wall_s", report.wall.as_secs_f64())?;
        Ok(d.into_any().unbind())
    })
}

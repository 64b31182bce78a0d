//! `cosim.sweep`: a plan made as `cosim sweep plan` makes it (`cosim_study::plan::Plan::make`,
//! so the run ids and values are the command's), run in this process on all cores by
//! `cosim_study::memory::sweep_in_memory` with the GIL released. Python's signal handlers run
//! meanwhile (`crate::wait`): Ctrl-C stops the runs at a communication point and raises
//! `KeyboardInterrupt`.

use cosim_core::interrupt::StopFlag;
use cosim_study::design::Design;
use cosim_study::execute::FIELDS;
use cosim_study::memory::{MemoryOptions, MemorySweep, Reuse, sweep_in_memory};
use cosim_study::plan::Plan;
use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use crate::errors::{Either, Error, Kind, guard_py};
use crate::system::{System, override_text};
use crate::wait::polling_signals;

/// `key=v1,v2,…` texts of a `{key: [values]}` dict (`--set` of `cosim sweep`).
fn grid_texts(grid: Option<&Bound<'_, PyDict>>) -> PyResult<Vec<String>> {
    let mut texts = Vec::new();
    for (key, values) in grid.iter().flat_map(|d| d.iter()) {
        let values = values
            .try_iter()?
            .map(|v| override_text(&v?))
            .collect::<PyResult<Vec<_>>>()?;
        texts.push(format!("{}={}", key.str()?, values.join(",")));
    }
    Ok(texts)
}

/// `key=distribution` texts of a `{key: "uniform(0.7,1.3)"}` dict (`--sample`).
fn sample_texts(sample: Option<&Bound<'_, PyDict>>) -> PyResult<Vec<String>> {
    let mut texts = Vec::new();
    for (key, spec) in sample.iter().flat_map(|d| d.iter()) {
        texts.push(format!("{}={}", key.str()?, spec.str()?));
    }
    Ok(texts)
}

fn reuse_of(reuse: &str) -> Result<Reuse, Error> {
    match reuse {
        "library" => Ok(Reuse::Library),
        "instance" => Ok(Reuse::Instance),
        "none" => Ok(Reuse::None),
        other => Err(Error::new(
            Kind::Scenario,
            format!(
                "reuse = '{other}': fix: use 'library' (each FMU loaded once, instantiated \
                 fresh per run), 'instance' (the instances kept and reset through fmi2Reset) \
                 or 'none' (loaded anew per run)"
            ),
        )),
    }
}

/// Runs a sweep of a system loaded from a scenario file: a grid (`grid={"pi_x.Kp": [10, 20]}`),
/// seeded random samples (`sample={"plant.mass_scale.payload": "uniform(0.7,1.3)"}, n=20,
/// seed=1`, `lhs=True` for a Latin hypercube), or both. Returns the varied keys and one dict
/// per run, in plan order (`cosim._sweep.SweepResult` makes the table).
#[pyfunction]
#[pyo3(signature = (system, *, grid = None, sample = None, n = None, seed = 0, lhs = false, jobs = None, reuse = "library", record = false))]
#[allow(clippy::too_many_arguments)] // the keyword arguments of `cosim sweep`'s options
pub fn sweep(
    py: Python<'_>,
    system: &System,
    grid: Option<Bound<'_, PyDict>>,
    sample: Option<Bound<'_, PyDict>>,
    n: Option<usize>,
    seed: u64,
    lhs: bool,
    jobs: Option<usize>,
    reuse: &str,
    record: bool,
) -> PyResult<Py<PyAny>> {
    let set = grid_texts(grid.as_ref())?;
    let samples = sample_texts(sample.as_ref())?;
    guard_py(py, || {
        let path = system.scenario_file()?;
        let scenario_error = |e: &dyn std::fmt::Display| Error::new(Kind::Scenario, e.to_string());
        let design = Design::parse(&set, &samples, n, seed, lhs).map_err(|e| scenario_error(&e))?;
        let plan = py
            .detach(|| Plan::make(path, design))
            .map_err(|e| scenario_error(&e))?;
        let jobs =
            jobs.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, usize::from));
        let opts = MemoryOptions {
            jobs,
            reuse: reuse_of(reuse)?,
            record,
            stop: StopFlag::new(),
        };
        let (runs, interrupted) = polling_signals(py, &opts.stop, || sweep_in_memory(&plan, &opts));
        if let Some(e) = interrupted {
            return Err(Either::Python(e));
        }
        let swept = runs
            .unwrap_or(Err(cosim_study::StudyError::Worker))
            .map_err(|e| Error::new(Kind::Cosim, e.to_string()))?;
        Ok(to_python(py, &plan, &swept)?)
    })
}

/// A TOML value as the Python value it reads as.
fn value_to_python<'py>(py: Python<'py>, v: &toml::Value) -> PyResult<Bound<'py, PyAny>> {
    Ok(match v {
        toml::Value::Float(x) => x.into_pyobject(py)?.into_any(),
        toml::Value::Integer(i) => i.into_pyobject(py)?.into_any(),
        toml::Value::Boolean(b) => b.into_pyobject(py)?.to_owned().into_any(),
        other => cosim_study::merge::value_text(other)
            .into_pyobject(py)?
            .into_any(),
    })
}

/// The plan's varied keys, each run as a dict (`id`, `overrides`, `outcome`, `reason`, `metrics`
/// by `sweep.csv`'s column names, `rows`, `wall_s`, and `columns` (names, units, arrays) when
/// recorded), and the sweep's notes (the FMUs instantiated fresh instead of reset).
fn to_python(py: Python<'_>, plan: &Plan, swept: &MemorySweep) -> PyResult<Py<PyAny>> {
    let list = PyList::empty(py);
    for r in &swept.runs {
        let d = PyDict::new(py);
        d.set_item("id", &r.run.id)?;
        let overrides = PyDict::new(py);
        for key in &plan.keys {
            if let Some(v) = r.run.overrides.get(key) {
                overrides.set_item(key, value_to_python(py, v)?)?;
            }
        }
        d.set_item("overrides", overrides)?;
        d.set_item("outcome", r.outcome.name())?;
        d.set_item("reason", r.reason.as_deref())?;
        let metrics = PyDict::new(py);
        for m in &r.metrics {
            for (field, value) in FIELDS.iter().zip(&m.values) {
                metrics.set_item(format!("{} {field}", m.signal), *value)?;
            }
        }
        d.set_item("metrics", metrics)?;
        d.set_item("rows", r.rows)?;
        d.set_item("wall_s", r.wall_s)?;
        match &r.columns {
            Some(c) => {
                let names: Vec<&str> = c.signals.iter().map(|s| s.name.as_str()).collect();
                let units: Vec<&str> = c.signals.iter().map(|s| s.unit.as_str()).collect();
                let arrays: Vec<_> = c
                    .columns
                    .iter()
                    .map(|v| PyArray1::from_slice(py, v))
                    .collect();
                d.set_item("columns", (names, units, arrays))?;
            }
            None => d.set_item("columns", py.None())?,
        }
        list.append(d)?;
    }
    Ok((plan.keys.clone(), list, swept.notes.clone())
        .into_pyobject(py)?
        .into_any()
        .unbind())
}

//! `cosim.load` and `System`: a system loaded from a file (`cosim_ssp::load`), ready to be
//! instantiated any number of times; its FMUs are loaded once, through one `FmuCache`.

use std::path::PathBuf;
use std::sync::Arc;

use cosim_core::FmuCache;
use cosim_core::system::model::{Algorithm, System as CoreSystem};
use cosim_scenario::overrides::parse_override;
use cosim_ssp::load::{LoadError, Loaded, Options};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict};

use crate::errors::{Error, Kind, guard};
use crate::simulation::Simulation;

/// A system to simulate: its components, connections and experiment.
#[pyclass(module = "cosim._native", frozen)]
#[derive(Debug)]
pub struct System {
    pub(crate) system: CoreSystem,
    pub(crate) name: String,
    /// An SSP's extracted archive, which its FMUs are read from while any run of it lives.
    pub(crate) opened: Option<Arc<cosim_ssp::read::Opened>>,
    pub(crate) cache: FmuCache,
}

#[pymethods]
impl System {
    /// The system's name (the scenario's `name`, the SSP's system name).
    #[getter]
    fn name(&self) -> &str {
        &self.name
    }

    /// The end time [s].
    #[getter]
    fn stop_time(&self) -> f64 {
        self.system.experiment.stop
    }

    /// The start time [s].
    #[getter]
    fn start_time(&self) -> f64 {
        self.system.experiment.start
    }

    /// The base communication step [s].
    #[getter]
    fn step(&self) -> f64 {
        self.system.experiment.step
    }

    /// `gauss-seidel` or `jacobi`.
    #[getter]
    fn algorithm(&self) -> &'static str {
        self.system.experiment.algorithm.name()
    }

    /// The components' names, in declaration order.
    #[getter]
    fn components(&self) -> Vec<String> {
        self.system
            .components
            .iter()
            .map(|c| c.id.0.clone())
            .collect()
    }

    /// The connections as (from, to) names.
    #[getter]
    fn connections(&self) -> Vec<(String, String)> {
        self.system
            .connections
            .iter()
            .map(|c| (c.from.to_string(), c.to.to_string()))
            .collect()
    }

    /// A running instance of the system: FMUs instantiated and initialized, at the start time.
    #[pyo3(signature = (*, record = Some(crate::simulation::RecordArg::One("*".into())), every = 1, telemetry = None, debug_logging = false))]
    fn instantiate(
        &self,
        py: Python<'_>,
        record: Option<crate::simulation::RecordArg>,
        every: usize,
        telemetry: Option<Bound<'_, PyAny>>,
        debug_logging: bool,
    ) -> PyResult<Simulation> {
        let record = crate::simulation::Record::new(record, every)?;
        guard(py, || {
            if telemetry.is_some_and(|t| !t.is_none()) {
                return Err(Error::new(
                    Kind::Cosim,
                    "telemetry from Python is not supported yet; fix: use `cosim run` for a \
                     run with Zenoh telemetry",
                ));
            }
            Ok(())
        })?;
        Simulation::new(py, self, record, debug_logging)
    }

    fn __repr__(&self) -> String {
        format!(
            "System({:?}, {} components, stop_time={}, step={}, algorithm={:?})",
            self.name,
            self.system.components.len(),
            self.system.experiment.stop,
            self.system.experiment.step,
            self.system.experiment.algorithm.name()
        )
    }
}

/// A TOML value's text for a `--set` override.
fn override_text(value: &Bound<'_, PyAny>) -> PyResult<String> {
    if value.is_instance_of::<PyBool>() {
        return Ok(if value.extract::<bool>()? {
            "true".into()
        } else {
            "false".into()
        });
    }
    Ok(value.str()?.to_string())
}

/// Loads a scenario (TOML) or an SSP (`.ssp`, `.ssd` or a folder holding
/// `SystemStructure.ssd`), with `--set` overrides and the run's stop time, step and algorithm.
#[pyfunction]
#[pyo3(signature = (path, *, set = None, stop_time = None, step = None, algorithm = None))]
pub fn load(
    py: Python<'_>,
    path: PathBuf,
    set: Option<Bound<'_, PyDict>>,
    stop_time: Option<f64>,
    step: Option<f64>,
    algorithm: Option<String>,
) -> PyResult<System> {
    let mut texts = Vec::new();
    for (key, value) in set.iter().flat_map(|d| d.iter()) {
        texts.push(format!("{}={}", key.str()?, override_text(&value)?));
    }
    guard(py, || {
        let scenario_error = |e: &dyn std::fmt::Display| Error::new(Kind::Scenario, e.to_string());
        let algorithm = algorithm
            .map(|a| {
                Algorithm::parse(&a).ok_or_else(|| {
                    Error::new(
                        Kind::Scenario,
                        format!("algorithm '{a}': fix: use 'gauss-seidel' or 'jacobi'"),
                    )
                })
            })
            .transpose()?;
        let set = texts
            .iter()
            .map(|t| parse_override(t).map_err(|e| scenario_error(&e)))
            .collect::<Result<Vec<_>, _>>()?;
        let options = Options {
            set,
            stop_time,
            step,
            algorithm,
        };
        let loaded = py
            .detach(|| cosim_ssp::load::load(&path, &options))
            .map_err(|e: LoadError| scenario_error(&e))?;
        Ok(match loaded {
            Loaded::Scenario(s) => System {
                system: s.system(),
                name: s.name.clone(),
                opened: None,
                cache: FmuCache::new(),
            },
            Loaded::Ssp {
                opened,
                system,
                name,
            } => System {
                system,
                name,
                opened: Some(Arc::from(opened)),
                cache: FmuCache::new(),
            },
        })
    })
}

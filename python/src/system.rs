//! `cosim.load` and `System`: a system loaded from a file (`cosim_ssp::load`) or built in code,
//! ready to be instantiated any number of times; its FMUs are loaded once, through one
//! `FmuCache`. A system built in code (or changed after loading) is a scenario written section
//! by section, as `cosim_scenario::SystemBuilder` writes one, and checked by
//! `Scenario::validate` before it runs, so its errors are the scenario file's (with the key
//! and the fix) and its system is the TOML one's.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use cosim_core::FmuCache;
use cosim_core::system::model::{Algorithm, ParameterValue, System as CoreSystem};
use cosim_scenario::overrides::{Override, parse_override};
use cosim_scenario::{
    ConnectionSection, DisturbanceSection, FmuSection, PlantSection, ReferenceSection, Scenario,
    TelemetrySection, Waveform,
};
use cosim_ssp::load::{LoadError, Loaded, Options};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt};
use serde::de::DeserializeOwned;

use crate::errors::{Error, Kind, guard};
use crate::simulation::{Extras, Record, RecordArg, Simulation};
use crate::variables::Variable;

/// The source component a scenario's `[[reference]]` signals belong to.
const REFERENCES: &str = "ref";
/// The component name a scenario's `[plant]` section takes.
const PLANT: &str = "plant";

/// A system to simulate: its components, connections and experiment.
#[pyclass(module = "cosim._native")]
#[derive(Debug)]
pub struct System {
    /// The scenario it is (none for an SSP).
    scenario: Option<Scenario>,
    /// The system, as last checked (`None` after a change, until the next check).
    checked: Option<CoreSystem>,
    name: String,
    /// The scenario file it was loaded from, unchanged (no `set=`, no later change): what a
    /// sweep plans from.
    file: Option<PathBuf>,
    /// An SSP's extracted archive, which its FMUs are read from while any run of it lives.
    opened: Option<Arc<cosim_ssp::read::Opened>>,
    cache: FmuCache,
}

impl System {
    fn of_scenario(scenario: Scenario, file: Option<PathBuf>) -> Self {
        Self {
            checked: Some(scenario.system()),
            name: scenario.name.clone(),
            scenario: Some(scenario),
            file,
            opened: None,
            cache: FmuCache::new(),
        }
    }

    /// The system, checked as a scenario file is (after a change).
    pub(crate) fn core(&mut self) -> Result<CoreSystem, Error> {
        if let Some(system) = &self.checked {
            return Ok(system.clone());
        }
        let scenario = self
            .scenario
            .as_ref()
            .ok_or_else(|| Error::new(Kind::Cosim, "internal error: a system with neither form"))?;
        let label = PathBuf::from(format!("{} (built in code)", scenario.name));
        scenario
            .validate(&label)
            .map_err(|e| Error::new(Kind::Scenario, e.to_string()))?;
        let system = scenario.system();
        self.checked = Some(system.clone());
        Ok(system)
    }

    /// The scenario file a sweep plans from.
    pub(crate) fn scenario_file(&self) -> Result<&Path, Error> {
        self.file.as_deref().ok_or_else(|| {
            Error::new(
                Kind::Scenario,
                format!(
                    "system '{}': a sweep plans from a scenario file as it is on disk, and this \
                     system was built in code, changed, loaded with set= or is an SSP; fix: \
                     load the TOML file without set= and give the varied keys as grid= or \
                     sample=",
                    self.name
                ),
            )
        })
    }

    /// The scenario, to change it (not an SSP's); the system is checked again before it runs.
    fn scenario_mut(&mut self) -> Result<&mut Scenario, Error> {
        let name = self.name.clone();
        let scenario = self.scenario.as_mut().ok_or_else(|| {
            Error::new(
                Kind::Scenario,
                format!(
                    "system '{name}' was read from an SSP file, which cannot be changed here; \
                     fix: change the SSP, or build the system in code"
                ),
            )
        })?;
        self.checked = None;
        self.file = None;
        Ok(scenario)
    }
}

/// A Python value (dict, list, number) as a scenario section, through JSON: the errors name
/// the TOML key (`unknown field `gain_scal``).
fn from_python<T: DeserializeOwned>(what: &str, value: &Bound<'_, PyAny>) -> PyResult<T> {
    let text: String = value
        .py()
        .import("json")?
        .call_method1("dumps", (value,))?
        .extract()?;
    serde_json::from_str(&text).map_err(|e| {
        Error::new(
            Kind::Scenario,
            format!("{what}: {e}; fix: use the scenario file's keys"),
        )
        .into_err(value.py())
    })
}

/// `telemetry=`: `None`/`False` (off), `True` (the `[telemetry]` defaults), or a dict of the
/// `[telemetry]` keys; on either way.
fn telemetry_section(value: Option<&Bound<'_, PyAny>>) -> PyResult<Option<TelemetrySection>> {
    let Some(value) = value.filter(|v| !v.is_none()) else {
        return Ok(None);
    };
    let mut section = if value.is_instance_of::<PyBool>() {
        if !value.extract::<bool>()? {
            return Ok(None);
        }
        TelemetrySection::default()
    } else {
        from_python::<TelemetrySection>("telemetry", value)?
    };
    section.enabled = true;
    Ok(Some(section))
}

/// A parameter value: a bool, an int or a float.
fn parameter_value(key: &str, value: &Bound<'_, PyAny>) -> PyResult<ParameterValue> {
    if value.is_instance_of::<PyBool>() {
        return Ok(ParameterValue::Bool(value.extract()?));
    }
    if value.is_instance_of::<PyInt>() {
        return Ok(ParameterValue::Integer(value.extract()?));
    }
    if value.is_instance_of::<PyFloat>() {
        return Ok(ParameterValue::Real(value.extract()?));
    }
    Err(Error::new(
        Kind::Scenario,
        format!(
            "parameter '{key}' = {}: fix: give a bool, an int or a float",
            value.repr()?
        ),
    )
    .into_err(value.py()))
}

fn parameters(
    values: Option<&Bound<'_, PyDict>>,
) -> PyResult<std::collections::BTreeMap<String, ParameterValue>> {
    let mut out = std::collections::BTreeMap::new();
    for (key, value) in values.iter().flat_map(|d| d.iter()) {
        let key: String = key.extract()?;
        let value = parameter_value(&key, &value)?;
        out.insert(key, value);
    }
    Ok(out)
}

fn algorithm(text: &str) -> Result<Algorithm, Error> {
    Algorithm::parse(text).ok_or_else(|| {
        Error::new(
            Kind::Scenario,
            format!("algorithm '{text}': fix: use 'gauss-seidel' or 'jacobi'"),
        )
    })
}

#[pymethods]
impl System {
    /// An empty system to build in code: the base communication step and the stop time [s].
    #[new]
    #[pyo3(signature = (step, stop_time, start_time = 0.0, algorithm = "gauss-seidel", name = "system"))]
    fn new(
        py: Python<'_>,
        step: f64,
        stop_time: f64,
        start_time: f64,
        algorithm: &str,
        name: &str,
    ) -> PyResult<Self> {
        guard(py, || {
            let mut scenario = Scenario::empty(name, stop_time, step);
            scenario.run.start_time = start_time;
            scenario.run.algorithm = self::algorithm(algorithm)?;
            // Python's runs publish nothing unless asked (`telemetry=`).
            scenario.telemetry.enabled = false;
            let mut system = Self::of_scenario(scenario, None);
            system.checked = None;
            Ok(system)
        })
    }

    /// A system from scenario text (a TOML file's contents); its relative paths are read
    /// against `base_dir` (default: the current folder).
    #[staticmethod]
    #[pyo3(signature = (text, base_dir = None))]
    fn from_toml(py: Python<'_>, text: &str, base_dir: Option<PathBuf>) -> PyResult<Self> {
        guard(py, || {
            let base = base_dir.unwrap_or_else(|| PathBuf::from("."));
            let label = base.join("<from_toml text>");
            let mut scenario = Scenario::from_text(text, &base, &label)
                .map_err(|e| Error::new(Kind::Scenario, e.to_string()))?;
            // Python's runs publish nothing unless asked (`telemetry=`), as `load` leaves it.
            scenario.telemetry.enabled = false;
            Ok(Self::of_scenario(scenario, None))
        })
    }

    /// The variables of a component (name, causality, type, unit, start, description): an
    /// FMU's from its model description, a plant's and a source's ports.
    fn variables(&mut self, py: Python<'_>, component: &str) -> PyResult<Vec<Variable>> {
        crate::errors::guard_py(py, || {
            let system = self.core()?;
            let Some(c) = system.components.iter().find(|c| c.id.0 == component) else {
                let known: Vec<&str> = system.components.iter().map(|c| c.id.0.as_str()).collect();
                return Err(Error::new(
                    Kind::UnknownVariable,
                    format!(
                        "no component '{component}'; the system has: {}",
                        known.join(", ")
                    ),
                )
                .into());
            };
            crate::variables::of_component(py, &c.kind, system.experiment.step)
        })
    }

    /// The system's name (the scenario's `name`, the SSP's system name).
    #[getter]
    fn name(&self) -> &str {
        &self.name
    }

    /// The end time [s].
    #[getter]
    fn stop_time(&mut self, py: Python<'_>) -> PyResult<f64> {
        guard(py, || Ok(self.core()?.experiment.stop))
    }

    /// The start time [s].
    #[getter]
    fn start_time(&mut self, py: Python<'_>) -> PyResult<f64> {
        guard(py, || Ok(self.core()?.experiment.start))
    }

    /// The base communication step [s].
    #[getter]
    fn step(&mut self, py: Python<'_>) -> PyResult<f64> {
        guard(py, || Ok(self.core()?.experiment.step))
    }

    /// `gauss-seidel` or `jacobi`.
    #[getter]
    fn algorithm(&mut self, py: Python<'_>) -> PyResult<&'static str> {
        guard(py, || Ok(self.core()?.experiment.algorithm.name()))
    }

    /// The components' names, in declaration order.
    #[getter]
    fn components(&mut self, py: Python<'_>) -> PyResult<Vec<String>> {
        guard(py, || {
            Ok(self
                .core()?
                .components
                .iter()
                .map(|c| c.id.0.clone())
                .collect())
        })
    }

    /// The connections as (from, to) names.
    #[getter]
    fn connections(&mut self, py: Python<'_>) -> PyResult<Vec<(String, String)>> {
        guard(py, || {
            Ok(self
                .core()?
                .connections
                .iter()
                .map(|c| (c.from.to_string(), c.to.to_string()))
                .collect())
        })
    }

    /// Adds an FMU component (`[[fmu]]`): its file, parameter start values, and how many base
    /// steps one of its steps spans.
    #[pyo3(signature = (name, path, *, parameters = None, step_multiple = 1))]
    fn add_fmu(
        &mut self,
        py: Python<'_>,
        name: &str,
        path: PathBuf,
        parameters: Option<Bound<'_, PyDict>>,
        step_multiple: u32,
    ) -> PyResult<()> {
        let parameters = self::parameters(parameters.as_ref())?;
        guard(py, || {
            self.scenario_mut()?.fmus.push(FmuSection {
                name: name.to_string(),
                path,
                parameters,
                step_multiple,
                host: None,
                call_timeout: None,
                on_fault: None,
                snapshot_every: None,
            });
            Ok(())
        })
    }

    /// Adds a native MuJoCo plant of an MJCF model; the keywords are the scenario's plant keys
    /// (`mass_scale={"payload": 1.2}`, `gain_scale=`, `input_delay=`, `initial_position=`,
    /// `load=[…]`). The plant named `plant` is the scenario's `[plant]`.
    #[pyo3(signature = (name, model, **perturbations))]
    fn add_plant(
        &mut self,
        py: Python<'_>,
        name: &str,
        model: PathBuf,
        perturbations: Option<Bound<'_, PyDict>>,
    ) -> PyResult<()> {
        let keys = perturbations.unwrap_or_else(|| PyDict::new(py));
        // As text: JSON has no path type.
        keys.set_item("model", model.to_string_lossy())?;
        let section: PlantSection = from_python(&format!("plant '{name}'"), keys.as_any())?;
        guard(py, || {
            let scenario = self.scenario_mut()?;
            if name == PLANT {
                scenario.plant = Some(section);
            } else {
                scenario.components.push(cosim_scenario::ComponentSection {
                    name: name.to_string(),
                    fmu: None,
                    plant: Some(section),
                    parameters: Default::default(),
                    step_multiple: 1,
                });
            }
            Ok(())
        })
    }

    /// Adds signal sources, one output per entry (`{"x": {"kind": "step", "time": 0.5,
    /// "final": 0.27}}`, the TOML's waveform tables) with their units; the component is `ref`.
    #[pyo3(signature = (name, signals, *, units = None))]
    fn add_source(
        &mut self,
        py: Python<'_>,
        name: &str,
        signals: Bound<'_, PyDict>,
        units: Option<Bound<'_, PyDict>>,
    ) -> PyResult<()> {
        let mut references = Vec::new();
        for (signal, wave) in signals.iter() {
            let signal: String = signal.extract()?;
            let unit: String = match units.as_ref().map(|u| u.get_item(&signal)).transpose()? {
                Some(Some(u)) => u.extract()?,
                _ => String::new(),
            };
            let wave: Waveform = from_python(&format!("source signal '{signal}'"), &wave)?;
            references.push(ReferenceSection {
                name: signal,
                unit,
                signal: wave,
            });
        }
        guard(py, || {
            if name != REFERENCES {
                return Err(Error::new(
                    Kind::Scenario,
                    format!(
                        "source '{name}': a scenario's sources are the component '{REFERENCES}' \
                         (its [[reference]] signals); fix: name it '{REFERENCES}'"
                    ),
                ));
            }
            self.scenario_mut()?.references.extend(references);
            Ok(())
        })
    }

    /// `src` (an output, or `time`) feeds `dst` (an input), through `factor · value + offset`
    /// when given.
    #[pyo3(signature = (src, dst, *, factor = None, offset = None))]
    fn connect(
        &mut self,
        py: Python<'_>,
        src: &str,
        dst: &str,
        factor: Option<f64>,
        offset: Option<f64>,
    ) -> PyResult<()> {
        guard(py, || {
            self.scenario_mut()?.connections.push(ConnectionSection {
                from: src.to_string(),
                to: dst.to_string(),
                factor,
                offset,
            });
            Ok(())
        })
    }

    /// Adds a signal onto an input (`[[disturbance]]`).
    fn disturb(&mut self, py: Python<'_>, target: &str, signal: Bound<'_, PyAny>) -> PyResult<()> {
        let wave: Waveform = from_python(&format!("disturbance on '{target}'"), &signal)?;
        guard(py, || {
            self.scenario_mut()?.disturbances.push(DisturbanceSection {
                target: target.to_string(),
                signal: wave,
            });
            Ok(())
        })
    }

    /// Sets FMU parameters' start values by name (`{"pi_x.Kp": 30.0}`).
    fn set_parameters(&mut self, py: Python<'_>, values: Bound<'_, PyDict>) -> PyResult<()> {
        let mut changes = Vec::new();
        for (key, value) in values.iter() {
            let key: String = key.extract()?;
            changes.push((key.clone(), parameter_value(&key, &value)?));
        }
        guard(py, || {
            let scenario = self.scenario_mut()?;
            for (key, value) in changes {
                let (component, variable) = key.split_once('.').unwrap_or((&key, ""));
                let target = scenario
                    .fmus
                    .iter_mut()
                    .find(|f| f.name == component)
                    .map(|f| &mut f.parameters)
                    .or_else(|| {
                        scenario
                            .controllers
                            .iter_mut()
                            .find(|c| c.name == component)
                            .map(|c| &mut c.parameters)
                    })
                    .or_else(|| {
                        scenario
                            .components
                            .iter_mut()
                            .find(|c| c.name == component && c.fmu.is_some())
                            .map(|c| &mut c.parameters)
                    });
                match target {
                    Some(p) if !variable.is_empty() => {
                        p.insert(variable.to_string(), value);
                    }
                    _ => {
                        return Err(Error::new(
                            Kind::UnknownVariable,
                            format!(
                                "'{key}': no FMU component '{component}' to set a parameter \
                                 of; fix: name it '<fmu component>.<variable>' (plant keys: \
                                 add_plant's keywords, or load(path, set=…))"
                            ),
                        ));
                    }
                }
            }
            Ok(())
        })
    }

    /// Writes the system as a self-contained `.ssp` archive (`cosim export-ssp`).
    fn export_ssp(&mut self, py: Python<'_>, path: PathBuf) -> PyResult<()> {
        guard(py, || {
            self.core()?;
            let scenario = self.scenario.as_ref().ok_or_else(|| {
                Error::new(
                    Kind::Scenario,
                    format!(
                        "system '{}' is an SSP already; fix: copy its file",
                        self.name
                    ),
                )
            })?;
            cosim_ssp::export::export_to(scenario, &path)
                .map(|_| ())
                .map_err(|e| Error::new(Kind::Scenario, e.to_string()))
        })
    }

    /// A copy to change on its own (the loaded FMUs stay shared).
    fn copy(&self) -> Self {
        Self {
            scenario: self.scenario.clone(),
            checked: self.checked.clone(),
            name: self.name.clone(),
            file: self.file.clone(),
            opened: self.opened.clone(),
            cache: self.cache.clone(),
        }
    }

    /// A running instance of the system: FMUs instantiated and initialized, at the start time.
    /// `telemetry` publishes the rows over Zenoh as `cosim run` does: `True` for the scenario
    /// file's `[telemetry]` defaults, or a dict of its keys (`{"listen":
    /// ["tcp/127.0.0.1:7450"]}`); off by default. `profile=True` times every FMU's steps
    /// (`Simulation.profile()`).
    #[pyo3(signature = (*, record = Some(RecordArg::One("*".into())), every = 1, telemetry = None, debug_logging = false, profile = false))]
    #[allow(clippy::too_many_arguments)] // the keyword arguments of the Python signature
    fn instantiate(
        &mut self,
        py: Python<'_>,
        record: Option<RecordArg>,
        every: usize,
        telemetry: Option<Bound<'_, PyAny>>,
        debug_logging: bool,
        profile: bool,
    ) -> PyResult<Simulation> {
        let record = Record::new(record, every)?;
        let telemetry = telemetry_section(telemetry.as_ref())?;
        let core = guard(py, || self.core())?;
        let mut job = match &self.scenario {
            Some(scenario) => cosim_run::Job::from_scenario(scenario),
            None => cosim_run::Job {
                name: self.name.clone(),
                description: format!("SSP system '{}'", self.name),
                system: core.clone(),
                telemetry: TelemetrySection::default(),
                metrics: Vec::new(),
                source: cosim_run::Source::Ssp,
                mcap: false,
            },
        };
        job.telemetry = telemetry.unwrap_or_else(|| TelemetrySection {
            enabled: false,
            ..TelemetrySection::default()
        });
        let extras = Extras { profile, job };
        Simulation::new(
            py,
            core,
            self.cache.clone(),
            self.opened.clone(),
            record,
            debug_logging,
            extras,
        )
    }

    fn __repr__(&mut self) -> String {
        match self.core() {
            Ok(s) => format!(
                "System({:?}, {} components, stop_time={}, step={}, algorithm={:?})",
                self.name,
                s.components.len(),
                s.experiment.stop,
                s.experiment.step,
                s.experiment.algorithm.name()
            ),
            Err(e) => format!("System({:?}, not valid: {e:?})", self.name),
        }
    }
}

/// A Python value's text as a TOML value for a `--set` override.
pub(crate) fn override_text(value: &Bound<'_, PyAny>) -> PyResult<String> {
    if value.is_instance_of::<PyBool>() {
        return Ok(if value.extract::<bool>()? {
            "true".into()
        } else {
            "false".into()
        });
    }
    if value.is_instance_of::<pyo3::types::PyString>() {
        let text: String = value.extract()?;
        return Ok(format!("{text:?}"));
    }
    Ok(value.str()?.to_string())
}

/// `key=value` texts of a `{key: value}` dict of `--set` overrides.
pub(crate) fn override_texts(set: Option<&Bound<'_, PyDict>>) -> PyResult<Vec<String>> {
    let mut texts = Vec::new();
    for (key, value) in set.iter().flat_map(|d| d.iter()) {
        texts.push(format!("{}={}", key.str()?, override_text(&value)?));
    }
    Ok(texts)
}

/// The overrides of [`override_texts`], parsed as `--set` parses them.
pub(crate) fn parse_overrides(texts: &[String]) -> Result<Vec<Override>, Error> {
    texts
        .iter()
        .map(|t| parse_override(t).map_err(|e| Error::new(Kind::Scenario, e.to_string())))
        .collect()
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
    let texts = override_texts(set.as_ref())?;
    guard(py, || {
        let algorithm = algorithm.as_deref().map(self::algorithm).transpose()?;
        let set = parse_overrides(&texts)?;
        let plain = set.is_empty() && stop_time.is_none() && step.is_none() && algorithm.is_none();
        let options = Options {
            set,
            stop_time,
            step,
            algorithm,
        };
        let loaded = py
            .detach(|| cosim_ssp::load::load(&path, &options))
            .map_err(|e: LoadError| Error::new(Kind::Scenario, e.to_string()))?;
        Ok(match loaded {
            Loaded::Scenario(s) => {
                let mut scenario = *s;
                // Python's runs publish nothing unless asked (`telemetry=`).
                scenario.telemetry.enabled = false;
                System::of_scenario(scenario, plain.then(|| path.clone()))
            }
            Loaded::Ssp {
                opened,
                system,
                name,
            } => System {
                scenario: None,
                checked: Some(system),
                name,
                file: None,
                opened: Some(Arc::from(opened)),
                cache: FmuCache::new(),
            },
        })
    })
}

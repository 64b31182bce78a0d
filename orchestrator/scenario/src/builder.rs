//! Building a system in code, with the same checks and messages as a scenario file: the
//! builder writes the scenario a file would hold (its general form: `[plant]`, `[[fmu]]`,
//! `[[component]]`, `[[reference]]`, `[[connection]]`, `[[disturbance]]`) and validates it
//! with [`Scenario::validate`], so a system built here and the same system in TOML are one
//! and the same `System`.
//!
//! ```text
//! let system = SystemBuilder::new("crane_pi", 10.0, 0.01)
//!     .plant("models/crane3d.xml")
//!     .fmu("pi_x", "target/fmu/pi.fmu")
//!     .parameter("pi_x", "Kp", 25.32)
//!     .reference("x", "m", Waveform::Step { time: 0.5, initial: 0.0, final_value: 0.27 })
//!     .connect("ref.x", "pi_x.r")
//!     .connect("plant.x", "pi_x.y")
//!     .connect("pi_x.u", "plant.ux")
//!     .system()?;
//! ```

use std::path::{Path, PathBuf};

use cosim_core::system::model::System;

use crate::{
    Algorithm, ComponentSection, ConnectionSection, DisturbanceSection, FmuSection, MetricsSection,
    ParameterValue, PlantSection, ReferenceSection, Scenario, ScenarioError, TelemetrySection,
    Waveform,
};

/// A scenario under construction. Every method takes and returns the builder; nothing is
/// checked before [`SystemBuilder::build`].
#[derive(Debug, Clone)]
pub struct SystemBuilder {
    scenario: Scenario,
    /// Parameters named for a component that is not (yet) there, reported by `build`.
    orphans: Vec<(String, String)>,
}

impl SystemBuilder {
    /// An empty system: its name (the results folder, the telemetry key), stop time and
    /// communication step in seconds.
    pub fn new(name: &str, stop_time: f64, step: f64) -> Self {
        Self {
            scenario: Scenario::empty(name, stop_time, step),
            orphans: Vec::new(),
        }
    }

    /// What the scenario says about itself (`description`).
    pub fn description(mut self, text: &str) -> Self {
        self.scenario.description = text.to_string();
        self
    }

    /// The master algorithm (default Gauss–Seidel).
    pub fn algorithm(mut self, algorithm: Algorithm) -> Self {
        self.scenario.run.algorithm = algorithm;
        self
    }

    /// The nominal native plant of an MJCF model, as the component `plant`.
    pub fn plant(self, model: impl Into<PathBuf>) -> Self {
        self.plant_section(PlantSection::new(model))
    }

    /// A native plant with perturbations and loads, as the component `plant`.
    pub fn plant_section(mut self, section: PlantSection) -> Self {
        self.scenario.plant = Some(section);
        self
    }

    /// A native plant under a name of its own (`[[component]]` with `plant`).
    pub fn native_plant(mut self, name: &str, section: PlantSection) -> Self {
        self.scenario.components.push(ComponentSection {
            name: name.to_string(),
            fmu: None,
            plant: Some(section),
            parameters: Default::default(),
            step_multiple: 1,
        });
        self
    }

    /// An FMU component, stepping at every communication step.
    pub fn fmu(self, name: &str, path: impl Into<PathBuf>) -> Self {
        self.fmu_every(name, path, 1)
    }

    /// An FMU component that steps every `step_multiple` communication steps.
    pub fn fmu_every(mut self, name: &str, path: impl Into<PathBuf>, step_multiple: u32) -> Self {
        self.scenario.fmus.push(FmuSection {
            name: name.to_string(),
            path: path.into(),
            parameters: Default::default(),
            step_multiple,
            host: None,
            call_timeout: None,
            on_fault: None,
            snapshot_every: None,
        });
        self
    }

    /// A parameter's start value of an FMU component added before.
    pub fn parameter(
        mut self,
        component: &str,
        name: &str,
        value: impl Into<ParameterValue>,
    ) -> Self {
        let value = value.into();
        let target = self
            .scenario
            .fmus
            .iter_mut()
            .find(|f| f.name == component)
            .map(|f| &mut f.parameters)
            .or_else(|| {
                self.scenario
                    .components
                    .iter_mut()
                    .find(|c| c.name == component)
                    .map(|c| &mut c.parameters)
            });
        match target {
            Some(parameters) => {
                parameters.insert(name.to_string(), value);
            }
            None => self.orphans.push((component.to_string(), name.to_string())),
        }
        self
    }

    /// A reference signal, the output `ref.<name>`.
    pub fn reference(mut self, name: &str, unit: &str, signal: Waveform) -> Self {
        self.scenario.references.push(ReferenceSection {
            name: name.to_string(),
            unit: unit.to_string(),
            signal,
        });
        self
    }

    /// `from` (an output, or `time`) feeds `to` (an input).
    pub fn connect(self, from: &str, to: &str) -> Self {
        self.connection(from, to, None, None)
    }

    /// `from` feeds `to` through `factor · value + offset` (SSP's linear transformation).
    pub fn connect_linear(self, from: &str, to: &str, factor: f64, offset: f64) -> Self {
        self.connection(from, to, Some(factor), Some(offset))
    }

    fn connection(
        mut self,
        from: &str,
        to: &str,
        factor: Option<f64>,
        offset: Option<f64>,
    ) -> Self {
        self.scenario.connections.push(ConnectionSection {
            from: from.to_string(),
            to: to.to_string(),
            factor,
            offset,
        });
        self
    }

    /// A signal added onto an input.
    pub fn disturbance(mut self, target: &str, signal: Waveform) -> Self {
        self.scenario.disturbances.push(DisturbanceSection {
            target: target.to_string(),
            signal,
        });
        self
    }

    /// Step-response metrics of `signal` against `reference`, for the runs that compute them.
    pub fn metrics(mut self, signal: &str, reference: &str) -> Self {
        self.scenario.metrics.push(MetricsSection {
            signal: signal.to_string(),
            reference: reference.to_string(),
            from: None,
        });
        self
    }

    /// Telemetry settings (default: as a scenario file without `[telemetry]`).
    pub fn telemetry(mut self, telemetry: TelemetrySection) -> Self {
        self.scenario.telemetry = telemetry;
        self
    }

    /// The scenario, checked as a scenario file is. Errors name the key as the file would
    /// (`fmu[0].path`, `connection[2].to`, …) and the system as `<name> (built in code)`.
    pub fn build(self) -> Result<Scenario, ScenarioError> {
        let label = PathBuf::from(format!("{} (built in code)", self.scenario.name));
        if let Some((component, name)) = self.orphans.first() {
            return Err(ScenarioError::Invalid {
                path: label,
                key: format!("{component}.parameters.{name}"),
                value: format!("{component:?}"),
                fix: "no FMU component of that name was added before the parameter: add it \
                      with fmu() first"
                    .into(),
            });
        }
        self.scenario.validate(Path::new(&label))?;
        Ok(self.scenario)
    }

    /// The system, checked as a scenario file's is.
    pub fn system(self) -> Result<System, ScenarioError> {
        Ok(self.build()?.system())
    }
}

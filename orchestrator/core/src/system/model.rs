//! The typed description of a system: components, connections, disturbances and the
//! experiment. Nothing here loads an FMU or a model; [`super::wiring`] resolves it against the
//! components' interfaces and [`crate::engine`] runs it.

use std::fmt;
use std::path::PathBuf;

use control_math::waveform::Waveform;

use super::plant::PlantSection;

/// A parameter value as written in the scenario.
#[derive(Debug, Clone, Copy, serde::Deserialize, serde::Serialize, PartialEq)]
#[serde(untagged)]
pub enum ParameterValue {
    Bool(bool),
    Integer(i64),
    Real(f64),
}

impl std::fmt::Display for ParameterValue {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ParameterValue::Bool(b) => write!(f, "{b}"),
            ParameterValue::Integer(i) => write!(f, "{i}"),
            ParameterValue::Real(x) => write!(f, "{x}"),
        }
    }
}

impl From<f64> for ParameterValue {
    fn from(x: f64) -> Self {
        Self::Real(x)
    }
}

impl From<i64> for ParameterValue {
    fn from(i: i64) -> Self {
        Self::Integer(i)
    }
}

impl From<bool> for ParameterValue {
    fn from(b: bool) -> Self {
        Self::Bool(b)
    }
}

/// A named signal with its unit: one column of the bus.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Signal {
    pub name: String,
    pub unit: String,
    pub description: String,
}

/// A component's name, unique within its system (letters, digits, `_`, `-`).
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct ComponentId(pub String);

impl ComponentId {
    pub fn new(name: impl Into<String>) -> Self {
        Self(name.into())
    }

    pub fn as_str(&self) -> &str {
        &self.0
    }
}

impl fmt::Display for ComponentId {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

/// One variable of one component: `<component>.<variable>`, which is also the name of its
/// column in `signals.csv`.
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct PortRef {
    pub component: ComponentId,
    pub variable: String,
}

impl PortRef {
    pub fn new(component: impl Into<String>, variable: impl Into<String>) -> Self {
        Self {
            component: ComponentId::new(component),
            variable: variable.into(),
        }
    }

    /// Parses `<component>.<variable>` (the component is the part before the first `.`, so a
    /// variable may contain dots).
    pub fn parse(text: &str) -> Option<Self> {
        let (component, variable) = text.split_once('.')?;
        (!component.is_empty() && !variable.is_empty()).then(|| Self::new(component, variable))
    }
}

impl fmt::Display for PortRef {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}.{}", self.component, self.variable)
    }
}

/// Where a connection takes its value from.
#[derive(Debug, Clone, PartialEq)]
pub enum Source {
    /// The simulation time (the `time` column).
    Time,
    /// A component's port: an output, or a native plant's input as applied.
    Port(PortRef),
}

impl fmt::Display for Source {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Source::Time => f.write_str("time"),
            Source::Port(p) => p.fmt(f),
        }
    }
}

/// `to = factor · from + offset` (SSP's `LinearTransformation`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Linear {
    pub factor: f64,
    pub offset: f64,
}

/// An output (or the time) feeding an input. Several connections into one Real input add up.
#[derive(Debug, Clone, PartialEq)]
pub struct Connection {
    pub from: Source,
    pub to: PortRef,
    pub transform: Option<Linear>,
    /// Whether the units of the two ends must match (when both declare one). An SSP's
    /// connections do not: the reader checked them against the `.ssd`'s connectors, where
    /// `suppressUnitConversion="true"` passes a value between different units as it is.
    pub check_units: bool,
}

/// A time function added onto an input, after the connections feeding it.
#[derive(Debug, Clone, PartialEq)]
pub struct Disturbance {
    pub to: PortRef,
    pub signal: Waveform,
}

/// One output of a [`ComponentKind::Source`].
#[derive(Debug, Clone, PartialEq)]
pub struct SourceSignal {
    pub name: String,
    pub unit: String,
    pub signal: Waveform,
}

/// What a component is.
#[derive(Debug, Clone)]
pub enum ComponentKind {
    /// An FMI 2.0 Co-Simulation FMU (ours, our plant FMUs or a third party's).
    Fmu {
        path: PathBuf,
        /// Start values set in initialization mode, in this order.
        parameters: Vec<(String, ParameterValue)>,
        /// Steps every `step_multiple` base steps, by `step_multiple · h`; its outputs hold
        /// in between.
        step_multiple: u32,
        /// Where it runs and what a fault of it does.
        hosting: Hosting,
    },
    /// A MuJoCo model driven natively (inputs = actuators, outputs = sensors), with the
    /// perturbations of its section.
    NativePlant(Box<PlantSection>),
    /// Time functions sampled at each communication point (the scenario's references).
    Source(Vec<SourceSignal>),
}

/// Where an FMU runs and what happens when it misbehaves. The core runs `local` FMUs itself and
/// hands any other host, with these settings as they are, to the component factory its caller
/// gives the engine ([`crate::engine::ComponentHosts`]): it knows nothing of processes.
#[derive(Debug, Clone, PartialEq)]
pub struct Hosting {
    /// `local` (in this process, the default) or the name of a host the factory knows.
    pub host: String,
    /// Seconds one call to the hosted FMU may take before it counts as hung.
    pub call_timeout: f64,
    pub on_fault: OnFault,
    /// Seconds of simulated time between the snapshots `on_fault = "restore"` restores.
    pub snapshot_every: f64,
}

impl Hosting {
    /// The host of FMUs run in this process.
    pub const LOCAL: &'static str = "local";
    /// The defaults: `call_timeout`, seconds.
    pub const CALL_TIMEOUT: f64 = 60.0;
    /// The defaults: `snapshot_every`, seconds of simulated time.
    pub const SNAPSHOT_EVERY: f64 = 1.0;

    pub fn is_local(&self) -> bool {
        self.host == Self::LOCAL
    }
}

impl Default for Hosting {
    fn default() -> Self {
        Self {
            host: Self::LOCAL.to_string(),
            call_timeout: Self::CALL_TIMEOUT,
            on_fault: OnFault::Fail,
            snapshot_every: Self::SNAPSHOT_EVERY,
        }
    }
}

/// What a crash or a hang of a hosted FMU does.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum OnFault {
    /// The run fails, naming the component, the call and the time.
    #[default]
    Fail,
    /// The host is restarted from the last snapshot and the call retried once.
    Restore,
}

impl OnFault {
    pub fn parse(text: &str) -> Option<Self> {
        match text {
            "fail" => Some(Self::Fail),
            "restore" => Some(Self::Restore),
            _ => None,
        }
    }
}

#[derive(Debug, Clone)]
pub struct Component {
    pub id: ComponentId,
    pub kind: ComponentKind,
}

/// How the components are stepped within one communication step.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Algorithm {
    /// In an order derived from the connections and the FMUs' direct feedthrough; each
    /// component reads the values the components before it just produced.
    #[default]
    GaussSeidel,
    /// Every component reads the values of the previous communication point (libcosim's
    /// fixed-step master).
    Jacobi,
}

impl Algorithm {
    pub fn parse(text: &str) -> Option<Self> {
        match text {
            "gauss-seidel" => Some(Self::GaussSeidel),
            "jacobi" => Some(Self::Jacobi),
            _ => None,
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Self::GaussSeidel => "gauss-seidel",
            Self::Jacobi => "jacobi",
        }
    }
}

impl fmt::Display for Algorithm {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Experiment {
    pub start: f64,
    pub stop: f64,
    /// The base communication step [s].
    pub step: f64,
    pub algorithm: Algorithm,
}

/// A complete system: what [`crate::engine::Engine::from_system`] runs.
#[derive(Debug, Clone)]
pub struct System {
    /// In declaration order: the column order of their outputs and the tie-break of the
    /// stepping order.
    pub components: Vec<Component>,
    pub connections: Vec<Connection>,
    pub disturbances: Vec<Disturbance>,
    pub experiment: Experiment,
}

impl System {
    pub fn component(&self, id: &ComponentId) -> Option<&Component> {
        self.components.iter().find(|c| &c.id == id)
    }
}

impl System {
    /// The waveform behind a source's output (a reference), if `port` is one.
    pub fn source_signal(&self, port: &PortRef) -> Option<&SourceSignal> {
        match &self.component(&port.component)?.kind {
            ComponentKind::Source(signals) => signals.iter().find(|s| s.name == port.variable),
            _ => None,
        }
    }
}

//! SSP 1.0 (System Structure and Parameterization): the system file that libcosim, FMPy,
//! OMSimulator and others exchange.
//!
//! This module holds the system as an SSP file says it, in plain types that reading
//! (`read`) and writing (`write`) share: components (FMUs, by their source in the archive),
//! their connectors, parameter values, connections with their linear transformations, and the
//! default experiment with the OSP annotations libcosim uses (`osp:FixedStepAlgorithm
//! baseStepSize`, `osp:StepSizeHint`). Turning it into a runnable system is the engine's job;
//! nothing here loads an FMU.

use std::path::PathBuf;

pub use cosim_scenario::ParameterValue;

pub mod export;
pub mod load;
pub mod read;
pub mod system;
pub mod write;

/// One `.ssd` system, flattened (SSP 1.0 allows nested systems; they are not supported and
/// reading one is an error naming it).
#[derive(Debug, Clone, PartialEq)]
pub struct SystemFile {
    /// `SystemStructureDescription name`.
    pub name: String,
    /// `System name`.
    pub system: String,
    /// The components, in file order.
    pub components: Vec<Component>,
    /// The connections, in file order.
    pub connections: Vec<Connection>,
    /// `DefaultExperiment`.
    pub experiment: Experiment,
}

/// An FMU component (`type="application/x-fmu-sharedlibrary"`).
#[derive(Debug, Clone, PartialEq)]
pub struct Component {
    /// `name`: unique within the system.
    pub name: String,
    /// `source`: where the FMU is. Reading resolves it against the archive or folder (an
    /// absolute path then); writing stores it relative to the archive root.
    pub source: PathBuf,
    /// The connectors, in file order.
    pub connectors: Vec<Connector>,
    /// Parameter values from the component's bindings (inline and `.ssv` files), in order.
    pub parameters: Vec<(String, ParameterValue)>,
    /// `osp:StepSizeHint value`, in seconds: the component steps at this interval (a whole
    /// multiple of the base step).
    pub step_size_hint: Option<f64>,
    /// Where it runs and what a fault of it does: cosim's hosting annotation
    /// ([`read::HOSTING_ANNOTATION_TYPE`]); `None`: in-process, as without it. Not written by
    /// the export (other tools would skip it).
    pub hosting: Option<cosim_scenario::Hosting>,
}

/// The direction of a connector.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ConnectorKind {
    /// `input`.
    Input,
    /// `output`.
    Output,
    /// `parameter`.
    Parameter,
    /// `calculatedParameter`.
    CalculatedParameter,
}

impl ConnectorKind {
    /// The XML spelling.
    pub fn xml(self) -> &'static str {
        match self {
            ConnectorKind::Input => "input",
            ConnectorKind::Output => "output",
            ConnectorKind::Parameter => "parameter",
            ConnectorKind::CalculatedParameter => "calculatedParameter",
        }
    }
}

/// The type of a connector (`ssc:Real` …).
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum ConnectorType {
    /// `ssc:Real`, with its `unit` if declared.
    Real {
        /// The unit name.
        unit: Option<String>,
    },
    /// `ssc:Integer`.
    Integer,
    /// `ssc:Boolean`.
    Boolean,
}

/// One connector of a component.
#[derive(Debug, Clone, PartialEq)]
pub struct Connector {
    /// The FMU variable's name.
    pub name: String,
    /// Its direction.
    pub kind: ConnectorKind,
    /// Its type.
    pub ty: ConnectorType,
}

/// `ssc:LinearTransformation`: the end receives `factor · start + offset`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Linear {
    /// `factor` (default 1).
    pub factor: f64,
    /// `offset` (default 0).
    pub offset: f64,
}

/// One connection: an output (start) feeds an input (end).
#[derive(Debug, Clone, PartialEq)]
pub struct Connection {
    /// `startElement`, `startConnector`.
    pub start: (String, String),
    /// `endElement`, `endConnector`.
    pub end: (String, String),
    /// The transformation applied on the way, if any.
    pub transform: Option<Linear>,
}

/// `DefaultExperiment`, with libcosim's fixed-step annotation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Experiment {
    /// `startTime` (default 0).
    pub start: f64,
    /// `stopTime`, if given.
    pub stop: Option<f64>,
    /// `osp:FixedStepAlgorithm baseStepSize`, in seconds, if given.
    pub base_step: Option<f64>,
}

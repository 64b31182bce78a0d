//! Scenario files (TOML): what to simulate, how signals connect, where results go.
//!
//! Paths inside a scenario are relative to the scenario file, so a scenario runs the same from
//! any working directory. Unknown keys are errors (a typo must not silently fall back to a
//! default). See `cosim run --help` and scenarios/crane_pi.toml for the format.

pub mod builder;
pub mod overrides;
pub mod system;
mod validate;

pub use builder::SystemBuilder;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::Deserialize;

use crate::overrides::Override;

/// A parsed scenario, with paths resolved against the scenario file's folder.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// Run name: used for the results folder and the telemetry key (`cosim/<name>/…`).
    pub name: String,
    #[serde(default)]
    pub description: String,
    pub run: RunSection,
    /// The native MuJoCo plant, component `plant` (optional: a system may have none, or
    /// plants as `[[component]]` entries).
    #[serde(default)]
    pub plant: Option<PlantSection>,
    #[serde(default, rename = "controller")]
    pub controllers: Vec<ControllerSection>,
    /// General form: FMU components, wired by `[[connection]]` entries.
    #[serde(default, rename = "fmu")]
    pub fmus: Vec<FmuSection>,
    /// General form: components of any kind (an FMU or a native plant).
    #[serde(default, rename = "component")]
    pub components: Vec<ComponentSection>,
    /// General form: output → input connections.
    #[serde(default, rename = "connection")]
    pub connections: Vec<ConnectionSection>,
    #[serde(default, rename = "reference")]
    pub references: Vec<ReferenceSection>,
    #[serde(default, rename = "disturbance")]
    pub disturbances: Vec<DisturbanceSection>,
    #[serde(default)]
    pub metrics: Vec<MetricsSection>,
    #[serde(default)]
    pub telemetry: TelemetrySection,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunSection {
    /// Start time [s] (default 0): the first row's time; the FMUs' experiment starts there.
    #[serde(default)]
    pub start_time: f64,
    /// End time [s].
    pub stop_time: f64,
    /// Communication step [s]: controllers and plant exchange values every `step`.
    pub step: f64,
    /// Results folder, relative to the scenario file (default: `results/<name>` in the
    /// current directory).
    pub output_dir: Option<PathBuf>,
    /// `gauss-seidel` (default: components step in the order of their connections) or
    /// `jacobi` (every component steps from the values of the previous communication point).
    #[serde(default)]
    pub algorithm: Algorithm,
    /// Write `run.mcap` beside `signals.csv` (for Foxglove, PlotJuggler, Rerun); `cosim run
    /// --no-mcap` turns it off.
    #[serde(default = "yes")]
    pub mcap: bool,
}

fn yes() -> bool {
    true
}

pub use cosim_core::system::model::{Algorithm, Hosting, OnFault, ParameterValue};

/// The hosts a scenario may name: in this process, or in a child process of its own.
pub const HOSTS: [&str; 2] = [Hosting::LOCAL, "process"];

/// A component's hosting from its four keys, the defaults where they are absent.
fn hosting(
    host: &Option<String>,
    call_timeout: Option<f64>,
    on_fault: Option<OnFault>,
    snapshot_every: Option<f64>,
) -> Hosting {
    let d = Hosting::default();
    Hosting {
        host: host.clone().unwrap_or(d.host),
        call_timeout: call_timeout.unwrap_or(d.call_timeout),
        on_fault: on_fault.unwrap_or(d.on_fault),
        snapshot_every: snapshot_every.unwrap_or(d.snapshot_every),
    }
}

/// `hosting()` of the tables that have the four hosting keys.
macro_rules! hosting_of {
    ($($table:ty),*) => {$(
        impl $table {
            /// Its `host`, `call_timeout`, `on_fault` and `snapshot_every`.
            pub fn hosting(&self) -> Hosting {
                hosting(&self.host, self.call_timeout, self.on_fault, self.snapshot_every)
            }
        }
    )*};
}

hosting_of!(FmuSection, ControllerSection);
pub use cosim_core::system::plant::{Load, PlantSection, PointMass};

/// An FMU component of the general form (`[[fmu]]`).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FmuSection {
    /// Component name; its variables are the signals `<name>.<variable>`.
    pub name: String,
    /// The `.fmu` file.
    pub path: PathBuf,
    /// Start values for parameters (by variable name).
    #[serde(default)]
    pub parameters: BTreeMap<String, ParameterValue>,
    /// Step every this many base steps (a multi-rate system; default 1).
    #[serde(default = "one")]
    pub step_multiple: u32,
    /// Where it runs: `local` (in this process, the default) or `process` (a child process of
    /// its own, so that a crash or a hang of it fails the run cleanly).
    #[serde(default)]
    pub host: Option<String>,
    /// Seconds one call to a hosted FMU may take (default 60).
    #[serde(default)]
    pub call_timeout: Option<f64>,
    /// What a crash or a hang of a hosted FMU does: `fail` (default) or `restore`.
    #[serde(default)]
    pub on_fault: Option<OnFault>,
    /// Seconds of simulated time between the snapshots `on_fault = "restore"` returns to
    /// (default 1).
    #[serde(default)]
    pub snapshot_every: Option<f64>,
}

fn one() -> u32 {
    1
}

/// A component of the general form (`[[component]]`): an FMU (`fmu = "…"`) or a native
/// MuJoCo plant (`plant = { model = "…", <perturbations> }`).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ComponentSection {
    pub name: String,
    #[serde(default)]
    pub fmu: Option<PathBuf>,
    #[serde(default)]
    pub plant: Option<PlantSection>,
    /// FMU parameters.
    #[serde(default)]
    pub parameters: BTreeMap<String, ParameterValue>,
    #[serde(default = "one")]
    pub step_multiple: u32,
}

/// `from` (an output `<component>.<variable>`, or `time`) feeds `to` (an input), optionally
/// through `factor · value + offset`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ConnectionSection {
    pub from: String,
    pub to: String,
    pub factor: Option<f64>,
    pub offset: Option<f64>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ControllerSection {
    /// Instance name; its outputs are the signals `<name>.<output>`.
    pub name: String,
    /// The `.fmu` file.
    pub fmu: PathBuf,
    /// Start values for parameters (by variable name): numbers for Real and Integer
    /// parameters, `true`/`false` for Boolean ones.
    #[serde(default)]
    pub parameters: BTreeMap<String, ParameterValue>,
    /// FMU input variable → signal feeding it (e.g. `y = "plant.x"`).
    #[serde(default)]
    pub inputs: BTreeMap<String, String>,
    /// FMU output variable → input it drives (e.g. `u = "plant.ux"`).
    #[serde(default)]
    pub outputs: BTreeMap<String, String>,
    /// Step every this many base steps (default 1).
    #[serde(default = "one")]
    pub step_multiple: u32,
    /// As [`FmuSection::host`], [`FmuSection::call_timeout`], [`FmuSection::on_fault`] and
    /// [`FmuSection::snapshot_every`].
    #[serde(default)]
    pub host: Option<String>,
    #[serde(default)]
    pub call_timeout: Option<f64>,
    #[serde(default)]
    pub on_fault: Option<OnFault>,
    #[serde(default)]
    pub snapshot_every: Option<f64>,
}

/// A time function: the shape of references and disturbances. The one definition lives in
/// control-math, which the `waveform` FMU evaluates too, so a reference exported as that FMU
/// gives the same values as in the engine.
pub use control_math::waveform::Waveform;

/// A reference signal `ref.<name>`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ReferenceSection {
    pub name: String,
    #[serde(default)]
    pub unit: String,
    pub signal: Waveform,
}

/// A signal added to an input (an input disturbance, paper 002's 0.3 at t = 3 s).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DisturbanceSection {
    /// An input, `<component>.<input>` (e.g. `plant.ux`).
    pub target: String,
    pub signal: Waveform,
}

/// Step-response metrics of a signal against a reference.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MetricsSection {
    /// The measured signal, e.g. `plant.x`.
    pub signal: String,
    /// The reference signal, e.g. `ref.x`.
    pub reference: String,
    /// Start of the measured window [s] (default: when the reference starts to change). Set it
    /// to a disturbance's time to measure its rejection.
    pub from: Option<f64>,
}

/// Zenoh telemetry. Defaults: peer mode, listen on `tcp/127.0.0.1:7447`, no multicast scouting.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TelemetrySection {
    pub enabled: bool,
    /// `peer` or `client` (a client needs a router in `connect`).
    pub mode: String,
    pub listen: Vec<String>,
    pub connect: Vec<String>,
    pub multicast_scouting: bool,
    /// Key-expression prefix (default `cosim`).
    pub prefix: String,
    /// Also publish each signal on its own key `…/signal/<name>`.
    pub per_signal: bool,
    /// Stamp every sample with the session's hybrid logical clock (Zenoh's `timestamping`):
    /// receivers then know when each frame was sent (latency, ordering across runs).
    pub timestamps: bool,
    /// TLS for `tls/host:port` endpoints.
    pub tls: Option<TlsSection>,
}

/// Zenoh TLS (`[telemetry.tls]`): the certificate and key this run presents, and the CA it
/// trusts; with `mutual`, peers must present a certificate of that CA too (mutual TLS).
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct TlsSection {
    /// PEM certificate (chain) of this run.
    pub certificate: PathBuf,
    /// PEM private key of that certificate.
    pub private_key: PathBuf,
    /// PEM certificate of the CA that signs the peers' (and routers') certificates.
    pub root_ca: PathBuf,
    #[serde(default)]
    pub mutual: bool,
}

impl Default for TelemetrySection {
    fn default() -> Self {
        Self {
            enabled: true,
            mode: "peer".into(),
            listen: vec!["tcp/127.0.0.1:7447".into()],
            connect: Vec::new(),
            multicast_scouting: false,
            prefix: "cosim".into(),
            per_signal: false,
            timestamps: false,
            tls: None,
        }
    }
}

/// The keys that are arrays of tables (`[[controller]]` …), for `--set` paths.
pub const ARRAY_TABLES: &[&str] = &[
    "controller",
    "reference",
    "disturbance",
    "metrics",
    "plant.point_mass",
    "plant.load",
    "fmu",
    "component",
    "connection",
];

/// Errors reading a scenario; each names the file, and the key where one is at fault.
#[derive(Debug, thiserror::Error)]
pub enum ScenarioError {
    #[error("scenario file '{path}' not found (check the path; examples are in scenarios/)")]
    NotFound { path: PathBuf },
    #[error("cannot read scenario file '{path}': {source}")]
    Read {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("scenario file '{path}' is malformed: {message}")]
    Parse { path: PathBuf, message: String },
    #[error("scenario file '{path}': key '{key}' = {value}: {fix}")]
    Invalid {
        path: PathBuf,
        key: String,
        value: String,
        fix: String,
    },
}

/// Why scenario text is not a scenario: the TOML is malformed, or a key is unknown or has the
/// wrong type. Its message is toml's, on one line (the first line and the "at line N" part).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
/// Not a `source`: the message already holds toml's, and a chain printed with `{:#}` would
/// repeat it.
#[error("{}", one_line(&.0.to_string()))]
pub struct SyntaxError(pub toml::de::Error);

impl Scenario {
    /// Reads, parses and validates a scenario; paths are resolved against its folder.
    pub fn load(path: impl AsRef<Path>) -> Result<Self, ScenarioError> {
        Self::load_with(path, &[])
    }

    /// Like [`load`](Self::load), with `--set` overrides applied to the document first.
    pub fn load_with(
        path: impl AsRef<Path>,
        overrides: &[Override],
    ) -> Result<Self, ScenarioError> {
        let path = path.as_ref();
        if !path.is_file() {
            return Err(ScenarioError::NotFound {
                path: path.to_path_buf(),
            });
        }
        let text = std::fs::read_to_string(path).map_err(|source| ScenarioError::Read {
            path: path.to_path_buf(),
            source,
        })?;
        let parse_error = |message: String| ScenarioError::Parse {
            path: path.to_path_buf(),
            message,
        };
        let mut scenario = if overrides.is_empty() {
            Self::parse(&text).map_err(|e| parse_error(e.to_string()))?
        } else {
            let mut doc: toml::Table =
                toml::from_str(&text).map_err(|e| parse_error(one_line(&e.to_string())))?;
            overrides::apply(&mut doc, overrides, ARRAY_TABLES)
                .map_err(|e| parse_error(format!("{e:#}")))?;
            toml::Value::Table(doc)
                .try_into()
                .map_err(|e: toml::de::Error| parse_error(one_line(&e.to_string())))?
        };
        let base = path.parent().unwrap_or(Path::new("."));
        scenario.resolve_paths(base);
        scenario.validate(path)?;
        Ok(scenario)
    }

    /// Parses TOML text (paths stay as written).
    pub fn parse(text: &str) -> Result<Self, SyntaxError> {
        toml::from_str(text).map_err(SyntaxError)
    }

    /// Parses and validates scenario text as [`load`](Self::load) does a file: paths are
    /// resolved against `base`, and messages name `label` as the file.
    pub fn from_text(text: &str, base: &Path, label: &Path) -> Result<Self, ScenarioError> {
        let mut scenario = Self::parse(text).map_err(|e| ScenarioError::Parse {
            path: label.to_path_buf(),
            message: e.to_string(),
        })?;
        scenario.resolve_paths(base);
        scenario.validate(label)?;
        Ok(scenario)
    }

    fn resolve_paths(&mut self, base: &Path) {
        let resolve = |p: &Path| {
            if p.is_absolute() {
                p.to_path_buf()
            } else {
                base.join(p)
            }
        };
        if let Some(plant) = &mut self.plant {
            plant.model = resolve(&plant.model);
        }
        for c in &mut self.controllers {
            c.fmu = resolve(&c.fmu);
        }
        for f in &mut self.fmus {
            f.path = resolve(&f.path);
        }
        for c in &mut self.components {
            if let Some(f) = &mut c.fmu {
                *f = resolve(f);
            }
            if let Some(p) = &mut c.plant {
                p.model = resolve(&p.model);
            }
        }
        if let Some(dir) = &self.run.output_dir {
            self.run.output_dir = Some(resolve(dir));
        }
    }
}

impl Scenario {
    /// A scenario with no component yet: its name, stop time and communication step [s], the
    /// defaults of a file's other keys. What a system built in code starts from
    /// ([`SystemBuilder`], the Python package's `System`); unchecked until validated.
    pub fn empty(name: &str, stop_time: f64, step: f64) -> Self {
        Self {
            name: name.to_string(),
            description: String::new(),
            run: RunSection {
                start_time: 0.0,
                stop_time,
                step,
                output_dir: None,
                algorithm: Algorithm::default(),
                mcap: true,
            },
            plant: None,
            controllers: Vec::new(),
            fmus: Vec::new(),
            components: Vec::new(),
            connections: Vec::new(),
            references: Vec::new(),
            disturbances: Vec::new(),
            metrics: Vec::new(),
            telemetry: TelemetrySection::default(),
        }
    }
}

impl Scenario {
    /// The typed system this scenario describes (see [`cosim_core::system`]).
    pub fn system(&self) -> cosim_core::system::model::System {
        crate::system::from_scenario(self)
    }
}

/// toml's messages span several lines (with a source excerpt); keep the first line and the
/// "at line N" part so the CLI error stays on one line.
fn one_line(message: &str) -> String {
    let mut lines = message.lines().filter(|l| !l.trim().is_empty());
    let first = lines.next().unwrap_or("").trim().to_string();
    let detail = message.lines().last().map(str::trim).unwrap_or("");
    if detail.is_empty() || detail == first {
        first
    } else {
        format!("{first}: {detail}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const MINIMAL: &str = r#"
        name = "t"
        [run]
        stop_time = 1.0
        step = 0.01
        [plant]
        model = "m.xml"
    "#;

    #[test]
    fn parses_minimal_with_defaults() {
        let s = Scenario::parse(MINIMAL).unwrap();
        assert!(s.telemetry.enabled);
        assert_eq!(s.telemetry.listen, ["tcp/127.0.0.1:7447"]);
        assert!(!s.telemetry.multicast_scouting);
    }

    #[test]
    fn unknown_key_is_an_error_naming_it() {
        let e = Scenario::parse(&MINIMAL.replace("step = 0.01", "step = 0.01\nstpo = 3"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("stpo"), "{e}");
    }

    #[test]
    fn a_negative_friction_or_armature_names_the_key() {
        for key in ["friction", "armature"] {
            let s = Scenario::parse(&format!("{MINIMAL}{key} = {{ x = -1.0 }}\n")).unwrap();
            let e = s.validate(Path::new("x.toml")).unwrap_err().to_string();
            assert!(
                e.contains(&format!("plant.{key}.x")) && e.contains("non-negative"),
                "{e}"
            );
        }
    }

    #[test]
    fn validation_names_key_and_fix() {
        let s = Scenario::parse(&MINIMAL.replace("step = 0.01", "step = -1")).unwrap();
        let e = s.validate(Path::new("x.toml")).unwrap_err().to_string();
        assert!(
            e.contains("x.toml") && e.contains("run.step") && e.contains("positive"),
            "{e}"
        );
    }
}

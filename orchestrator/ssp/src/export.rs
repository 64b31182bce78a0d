//! A scenario as an SSP system: `cosim export-ssp scenario.toml -o system.ssp`.
//!
//! # Mapping
//!
//! | scenario | exported component | FMU |
//! |---|---|---|
//! | `[plant] model = ".../crane3d.xml"` | `plant` | `crane3d.fmu`, the plant FMU packaged from that model file |
//! | `plant.mass_scale.<body>`, `gain_scale.<actuator>`, `input_delay.<input>` (`"*"`: every input), `initial_position.<joint>`, `initial_velocity.<joint>` | the plant's parameters of the same names | |
//! | `[[plant.load]] kind = "joint_step"` | `load.<joint>` = value, `load_time.<joint>` = time | |
//! | `[[controller]] name = "pi_x"` | `pi_x`, with its `parameters`; a `step_multiple` m ≠ 1 as `osp:StepSizeHint` m·`run.step` | its `fmu` |
//! | `[[reference]] name = "x"` | `ref_x` (`kind` and the waveform's parameters, same names) | `waveform.fmu` |
//! | `[[disturbance]] target = "plant.ux"` | `dist_ux` (`dist_ux_2`, … for more), a waveform | `waveform.fmu` |
//! | a plant input fed by more than one signal | `sum_ux`: `a` = the controller output, `b` = the disturbance (more sources: `sum_ux_2` adds the next onto `sum_ux.y`, and so on) | `sum.fmu` |
//! | the signal `time` as a controller input | `time`, a ramp of slope 1 from 0 | `waveform.fmu` |
//!
//! Outputs and disturbances may also target a controller's input (then `dist_<controller>_<input>`,
//! `sum_<controller>_<input>`, with the input's own `inputs` signal as the first summand).
//! A plant input fed by exactly one signal is connected to it directly. Controller inputs are
//! connected from `ref.<name>` (`ref_<name>.y`), `plant.<output>`, `<controller>.<output>`,
//! or `plant.<input>` (whatever feeds that input: the last sum, or its one source).
//! Every component declares its outputs, its connected inputs and its bound parameters as
//! connectors, typed and with units as its `modelDescription.xml` declares them. The default
//! experiment is `[run.start_time, run.stop_time]` with libcosim's fixed-step algorithm at
//! `run.step`. The FMU files go to `resources/<file name>` (one copy per file, however many
//! components use it).
//!
//! Not exported, as SSP has no place for them: `[[metrics]]`, `[telemetry]`, `run.output_dir`,
//! `run.algorithm` (the receiving master has its own). The general form's `[[fmu]]` and
//! `[[connection]]` entries (what a system built in code writes) are exported as the
//! `[[controller]]` entries they amount to ([`general`]); `[[component]]` and connections the
//! controller form cannot hold (scaled, or between two non-FMU components) are refused, naming
//! the key: not exported yet.
//! Refused, naming the key, because the plant FMU has no parameter for them:
//! `plant.point_mass`, and loads of kind `joint_impulse`, `body_step` and `body_impulse`.
//!
//! The plant FMU is found as `<model file stem>.fmu` (`crane3d.xml` → `crane3d.fmu`) in, in
//! order: `$CARGO_TARGET_DIR/fmu`, the folders of the scenario's controller FMUs, `target/fmu`
//! in the folders above the model file, and this build's workspace `target/fmu`; the signal
//! sources `waveform.fmu` and `sum.fmu` likewise. Model files the FMU carries
//! (`resources/<file>`) must equal the scenario's, else the export is refused (the FMU is stale:
//! `cargo fmu <id>` rebuilds it).
//!
//! # Timing: the exported system in a Jacobi master, against `cosim run`
//!
//! libcosim's fixed-step algorithm (and FMPy's `simulate_ssp`) is Jacobi-like: in step k, from
//! `t_k` to `t_k + h`, every component steps with the inputs it was given after step k − 1
//! (after initialization for k = 0), then all outputs are transferred. `cosim run` instead goes
//! through one step in signal order (references at `t_k`, plant outputs at `t_k`, the
//! controllers step and their outputs feed the plant input of the same step). Following one
//! signal through the exported system (`u_k` is the controller's output after its step k, the
//! same function of `r(t_k)` and `y(t_k)` as in `cosim run` when its inputs are the same):
//!
//! - **References: no delay.** The `waveform` FMU's output after `fmi2DoStep(t, h)` is the
//!   waveform at `t + h`. So after step k − 1, `ref_x.y = r(t_{k-1} + h) = r(t_k)`, the very
//!   value `cosim run` samples at `t_k` for the controller's step k. A step reference at 0.5 s
//!   reaches the controller in step 50 (h = 10 ms) in both. The one caveat is floating point:
//!   the FMU evaluates the `t + h` of the master's own arguments. libcosim counts time in
//!   integer nanoseconds and passes `t_k = fl(k·h_ns / 1e9)` and `h_k = t_{k+1} − t_k` (its
//!   `to_double_duration`), so `t_k + h_k = t_{k+1}` exactly and a jump at a whole multiple of
//!   the step fires exactly there, as in `cosim run` (`t_k = k as f64 · h`; for crane_pi's
//!   0.5 s and 5 s jumps both give steps 50 and 500). FMPy's `simulate_ssp` accumulates
//!   `time += h` and sees the 5 s jump one step late (4.999999999999938 + 0.01 < 5).
//! - **Plant outputs: no delay.** The plant FMU's outputs after step k − 1 are the state at
//!   `t_k`, which the controller gets for its step k, as in `cosim run`.
//! - **Controller → plant: one step per component boundary.** `u_k` is transferred after
//!   step k and drives the plant in step k + 1 when connected directly (one step later than in
//!   `cosim run`). Through a `sum` (a disturbance on that input) it is `sum.a` in step k + 1,
//!   `sum.y` after it, and drives the plant in step k + 2: two steps of delay. Each further sum
//!   of a chain adds one.
//! - **Disturbances: one step** through the sum: the plant's step k gets `d(t_{k-1})`, where
//!   `cosim run` adds `d(t_k)`: crane_pi's 5 s disturbance acts from 5.01 s.
//!
//! So the exported crane_pi is `cosim run` with the PI's output delayed by 2 h = 20 ms and the
//! disturbance by h; the closed loop settles to the same point, but the trajectories differ by
//! those delays. A step-by-step comparison must therefore run the exported system itself in a
//! Jacobi scheme — every component, the `waveform` and `sum` ones included, stepped as an FMU,
//! with libcosim's time points `fl(k·h_ns / 1e9)` and steps `t_{k+1} − t_k` — and with
//! libcosim's initialization: outputs transferred to inputs in initialization mode, once per
//! component (and function) of the system, before `fmi2ExitInitializationMode`. FMPy's
//! `simulate_ssp` starts every input at 0 instead; for crane_pi every initial signal is 0, so
//! only its accumulated time differs.

use std::collections::{BTreeMap, BTreeSet};
use std::io::Read as _;
use std::path::{Path, PathBuf};

use zip::result::ZipError;

use super::write::WriteError;

mod general;

use super::{
    Component, Connection, Connector, ConnectorKind, ConnectorType, Experiment, ParameterValue,
    SystemFile,
};
use cosim_scenario::{Load, PlantSection, Scenario, Waveform};
use fmi_import::model_description::VariableType;
use fmi_import::{Causality, ModelDescription};

/// The name of the plant's component.
pub const PLANT: &str = "plant";

/// Why a scenario could not be exported. Every message names the scenario key or the file at
/// fault and the fix; [`ExportError::At`] adds where an inner error arose.
#[derive(Debug, thiserror::Error)]
pub enum ExportError {
    /// The scenario uses something the exported system cannot express.
    #[error("{0}")]
    Unsupported(String),
    /// A key names a component, signal or variable that does not exist, or a name is taken.
    #[error("{0}")]
    Invalid(String),
    /// An FMU the export needs is not built, or was built from other model files.
    #[error("{0}")]
    Fmu(String),
    /// A controller FMU has no parameter of a `parameters` key's name.
    #[error(transparent)]
    NoParameter(#[from] fmi_import::ModelDescriptionError),
    /// A file could not be read.
    #[error("cannot read '{}'", path.display())]
    Read {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// An FMU file is not a readable zip archive.
    #[error("'{}' is not an FMU (zip) file", path.display())]
    NotZip {
        path: PathBuf,
        #[source]
        source: ZipError,
    },
    /// An FMU's `modelDescription.xml` is missing or invalid.
    #[error("'{}': {message}", path.display())]
    Description { path: PathBuf, message: String },
    /// The archive could not be written.
    #[error(transparent)]
    Write(#[from] WriteError),
    /// An error with the key or file where it arose; `{:#}` prints "context: error".
    #[error("{context}")]
    At {
        context: String,
        #[source]
        inner: Box<ExportError>,
    },
}

type Result<T, E = ExportError> = std::result::Result<T, E>;

/// Adds the key or file where an error arose (the typed counterpart of anyhow's context).
trait At<T> {
    fn at(self, context: impl FnOnce() -> String) -> Result<T>;
}

impl<T> At<T> for Result<T> {
    fn at(self, context: impl FnOnce() -> String) -> Result<T> {
        self.map_err(|inner| ExportError::At {
            context: context(),
            inner: Box::new(inner),
        })
    }
}

/// `Err(ExportError::$kind(format!(…)))`, returned.
macro_rules! fail {
    ($kind:ident, $($fmt:tt)*) => {
        return Err(ExportError::$kind(format!($($fmt)*)))
    };
}

/// A scenario as an SSP system and the FMU files its components name.
#[derive(Debug, Clone, PartialEq)]
pub struct Exported {
    /// The system, with component sources `resources/<file>.fmu`.
    pub system: SystemFile,
    /// `(name in the archive, file on disk)`, one per distinct FMU file, in the order the
    /// components first name them.
    pub fmus: Vec<(String, PathBuf)>,
}

/// Exports a loaded scenario (paths resolved, as [`Scenario::load`] returns it) and writes
/// the archive to `out`.
pub fn export_to(scenario: &Scenario, out: &Path) -> Result<Exported> {
    let exported = export(scenario)?;
    super::write::write_archive(&exported.system, &exported.fmus, out)?;
    Ok(exported)
}

/// Maps a loaded scenario to an SSP system (see the module documentation). Errors name the
/// scenario key at fault, or the FMU that is missing and how to build it.
pub fn export(scenario: &Scenario) -> Result<Exported> {
    let scenario = &*general::controller_form(scenario)?;
    let plant = exported_plant(scenario)?;
    let mut b = Builder {
        dirs: search_dirs(scenario, &plant.model),
        names: BTreeSet::from([PLANT.to_string()]),
        components: Vec::new(),
        connections: Vec::new(),
        fmus: Vec::new(),
    };

    // The plant FMU and its parameters.
    let plant_fmu = b.plant_fmu(&plant.model)?;
    let plant_md = describe(&plant_fmu)?;
    let plant_parameters = plant_parameters(plant, &plant_md)?;

    let refs = add_references(&mut b, scenario)?;
    let mut mds = add_controllers(&mut b, scenario)?;
    mds.insert(PLANT.into(), plant_md.clone());
    let feeds = collect_feeds(scenario, &mds)?;

    // Wire: plant inputs first (a controller input may name one as its signal), then the
    // controllers' inputs.
    let order: Vec<(String, String)> = plant_md
        .with_causality(Causality::Input)
        .map(|v| (PLANT.to_string(), v.name.clone()))
        .filter(|k| feeds.contains_key(k))
        .chain(feeds.keys().filter(|(c, _)| c != PLANT).cloned())
        .collect();
    let mut wiring = Wiring {
        refs: &refs,
        mds: &mds,
        drivers: BTreeMap::new(),
        time_source: None,
    };
    for to in order {
        wiring.input(&mut b, &feeds[&to], to)?;
    }

    // The plant goes last.
    let source = b.add_fmu(&plant_fmu);
    b.components.push(Pending {
        name: PLANT.into(),
        source,
        md: plant_md,
        parameters: plant_parameters,
        step_size_hint: None,
    });

    Ok(b.finish(scenario))
}

/// The scenario's plant, once the scenario is of the form the export maps: `[[component]]`
/// has no mapping yet, and the exported system is built around the plant FMU, so a scenario
/// without a plant cannot be exported.
fn exported_plant(scenario: &Scenario) -> Result<&PlantSection> {
    if !scenario.components.is_empty() {
        fail!(
            Unsupported,
            "component[0]: export-ssp exports [plant], [[controller]], [[fmu]], \
             [[connection]], [[reference]] and [[disturbance]]; [[component]] is not exported \
             yet"
        );
    }
    scenario.plant.as_ref().ok_or_else(|| {
        ExportError::Unsupported(
            "the scenario has no [plant]: export-ssp exports it as its plant FMU and needs one"
                .into(),
        )
    })
}

/// A component's name in the exported system.
type Name = String;

/// The component of each `[[reference]]`, by reference name.
type Refs<'s> = BTreeMap<&'s str, String>;

/// A signal-source component per `[[reference]]`, named `ref_<name>`; returns the component
/// of each reference name, for the signals `ref.<name>`.
fn add_references<'s>(b: &mut Builder, scenario: &'s Scenario) -> Result<Refs<'s>> {
    let mut refs = BTreeMap::new();
    for (i, r) in scenario.references.iter().enumerate() {
        let name = b.claim(format!("ref_{}", r.name), &format!("reference[{i}]"))?;
        b.waveform(&name, &r.signal)?;
        refs.insert(r.name.as_str(), name);
    }
    Ok(refs)
}

/// A component per `[[controller]]`, with its parameters typed as its FMU declares them;
/// returns each controller's model description, by component name, for the wiring.
fn add_controllers(
    b: &mut Builder,
    scenario: &Scenario,
) -> Result<BTreeMap<String, ModelDescription>> {
    let h = scenario.run.step;
    let mut mds = BTreeMap::new();
    for (i, c) in scenario.controllers.iter().enumerate() {
        let key = format!("controller[{i}]");
        let name = b.claim(c.name.clone(), &format!("{key}.name"))?;
        let md = describe(&c.fmu).at(|| format!("{key} '{}'", c.name))?;
        let mut parameters = Vec::new();
        for (p, value) in &c.parameters {
            let v = typed(&md, p, *value)
                .at(|| format!("{key} '{}' ('{}'): parameters.{p}", c.name, c.fmu.display()))?;
            parameters.push((p.clone(), v));
        }
        let source = b.add_fmu(&c.fmu);
        mds.insert(name.clone(), md.clone());
        b.components.push(Pending {
            name,
            source,
            md,
            parameters,
            step_size_hint: (c.step_multiple != 1).then(|| f64::from(c.step_multiple) * h),
        });
    }
    Ok(mds)
}

/// What feeds each input (a plant input, or a controller input that a controller output or
/// a disturbance targets): the controller's own `inputs` entry, then controller outputs in
/// scenario order, then disturbances. Sources are signal names, resolved by [`Wiring`].
fn collect_feeds(
    scenario: &Scenario,
    mds: &BTreeMap<String, ModelDescription>,
) -> Result<BTreeMap<(String, String), Vec<Feed>>> {
    let mut feeds: BTreeMap<(String, String), Vec<Feed>> = BTreeMap::new();
    for (i, c) in scenario.controllers.iter().enumerate() {
        for (var, t) in &c.outputs {
            let key = format!("controller[{i}].outputs.{var}");
            real_variable(&mds[&c.name], var, Causality::Output)
                .at(|| format!("{key} ('{}')", c.fmu.display()))?;
            let to = input_target(mds, t, &key)?;
            feeds
                .entry(to)
                .or_default()
                .push(Feed::Port(c.name.clone(), var.clone()));
        }
    }
    for (i, d) in scenario.disturbances.iter().enumerate() {
        let to = input_target(mds, &d.target, &format!("disturbance[{i}].target"))?;
        feeds
            .entry(to)
            .or_default()
            .push(Feed::Disturbance(i, d.signal));
    }
    for (i, c) in scenario.controllers.iter().enumerate() {
        for (var, signal) in &c.inputs {
            let key = format!("controller[{i}].inputs.{var}");
            real_variable(&mds[&c.name], var, Causality::Input)
                .at(|| format!("{key} ('{}')", c.fmu.display()))?;
            feeds
                .entry((c.name.clone(), var.clone()))
                .or_default()
                .insert(0, Feed::Signal(key, signal.clone()));
        }
    }
    Ok(feeds)
}

/// The input `t` (`<component>.<input>`, at scenario key `key`) that an output or a
/// disturbance targets: a Real input of the plant or of a controller.
fn input_target(
    mds: &BTreeMap<String, ModelDescription>,
    t: &str,
    key: &str,
) -> Result<(String, String)> {
    let (comp, var) = t.split_once('.').ok_or_else(|| {
        ExportError::Invalid(format!(
            "{key} = \"{t}\": write \"<component>.<input>\", e.g. \"plant.ux\""
        ))
    })?;
    let md = mds.get(comp).ok_or_else(|| {
        ExportError::Invalid(format!(
            "{key} = \"{t}\": no component '{comp}' (plant or a [[controller]])"
        ))
    })?;
    real_variable(md, var, Causality::Input).at(|| format!("{key} = \"{t}\""))?;
    Ok((comp.to_string(), var.to_string()))
}

/// Wiring the inputs, one after the other: a component's signal may name what drives a plant
/// input wired before it, and the `time` source is made once, by the first input that asks.
struct Wiring<'a> {
    refs: &'a Refs<'a>,
    mds: &'a BTreeMap<String, ModelDescription>,
    /// The port that drives each plant input wired so far.
    drivers: BTreeMap<String, (String, String)>,
    time_source: Option<String>,
}

impl Wiring<'_> {
    /// Connects input `to` from its feeds: one feed directly, more through a chain of sums.
    fn input(&mut self, b: &mut Builder, feeds: &[Feed], to: (String, String)) -> Result<()> {
        let label = if to.0 == PLANT {
            to.1.clone()
        } else {
            format!("{}_{}", to.0, to.1)
        };
        let mut ports = Vec::new();
        let mut disturbances = 0;
        for feed in feeds {
            ports.push(match feed {
                Feed::Port(c, v) => (c.clone(), v.clone()),
                Feed::Disturbance(i, w) => {
                    disturbances += 1;
                    let name = if disturbances == 1 {
                        format!("dist_{label}")
                    } else {
                        format!("dist_{label}_{disturbances}")
                    };
                    let name = b.claim(name, &format!("disturbance[{i}]"))?;
                    b.waveform(&name, w)?;
                    (name, "y".into())
                }
                Feed::Signal(key, signal) if signal == "time" => (self.time(b, key)?, "y".into()),
                Feed::Signal(key, signal) => {
                    signal_port(signal, key, self.refs, self.mds, &self.drivers)?
                }
            });
        }
        let acc = sum_chain(b, &label, &to, &ports)?;
        if to.0 == PLANT {
            self.drivers.insert(to.1.clone(), acc.clone());
        }
        b.connect(acc, to);
        Ok(())
    }

    /// The component of signal `time` (a unit ramp), made by the first input (at `key`) that
    /// names it.
    fn time(&mut self, b: &mut Builder, key: &str) -> Result<Name> {
        if let Some(name) = &self.time_source {
            return Ok(name.clone());
        }
        let name = b.claim("time".into(), key)?;
        b.waveform(
            &name,
            &Waveform::Ramp {
                time: 0.0,
                slope: 1.0,
                final_value: None,
            },
        )?;
        self.time_source = Some(name.clone());
        Ok(name)
    }
}

/// The sum of `ports` for input `to`: the first port itself, or a chain of two-input sum
/// components `sum_<label>`, `sum_<label>_2` …; returns the port that carries the total.
fn sum_chain(
    b: &mut Builder,
    label: &str,
    to: &(String, String),
    ports: &[(String, String)],
) -> Result<(String, String)> {
    let mut acc = ports[0].clone();
    for (j, next) in ports[1..].iter().enumerate() {
        let name = if j == 0 {
            format!("sum_{label}")
        } else {
            format!("sum_{label}_{}", j + 1)
        };
        let name = b.claim(name, &format!("input {}.{}", to.0, to.1))?;
        b.sum(&name)?;
        b.connect(acc, (name.clone(), "a".into()));
        b.connect(next.clone(), (name.clone(), "b".into()));
        acc = (name, "y".into());
    }
    Ok(acc)
}

/// One source of an input, before it is a port.
enum Feed {
    /// `<component>.<output>`.
    Port(String, String),
    /// `disturbance[i]`.
    Disturbance(usize, Waveform),
    /// A controller's `inputs` entry: (its key, the signal).
    Signal(String, String),
}

/// The port a signal name denotes: `ref.<name>`, `plant.<output>`, `plant.<input>` (what
/// drives it), `<controller>.<output>`.
fn signal_port(
    signal: &str,
    key: &str,
    refs: &Refs,
    mds: &BTreeMap<String, ModelDescription>,
    drivers: &BTreeMap<String, (String, String)>,
) -> Result<(String, String)> {
    let Some((comp, var)) = signal.split_once('.') else {
        fail!(
            Invalid,
            "{key} = \"{signal}\": no such signal (use time, ref.<name>, plant.<output>, \
             plant.<input> or <controller>.<output>)"
        );
    };
    if comp == "ref" {
        let name = refs.get(var).ok_or_else(|| {
            ExportError::Invalid(format!(
                "{key} = \"{signal}\": no [[reference]] is named '{var}'"
            ))
        })?;
        return Ok((name.clone(), "y".into()));
    }
    let md = mds.get(comp).ok_or_else(|| {
        ExportError::Invalid(format!(
            "{key} = \"{signal}\": no component '{comp}' (ref, plant or a [[controller]])"
        ))
    })?;
    if real_variable(md, var, Causality::Output).is_ok() {
        return Ok((comp.to_string(), var.to_string()));
    }
    if comp == PLANT && real_variable(md, var, Causality::Input).is_ok() {
        return drivers.get(var).cloned().ok_or_else(|| {
            ExportError::Invalid(format!(
                "{key} = \"{signal}\": nothing drives the plant input '{var}'"
            ))
        });
    }
    real_variable(md, var, Causality::Output).at(|| format!("{key} = \"{signal}\""))?;
    unreachable!("real_variable failed above")
}

/// A component before its connectors are known.
struct Pending {
    name: String,
    source: String,
    md: ModelDescription,
    parameters: Vec<(String, ParameterValue)>,
    step_size_hint: Option<f64>,
}

struct Builder {
    dirs: Vec<PathBuf>,
    /// The component names taken so far (the plant's from the start).
    names: BTreeSet<String>,
    components: Vec<Pending>,
    connections: Vec<Connection>,
    fmus: Vec<(String, PathBuf)>,
}

impl Builder {
    /// Takes component name `name` for `who` (a scenario key), refusing one already taken.
    fn claim(&mut self, name: String, who: &str) -> Result<Name> {
        if self.names.insert(name.clone()) {
            Ok(name)
        } else {
            fail!(
                Invalid,
                "{who}: the exported system already has a component named '{name}' (rename it)"
            )
        }
    }

    /// The archive name of an FMU file, added once: `resources/<file name>`, or
    /// `resources/<stem>_2.fmu` … when two different files share a name.
    fn add_fmu(&mut self, path: &Path) -> String {
        let canonical = path.canonicalize().unwrap_or_else(|_| path.to_path_buf());
        if let Some((name, _)) = self
            .fmus
            .iter()
            .find(|(_, p)| p.canonicalize().unwrap_or_else(|_| p.clone()) == canonical)
        {
            return name.clone();
        }
        let stem = path
            .file_stem()
            .map_or("model".into(), |s| s.to_string_lossy().into_owned());
        let mut name = format!("resources/{stem}.fmu");
        let mut n = 2;
        while self.fmus.iter().any(|(x, _)| *x == name) {
            name = format!("resources/{stem}_{n}.fmu");
            n += 1;
        }
        self.fmus.push((name.clone(), path.to_path_buf()));
        name
    }

    fn source_fmu(&self, file: &str, what: &str) -> Result<PathBuf> {
        find(&self.dirs, file).ok_or_else(|| {
            ExportError::Fmu(format!(
                "{what} need the signal-source FMU '{file}', not found in {}: build it with \
                 `cargo fmu waveform sum`",
                shown(&self.dirs)
            ))
        })
    }

    fn plant_fmu(&self, model: &Path) -> Result<PathBuf> {
        let stem = model
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .ok_or_else(|| {
                ExportError::Invalid(format!("plant.model '{}' names no file", model.display()))
            })?;
        let file = format!("{stem}.fmu");
        let fmu = find(&self.dirs, &file).ok_or_else(|| {
            ExportError::Fmu(format!(
                "plant.model '{}': its plant FMU '{file}' is not in {}: build it with `cargo fmu \
                 {stem}` (plant FMUs exist for the models of plant-fmu's registry)",
                model.display(),
                shown(&self.dirs)
            ))
        })?;
        check_model_files(&fmu, model, &stem)?;
        Ok(fmu)
    }

    fn waveform(&mut self, name: &str, w: &Waveform) -> Result<()> {
        let fmu = self.source_fmu("waveform.fmu", "references and disturbances")?;
        let md = describe(&fmu)?;
        let parameters = waveform_parameters(w)
            .into_iter()
            .map(|(p, v)| Ok((p.to_string(), typed(&md, p, v)?)))
            .collect::<Result<Vec<_>>>()
            .at(|| format!("'{}' does not fit this export", fmu.display()))?;
        let source = self.add_fmu(&fmu);
        self.components.push(Pending {
            name: name.into(),
            source,
            md,
            parameters,
            step_size_hint: None,
        });
        Ok(())
    }

    fn sum(&mut self, name: &str) -> Result<()> {
        let fmu = self.source_fmu("sum.fmu", "disturbances on a driven plant input")?;
        let md = describe(&fmu)?;
        for v in ["a", "b"] {
            real_variable(&md, v, Causality::Input).at(|| format!("'{}'", fmu.display()))?;
        }
        let source = self.add_fmu(&fmu);
        self.components.push(Pending {
            name: name.into(),
            source,
            md,
            parameters: Vec::new(),
            step_size_hint: None,
        });
        Ok(())
    }

    fn connect(&mut self, start: (String, String), end: (String, String)) {
        self.connections.push(Connection {
            start,
            end,
            transform: None,
        });
    }

    fn finish(self, scenario: &Scenario) -> Exported {
        let connected: BTreeSet<(&str, &str)> = self
            .connections
            .iter()
            .map(|c| (c.end.0.as_str(), c.end.1.as_str()))
            .collect();
        let components = self
            .components
            .into_iter()
            .map(|p| {
                let bound: BTreeSet<&str> = p.parameters.iter().map(|(n, _)| n.as_str()).collect();
                let connectors =
                    p.md.variables
                        .iter()
                        .filter_map(|v| {
                            let kind = match v.causality {
                                Causality::Output => ConnectorKind::Output,
                                Causality::Input
                                    if connected.contains(&(p.name.as_str(), v.name.as_str())) =>
                                {
                                    ConnectorKind::Input
                                }
                                Causality::Parameter if bound.contains(v.name.as_str()) => {
                                    ConnectorKind::Parameter
                                }
                                _ => return None,
                            };
                            let ty = match &v.kind {
                                VariableType::Real { unit, .. } => {
                                    ConnectorType::Real { unit: unit.clone() }
                                }
                                VariableType::Integer { .. } => ConnectorType::Integer,
                                VariableType::Boolean { .. } => ConnectorType::Boolean,
                                _ => return None,
                            };
                            Some(Connector {
                                name: v.name.clone(),
                                kind,
                                ty,
                            })
                        })
                        .collect();
                Component {
                    name: p.name,
                    source: PathBuf::from(p.source),
                    connectors,
                    parameters: p.parameters,
                    step_size_hint: p.step_size_hint,
                    hosting: None,
                }
            })
            .collect();
        Exported {
            system: SystemFile {
                name: scenario.name.clone(),
                system: scenario.name.clone(),
                components,
                connections: self.connections,
                experiment: Experiment {
                    start: scenario.run.start_time,
                    stop: Some(scenario.run.stop_time),
                    base_step: Some(scenario.run.step),
                },
            },
            fmus: self.fmus,
        }
    }
}

/// The waveform FMU's parameters for a scenario waveform (controller-fmu/README.md).
fn waveform_parameters(w: &Waveform) -> Vec<(&'static str, ParameterValue)> {
    use ParameterValue::{Bool, Integer, Real};
    match *w {
        Waveform::Constant { value } => vec![("kind", Integer(0)), ("value", Real(value))],
        Waveform::Step {
            time,
            initial,
            final_value,
        } => vec![
            ("kind", Integer(1)),
            ("time", Real(time)),
            ("initial", Real(initial)),
            ("final", Real(final_value)),
        ],
        Waveform::Pulse {
            time,
            duration,
            amplitude,
        } => vec![
            ("kind", Integer(2)),
            ("time", Real(time)),
            ("duration", Real(duration)),
            ("amplitude", Real(amplitude)),
        ],
        Waveform::Sine {
            time,
            amplitude,
            frequency,
            phase,
            offset,
        } => vec![
            ("kind", Integer(3)),
            ("time", Real(time)),
            ("amplitude", Real(amplitude)),
            ("frequency", Real(frequency)),
            ("phase", Real(phase)),
            ("offset", Real(offset)),
        ],
        Waveform::Ramp {
            time,
            slope,
            final_value,
        } => {
            let mut p = vec![
                ("kind", Integer(4)),
                ("time", Real(time)),
                ("slope", Real(slope)),
                ("limited", Bool(final_value.is_some())),
            ];
            if let Some(f) = final_value {
                p.push(("final", Real(f)));
            }
            p
        }
    }
}

/// The plant section as plant-FMU parameters; keys without a plant-FMU parameter are errors.
fn plant_parameters(
    plant: &PlantSection,
    md: &ModelDescription,
) -> Result<Vec<(String, ParameterValue)>> {
    if !plant.point_mass.is_empty() {
        fail!(
            Unsupported,
            "plant.point_mass[0] (body '{}'): the plant FMU has no parameter for a point mass, so \
             this scenario cannot be exported; add the mass to the MJCF model instead",
            plant.point_mass[0].body
        );
    }
    // (parameter, value, scenario key), later entries replacing earlier ones.
    let mut out: Vec<(String, ParameterValue, String)> = Vec::new();
    let mut set = |name: String, value: ParameterValue, key: String| {
        out.retain(|(n, _, _)| *n != name);
        out.push((name, value, key));
    };
    for (body, f) in &plant.mass_scale {
        set(
            format!("mass_scale.{body}"),
            ParameterValue::Real(*f),
            format!("plant.mass_scale.{body}"),
        );
    }
    for (actuator, f) in &plant.gain_scale {
        set(
            format!("gain_scale.{actuator}"),
            ParameterValue::Real(*f),
            format!("plant.gain_scale.{actuator}"),
        );
    }
    let inputs: Vec<String> = md
        .with_causality(Causality::Input)
        .map(|v| v.name.clone())
        .collect();
    // "*" first (it sorts first), so a named input's delay overrides it, as in the engine.
    for (input, steps) in &plant.input_delay {
        let value = ParameterValue::Integer(*steps as i64);
        let key = format!("plant.input_delay.{input}");
        if input == "*" {
            for i in &inputs {
                set(format!("input_delay.{i}"), value, key.clone());
            }
        } else {
            set(format!("input_delay.{input}"), value, key);
        }
    }
    for (joint, q) in &plant.initial_position {
        set(
            format!("initial_position.{joint}"),
            ParameterValue::Real(*q),
            format!("plant.initial_position.{joint}"),
        );
    }
    for (joint, v) in &plant.initial_velocity {
        set(
            format!("initial_velocity.{joint}"),
            ParameterValue::Real(*v),
            format!("plant.initial_velocity.{joint}"),
        );
    }
    let mut loaded = BTreeSet::new();
    for (i, load) in plant.load.iter().enumerate() {
        let key = format!("plant.load[{i}]");
        match load {
            Load::JointStep { joint, time, value } => {
                if !loaded.insert(joint.clone()) {
                    fail!(
                        Unsupported,
                        "{key}: a second joint_step load on joint '{joint}'; the plant FMU has one \
                         step load per joint (load.{joint}, load_time.{joint}): merge them"
                    );
                }
                set(
                    format!("load.{joint}"),
                    ParameterValue::Real(*value),
                    key.clone(),
                );
                set(
                    format!("load_time.{joint}"),
                    ParameterValue::Real(*time),
                    key,
                );
            }
            other => {
                let kind = match other {
                    Load::JointImpulse { .. } => "joint_impulse",
                    Load::BodyStep { .. } => "body_step",
                    _ => "body_impulse",
                };
                fail!(
                    Unsupported,
                    "{key} (kind = \"{kind}\"): the plant FMU has no parameter for this load, so \
                     this scenario cannot be exported; only joint_step loads are (load.<joint>, \
                     load_time.<joint>)"
                );
            }
        }
    }
    out.into_iter()
        .map(|(name, value, key)| {
            let v = typed(md, &name, value).at(|| key.clone())?;
            Ok((name, v))
        })
        .collect()
}

/// A scenario value as the type the FMU declares for parameter `name`.
fn typed(md: &ModelDescription, name: &str, value: ParameterValue) -> Result<ParameterValue> {
    let var = md.parameter(name)?;
    Ok(match (&var.kind, value) {
        (VariableType::Real { .. }, ParameterValue::Real(x)) => ParameterValue::Real(x),
        (VariableType::Real { .. }, ParameterValue::Integer(i)) => ParameterValue::Real(i as f64),
        (VariableType::Integer { .. }, ParameterValue::Integer(i)) => {
            i32::try_from(i).map_err(|_| {
                ExportError::Invalid(format!("{i} does not fit a 32-bit FMI Integer"))
            })?;
            ParameterValue::Integer(i)
        }
        (VariableType::Boolean { .. }, ParameterValue::Bool(b)) => ParameterValue::Bool(b),
        (kind, v) => {
            let want = match kind {
                VariableType::Real { .. } => "a Real: write a number such as 1.5",
                VariableType::Integer { .. } => "an Integer: write a whole number such as 4",
                VariableType::Boolean { .. } => "a Boolean: write true or false",
                _ => "neither Real, Integer nor Boolean, not settable from a scenario",
            };
            fail!(Invalid, "{v} does not fit '{name}', which is {want}")
        }
    })
}

/// Checks that `name` is a Real variable of that causality.
fn real_variable(md: &ModelDescription, name: &str, causality: Causality) -> Result<()> {
    if md
        .variable(name)
        .is_some_and(|v| v.causality == causality && v.is_real())
    {
        return Ok(());
    }
    fail!(
        Invalid,
        "'{}' has no Real {} '{name}' (its {0} variables: {})",
        md.model_identifier,
        fmi2_abi::XmlName::xml(causality),
        md.with_causality(causality)
            .map(|v| v.name.as_str())
            .collect::<Vec<_>>()
            .join(", ")
    )
}

/// Reads the `modelDescription.xml` of an FMU file.
pub fn describe(fmu: &Path) -> Result<ModelDescription> {
    let description = |message: String| ExportError::Description {
        path: fmu.to_path_buf(),
        message,
    };
    let xml = read_entry(fmu, "modelDescription.xml")?
        .ok_or_else(|| description("it has no modelDescription.xml".into()))?;
    let xml = String::from_utf8(xml)
        .map_err(|_| description("modelDescription.xml is not UTF-8".into()))?;
    ModelDescription::parse(&xml).map_err(|e| description(e.to_string()))
}

/// One entry of a zip file, `None` if absent.
fn read_entry(zip_path: &Path, name: &str) -> Result<Option<Vec<u8>>> {
    let mut archive = open_zip(zip_path)?;
    let mut entry = match archive.by_name(name) {
        Ok(e) => e,
        Err(ZipError::FileNotFound) => return Ok(None),
        Err(source) => {
            return Err(ExportError::NotZip {
                path: zip_path.to_path_buf(),
                source,
            });
        }
    };
    let mut bytes = Vec::new();
    entry
        .read_to_end(&mut bytes)
        .map_err(|source| ExportError::Read {
            path: zip_path.to_path_buf(),
            source,
        })
        .at(|| format!("entry {name}"))?;
    Ok(Some(bytes))
}

/// Opens an FMU (or any zip) file.
fn open_zip(path: &Path) -> Result<zip::ZipArchive<std::fs::File>> {
    let file = std::fs::File::open(path).map_err(|source| ExportError::Read {
        path: path.to_path_buf(),
        source,
    })?;
    zip::ZipArchive::new(file).map_err(|source| ExportError::NotZip {
        path: path.to_path_buf(),
        source,
    })
}

/// Refuses a plant FMU whose model files differ from the scenario's (a stale build, or a
/// scenario model edited since).
fn check_model_files(fmu: &Path, model: &Path, stem: &str) -> Result<()> {
    let archive = open_zip(fmu)?;
    let dir = model.parent().unwrap_or(Path::new("."));
    let main = model
        .file_name()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let carried: Vec<String> = archive
        .file_names()
        .filter_map(|n| n.strip_prefix("resources/"))
        .filter(|n| !n.is_empty() && !n.contains('/'))
        .map(str::to_string)
        .collect();
    if !carried.contains(&main) {
        fail!(
            Fmu,
            "'{}' is not the plant FMU of plant.model '{}' (it carries no resources/{main})",
            fmu.display(),
            model.display()
        );
    }
    for name in carried {
        let here = dir.join(&name);
        if !here.is_file() {
            continue;
        }
        let ours = std::fs::read(&here).map_err(|source| ExportError::Read {
            path: here.clone(),
            source,
        })?;
        let theirs = read_entry(fmu, &format!("resources/{name}"))?.unwrap_or_default();
        if ours != theirs {
            fail!(
                Fmu,
                "'{}' was built from another {name} than '{}': rebuild it with `cargo fmu {stem}`",
                fmu.display(),
                here.display()
            );
        }
    }
    Ok(())
}

/// Where FMUs are looked for, in order, without duplicates.
fn search_dirs(scenario: &Scenario, model: &Path) -> Vec<PathBuf> {
    let mut dirs = Vec::new();
    if let Some(t) = std::env::var_os("CARGO_TARGET_DIR") {
        dirs.push(PathBuf::from(t).join("fmu"));
    }
    for c in &scenario.controllers {
        if let Some(p) = c.fmu.parent() {
            dirs.push(p.to_path_buf());
        }
    }
    let model = absolute(model);
    for a in model.ancestors().skip(1) {
        dirs.push(a.join("target").join("fmu"));
    }
    dirs.push(
        Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../..")
            .join("target")
            .join("fmu"),
    );
    let mut seen = BTreeSet::new();
    dirs.into_iter()
        .filter(|d| seen.insert(normalize(&absolute(d))))
        .collect()
}

fn find(dirs: &[PathBuf], file: &str) -> Option<PathBuf> {
    dirs.iter().map(|d| d.join(file)).find(|p| p.is_file())
}

fn absolute(p: &Path) -> PathBuf {
    if p.is_absolute() {
        p.to_path_buf()
    } else {
        std::env::current_dir()
            .map(|d| d.join(p))
            .unwrap_or_else(|_| p.to_path_buf())
    }
}

/// Removes `.` and resolves `..` lexically (for de-duplication and messages).
fn normalize(p: &Path) -> PathBuf {
    let mut out = PathBuf::new();
    for c in p.components() {
        match c {
            std::path::Component::CurDir => {}
            std::path::Component::ParentDir => {
                out.pop();
            }
            c => out.push(c),
        }
    }
    out
}

fn shown(dirs: &[PathBuf]) -> String {
    let dirs: Vec<String> = dirs
        .iter()
        .filter(|d| d.is_dir())
        .map(|d| normalize(&absolute(d)).display().to_string())
        .collect();
    if dirs.is_empty() {
        "any FMU folder (no target/fmu found)".into()
    } else {
        dirs.join(", ")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn waveform_parameters_follow_the_fmu_names() {
        let p = waveform_parameters(&Waveform::Ramp {
            time: 1.0,
            slope: 2.0,
            final_value: Some(3.0),
        });
        assert_eq!(
            p,
            [
                ("kind", ParameterValue::Integer(4)),
                ("time", ParameterValue::Real(1.0)),
                ("slope", ParameterValue::Real(2.0)),
                ("limited", ParameterValue::Bool(true)),
                ("final", ParameterValue::Real(3.0)),
            ]
        );
    }

    #[test]
    fn normalize_resolves_dots() {
        assert_eq!(
            normalize(Path::new("/a/b/../c/./d")),
            PathBuf::from("/a/c/d")
        );
    }
}

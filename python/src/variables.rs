//! `Variable` records: what `System.variables(component)` and `cosim.read_model_description`
//! list. An FMU's come from its `modelDescription.xml` (`cosim_ssp::export::describe`, which
//! reads the archive without loading the binary); a native plant's and a source's are the
//! ports the wiring sees (`cosim_core`'s interfaces), without start values.

use std::path::{Path, PathBuf};

use cosim_core::system::model::ComponentKind;
use cosim_core::system::wiring::{Interface, PortKind, PortType, source_interface};
use fmi_import::ModelDescription;
use fmi_import::model_description::VariableType;
use fmi2_abi::XmlName as _;
use pyo3::prelude::*;

use crate::errors::{Error, Kind, guard};

/// One variable of a component: its name, causality (`parameter`, `input`, `output`, `local`,
/// …), type (`Real`, `Integer`, `Boolean`, `String`, `Enumeration`), unit ("" when none),
/// start value (`None` when none is declared) and description.
#[pyclass(module = "cosim._native", frozen, get_all)]
#[derive(Debug)]
pub struct Variable {
    name: String,
    causality: String,
    #[pyo3(name = "type")]
    type_: String,
    unit: String,
    start: Option<Py<PyAny>>,
    description: String,
}

#[pymethods]
impl Variable {
    fn __repr__(&self) -> String {
        format!(
            "Variable(name={:?}, causality={:?}, type={:?}, unit={:?})",
            self.name, self.causality, self.type_, self.unit
        )
    }
}

/// The variables of a model description, in its order.
fn of_description(py: Python<'_>, md: &ModelDescription) -> PyResult<Vec<Variable>> {
    md.variables
        .iter()
        .map(|v| {
            let (ty, start): (&str, Option<Bound<'_, PyAny>>) = match &v.kind {
                VariableType::Real { start, .. } => (
                    "Real",
                    start
                        .map(|s| s.into_pyobject(py))
                        .transpose()?
                        .map(Bound::into_any),
                ),
                VariableType::Integer { start } => (
                    "Integer",
                    start
                        .map(|s| s.into_pyobject(py))
                        .transpose()?
                        .map(Bound::into_any),
                ),
                VariableType::Boolean { start } => (
                    "Boolean",
                    start
                        .map(|s| s.into_pyobject(py).map(|b| b.to_owned().into_any()))
                        .transpose()?,
                ),
                VariableType::String { start } => (
                    "String",
                    start
                        .as_ref()
                        .map(|s| s.into_pyobject(py))
                        .transpose()?
                        .map(Bound::into_any),
                ),
                VariableType::Enumeration => ("Enumeration", None),
            };
            Ok(Variable {
                name: v.name.clone(),
                causality: v.causality.xml().to_string(),
                type_: ty.to_string(),
                unit: v.unit().to_string(),
                start: start.map(Bound::unbind),
                description: v.description.clone(),
            })
        })
        .collect()
}

/// The ports of an interface as variables.
fn of_interface(iface: &Interface) -> Vec<Variable> {
    iface
        .ports
        .iter()
        .map(|p| Variable {
            name: p.name.clone(),
            causality: match p.kind {
                PortKind::Input => "input",
                PortKind::Output => "output",
            }
            .to_string(),
            type_: match p.ty {
                PortType::Real => "Real",
                PortType::Integer => "Integer",
                PortType::Boolean => "Boolean",
            }
            .to_string(),
            unit: p.unit.clone(),
            start: None,
            description: p.description.clone(),
        })
        .collect()
}

fn described(path: &Path) -> Result<ModelDescription, Error> {
    cosim_ssp::export::describe(path).map_err(|e| Error::new(Kind::Fmu, format!("{e:#}")))
}

/// The variables of a component of a system with communication step `h`.
pub fn of_component(
    py: Python<'_>,
    kind: &ComponentKind,
    h: f64,
) -> Result<Vec<Variable>, crate::errors::Either> {
    Ok(match kind {
        ComponentKind::Fmu { path, .. } => of_description(py, &described(path)?)?,
        ComponentKind::NativePlant(section) => {
            let plant = py
                .detach(|| {
                    mujoco_plant::Plant::builder(&section.model)
                        .comm_step(h)
                        .build()
                })
                .map_err(|e| {
                    Error::new(
                        Kind::Plant,
                        format!("plant '{}': {e}", section.model.display()),
                    )
                })?;
            of_interface(&cosim_core::engine::plant_interface(&plant))
        }
        ComponentKind::Source(_) => source_interface(kind)
            .map(|i| of_interface(&i))
            .unwrap_or_default(),
    })
}

/// The variables an FMU file declares (its `modelDescription.xml`), in its order.
#[pyfunction]
pub fn read_model_description(py: Python<'_>, path: PathBuf) -> PyResult<Vec<Variable>> {
    let md = guard(py, || described(&path))?;
    of_description(py, &md)
}

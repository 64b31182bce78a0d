//! Signal metadata: names, units and descriptions read from the model file itself.
//!
//! Inputs are the model's actuators and outputs its sensors, both in file order, so the MJCF is
//! the single source of truth for what a plant exposes. Units and descriptions live in the
//! model's `<custom>` section as `<text name="unit:NAME" data="m"/>` and
//! `<text name="desc:NAME" data="..."/>`: a unit is mandatory (a co-simulation that mixes up
//! metres and millimetres should fail at load, not in a plot), a description is optional.
//! Numeric entries named `plant:...` carry plant defaults such as `plant:comm_step`.

use std::collections::HashMap;
use std::path::Path;

use mujoco_rs::prelude::{MjModel, MjtObjBase};

use crate::error::PlantError;

/// Name, unit and meaning of one plant input or output.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SignalInfo {
    /// The name used by [`Plant::input_index`](crate::Plant::input_index) and friends.
    pub name: String,
    /// Unit as written in the model (`m`, `rad`, `V`, `1` for dimensionless).
    pub unit: String,
    /// One line saying what the signal is; empty when the model gives none.
    pub description: String,
}

/// The `<custom>` entries of a model, by name.
#[derive(Debug, Default)]
pub(crate) struct Custom {
    texts: HashMap<String, String>,
    numerics: HashMap<String, Vec<f64>>,
}

impl Custom {
    pub(crate) fn read(model: &MjModel) -> Self {
        let mut custom = Self::default();
        let text_data = model.text_data();
        for (i, (&adr, &size)) in model.text_adr().iter().zip(model.text_size()).enumerate() {
            let Some(name) = model.id_to_name(MjtObjBase::mjOBJ_TEXT, i) else {
                continue;
            };
            let (start, len) = (adr.max(0) as usize, size.max(0) as usize);
            let bytes: Vec<u8> = text_data
                .get(start..start + len)
                .unwrap_or(&[])
                .iter()
                .map(|&c| c as u8)
                .take_while(|&b| b != 0)
                .collect();
            custom.texts.insert(
                name.to_owned(),
                String::from_utf8_lossy(&bytes).into_owned(),
            );
        }
        let numeric_data = model.numeric_data();
        for (i, (&adr, &size)) in model
            .numeric_adr()
            .iter()
            .zip(model.numeric_size())
            .enumerate()
        {
            let Some(name) = model.id_to_name(MjtObjBase::mjOBJ_NUMERIC, i) else {
                continue;
            };
            let (start, len) = (adr.max(0) as usize, size.max(0) as usize);
            let values = numeric_data.get(start..start + len).unwrap_or(&[]).to_vec();
            custom.numerics.insert(name.to_owned(), values);
        }
        custom
    }

    pub(crate) fn text(&self, key: &str) -> Option<&str> {
        self.texts.get(key).map(String::as_str)
    }

    pub(crate) fn numeric(&self, key: &str) -> Option<f64> {
        self.numerics.get(key).and_then(|v| v.first().copied())
    }

    fn signal(&self, path: &Path, name: &str) -> Result<SignalInfo, PlantError> {
        let unit = self
            .text(&format!("unit:{name}"))
            .ok_or_else(|| PlantError::MissingUnit {
                path: path.to_owned(),
                signal: name.to_owned(),
            })?;
        Ok(SignalInfo {
            name: name.to_owned(),
            unit: unit.to_owned(),
            description: self.text(&format!("desc:{name}")).unwrap_or("").to_owned(),
        })
    }
}

/// The inputs: one per actuator, in model order.
pub(crate) fn inputs(
    model: &MjModel,
    custom: &Custom,
    path: &Path,
) -> Result<Vec<SignalInfo>, PlantError> {
    (0..model.ffi().nu as usize)
        .map(|i| {
            let name = model
                .id_to_name(MjtObjBase::mjOBJ_ACTUATOR, i)
                .filter(|n| !n.is_empty())
                .ok_or(PlantError::UnnamedSignal {
                    path: path.to_owned(),
                    kind: "actuator",
                    index: i,
                })?;
            custom.signal(path, name)
        })
        .collect()
}

/// The outputs and, for each, its address in `sensordata`. A sensor of dimension n > 1 gives n
/// outputs `name[0]` .. `name[n-1]` sharing the sensor's unit.
pub(crate) fn outputs(
    model: &MjModel,
    custom: &Custom,
    path: &Path,
) -> Result<(Vec<SignalInfo>, Vec<usize>), PlantError> {
    let mut infos = Vec::new();
    let mut addresses = Vec::new();
    for (i, (&adr, &dim)) in model
        .sensor_adr()
        .iter()
        .zip(model.sensor_dim())
        .enumerate()
    {
        let name = model
            .id_to_name(MjtObjBase::mjOBJ_SENSOR, i)
            .filter(|n| !n.is_empty())
            .ok_or(PlantError::UnnamedSignal {
                path: path.to_owned(),
                kind: "sensor",
                index: i,
            })?;
        let info = custom.signal(path, name)?;
        let (adr, dim) = (adr.max(0) as usize, dim.max(0) as usize);
        if dim == 1 {
            infos.push(info);
            addresses.push(adr);
        } else {
            for k in 0..dim {
                infos.push(SignalInfo {
                    name: format!("{name}[{k}]"),
                    ..info.clone()
                });
                addresses.push(adr + k);
            }
        }
    }
    Ok((infos, addresses))
}

/// Looks `name` up in `signals`.
pub(crate) fn index_of(signals: &[SignalInfo], name: &str) -> Option<usize> {
    signals.iter().position(|s| s.name == name)
}

/// All names of `signals`, for error messages.
pub(crate) fn names(signals: &[SignalInfo]) -> Vec<String> {
    signals.iter().map(|s| s.name.clone()).collect()
}

//! The variable tables: the committed reference is current, inputs and outputs are the native
//! plant's, parameters follow the naming scheme of `layout.rs`, and every default is neutral.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use crate::common;

use common::*;
use fmi2_export::variables::{Causality, Kind, Variability};
use plant_fmu::fmi2::*;
use plant_fmu::registry;

#[test]
fn variables_md_is_current() {
    let refs: Vec<_> = registry::PLANTS
        .iter()
        .map(|s| info(s.model_identifier))
        .collect();
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/VARIABLES.md");
    if let Err(e) =
        fmi2_export::reference::check_committed(path.as_ref(), registry::DOCUMENT, &refs)
    {
        panic!("{e}");
    }
}

/// What a variable should be: name, kind, causality, unit, start.
type Expected = (String, Kind, Causality, Option<String>, Option<f64>);

/// The table `layout.rs` documents, built from the native plant's own listings.
fn expected(id: &str) -> Vec<Expected> {
    let plant = native(id, |b| b);
    let mut want: Vec<Expected> = Vec::new();
    for s in plant.inputs() {
        let unit = Some(s.unit.clone());
        want.push((
            s.name.clone(),
            Kind::Real,
            Causality::Input,
            unit,
            Some(0.0),
        ));
    }
    for s in plant.outputs() {
        let unit = Some(s.unit.clone());
        want.push((s.name.clone(), Kind::Real, Causality::Output, unit, None));
    }
    let param = |name: String, kind, unit: Option<&str>, start| {
        (
            name,
            kind,
            Causality::Parameter,
            unit.map(str::to_owned),
            Some(start),
        )
    };
    for body in plant.body_names() {
        want.push(param(
            format!("mass_scale.{body}"),
            Kind::Real,
            Some("1"),
            1.0,
        ));
    }
    for s in plant.inputs() {
        let name = format!("gain_scale.{}", s.name);
        want.push(param(name, Kind::Real, Some("1"), 1.0));
    }
    for s in plant.inputs() {
        want.push(param(
            format!("input_delay.{}", s.name),
            Kind::Integer,
            None,
            0.0,
        ));
    }
    let joints = plant.scalar_joints();
    assert!(!joints.is_empty(), "{id}: no hinge or slide joints");
    for j in &joints {
        // The model's initial position is where the native plant starts.
        let q0 = plant.joint_position(&j.name).unwrap();
        assert_eq!(
            q0.to_bits(),
            j.initial_position.to_bits(),
            "{id}: {}",
            j.name
        );
        let unit = if j.slide { "m" } else { "rad" };
        let name = format!("initial_position.{}", j.name);
        want.push(param(name, Kind::Real, Some(unit), q0));
    }
    for j in &joints {
        let unit = if j.slide { "m/s" } else { "rad/s" };
        let name = format!("initial_velocity.{}", j.name);
        want.push(param(name, Kind::Real, Some(unit), 0.0));
    }
    for j in &joints {
        let unit = if j.slide { "N" } else { "N*m" };
        let name = format!("friction.{}", j.name);
        want.push(param(name, Kind::Real, Some(unit), j.friction));
    }
    for j in &joints {
        let unit = if j.slide { "N" } else { "N*m" };
        want.push(param(
            format!("load.{}", j.name),
            Kind::Real,
            Some(unit),
            0.0,
        ));
    }
    for j in &joints {
        let name = format!("load_time.{}", j.name);
        want.push(param(name, Kind::Real, Some("s"), 0.0));
    }
    assert!(plant.has_gravity(), "{id}");
    want.push(param("gravity".into(), Kind::Boolean, None, 1.0));
    want
}

#[test]
fn the_tables_follow_the_native_plants_and_the_naming_scheme() {
    for id in IDS {
        let info = info(id);
        let want = expected(id);
        let got: Vec<Expected> = info
            .variables
            .iter()
            .map(|v| {
                (
                    v.name.to_string(),
                    v.kind,
                    v.causality,
                    v.unit.as_deref().map(str::to_owned),
                    v.start,
                )
            })
            .collect();
        assert_eq!(got.len(), want.len(), "{id}: number of variables");
        for (k, (g, w)) in got.iter().zip(&want).enumerate() {
            assert_eq!(g, w, "{id}: variable {k}");
        }
        for (k, v) in info.variables.iter().enumerate() {
            assert_eq!(v.vr as usize, k, "{id}: `{}` value reference", v.name);
            let variability = match v.causality {
                Causality::Parameter => Variability::Fixed,
                _ => Variability::Continuous,
            };
            assert_eq!(v.variability, variability, "{id}: `{}`", v.name);
            if let Some(start) = v.start {
                assert_eq!(v.check(start), Ok(()), "{id}: `{}` start", v.name);
            }
        }
        // The documented outputs are described, as the model file describes them.
        let plant = native(id, |b| b);
        for (v, s) in info.outputs().zip(plant.outputs()) {
            assert_eq!(v.description, s.description, "{id}: `{}`", v.name);
        }
    }
}

#[test]
fn explicitly_set_start_values_change_nothing() {
    // Every parameter set (through the C API) to its declared start value: still the nominal
    // plant, bit for bit.
    for id in IDS {
        let fmu = Fmu::new(id);
        for v in fmu.info.variables.iter() {
            if v.causality == Causality::Parameter {
                let start = v.start.unwrap();
                assert_eq!(fmu.set(&v.name, start), FMI2_OK, "{id}: `{}`", v.name);
            }
        }
        fmu.init();
        let mut plant = native(id, |b| b);
        assert_bits(
            &fmu.outputs(),
            plant.output_values(),
            &format!("{id}: initial"),
        );
        let mut inputs = Inputs::new(id, 5);
        for k in 0..20 {
            let u = inputs.next();
            assert_eq!(fmu.set_inputs(&u), FMI2_OK);
            for (i, &x) in u.iter().enumerate() {
                plant.set_input(i, x);
            }
            fmu.step_ok(plant.comm_step());
            plant.step().unwrap();
            assert_bits(
                &fmu.outputs(),
                plant.output_values(),
                &format!("{id}: step {k}"),
            );
        }
    }
}

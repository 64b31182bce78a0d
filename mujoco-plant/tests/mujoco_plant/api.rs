//! Contract of the plant API: end-of-step outputs, substeps, error messages.
// Test helpers outside #[test] functions panic on failure by design.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use crate::common;

use std::io::Write;

use common::model;
use mujoco_plant::{Plant, PlantError};
use mujoco_rs::prelude::{MjData, MjModel};

/// After `step()` the outputs are the sensors of the *end* state: they equal what raw MuJoCo
/// gives after the same steps followed by `mj_forward`, and differ from the stale `sensordata`
/// a bare `mj_step` leaves (the start-of-last-step state).
#[test]
fn outputs_reflect_end_of_step_state() {
    for comm_step in [0.001, 0.01] {
        let mut crane = Plant::builder(model("crane3d.xml"))
            .comm_step(comm_step)
            .build()
            .unwrap();
        let raw_model = MjModel::from_xml(model("crane3d.xml")).unwrap();
        let mut raw = MjData::new(&raw_model);
        let n = crane.substeps();
        for k in 0..20 {
            let u = [0.8, -0.5, 0.0];
            for (i, &v) in u.iter().enumerate() {
                crane.set_input(i, v);
            }
            raw.ctrl_mut().copy_from_slice(&u);
            crane.step().unwrap();
            for _ in 0..n {
                raw.step();
            }
            let stale = raw.sensordata().to_vec();
            raw.forward();
            assert_eq!(crane.output_values(), raw.sensordata(), "step {k}");
            assert_ne!(crane.output_values(), &stale[..], "step {k}");
            assert_eq!(crane.time(), raw.time());
        }
        assert!((crane.time() - 20.0 * comm_step).abs() < 1e-12);
        assert_eq!(crane.substeps(), (comm_step / 0.001).round() as usize);
    }
}

/// One step of 1 ms from rest with ux = 1: the velocity output is already the end velocity
/// a·u·h/M_eff (> 0), where a start-of-step reading would be exactly 0.
#[test]
fn first_step_velocity_is_not_delayed() {
    let mut crane = Plant::builder(model("crane3d.xml"))
        .comm_step(0.001)
        .build()
        .unwrap();
    crane.set_input(crane.input_index("ux").unwrap(), 1.0);
    crane.step().unwrap();
    let v = crane.output_values()[crane.output_index("xdot").unwrap()];
    // a = 30.7505 N. At the first instant the hanging payload is not yet dragged along: the
    // effective mass is rail+cart+line+payload+armature = 18.816 kg less S²/I = 1.0048 kg
    // (S, I: first and second moment of the pendulum about the pivot). The implicit
    // integration of the drive friction divides by 1 + b h / M_eff.
    let m_eff = 18.816 - 0.5325f64.powi(2) / 0.282194;
    let expected = 30.7505 * 0.001 / m_eff / (1.0 + 100.0 * 0.001 / m_eff);
    assert!(common::rel(v, expected) < 1e-3, "{v} vs {expected}");
}

#[test]
fn bad_path_error_names_the_path() {
    let err = Plant::builder("no/such/dir/crane.xml").build().unwrap_err();
    assert!(matches!(err, PlantError::Load { .. }));
    let msg = err.to_string();
    assert!(msg.contains("no/such/dir/crane.xml"), "{msg}");
}

#[test]
fn unknown_signal_lists_valid_names() {
    let crane = Plant::builder(model("crane3d.xml")).build().unwrap();
    let msg = crane.input_index("u_x").unwrap_err().to_string();
    assert!(msg.contains("u_x") && msg.contains("ux, uy, uz"), "{msg}");
    let msg = crane.output_index("gamma").unwrap_err().to_string();
    assert!(
        msg.contains("gamma") && msg.contains("x, y, l, alpha, beta"),
        "{msg}"
    );
    let msg = crane.joint_position("theta").unwrap_err().to_string();
    assert!(msg.contains("theta") && msg.contains("alpha"), "{msg}");
}

#[test]
fn comm_step_must_be_a_multiple_of_the_timestep() {
    let err = Plant::builder(model("crane3d.xml"))
        .comm_step(0.0105)
        .build()
        .unwrap_err();
    let msg = err.to_string();
    assert!(
        msg.contains("0.0105") && msg.contains("0.001") && msg.contains("crane3d.xml"),
        "{msg}"
    );
}

#[test]
fn bad_input_index_and_nan_input_are_reported_by_step() {
    let mut crane = Plant::builder(model("crane3d.xml")).build().unwrap();
    assert!(matches!(
        crane.try_set_input(7, 0.0),
        Err(PlantError::InputIndex { index: 7, count: 3 })
    ));
    crane.set_input(7, 0.0);
    assert!(matches!(crane.step(), Err(PlantError::InputIndex { .. })));
    crane.set_input(1, f64::NAN);
    let msg = crane.step().unwrap_err().to_string();
    assert!(msg.contains("`uy`") && msg.contains("NaN"), "{msg}");
    crane.set_input(1, 0.0);
    crane.step().unwrap();
}

fn write_model(dir: &tempfile::TempDir, name: &str, xml: &str) -> std::path::PathBuf {
    let path = dir.path().join(name);
    let mut f = std::fs::File::create(&path).unwrap();
    f.write_all(xml.as_bytes()).unwrap();
    path
}

#[test]
fn missing_unit_is_an_error_naming_the_signal_and_the_fix() {
    let dir = tempfile::tempdir().unwrap();
    let path = write_model(
        &dir,
        "nounit.xml",
        r#"<mujoco><worldbody><body><joint name="j" type="hinge"/><geom size="0.1"/></body></worldbody>
           <actuator><motor name="tau" joint="j"/></actuator></mujoco>"#,
    );
    let msg = Plant::builder(&path).build().unwrap_err().to_string();
    assert!(
        msg.contains("`tau`") && msg.contains("unit:tau") && msg.contains("nounit.xml"),
        "{msg}"
    );
}

/// Includes resolve relative to the model file, not the working directory.
#[test]
fn includes_resolve_relative_to_the_model_file() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::create_dir(dir.path().join("sub")).unwrap();
    write_model(
        &dir,
        "sub/body.xml",
        r#"<mujoco><worldbody><body><joint name="j" type="hinge"/><geom size="0.1"/></body></worldbody></mujoco>"#,
    );
    let path = write_model(
        &dir,
        "sub/main.xml",
        r#"<mujoco><include file="body.xml"/><custom><text name="unit:q" data="rad"/></custom>
           <sensor><jointpos name="q" joint="j"/></sensor></mujoco>"#,
    );
    let plant = Plant::builder(&path).build().unwrap();
    assert_eq!(plant.outputs()[0].unit, "rad");
}

/// A blow-up is reported as an error (MuJoCo's own reaction is a silent reset of the state),
/// and the plant stays failed until reset.
#[test]
fn instability_is_an_error() {
    let dir = tempfile::tempdir().unwrap();
    // A 1 kg slider on a 1e9 N/m spring with explicit Euler at 10 ms: |1 - (ωh)²| ≫ 1.
    let path = write_model(
        &dir,
        "unstable.xml",
        r#"<mujoco><option timestep="0.01" integrator="Euler" gravity="0 0 0"/>
           <custom><text name="unit:f" data="N"/><text name="unit:q" data="m"/></custom>
           <worldbody><body><joint name="j" type="slide" stiffness="1e9"/>
           <inertial pos="0 0 0" mass="1" diaginertia="1 1 1"/></body></worldbody>
           <actuator><motor name="f" joint="j"/></actuator>
           <sensor><jointpos name="q" joint="j"/></sensor></mujoco>"#,
    );
    let mut plant = Plant::builder(&path).build().unwrap();
    plant.set_input(0, 1.0);
    let mut failure = None;
    for _ in 0..1000 {
        if let Err(e) = plant.step() {
            failure = Some(e);
            break;
        }
    }
    let err = failure.expect("the blow-up is detected");
    let msg = err.to_string();
    assert!(
        msg.contains("unstable.xml") && msg.contains("mjWARN_BADQACC")
            || msg.contains("not finite"),
        "{msg}"
    );
    assert!(plant.step().is_err(), "stays failed");
    plant.reset();
    plant.set_input(0, 0.0);
    plant.step().unwrap();
}

#[test]
fn plant_is_send() {
    fn assert_send<T: Send>() {}
    assert_send::<Plant>();
}

//! What a master runs into: communication steps that do not fit the model timestep, unstable
//! simulations, the forms of `fmuResourceLocation`, missing resources and foreign GUIDs.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use crate::common;

use common::*;
use fmi2_export::resources::file_uri;
use plant_fmu::fmi2::*;

#[test]
fn a_step_that_is_not_a_whole_number_of_timesteps_is_an_error_naming_both() {
    for (id, h) in [
        ("crane3d", 0.0015),
        ("neuroarm", 0.0015),
        ("crane3d", 0.0005),
    ] {
        let fmu = Fmu::new(id);
        fmu.init();
        let st = fmu.step(h);
        assert_eq!(st, FMI2_ERROR, "{id}: h = {h}");
        let errors = fmu.errors();
        let timestep = native(id, |b| b).timestep();
        assert!(
            errors.iter().any(|m| m.starts_with("fmi2DoStep:")
                && m.contains(&format!("communication step {h} s"))
                && m.contains(&format!("timestep {timestep} s"))),
            "{id}: {errors:?}"
        );
    }
}

/// The `t = …` of a "failed at t = … s" message.
fn failure_time(message: &str) -> f64 {
    let rest = message.split("failed at t = ").nth(1).expect(message);
    rest.split(' ').next().unwrap().parse().expect(message)
}

#[test]
fn an_unstable_step_is_an_error_with_the_reason_and_stays_one() {
    // A rail velocity of 1e6 m/s against the rail's end stops: MuJoCo flags the acceleration
    // (mjWARN_BADQACC) within the first communication step, then resets its state.
    let fmu = Fmu::new("crane3d");
    assert_eq!(fmu.set("initial_velocity.x", 1e6), FMI2_OK);
    fmu.init();
    let before = fmu.outputs();
    assert_eq!(fmu.step(0.01), FMI2_ERROR);
    let errors = fmu.errors();
    assert!(
        errors.iter().any(|m| m.starts_with("fmi2DoStep:")
            && m.contains("crane3d.xml")
            && m.contains("mjWARN_BADQACC")),
        "{errors:?}"
    );
    // No silent reset: the instance is failed, later steps are refused, and the outputs are
    // still those of the last good state rather than of MuJoCo's reset state.
    for _ in 0..2 {
        assert_eq!(fmu.do_step(0.0, 0.01), FMI2_ERROR);
        assert!(
            fmu.errors()
                .iter()
                .any(|m| m.contains("Illegal call sequence"))
        );
    }
    assert_bits(&fmu.outputs(), &before, "outputs after the failed step");

    // A torque of 1e9 N·m in the middle of a run of the torque-driven arm; the model itself
    // (below the FMI state machine) refuses every later step with the same reason.
    let info = info("neuroarm_torque");
    let mut model = info.new.make();
    let mut values = info.start_values();
    model.configure(&mut values).unwrap();
    model.initialize(&values);
    let h = info.default_step;
    for _ in 0..5 {
        model.step(&values, h).unwrap();
    }
    values[0] = 1e9;
    let first = model.step(&values, h).unwrap_err().to_string();
    assert!(
        first.contains("mjWARN_BADQACC") || first.contains("mjWARN_BADQVEL"),
        "{first}"
    );
    // The failure is reported within the sixth step, where it happened, not at the time
    // MuJoCo's reset of the data left behind.
    let t = failure_time(&first);
    assert!(t > 5.0 * h - 1e-12 && t < 6.0 * h + 1e-12, "{first}");
    values[0] = 0.0;
    for _ in 0..3 {
        assert_eq!(model.step(&values, h).unwrap_err().to_string(), first);
    }
}

#[test]
fn every_form_of_a_file_uri_finds_the_resources() {
    // A folder whose name needs percent-encoding (a space and a '%').
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("plant res 100%");
    copy_models(&["crane3d", "neuroarm"], &dir);
    let encoded = file_uri(&dir);
    assert!(
        encoded.contains("%20") && encoded.contains("%25"),
        "{encoded}"
    );
    let path = encoded.strip_prefix("file://").unwrap();
    let mut uris = Vec::new();
    for base in [
        format!("file://{path}"),
        format!("file:{path}"),
        format!("file://localhost{path}"),
    ] {
        uris.push(format!("{base}/"));
        uris.push(base);
    }
    for uri in &uris {
        for id in ["crane3d", "neuroarm"] {
            let fmu = Fmu::open(id, guid(id), uri)
                .unwrap_or_else(|log| panic!("{id} with {uri}: {log:?}"));
            fmu.init();
            fmu.step_ok(info(id).default_step);
            assert!(fmu.log.take().is_empty(), "{id} with {uri}");
        }
    }
}

#[test]
fn missing_resources_give_null_with_a_reason() {
    let id = "crane3d";
    let g = guid(id);
    let tmp = tempfile::tempdir().unwrap();
    let empty = tmp.path().join("empty");
    std::fs::create_dir(&empty).unwrap();
    let broken = tmp.path().join("broken");
    std::fs::create_dir(&broken).unwrap();
    std::fs::write(broken.join("crane3d.xml"), "<mujoco><worldbody>").unwrap();
    let cases: [(Option<String>, &[&str]); 5] = [
        (None, &["needs its resources/ folder"]),
        (
            Some("http://example.com/resources".into()),
            &["is not a file: URI", "needs its resources/ folder"],
        ),
        (
            Some(file_uri(&empty)),
            &["holds none of the model files", "crane3d.xml"],
        ),
        (
            Some(file_uri(&tmp.path().join("does-not-exist"))),
            &["holds none of the model files"],
        ),
        (
            Some(file_uri(&broken)),
            &["cannot load MuJoCo model", "crane3d.xml"],
        ),
    ];
    for (uri, needles) in cases {
        let (c, log, _cb) = instantiate_raw("missing", g, uri.as_deref());
        assert!(c.is_null(), "{uri:?}");
        let messages: Vec<String> = log.take().into_iter().map(|(_, _, m)| m).collect();
        for needle in needles {
            assert!(
                messages
                    .iter()
                    .any(|m| m.starts_with("fmi2Instantiate:") && m.contains(needle)),
                "{uri:?}: no `{needle}` in {messages:?}"
            );
        }
    }
}

#[test]
fn a_wrong_guid_gives_null_naming_what_the_binary_provides() {
    let bogus = "{00000000-0000-0000-0000-000000000000}";
    let (c, log, _cb) = instantiate_raw("wrong", bogus, Some(&models_uri()));
    assert!(c.is_null());
    let messages: Vec<String> = log.take().into_iter().map(|(_, _, m)| m).collect();
    let m = messages
        .iter()
        .find(|m| m.contains("matches no plant"))
        .unwrap_or_else(|| panic!("{messages:?}"));
    assert!(m.contains(bogus), "{m}");
    for id in IDS {
        assert!(
            m.contains(&format!("{} {}", spec(id).file, guid(id))),
            "{id}: {m}"
        );
    }
    // A plant's GUID with another plant's resources.
    let tmp = tempfile::tempdir().unwrap();
    copy_models(&["beam"], tmp.path());
    let err = Fmu::open("crane3d", guid("crane3d"), &file_uri(tmp.path()))
        .err()
        .expect("crane3d's GUID with the beam's resources");
    assert!(
        err.iter()
            .any(|(_, _, m)| m.contains(&format!("beam.xml {}", guid("beam")))),
        "{err:?}"
    );
}

#[test]
fn an_initial_state_mujoco_rejects_fails_initialization_with_the_reason() {
    // A swing rate of 1e12 rad/s: MuJoCo flags the velocity (mjWARN_BADQVEL) as soon as the
    // state is evaluated, and would reset it; it must not pass as the initial state asked for.
    let fmu = Fmu::new("crane3d");
    assert_eq!(fmu.setup(), FMI2_OK);
    assert_eq!(fmu.enter(), FMI2_OK);
    assert_eq!(fmu.set("initial_velocity.alpha", 1e12), FMI2_OK);
    assert_eq!(fmu.exit(), FMI2_ERROR);
    let errors = fmu.errors();
    assert!(
        errors
            .iter()
            .any(|m| m.starts_with("fmi2ExitInitializationMode:")
                && m.contains("initial state rejected")
                && m.contains("mjWARN_BADQVEL")),
        "{errors:?}"
    );
    assert_eq!(fmu.step(0.01), FMI2_ERROR);
}

//! FMU states: Get/SetFMUstate and Serialize/DeSerialize resume bit-identically (input delay
//! pipeline included); corrupt, truncated and foreign bytes are rejected.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use crate::common;

use common::*;
use plant_fmu::fmi2::*;

const BEFORE: usize = 20;
const AFTER: usize = 30;

/// An initialized instance of `id` with a 3-step delay on its first input, so that the state
/// includes a non-trivial delay pipeline.
fn delayed(id: &str) -> Fmu {
    let fmu = Fmu::new(id);
    let first = &fmu.info.variables[0].name;
    assert_eq!(fmu.set(&format!("input_delay.{first}"), 3.0), FMI2_OK);
    fmu.init();
    fmu
}

#[test]
fn states_resume_bit_identically() {
    for id in IDS {
        let h = info(id).default_step;
        let fmu = delayed(id);
        let mut inputs = Inputs::new(id, 7);
        trajectory(&fmu, &mut inputs, BEFORE, h);
        let saved = fmu.get_state();
        let bytes = fmu.serialize(saved);
        let t0 = fmu.time.get();
        // From here on the inputs are zero: what the plant does next depends on the inputs
        // still in the delay pipeline.
        let zero = |fmu: &Fmu| {
            let n = fmu.input_count();
            let mut out = Vec::new();
            for _ in 0..AFTER {
                assert_eq!(fmu.set_inputs(&vec![0.0; n]), FMI2_OK);
                fmu.step_ok(h);
                out.extend(fmu.outputs());
            }
            out
        };
        let first = zero(&fmu);

        // SetFMUstate on the same instance.
        assert_eq!(fmu.set_state(saved), FMI2_OK, "{:?}", fmu.log.take());
        fmu.time.set(t0);
        assert_bits(&zero(&fmu), &first, &format!("{id}: after SetFMUstate"));
        fmu.free_state(saved);

        // DeSerialize into a fresh instance of the same FMU (still in Instantiated, with the
        // default start values: no input delay).
        let fresh = Fmu::new(id);
        let (st, s) = fresh.deserialize(&bytes);
        assert_eq!(st, FMI2_OK, "{:?}", fresh.log.take());
        assert_eq!(fresh.set_state(s), FMI2_OK, "{:?}", fresh.log.take());
        fresh.time.set(t0);
        let first_input = &fresh.info.variables[0].name;
        assert_eq!(fresh.get_integer(&format!("input_delay.{first_input}")), 3);
        assert_bits(&zero(&fresh), &first, &format!("{id}: after DeSerialize"));

        // The same state serializes to the same bytes.
        let again = fresh.serialize(s);
        assert_eq!(
            again, bytes,
            "{id}: deserialize + serialize is not the identity"
        );
    }
}

#[test]
fn the_delay_pipeline_is_part_of_the_state() {
    // Two cranes given the same commands except the last three of ux: with a 3-step delay these have
    // not reached the actuator yet, so both are in the same physical state and differ only in
    // their pipelines. Restoring one's state into the other must bring the pipeline along.
    let id = "crane3d";
    let h = info(id).default_step;
    let (a, b) = (delayed(id), delayed(id));
    let mut inputs = Inputs::new(id, 7);
    for k in 0..BEFORE {
        let u = inputs.next();
        // Only the first input (ux) is delayed.
        let mut v = u.clone();
        if k + 3 >= BEFORE {
            v[0] = 0.9;
        }
        assert_eq!(a.set_inputs(&u), FMI2_OK);
        assert_eq!(b.set_inputs(&v), FMI2_OK);
        a.step_ok(h);
        b.step_ok(h);
    }
    assert_bits(&a.outputs(), &b.outputs(), "same physical state");
    let t0 = a.time.get();
    let saved_a = a.get_state();
    let b_bytes = b.serialize(b.get_state());
    let run = |fmu: &Fmu| {
        let mut out = Vec::new();
        for _ in 0..5 {
            assert_eq!(fmu.set_inputs(&[0.0; 3]), FMI2_OK);
            fmu.step_ok(h);
            out.extend(fmu.outputs());
        }
        out
    };
    let (from_a, from_b) = (run(&a), run(&b));
    assert_ne!(from_a, from_b, "the pipelines make no difference");
    // a restored to b's state continues as b did, to its own state as it did.
    let (st, s) = a.deserialize(&b_bytes);
    assert_eq!(st, FMI2_OK);
    assert_eq!(a.set_state(s), FMI2_OK);
    a.time.set(t0);
    assert_bits(&run(&a), &from_b, "a with b's state");
    assert_eq!(a.set_state(saved_a), FMI2_OK);
    a.time.set(t0);
    assert_bits(&run(&a), &from_a, "a with its own state");
}

#[test]
fn corrupt_truncated_and_foreign_states_are_rejected() {
    let h = info("crane3d").default_step;
    let crane = delayed("crane3d");
    trajectory(&crane, &mut Inputs::new("crane3d", 3), 5, h);
    let s = crane.get_state();
    let bytes = crane.serialize(s);

    let beam = Fmu::new("beam");
    beam.init();
    beam.step_ok(info("beam").default_step);
    let beam_bytes = beam.serialize(beam.get_state());

    let mut flipped = bytes.clone();
    flipped[bytes.len() / 2] ^= 0x01;
    let cases: [(&str, &[u8], &str); 5] = [
        ("a flipped byte", &flipped, "checksum"),
        (
            "the last byte cut",
            &bytes[..bytes.len() - 1],
            "serialized state",
        ),
        (
            "half the bytes",
            &bytes[..bytes.len() / 2],
            "serialized state",
        ),
        ("no bytes", &[], "serialized state"),
        ("a beam state", &beam_bytes, "belongs to FMU"),
    ];
    for (what, data, needle) in cases {
        let (st, state) = crane.deserialize(data);
        assert_eq!(st, FMI2_ERROR, "{what}");
        assert!(state.is_null(), "{what}");
        let errors = crane.errors();
        assert!(
            errors
                .iter()
                .any(|m| m.starts_with("fmi2DeSerializeFMUstate:") && m.contains(needle)),
            "{what}: {errors:?}"
        );
    }
    // The good bytes still restore the instance (SetFMUstate is allowed after an error).
    let (st, good) = crane.deserialize(&bytes);
    assert_eq!(st, FMI2_OK, "{:?}", crane.log.take());
    assert_eq!(crane.set_state(good), FMI2_OK, "{:?}", crane.log.take());
    crane.step_ok(h);
}

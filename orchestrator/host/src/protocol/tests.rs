//! The codec against hand-made values: every message survives a round trip bit for bit, a
//! frame's length and version are where the document says, and damaged frames are errors.

use super::*;

fn body(frame: &[u8]) -> &[u8] {
    assert_eq!(
        frame_length([frame[0], frame[1], frame[2], frame[3]]),
        frame.len() - 4
    );
    &frame[4..]
}

fn request_round_trip(req: Request<'_>) {
    let mut buf = Vec::new();
    req.encode(&mut buf);
    assert_eq!(Request::decode(body(&buf)), Ok(req));
}

fn reply_round_trip(reply: Reply) {
    let mut buf = Vec::new();
    reply.encode(&mut buf);
    assert_eq!(Reply::decode(body(&buf)), Ok(reply));
}

#[test]
fn every_request_survives_a_round_trip() {
    let open = Open {
        fmu: "/x/pi.fmu".into(),
        instance: "pi_x".into(),
        start: 0.0,
        stop: 10.0,
        debug_logging: true,
        parameters: vec![
            ("Kp".into(), ParameterValue::Real(25.32)),
            ("n".into(), ParameterValue::Integer(-3)),
            ("limit".into(), ParameterValue::Bool(true)),
        ],
        inputs: vec!["r".into(), "y".into()],
        outputs: vec![("u".into(), true), ("e".into(), false)],
    };
    let inputs = [0.27, -0.0, f64::MIN_POSITIVE, 1e300];
    for req in [
        Request::Open(Cow::Owned(open)),
        Request::SetInputs(Cow::Borrowed(&inputs)),
        Request::Step {
            t: 1.0,
            h: 0.01,
            inputs: Some(Cow::Borrowed(&inputs)),
            snapshot: true,
        },
        Request::Step {
            t: 0.1 + 0.2,
            h: 0.01,
            inputs: None,
            snapshot: false,
        },
        Request::GetOutputs(Group::Delayed),
        Request::GetOutputs(Group::Feedthrough),
        Request::ExitInitializationMode,
        Request::Terminate,
        Request::GetVariable(Cow::Borrowed("Kp")),
        Request::SetVariable(Cow::Borrowed("Kp"), 3.5),
        Request::SaveState { serialize: true },
        Request::RestoreState(Cow::Owned(ComponentState::Fmu(SavedState::Bytes(vec![
            1, 2, 3,
        ])))),
        Request::RestoreState(Cow::Owned(ComponentState::Fmu(SavedState::Handle {
            instance: 7,
            slot: 2,
        }))),
        Request::RestoreState(Cow::Owned(ComponentState::Plant(vec![1.5, 2.5]))),
        Request::Close,
    ] {
        request_round_trip(req);
    }
}

#[test]
fn every_reply_survives_a_round_trip() {
    for reply in [
        Reply::Done,
        Reply::Opened {
            library: "pi.so".into(),
            can_serialize: true,
        },
        Reply::Stepped {
            status: StepStatus::Completed,
            feedthrough: vec![0.1 + 0.2],
            delayed: vec![],
            snapshot: Some(vec![0, 255]),
        },
        Reply::Stepped {
            status: StepStatus::Terminated(Termination {
                reason: "the end".into(),
                last_successful_time: Some(1.005),
            }),
            feedthrough: vec![],
            delayed: vec![f64::MAX],
            snapshot: None,
        },
        Reply::Values(vec![1.0, 2.0]),
        Reply::Value(-7.25),
        Reply::State(ComponentState::Fmu(SavedState::Bytes(vec![9; 100]))),
        Reply::Failed {
            kind: ErrorKind::Fmi,
            message: "fmi2DoStep on instance 'x' returned fmi2Error".into(),
        },
    ] {
        reply_round_trip(reply);
    }
}

#[test]
fn values_cross_bit_for_bit_even_nan_payloads() {
    let odd = f64::from_bits(0x7ff8_0000_dead_beef);
    let mut buf = Vec::new();
    Request::SetInputs(Cow::Owned(vec![odd, -0.0])).encode(&mut buf);
    let Ok(Request::SetInputs(v)) = Request::decode(body(&buf)) else {
        panic!("a SetInputs")
    };
    assert_eq!(v[0].to_bits(), odd.to_bits());
    assert_eq!(v[1].to_bits(), (-0.0f64).to_bits());
}

#[test]
fn the_header_is_length_version_tag() {
    let mut buf = Vec::new();
    Request::Close.encode(&mut buf);
    // Length 3 (version + tag), version 1, tag 11.
    assert_eq!(buf, [3, 0, 0, 0, 1, 0, 11]);
    // A step: 8 + 8 + 1 + 1 + (4 + 8·n) bytes of fields.
    Request::Step {
        t: 0.0,
        h: 0.01,
        inputs: Some(Cow::Owned(vec![1.0, 2.0])),
        snapshot: false,
    }
    .encode(&mut buf);
    assert_eq!(
        frame_length([buf[0], buf[1], buf[2], buf[3]]),
        3 + 8 + 8 + 1 + 1 + 4 + 16
    );
}

#[test]
fn another_version_is_refused_by_name() {
    let mut buf = Vec::new();
    Request::Terminate.encode(&mut buf);
    buf[4] = 9;
    assert_eq!(
        Request::decode(&buf[4..]),
        Err(FrameError::Version { theirs: 9 })
    );
}

#[test]
fn damaged_frames_are_errors_not_panics() {
    let mut buf = Vec::new();
    Request::SetInputs(Cow::Owned(vec![1.0, 2.0])).encode(&mut buf);
    // Cut short: every prefix fails to decode.
    for n in 0..buf.len() - 4 {
        assert!(
            Request::decode(&buf[4..4 + n]).is_err(),
            "prefix of {n} bytes"
        );
    }
    // A length that claims more values than there are bytes.
    let mut long = buf.clone();
    long[7..11].copy_from_slice(&u32::MAX.to_le_bytes());
    assert!(matches!(
        Request::decode(&long[4..]),
        Err(FrameError::Codec(CodecError::Truncated { .. }))
    ));
    // Trailing bytes and unknown tags.
    let mut trailing = buf.clone();
    trailing.push(0);
    assert!(matches!(
        Request::decode(&trailing[4..]),
        Err(FrameError::Codec(CodecError::Trailing { extra: 1 }))
    ));
    let mut tag = buf;
    tag[6] = 200;
    assert!(matches!(
        Request::decode(&tag[4..]),
        Err(FrameError::Codec(CodecError::Tag { tag: 200, .. }))
    ));
}

#[test]
fn only_reads_are_left_out_of_a_replay() {
    assert!(
        Request::Step {
            t: 0.0,
            h: 0.1,
            inputs: None,
            snapshot: false
        }
        .changes_state()
    );
    assert!(Request::SetVariable(Cow::Borrowed("k"), 1.0).changes_state());
    assert!(!Request::GetOutputs(Group::Delayed).changes_state());
    assert!(!Request::SaveState { serialize: true }.changes_state());
}

#[test]
fn every_call_code_reads_back_as_its_call() {
    for (code, call) in HostCall::ALL.iter().enumerate() {
        assert_eq!(*call as u64, code as u64);
        assert_eq!(HostCall::of(code as u64), *call);
    }
    assert_eq!(HostCall::of(999), HostCall::Idle);
    for kind in ErrorKind::ALL {
        assert_eq!(ErrorKind::of(kind as u8), Ok(kind));
    }
}

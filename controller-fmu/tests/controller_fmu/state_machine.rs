//! The FMI 2.0 CS state machine and argument checks, through the C API.

use crate::common;

use std::ffi::CString;

use common::{Fmu, Log, callbacks, info};
use controller_fmu::capi::*;
use controller_fmu::description;
use controller_fmu::fmi2::*;

#[derive(Debug, Clone, Copy, PartialEq)]
enum State {
    Instantiated,
    Initialization,
    StepComplete,
    Terminated,
    Error,
}

fn reach(state: State) -> Fmu {
    let f = Fmu::new("pi");
    unsafe {
        match state {
            State::Instantiated => {}
            State::Initialization => {
                assert_eq!(fmi2EnterInitializationMode(f.c), FMI2_OK);
            }
            State::StepComplete => f.init(),
            State::Terminated => {
                f.init();
                assert_eq!(fmi2Terminate(f.c), FMI2_OK);
            }
            State::Error => {
                f.init();
                assert_eq!(f.step(5.0, 0.1), FMI2_ERROR); // wrong communication point
            }
        }
    }
    f.log.take();
    f
}

type Call = (&'static str, fn(&Fmu) -> fmi2Status);

fn calls() -> Vec<Call> {
    unsafe fn vr(f: &Fmu, name: &str) -> u32 {
        f.vr(name)
    }
    vec![
        ("fmi2SetupExperiment", |f| f.setup(0.0, Some(10.0))),
        ("fmi2EnterInitializationMode", |f| unsafe {
            fmi2EnterInitializationMode(f.c)
        }),
        ("fmi2ExitInitializationMode", |f| unsafe {
            fmi2ExitInitializationMode(f.c)
        }),
        ("fmi2DoStep", |f| f.step(0.0, 0.1)),
        ("fmi2Terminate", |f| unsafe { fmi2Terminate(f.c) }),
        ("fmi2SetReal", |f| f.set("r", 1.0)),
        ("fmi2GetReal", |f| {
            let v = unsafe { vr(f, "u") };
            let mut x = 0.0;
            unsafe { fmi2GetReal(f.c, &v, 1, &mut x) }
        }),
        ("fmi2GetBoolean", |f| {
            let v = unsafe { vr(f, "limit") };
            let mut x = 7;
            unsafe { fmi2GetBoolean(f.c, &v, 1, &mut x) }
        }),
        ("fmi2SetBoolean", |f| {
            let v = unsafe { vr(f, "limit") };
            unsafe { fmi2SetBoolean(f.c, &v, 1, &FMI2_TRUE) }
        }),
        ("fmi2CancelStep", |f| unsafe { fmi2CancelStep(f.c) }),
        ("fmi2GetRealStatus", |f| {
            let mut x = 0.0;
            unsafe { fmi2GetRealStatus(f.c, FMI2_LAST_SUCCESSFUL_TIME, &mut x) }
        }),
        ("fmi2GetBooleanStatus", |f| {
            let mut x = 0;
            unsafe { fmi2GetBooleanStatus(f.c, FMI2_TERMINATED, &mut x) }
        }),
        ("fmi2GetFMUstate", |f| {
            let mut s: fmi2FMUstate = std::ptr::null_mut();
            let st = unsafe { fmi2GetFMUstate(f.c, &mut s) };
            if !s.is_null() {
                unsafe { fmi2FreeFMUstate(f.c, &mut s) };
            }
            st
        }),
        ("fmi2SetDebugLogging", |f| unsafe {
            fmi2SetDebugLogging(f.c, FMI2_TRUE, 0, std::ptr::null())
        }),
        ("fmi2Reset", |f| unsafe { fmi2Reset(f.c) }),
    ]
}

/// Expected legality, from the FMI 2.0 CS state table (FMI2.md) plus the error state's rules.
fn legal(call: &str, s: State) -> bool {
    use State::*;
    match call {
        "fmi2SetupExperiment" | "fmi2EnterInitializationMode" => s == Instantiated,
        "fmi2ExitInitializationMode" => s == Initialization,
        "fmi2DoStep" => s == StepComplete,
        "fmi2Terminate" => s == StepComplete,
        "fmi2SetReal" | "fmi2SetBoolean" => {
            matches!(s, Instantiated | Initialization | StepComplete)
        }
        "fmi2GetReal" | "fmi2GetBoolean" => {
            matches!(s, Initialization | StepComplete | Terminated | Error)
        }
        "fmi2CancelStep" => false,
        "fmi2GetRealStatus" | "fmi2GetBooleanStatus" => matches!(s, StepComplete | Terminated),
        "fmi2GetFMUstate" | "fmi2SetDebugLogging" | "fmi2Reset" => true,
        other => panic!("no rule for {other}"),
    }
}

#[test]
fn illegal_call_table() {
    use State::*;
    let mut checked = 0;
    for state in [
        Instantiated,
        Initialization,
        StepComplete,
        Terminated,
        Error,
    ] {
        for (name, call) in calls() {
            let f = reach(state);
            let status = call(&f);
            let log = f.log.take();
            if legal(name, state) {
                assert_eq!(status, FMI2_OK, "{name} in {state:?}: {log:?}");
            } else {
                assert_eq!(status, FMI2_ERROR, "{name} in {state:?} must be rejected");
                assert!(
                    log.iter().any(|(st, cat, m)| *st == FMI2_ERROR
                        && cat == "logStatusError"
                        && m.starts_with(&format!("{name}: Illegal call sequence."))),
                    "{name} in {state:?}: {log:?}"
                );
            }
            checked += 1;
        }
    }
    assert_eq!(checked, 75);
}

#[test]
fn after_an_error_only_recovery_calls_work_and_reset_restores_start_values() {
    let f = reach(State::Error);
    assert_eq!(f.set("Kp", 1.0), FMI2_ERROR);
    assert_eq!(f.step(0.0, 0.1), FMI2_ERROR);
    assert_eq!(unsafe { fmi2Reset(f.c) }, FMI2_OK);
    assert_eq!(f.set("Kp", 1.0), FMI2_OK);
    assert_eq!(unsafe { fmi2Reset(f.c) }, FMI2_OK);
    f.init();
    assert_eq!(f.get("Kp"), 25.32);
    assert_eq!(f.step(0.0, 0.5), FMI2_OK);
}

#[test]
fn instantiate_rejects_bad_arguments_with_a_logged_reason() {
    let inf = info("pi");
    let guid = CString::new(description::default_guid(inf)).unwrap();
    let log = Log::default();
    let cb = callbacks(&log);
    let name = CString::new("x").unwrap();
    let empty = CString::new("").unwrap();
    let wrong = CString::new("{00000000-0000-0000-0000-000000000000}").unwrap();
    unsafe {
        let cases: [(fmi2String, fmi2Type, fmi2String, &str); 5] = [
            (
                empty.as_ptr(),
                FMI2_CO_SIMULATION,
                guid.as_ptr(),
                "instanceName",
            ),
            (
                std::ptr::null(),
                FMI2_CO_SIMULATION,
                guid.as_ptr(),
                "instanceName",
            ),
            (
                name.as_ptr(),
                FMI2_MODEL_EXCHANGE,
                guid.as_ptr(),
                "Co-Simulation only",
            ),
            (
                name.as_ptr(),
                FMI2_CO_SIMULATION,
                wrong.as_ptr(),
                "matches no controller",
            ),
            (
                name.as_ptr(),
                FMI2_CO_SIMULATION,
                std::ptr::null(),
                "fmuGUID",
            ),
        ];
        for (n, t, g, why) in cases {
            let c = fmi2Instantiate(n, t, g, std::ptr::null(), &cb, 0, 0);
            assert!(c.is_null(), "{why}");
            assert!(
                log.take()
                    .iter()
                    .any(|(s, _, m)| *s == FMI2_ERROR && m.contains(why)),
                "{why}"
            );
        }
        // No callbacks at all: NULL, nothing to log with, no crash.
        assert!(
            fmi2Instantiate(
                name.as_ptr(),
                FMI2_CO_SIMULATION,
                guid.as_ptr(),
                std::ptr::null(),
                std::ptr::null(),
                0,
                0
            )
            .is_null()
        );
        // A null logger is allowed.
        let quiet = fmi2CallbackFunctions { logger: None, ..cb };
        let c = fmi2Instantiate(
            name.as_ptr(),
            FMI2_CO_SIMULATION,
            guid.as_ptr(),
            std::ptr::null(),
            &quiet,
            0,
            0,
        );
        assert!(!c.is_null());
        assert_eq!(fmi2DoStep(c, 0.0, 1.0, 0), FMI2_ERROR); // logged nowhere, still refused
        fmi2FreeInstance(c);
    }
    assert_eq!(
        unsafe { std::ffi::CStr::from_ptr(fmi2GetVersion()) }.to_str(),
        Ok("2.0")
    );
    assert_eq!(
        unsafe { std::ffi::CStr::from_ptr(fmi2GetTypesPlatform()) }.to_str(),
        Ok("default")
    );
}

#[test]
fn null_instance_and_null_arrays_never_crash() {
    let null: fmi2Component = std::ptr::null_mut();
    unsafe {
        assert_eq!(fmi2DoStep(null, 0.0, 1.0, 0), FMI2_ERROR);
        assert_eq!(
            fmi2GetReal(null, std::ptr::null(), 1, std::ptr::null_mut()),
            FMI2_ERROR
        );
        assert_eq!(
            fmi2SetDebugLogging(null, 1, 0, std::ptr::null()),
            FMI2_ERROR
        );
        assert_eq!(
            fmi2GetDerivatives(null, std::ptr::null_mut(), 0),
            FMI2_ERROR
        );
        fmi2FreeInstance(null);
    }
    let f = Fmu::new("pi");
    f.init();
    unsafe {
        // n = 0 with null arrays is fine.
        assert_eq!(
            fmi2GetReal(f.c, std::ptr::null(), 0, std::ptr::null_mut()),
            FMI2_OK
        );
        assert_eq!(
            fmi2SetReal(f.c, std::ptr::null(), 0, std::ptr::null()),
            FMI2_OK
        );
        assert_eq!(fmi2SetDebugLogging(f.c, 1, 0, std::ptr::null()), FMI2_OK);
    }
    for call in [
        |c| unsafe { fmi2GetReal(c, std::ptr::null(), 2, std::ptr::null_mut()) },
        |c| unsafe { fmi2SetReal(c, std::ptr::null(), 1, std::ptr::null()) },
        |c| unsafe { fmi2GetFMUstate(c, std::ptr::null_mut()) },
        |c| unsafe { fmi2SerializedFMUstateSize(c, std::ptr::null_mut(), std::ptr::null_mut()) },
        |c| unsafe { fmi2DeSerializeFMUstate(c, std::ptr::null(), 10, std::ptr::null_mut()) },
        |c| unsafe { fmi2SetDebugLogging(c, 1, 2, std::ptr::null()) },
        |c| unsafe { fmi2GetRealStatus(c, FMI2_LAST_SUCCESSFUL_TIME, std::ptr::null_mut()) },
    ] as [fn(fmi2Component) -> fmi2Status; 7]
    {
        let f = Fmu::new("pi");
        f.init();
        assert_eq!(call(f.c), FMI2_ERROR);
        assert!(
            f.log
                .take()
                .iter()
                .any(|(s, _, m)| *s == FMI2_ERROR && m.contains("NULL"))
        );
    }
}

/// (variable, value, phase where it is set, message fragment)
#[test]
fn bad_values_are_rejected_atomically_with_the_variable_named() {
    let cases: [(&str, &str, f64, bool, &str); 9] = [
        (
            "pi",
            "r",
            f64::NAN,
            false,
            "`r` (vr 0): NaN is not a finite number",
        ),
        (
            "pi",
            "y",
            f64::INFINITY,
            true,
            "`y` (vr 1): inf is not a finite number",
        ),
        ("pi", "u", 1.0, false, "`u` (vr 2) is an output"),
        ("pd", "Td", -1.0, false, "`Td` (vr 4): -1 is below min = 0"),
        (
            "fopi",
            "alpha",
            0.5,
            true,
            "`alpha` (vr 5) is a fixed parameter",
        ),
        (
            "fopi",
            "Ti",
            1.0,
            false,
            "`Ti` (vr 9) is a calculated parameter",
        ),
        (
            "fo_lag",
            "tau_f",
            -0.1,
            false,
            "`tau_f` (vr 9): -0.1 is below min = 0",
        ),
        (
            "computed_torque",
            "m2",
            -1.0,
            true,
            "`m2` (vr 16): -1 is below min = 0",
        ),
        ("pid", "tau", 1.0, false, "is not a Real variable"),
    ];
    for (id, name, value, initialized, fragment) in cases {
        let f = Fmu::new(id);
        if initialized {
            f.init();
        }
        let (vr, before) = match f.info.variable(name) {
            Some(v) => (v.vr, v.start),
            None => (999, None),
        };
        // Batch with a valid first entry: nothing may be stored when one value is bad.
        let first = f
            .info
            .variables
            .iter()
            .find(|v| v.causality == controller_fmu::variables::Causality::Input)
            .unwrap();
        let vrs = [first.vr, vr];
        let vals = [123.0, value];
        let st = unsafe { fmi2SetReal(f.c, vrs.as_ptr(), 2, vals.as_ptr()) };
        assert_eq!(st, FMI2_ERROR, "{id}.{name}");
        let log = f.log.take();
        assert!(
            log.iter()
                .any(|(_, _, m)| m.starts_with("fmi2SetReal: ") && m.contains(fragment)),
            "{id}.{name}: {log:?}"
        );
        // The instance is in the error phase now; Reset and check nothing was stored.
        unsafe { fmi2Reset(f.c) };
        f.init();
        assert_eq!(f.get(&first.name), 0.0, "{id}: partial write");
        if let Some(b) = before {
            assert_eq!(f.get(name), b);
        }
    }
}

#[test]
fn wrong_type_and_unknown_references_name_function_and_vr() {
    let f = Fmu::new("pi");
    f.init();
    let vr = 3u32; // Kp is Real
    let mut i = 0;
    assert_eq!(unsafe { fmi2GetInteger(f.c, &vr, 1, &mut i) }, FMI2_ERROR);
    assert!(f.log.contains(
        "fmi2GetInteger: value reference 3 is the Real variable `Kp`, not a Integer variable"
    ));
    let f = Fmu::new("pi");
    f.init();
    let vr = 4242u32;
    let mut x = 0.0;
    assert_eq!(unsafe { fmi2GetReal(f.c, &vr, 1, &mut x) }, FMI2_ERROR);
    assert!(
        f.log
            .contains("fmi2GetReal: value reference 4242 is not a Real variable of `pi`")
    );
    let f = Fmu::new("pi");
    f.init();
    let mut s: fmi2String = std::ptr::null();
    assert_eq!(unsafe { fmi2GetString(f.c, &vr, 1, &mut s) }, FMI2_ERROR);
    assert!(
        f.log
            .contains("fmi2GetString: value reference 4242 is not a String variable")
    );
}

#[test]
fn do_step_checks_time_step_size_and_stop_time() {
    for (t, h, fragment) in [
        (
            0.1,
            0.1,
            "currentCommunicationPoint = 0.1, but the instance is at t = 0",
        ),
        (0.0, 0.0, "communicationStepSize = 0 must be finite and > 0"),
        (0.0, -1.0, "communicationStepSize = -1"),
        (0.0, f64::NAN, "communicationStepSize = NaN"),
        (0.0, 2.5, "would pass the stop time 2"),
    ] {
        let f = Fmu::new("pi");
        assert_eq!(f.setup(0.0, Some(2.0)), FMI2_OK);
        unsafe {
            fmi2EnterInitializationMode(f.c);
            fmi2ExitInitializationMode(f.c);
        }
        assert_eq!(f.step(t, h), FMI2_ERROR);
        assert!(f.log.contains(fragment), "{fragment}: {:?}", f.log.take());
    }
    // Up to the stop time is fine, with tolerance for accumulated rounding.
    let f = Fmu::new("pi");
    f.setup(1.0, Some(2.0));
    unsafe {
        fmi2EnterInitializationMode(f.c);
        fmi2ExitInitializationMode(f.c);
    }
    let mut t = 1.0;
    for _ in 0..10 {
        assert_eq!(f.step(t, 0.1), FMI2_OK);
        t += 0.1;
    }
    let mut last = 0.0;
    assert_eq!(
        unsafe { fmi2GetRealStatus(f.c, FMI2_LAST_SUCCESSFUL_TIME, &mut last) },
        FMI2_OK
    );
    assert!((last - 2.0).abs() < 1e-12);
    let f = Fmu::new("pi");
    assert_eq!(f.setup(1.0, Some(0.5)), FMI2_ERROR);
    assert!(
        f.log
            .contains("stopTime = 0.5 must be finite and >= startTime = 1")
    );
}

#[test]
fn unsupported_functions_fail_with_a_reason() {
    let f = Fmu::new("pi");
    f.init();
    let vr = 0u32;
    let order = 1;
    let x = 1.0;
    let mut y = 0.0;
    unsafe {
        assert_eq!(
            fmi2SetRealInputDerivatives(f.c, &vr, 1, &order, &x),
            FMI2_ERROR
        );
    }
    assert!(f.log.contains("canInterpolateInputs"));
    let f = Fmu::new("pi");
    f.init();
    unsafe {
        assert_eq!(
            fmi2GetRealOutputDerivatives(f.c, &vr, 1, &order, &mut y),
            FMI2_ERROR
        );
    }
    assert!(f.log.contains("maxOutputDerivativeOrder"));
    let f = Fmu::new("pi");
    f.init();
    unsafe {
        assert_eq!(
            fmi2GetDirectionalDerivative(f.c, &vr, 1, &vr, 1, &x, &mut y),
            FMI2_ERROR
        );
    }
    assert!(f.log.contains("providesDirectionalDerivative"));
    let f = Fmu::new("pi");
    unsafe {
        assert_eq!(fmi2SetTime(f.c, 0.0), FMI2_ERROR);
    }
    assert!(
        f.log
            .contains("fmi2SetTime: this FMU implements Co-Simulation only")
    );
}

#[test]
fn debug_logging_categories() {
    // Off by default: no events, but errors are always reported.
    let f = Fmu::new("pi");
    f.init();
    assert!(f.log.take().is_empty());
    assert_eq!(f.step(9.0, 1.0), FMI2_ERROR);
    assert!(
        f.log
            .take()
            .iter()
            .any(|(s, c, _)| *s == FMI2_ERROR && c == "logStatusError")
    );

    // One category on.
    let f = Fmu::new("pi");
    let cats = [CString::new("logEvents").unwrap()];
    let ptrs: Vec<fmi2String> = cats.iter().map(|c| c.as_ptr()).collect();
    assert_eq!(
        unsafe { fmi2SetDebugLogging(f.c, FMI2_TRUE, 1, ptrs.as_ptr()) },
        FMI2_OK
    );
    f.init();
    let log = f.log.take();
    assert!(
        log.iter()
            .any(|(s, c, m)| *s == FMI2_OK && c == "logEvents" && m.contains("InitializationMode"))
    );
    assert!(log.iter().all(|(_, c, _)| c != "logCalls"));

    // n = 0 switches all on, then all off.
    unsafe { fmi2SetDebugLogging(f.c, FMI2_TRUE, 0, std::ptr::null()) };
    f.step(0.0, 0.1);
    assert!(
        f.log
            .take()
            .iter()
            .any(|(_, c, m)| c == "logCalls" && m == "fmi2DoStep -> fmi2OK")
    );
    unsafe { fmi2SetDebugLogging(f.c, FMI2_FALSE, 0, std::ptr::null()) };
    f.step(0.1, 0.1);
    assert!(f.log.take().is_empty());

    // An unknown category is an error naming the declared ones.
    let bad = [CString::new("logEverything").unwrap()];
    let ptrs: Vec<fmi2String> = bad.iter().map(|c| c.as_ptr()).collect();
    assert_eq!(
        unsafe { fmi2SetDebugLogging(f.c, FMI2_TRUE, 1, ptrs.as_ptr()) },
        FMI2_ERROR
    );
    assert!(
        f.log
            .contains("unknown log category `logEverything` (declared: logStatusWarning")
    );

    // loggingOn at instantiation enables everything.
    let f = Fmu::with("pi", None, true).unwrap();
    f.init();
    assert!(f.log.take().iter().any(|(_, c, _)| c == "logCalls"));
}

#[test]
fn messages_with_format_characters_are_passed_verbatim() {
    // A resource location with '%' and '#' reaches the logger as data, never as a format.
    let f = Fmu::with("pi", Some("http://example.com/%s%n#x"), false).unwrap();
    assert!(
        f.log
            .contains("`http://example.com/%s%n#x` is not a file: URI")
    );
}

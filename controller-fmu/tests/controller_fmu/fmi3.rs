//! The FMI 3.0 legal-call table and argument checks, through the exported `fmi3*` functions, as
//! `state_machine.rs` does for FMI 2: each refusal returns fmi3Error (or NULL) with a logged
//! reason, and what FMI 3 allows beyond FMI 2 (Get in Instantiated) works.

// Test code: a failed unwrap is a failed test.
#![allow(clippy::unwrap_used)]

use std::ffi::CString;

use controller_fmu::capi3::*;
use controller_fmu::registry;
use fmi2_export::capture::{Log, fmi3_logger};
use fmi2_export::fmi3::abi::*;
use fmi2_export::fmi3::description::default_token;

/// One FMI 3 instance of a controller, with its log.
struct Fmu3 {
    c: fmi3Instance,
    log: Box<Log>,
    info: &'static controller_fmu::controller::ControllerInfo,
}

impl Drop for Fmu3 {
    fn drop(&mut self) {
        unsafe { fmi3FreeInstance(self.c) };
    }
}

/// Instantiates `id` with `token` (None: its own) and `event_mode_used`; the log either way.
fn instantiate(id: &str, token: Option<&str>, event_mode_used: bool) -> (fmi3Instance, Box<Log>) {
    let info = registry::find(id).unwrap();
    let log = Box::new(Log::default());
    let (env, logger) = fmi3_logger(&log);
    let token = CString::new(token.unwrap_or(default_token(info))).unwrap();
    let c = unsafe {
        fmi3InstantiateCoSimulation(
            c"fmi3_test".as_ptr(),
            token.as_ptr(),
            std::ptr::null(),
            false,
            false,
            event_mode_used,
            false,
            std::ptr::null(),
            0,
            env,
            logger,
            None,
        )
    };
    (c, log)
}

impl Fmu3 {
    fn new(id: &str) -> Fmu3 {
        let (c, log) = instantiate(id, None, false);
        assert!(!c.is_null(), "{:?}", log.take());
        Fmu3 {
            c,
            log,
            info: registry::find(id).unwrap(),
        }
    }

    fn vr(&self, name: &str) -> u32 {
        self.info.variable(name).unwrap().vr
    }

    fn enter(&self) {
        assert_eq!(
            unsafe { fmi3EnterInitializationMode(self.c, false, 0.0, 0.0, false, 0.0) },
            FMI3_OK
        );
    }

    fn init(&self) {
        self.enter();
        assert_eq!(unsafe { fmi3ExitInitializationMode(self.c) }, FMI3_OK);
    }

    fn get(&self, name: &str) -> (fmi3Status, f64) {
        let vr = self.vr(name);
        let mut x = f64::NAN;
        let status = unsafe { fmi3GetFloat64(self.c, &vr, 1, &mut x, 1) };
        (status, x)
    }

    fn set(&self, name: &str, x: f64) -> fmi3Status {
        let vr = self.vr(name);
        unsafe { fmi3SetFloat64(self.c, &vr, 1, &x, 1) }
    }

    fn step(&self, t: f64, h: f64) -> fmi3Status {
        let (mut event, mut terminate, mut early, mut last) = (true, true, true, f64::NAN);
        let status = unsafe {
            fmi3DoStep(
                self.c,
                t,
                h,
                true,
                &mut event,
                &mut terminate,
                &mut early,
                &mut last,
            )
        };
        if status == FMI3_OK {
            assert!(!event && !terminate && !early);
            assert_eq!(last, t + h);
        }
        status
    }

    /// Asserts that the last call failed with fmi3Error and a logged reason containing `why`,
    /// under `logStatusError`.
    fn refused(&self, status: fmi3Status, why: &str) {
        assert_eq!(status, FMI3_ERROR);
        let log = self.log.take();
        assert!(
            log.iter()
                .any(|(s, cat, m)| *s == FMI3_ERROR && cat == "logStatusError" && m.contains(why)),
            "expected a logged `{why}`, got {log:?}"
        );
    }
}

#[test]
fn get_in_instantiated_returns_the_start_values() {
    let f = Fmu3::new("pi");
    for name in ["Kp", "Ki", "r", "y"] {
        let start = f.info.variable(name).unwrap().start.unwrap();
        assert_eq!(f.get(name), (FMI3_OK, start), "{name}");
    }
    // A set in Instantiated is read back as it is.
    assert_eq!(f.set("Kp", 2.5), FMI3_OK);
    assert_eq!(f.get("Kp"), (FMI3_OK, 2.5));
    // The output has no start value: it exists only after initialization.
    let (status, _) = f.get("u");
    f.refused(status, "has no start value");
}

#[test]
fn a_type_mismatch_is_refused_naming_the_variable_and_its_type() {
    let f = Fmu3::new("pi");
    let limit = f.vr("limit");
    let mut x = 0.0;
    let status = unsafe { fmi3GetFloat64(f.c, &limit, 1, &mut x, 1) };
    f.refused(
        status,
        "is the Boolean variable `limit`, not a Float64 variable",
    );
    let kp = f.vr("Kp");
    let mut i = 0;
    let status = unsafe { fmi3GetInt32(f.c, &kp, 1, &mut i, 1) };
    f.refused(status, "is the Float64 variable `Kp`, not a Int32 variable");
    let mut b = 0.0f32;
    let status = unsafe { fmi3GetFloat32(f.c, &kp, 1, &mut b, 1) };
    f.refused(status, "not a Float32 variable");
}

#[test]
fn a_wrong_number_of_values_is_refused() {
    let f = Fmu3::new("pi");
    let kp = f.vr("Kp");
    let mut x = [0.0; 2];
    let status = unsafe { fmi3GetFloat64(f.c, &kp, 1, x.as_mut_ptr(), 2) };
    f.refused(status, "nValues = 2");
    let f = Fmu3::new("pi");
    let status = unsafe { fmi3SetFloat64(f.c, &kp, 1, x.as_ptr(), 0) };
    f.refused(status, "nValues = 0");
}

#[test]
fn do_step_before_initialization_is_an_illegal_call() {
    let f = Fmu3::new("pi");
    let status = f.step(0.0, 0.1);
    f.refused(status, "Illegal call sequence");
    // Inside initialization too.
    let f = Fmu3::new("pi");
    f.enter();
    let status = f.step(0.0, 0.1);
    f.refused(status, "Illegal call sequence");
}

#[test]
fn event_mode_is_refused_at_instantiation_and_after() {
    let (c, log) = instantiate("pi", None, true);
    assert!(c.is_null());
    assert!(log.contains("hasEventMode=\"false\""), "{:?}", log.all());
    let f = Fmu3::new("pi");
    f.init();
    let status = unsafe { fmi3EnterEventMode(f.c) };
    f.refused(status, "no event mode");
}

#[test]
fn an_fmi2_guid_is_no_instantiation_token() {
    let info = registry::find("pi").unwrap();
    let guid = controller_fmu::description::default_guid(info);
    let (c, log) = instantiate("pi", Some(guid), false);
    assert!(c.is_null());
    assert!(
        log.contains(&format!("instantiationToken {guid} matches no controller")),
        "{:?}",
        log.all()
    );
}

#[test]
fn no_get_after_set_of_an_input_in_step_mode_without_do_step() {
    let f = Fmu3::new("pi");
    f.init();
    assert_eq!(f.set("r", 1.0), FMI3_OK);
    let (status, _) = f.get("u");
    f.refused(status, "no fmi3Get after fmi3Set without fmi3DoStep");
    // Set, DoStep, Get is the legal sequence.
    let f = Fmu3::new("pi");
    f.init();
    assert_eq!(f.set("r", 1.0), FMI3_OK);
    assert_eq!(f.step(0.0, 0.1), FMI3_OK);
    assert_eq!(f.get("u").0, FMI3_OK);
    // A tunable parameter set in Step Mode does not arm the rule.
    assert_eq!(f.set("Kp", 2.0), FMI3_OK);
    assert_eq!(f.get("u").0, FMI3_OK);
    // Nor does an input set in Initialization Mode.
    let f = Fmu3::new("pi");
    f.enter();
    assert_eq!(f.set("r", 1.0), FMI3_OK);
    assert_eq!(f.get("u").0, FMI3_OK);
    assert_eq!(unsafe { fmi3ExitInitializationMode(f.c) }, FMI3_OK);
    assert_eq!(f.get("u").0, FMI3_OK);
}

#[test]
fn booleans_are_single_bytes_any_nonzero_true() {
    let f = Fmu3::new("pi");
    let limit = f.vr("limit");
    for (byte, expect) in [(2u8, 1u8), (0, 0), (1, 1)] {
        let status = unsafe { fmi3SetBoolean(f.c, &limit, 1, (&byte as *const u8).cast(), 1) };
        assert_eq!(status, FMI3_OK, "{:?}", f.log.take());
        let mut out = 7u8;
        let status = unsafe { fmi3GetBoolean(f.c, &limit, 1, (&mut out as *mut u8).cast(), 1) };
        assert_eq!((status, out), (FMI3_OK, expect));
    }
}

#[test]
fn a_serialized_state_restores_and_an_fmi2_state_does_not() {
    let f = Fmu3::new("pi");
    f.init();
    assert_eq!(f.set("r", 1.0), FMI3_OK);
    let mut t = 0.0;
    for _ in 0..5 {
        assert_eq!(f.step(t, 0.1), FMI3_OK);
        t += 0.1;
    }
    let mut state: fmi3FMUState = std::ptr::null_mut();
    assert_eq!(unsafe { fmi3GetFMUState(f.c, &mut state) }, FMI3_OK);
    let mut size = 0;
    assert_eq!(
        unsafe { fmi3SerializedFMUStateSize(f.c, state, &mut size) },
        FMI3_OK
    );
    let mut bytes = vec![0u8; size];
    assert_eq!(
        unsafe { fmi3SerializeFMUState(f.c, state, bytes.as_mut_ptr(), size) },
        FMI3_OK
    );
    let run = |f: &Fmu3, mut t: f64| {
        (0..5)
            .map(|_| {
                assert_eq!(f.step(t, 0.1), FMI3_OK);
                t += 0.1;
                f.get("u").1.to_bits()
            })
            .collect::<Vec<_>>()
    };
    let first = run(&f, t);
    let mut restored: fmi3FMUState = std::ptr::null_mut();
    assert_eq!(
        unsafe { fmi3DeserializeFMUState(f.c, bytes.as_ptr(), size, &mut restored) },
        FMI3_OK
    );
    assert_eq!(unsafe { fmi3SetFMUState(f.c, restored) }, FMI3_OK);
    assert_eq!(run(&f, t), first);
    assert_eq!(unsafe { fmi3FreeFMUState(f.c, &mut restored) }, FMI3_OK);
    assert!(restored.is_null());
    assert_eq!(unsafe { fmi3FreeFMUState(f.c, &mut state) }, FMI3_OK);

    // The same controller's FMI 2 state carries the GUID, not the token.
    let f2 = crate::common::Fmu::new("pi");
    f2.init();
    let mut s2: controller_fmu::fmi2::fmi2FMUstate = std::ptr::null_mut();
    let mut size2 = 0;
    unsafe {
        use controller_fmu::capi::*;
        assert_eq!(fmi2GetFMUstate(f2.c, &mut s2), 0);
        assert_eq!(fmi2SerializedFMUstateSize(f2.c, s2, &mut size2), 0);
    }
    let mut bytes2 = vec![0i8; size2];
    unsafe {
        use controller_fmu::capi::*;
        assert_eq!(
            fmi2SerializeFMUstate(f2.c, s2, bytes2.as_mut_ptr(), size2),
            0
        );
    }
    let mut foreign: fmi3FMUState = std::ptr::null_mut();
    let status =
        unsafe { fmi3DeserializeFMUState(f.c, bytes2.as_ptr().cast(), size2, &mut foreign) };
    assert_eq!(status, FMI3_ERROR);
    assert!(foreign.is_null());
}

#[test]
fn unsupported_functions_fail_with_their_reason() {
    let f = Fmu3::new("pi");
    f.init();
    let status = unsafe { fmi3EnterConfigurationMode(f.c) };
    f.refused(status, "Configuration Mode");
    let mut n = 0;
    let status = unsafe { fmi3GetNumberOfContinuousStates(f.c, &mut n) };
    f.refused(status, "Co-Simulation only");
    let status = unsafe { fmi3GetClock(f.c, std::ptr::null(), 0, std::ptr::null_mut()) };
    f.refused(status, "no clocks");
}

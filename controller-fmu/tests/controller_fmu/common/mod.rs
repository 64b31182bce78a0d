//! Test harness: drives the exported `fmi2*` functions in-process, exactly as a master would,
//! with a logger that records every message.

#![allow(dead_code)]
// Test harness code: a failed unwrap is a failed test.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::ffi::CString;

use controller_fmu::capi::*;
use controller_fmu::controller::ControllerInfo;
use controller_fmu::description;
use controller_fmu::fmi2::*;
use controller_fmu::registry;

pub use fmi2_export::capture::{Log, callbacks};

/// One instance with its own log; freed on drop.
pub struct Fmu {
    pub c: fmi2Component,
    pub log: Box<Log>,
    pub callbacks: Box<fmi2CallbackFunctions>,
    pub info: &'static ControllerInfo,
}

impl Drop for Fmu {
    fn drop(&mut self) {
        unsafe { fmi2FreeInstance(self.c) };
    }
}

pub fn info(id: &str) -> &'static ControllerInfo {
    registry::find(id).unwrap()
}

impl Fmu {
    pub fn new(id: &str) -> Fmu {
        Fmu::with(id, None, false).unwrap()
    }

    pub fn with(id: &str, resources: Option<&str>, logging_on: bool) -> Option<Fmu> {
        let info = info(id);
        Fmu::with_guid(info, description::default_guid(info), resources, logging_on)
    }

    pub fn with_guid(
        info: &'static ControllerInfo,
        guid: &str,
        resources: Option<&str>,
        logging_on: bool,
    ) -> Option<Fmu> {
        let log = Box::new(Log::default());
        let callbacks = Box::new(callbacks(&log));
        let name = CString::new(format!("{}_test", info.model_identifier)).unwrap();
        let guid = CString::new(guid).unwrap();
        let res = resources.map(|r| CString::new(r).unwrap());
        let c = unsafe {
            fmi2Instantiate(
                name.as_ptr(),
                FMI2_CO_SIMULATION,
                guid.as_ptr(),
                res.as_ref().map_or(std::ptr::null(), |r| r.as_ptr()),
                &*callbacks,
                FMI2_FALSE,
                i32::from(logging_on),
            )
        };
        if c.is_null() {
            // Keep the log for the caller's assertions by leaking nothing: report via panic-free None.
            return None;
        }
        Some(Fmu {
            c,
            log,
            callbacks,
            info,
        })
    }

    pub fn vr(&self, name: &str) -> u32 {
        self.info.variable(name).unwrap().vr
    }

    pub fn setup(&self, start: f64, stop: Option<f64>) -> fmi2Status {
        unsafe {
            fmi2SetupExperiment(
                self.c,
                0,
                0.0,
                start,
                i32::from(stop.is_some()),
                stop.unwrap_or(0.0),
            )
        }
    }

    /// Setup at t = 0 without stop time, enter and exit initialization.
    pub fn init(&self) {
        assert_eq!(self.setup(0.0, None), FMI2_OK);
        assert_eq!(unsafe { fmi2EnterInitializationMode(self.c) }, FMI2_OK);
        assert_eq!(unsafe { fmi2ExitInitializationMode(self.c) }, FMI2_OK);
    }

    pub fn set(&self, name: &str, x: f64) -> fmi2Status {
        let vr = self.vr(name);
        unsafe { fmi2SetReal(self.c, &vr, 1, &x) }
    }

    pub fn get(&self, name: &str) -> f64 {
        let vr = self.vr(name);
        let mut x = f64::NAN;
        assert_eq!(
            unsafe { fmi2GetReal(self.c, &vr, 1, &mut x) },
            FMI2_OK,
            "{:?}",
            self.log.take()
        );
        x
    }

    pub fn step(&self, t: f64, h: f64) -> fmi2Status {
        unsafe { fmi2DoStep(self.c, t, h, FMI2_TRUE) }
    }

    /// All Real outputs, in declaration order.
    pub fn outputs(&self) -> Vec<f64> {
        self.info.outputs().map(|v| self.get(&v.name)).collect()
    }

    /// Names of the Real inputs.
    pub fn inputs(&self) -> Vec<&'static str> {
        self.info
            .variables
            .iter()
            .filter(|v| v.causality == controller_fmu::variables::Causality::Input)
            .map(|v| v.name.as_ref())
            .collect()
    }
}

/// A deterministic pseudo-random generator (xorshift64*), so failures reproduce.
pub struct Rng(pub u64);

impl Rng {
    pub fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }
    pub fn below(&mut self, n: u64) -> u64 {
        self.next() % n
    }
    pub fn unit(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }
    pub fn normal(&mut self) -> f64 {
        let (u, v) = (self.unit().max(1e-300), self.unit());
        (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
    }
}

/// Runs a standard input sequence through a fresh instance: inputs from `rng`, `steps` steps of
/// `h`; returns every output after every step.
pub fn trajectory(id: &str, seed: u64, steps: usize, h: f64) -> Vec<f64> {
    let fmu = Fmu::new(id);
    fmu.init();
    let mut rng = Rng(seed);
    let inputs = fmu.inputs();
    let mut out = Vec::with_capacity(steps * 3);
    for k in 0..steps {
        for name in &inputs {
            assert_eq!(fmu.set(name, 0.3 * rng.normal()), FMI2_OK);
        }
        assert_eq!(fmu.step(k as f64 * h, h), FMI2_OK, "{:?}", fmu.log.take());
        out.extend(fmu.outputs());
    }
    out
}

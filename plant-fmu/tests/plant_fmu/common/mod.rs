//! Test harness: drives the exported `fmi2*` functions of the plant FMUs in-process, exactly as
//! a master would (resources = the workspace's `models/` folder), with a logger that records
//! every message, plus the native plants (`mujoco_plant::Plant`) to compare against.

#![allow(dead_code)]
// Test harness code: a failed unwrap is a failed test.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::cell::Cell;
use std::ffi::CString;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use fmi2_export::description;
use fmi2_export::model::ModelInfo;
use fmi2_export::resources;
use fmi2_export::variables::{Causality, Kind};
use mujoco_plant::{Plant, PlantBuilder};
use plant_fmu::capi::*;
use plant_fmu::fmi2::*;
use plant_fmu::registry::{self, PlantSpec};

/// The plants' model identifiers, in registry order.
pub const IDS: [&str; 4] = ["crane3d", "neuroarm", "neuroarm_torque", "beam"];

/// The workspace's `models/` folder (canonical, so URIs carry no `..`).
pub fn models_dir() -> PathBuf {
    std::fs::canonicalize(concat!(env!("CARGO_MANIFEST_DIR"), "/../models")).unwrap()
}

/// `file:///…/models`, what a master passes as `fmuResourceLocation`.
pub fn models_uri() -> String {
    resources::file_uri(&models_dir())
}

pub fn spec(id: &str) -> &'static PlantSpec {
    registry::find(id).unwrap_or_else(|| panic!("no plant `{id}`"))
}

/// The descriptions of every plant, built once per test binary from `models/`.
pub fn infos() -> &'static [ModelInfo] {
    static INFOS: OnceLock<Vec<ModelInfo>> = OnceLock::new();
    INFOS.get_or_init(|| {
        let dir = models_dir();
        registry::PLANTS
            .iter()
            .map(|s| registry::describe(s, &dir).unwrap())
            .collect()
    })
}

pub fn info(id: &str) -> &'static ModelInfo {
    infos()
        .iter()
        .find(|i| i.model_identifier == id)
        .unwrap_or_else(|| panic!("no description of `{id}`"))
}

/// The GUID of the plant's description with its declared start values.
pub fn guid(id: &str) -> &'static str {
    description::default_guid(info(id))
}

/// A native plant of the same model file, built (under the FMU's compile lock) with `configure`.
pub fn native(id: &str, configure: impl FnOnce(PlantBuilder) -> PlantBuilder) -> Plant {
    plant_fmu::model::build(&models_dir().join(spec(id).file), configure).unwrap()
}

pub use fmi2_export::capture::{Log, Message, callbacks};

/// `fmi2Instantiate` with a recording logger: the component (NULL on failure) and the log.
pub fn instantiate_raw(
    name: &str,
    guid: &str,
    resources: Option<&str>,
) -> (fmi2Component, Box<Log>, Box<fmi2CallbackFunctions>) {
    let log = Box::new(Log::default());
    let callbacks = Box::new(callbacks(&log));
    let name = CString::new(name).unwrap();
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
            FMI2_FALSE,
        )
    };
    (c, log, callbacks)
}

/// One plant instance with its own log; freed on drop. Keeps the current communication point
/// for [`Fmu::step`].
pub struct Fmu {
    pub c: fmi2Component,
    pub log: Box<Log>,
    _callbacks: Box<fmi2CallbackFunctions>,
    pub info: &'static ModelInfo,
    pub time: Cell<f64>,
    inputs: Vec<u32>,
    outputs: Vec<u32>,
}

impl Drop for Fmu {
    fn drop(&mut self) {
        unsafe { fmi2FreeInstance(self.c) };
    }
}

impl Fmu {
    /// The plant `id` with the models/ resources and its default GUID.
    pub fn new(id: &str) -> Fmu {
        Fmu::open(id, guid(id), &models_uri()).unwrap_or_else(|log| panic!("{log:?}"))
    }

    /// Instantiates with this GUID and resource location; the log on failure (NULL).
    pub fn open(id: &str, guid: &str, resources: &str) -> Result<Fmu, Vec<Message>> {
        let info = info(id);
        let (c, log, callbacks) = instantiate_raw(&format!("{id}_test"), guid, Some(resources));
        if c.is_null() {
            return Err(log.take());
        }
        let vrs = |causality| {
            info.variables
                .iter()
                .filter(|v| v.causality == causality)
                .map(|v| v.vr)
                .collect()
        };
        Ok(Fmu {
            c,
            log,
            _callbacks: callbacks,
            info,
            time: Cell::new(0.0),
            inputs: vrs(Causality::Input),
            outputs: vrs(Causality::Output),
        })
    }

    pub fn vr(&self, name: &str) -> u32 {
        self.info
            .variable(name)
            .unwrap_or_else(|| panic!("`{}` has no variable `{name}`", self.info.model_identifier))
            .vr
    }

    pub fn kind(&self, name: &str) -> Kind {
        self.info.variable(name).unwrap().kind
    }

    pub fn setup(&self) -> fmi2Status {
        self.time.set(0.0);
        unsafe { fmi2SetupExperiment(self.c, 0, 0.0, 0.0, 0, 0.0) }
    }

    pub fn enter(&self) -> fmi2Status {
        unsafe { fmi2EnterInitializationMode(self.c) }
    }

    pub fn exit(&self) -> fmi2Status {
        unsafe { fmi2ExitInitializationMode(self.c) }
    }

    /// Setup at t = 0 without stop time, enter and exit initialization.
    pub fn init(&self) {
        assert_eq!(self.setup(), FMI2_OK, "{:?}", self.log.take());
        assert_eq!(self.enter(), FMI2_OK, "{:?}", self.log.take());
        assert_eq!(self.exit(), FMI2_OK, "{:?}", self.log.take());
    }

    /// Sets a parameter of any kind by name (`x` converted to the variable's type).
    pub fn set(&self, name: &str, x: f64) -> fmi2Status {
        match self.kind(name) {
            Kind::Real => self.set_real(name, x),
            Kind::Integer => self.set_integer(name, x as i32),
            Kind::Boolean => self.set_boolean(name, x != 0.0),
        }
    }

    pub fn set_real(&self, name: &str, x: f64) -> fmi2Status {
        let vr = self.vr(name);
        unsafe { fmi2SetReal(self.c, &vr, 1, &x) }
    }

    pub fn set_integer(&self, name: &str, x: i32) -> fmi2Status {
        let vr = self.vr(name);
        unsafe { fmi2SetInteger(self.c, &vr, 1, &x) }
    }

    pub fn set_boolean(&self, name: &str, x: bool) -> fmi2Status {
        let vr = self.vr(name);
        let b = if x { FMI2_TRUE } else { FMI2_FALSE };
        unsafe { fmi2SetBoolean(self.c, &vr, 1, &b) }
    }

    pub fn get_real(&self, name: &str) -> f64 {
        let vr = self.vr(name);
        let mut x = f64::NAN;
        let st = unsafe { fmi2GetReal(self.c, &vr, 1, &mut x) };
        assert_eq!(st, FMI2_OK, "{:?}", self.log.take());
        x
    }

    pub fn get_integer(&self, name: &str) -> i32 {
        let vr = self.vr(name);
        let mut x = -1;
        let st = unsafe { fmi2GetInteger(self.c, &vr, 1, &mut x) };
        assert_eq!(st, FMI2_OK, "{:?}", self.log.take());
        x
    }

    pub fn get_boolean(&self, name: &str) -> bool {
        let vr = self.vr(name);
        let mut x = -1;
        let st = unsafe { fmi2GetBoolean(self.c, &vr, 1, &mut x) };
        assert_eq!(st, FMI2_OK, "{:?}", self.log.take());
        x != FMI2_FALSE
    }

    pub fn input_count(&self) -> usize {
        self.inputs.len()
    }

    /// Sets every input (in value-reference order) in one fmi2SetReal.
    pub fn set_inputs(&self, u: &[f64]) -> fmi2Status {
        assert_eq!(u.len(), self.inputs.len());
        unsafe { fmi2SetReal(self.c, self.inputs.as_ptr(), u.len(), u.as_ptr()) }
    }

    /// Every output, in value-reference order, from one fmi2GetReal.
    pub fn outputs(&self) -> Vec<f64> {
        let mut y = vec![f64::NAN; self.outputs.len()];
        let st = unsafe { fmi2GetReal(self.c, self.outputs.as_ptr(), y.len(), y.as_mut_ptr()) };
        assert_eq!(st, FMI2_OK, "{:?}", self.log.take());
        y
    }

    pub fn do_step(&self, t: f64, h: f64) -> fmi2Status {
        unsafe { fmi2DoStep(self.c, t, h, FMI2_TRUE) }
    }

    /// DoStep from the current communication point; advances it on success.
    pub fn step(&self, h: f64) -> fmi2Status {
        let st = self.do_step(self.time.get(), h);
        if st == FMI2_OK {
            self.time.set(self.time.get() + h);
        }
        st
    }

    /// [`Fmu::step`] that must succeed.
    pub fn step_ok(&self, h: f64) {
        let st = self.step(h);
        assert_eq!(st, FMI2_OK, "{:?}", self.log.take());
    }

    pub fn get_state(&self) -> fmi2FMUstate {
        let mut s: fmi2FMUstate = std::ptr::null_mut();
        let st = unsafe { fmi2GetFMUstate(self.c, &mut s) };
        assert_eq!(st, FMI2_OK, "{:?}", self.log.take());
        assert!(!s.is_null());
        s
    }

    pub fn set_state(&self, s: fmi2FMUstate) -> fmi2Status {
        unsafe { fmi2SetFMUstate(self.c, s) }
    }

    pub fn free_state(&self, mut s: fmi2FMUstate) {
        let st = unsafe { fmi2FreeFMUstate(self.c, &mut s) };
        assert_eq!(st, FMI2_OK, "{:?}", self.log.take());
        assert!(s.is_null());
    }

    pub fn serialize(&self, s: fmi2FMUstate) -> Vec<u8> {
        let mut size = 0usize;
        let st = unsafe { fmi2SerializedFMUstateSize(self.c, s, &mut size) };
        assert_eq!(st, FMI2_OK, "{:?}", self.log.take());
        let mut bytes = vec![0u8; size];
        let st = unsafe { fmi2SerializeFMUstate(self.c, s, bytes.as_mut_ptr().cast(), size) };
        assert_eq!(st, FMI2_OK, "{:?}", self.log.take());
        bytes
    }

    /// fmi2DeSerializeFMUstate: the status and the new state (NULL unless fmi2OK).
    pub fn deserialize(&self, bytes: &[u8]) -> (fmi2Status, fmi2FMUstate) {
        let mut s: fmi2FMUstate = std::ptr::null_mut();
        let st =
            unsafe { fmi2DeSerializeFMUstate(self.c, bytes.as_ptr().cast(), bytes.len(), &mut s) };
        (st, s)
    }

    /// The error messages logged so far (taken from the log).
    pub fn errors(&self) -> Vec<String> {
        self.log
            .take()
            .into_iter()
            .filter(|(s, _, _)| *s == FMI2_ERROR)
            .map(|(_, _, m)| m)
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
    /// Uniform in [0, 1).
    pub fn unit(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// A deterministic input sequence that keeps each plant in a sensible range: a slow sine per
/// input plus noise, around a centre (crane PWM within ±1, NeuroArm within a few volts or
/// a fraction of a newton metre, the beam's coils between 0 and 10 V).
pub struct Inputs {
    rng: Rng,
    k: usize,
    n: usize,
    centre: f64,
    amplitude: f64,
}

impl Inputs {
    pub fn new(id: &str, seed: u64) -> Inputs {
        let (centre, amplitude) = match id {
            "crane3d" => (0.0, 0.6),
            "neuroarm" => (0.0, 4.0),
            "neuroarm_torque" => (0.0, 0.2),
            "beam" => (5.0, 4.0),
            _ => panic!("no input range for `{id}`"),
        };
        Inputs {
            rng: Rng(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1),
            k: 0,
            n: info(id)
                .variables
                .iter()
                .filter(|v| v.causality == Causality::Input)
                .count(),
            centre,
            amplitude,
        }
    }

    pub fn next(&mut self) -> Vec<f64> {
        let k = self.k as f64;
        self.k += 1;
        (0..self.n)
            .map(|i| {
                let wave = (0.05 * k + 1.7 * i as f64).sin();
                let noise = 2.0 * self.rng.unit() - 1.0;
                self.centre + self.amplitude * (0.7 * wave + 0.3 * noise)
            })
            .collect()
    }
}

/// Runs `steps` communication steps of `h` with `inputs` set before each; every output after
/// every step, flattened.
pub fn trajectory(fmu: &Fmu, inputs: &mut Inputs, steps: usize, h: f64) -> Vec<f64> {
    let mut out = Vec::with_capacity(steps * fmu.outputs.len());
    for _ in 0..steps {
        assert_eq!(fmu.set_inputs(&inputs.next()), FMI2_OK);
        fmu.step_ok(h);
        out.extend(fmu.outputs());
    }
    out
}

/// Fails with the first differing value unless `a` and `b` are equal bit for bit.
pub fn assert_bits(a: &[f64], b: &[f64], what: &str) {
    assert_eq!(a.len(), b.len(), "{what}: lengths differ");
    if let Some(i) = a
        .iter()
        .zip(b)
        .position(|(x, y)| x.to_bits() != y.to_bits())
    {
        panic!(
            "{what}: value {i} differs: {:e} vs {:e} (difference {:e})",
            a[i],
            b[i],
            a[i] - b[i]
        );
    }
}

/// Copies the model files of `ids` into `dir`.
pub fn copy_models(ids: &[&str], dir: &Path) {
    std::fs::create_dir_all(dir).unwrap();
    for id in ids {
        for file in spec(id).files {
            std::fs::copy(models_dir().join(file), dir.join(file)).unwrap();
        }
    }
}

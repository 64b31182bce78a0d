//! Cost of one communication step per plant, in one run: `fmi2DoStep` through the C API, with
//! the fmi2SetReal of the inputs and the fmi2GetReal of the outputs a master makes around it,
//! against the native plant (`set_input` + `Plant::step` + `output_values`) of the same model
//! at the same substeps. Prints native time / FMU time per plant at the end (target >= 0.95),
//! from criterion's estimates and from the best of interleaved rounds of both variants (on a
//! shared 2-core machine, the load of other processes moves criterion's separate runs apart).
//!
//! Both variants replay the same trajectory: chunks of `CHUNK` steps from the initial state
//! (the state is restored between chunks, outside the timed region), so neither spends its time
//! in a costlier part of the state space than the other.
//!
//! `cargo bench -p plant-fmu --bench dostep`

// Benchmark set-up code: a failed unwrap is a broken benchmark, reported at once.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::ffi::CString;
use std::hint::black_box;
use std::path::PathBuf;
use std::time::{Duration, Instant};

use criterion::Criterion;
use fmi2_export::description;
use fmi2_export::resources::file_uri;
use fmi2_export::variables::Causality;
use plant_fmu::capi::*;
use plant_fmu::fmi2::*;
use plant_fmu::registry::{self, PLANTS};

const SAMPLE_SIZE: usize = 20;
/// Steps between two returns to the initial state.
const CHUNK: usize = 1000;

fn models_dir() -> PathBuf {
    std::fs::canonicalize(concat!(env!("CARGO_MANIFEST_DIR"), "/../models")).unwrap()
}

/// The input of step `k` of a chunk: a slow sine per input around the plant's operating point.
fn input(id: &str, k: usize, i: usize) -> f64 {
    let (centre, amplitude) = match id {
        "crane3d" => (0.0, 0.6),
        "neuroarm" => (0.0, 4.0),
        "neuroarm_torque" => (0.0, 0.2),
        "beam" => (5.0, 4.0),
        _ => (0.0, 0.0),
    };
    centre + amplitude * (0.01 * k as f64 + 1.7 * i as f64).sin()
}

/// Per-sample (iterations, time) of criterion's measurement, for the ratio.
#[derive(Default)]
struct Samples(Vec<(u64, Duration)>);

impl Samples {
    /// Time per iteration: the slope through the origin of criterion's linear sampling
    /// (criterion's own estimate), over the measurement samples (the warm-up runs come first).
    fn per_iter(&self) -> Duration {
        let last = &self.0[self.0.len().saturating_sub(SAMPLE_SIZE)..];
        let (xy, xx) = last.iter().fold((0.0, 0.0), |(xy, xx), &(n, d)| {
            let x = n as f64;
            (xy + x * d.as_secs_f64(), xx + x * x)
        });
        Duration::from_secs_f64(xy / xx)
    }
}

/// One way of stepping a plant: natively or through the C API.
trait Stepper {
    /// Back to the initial state (untimed).
    fn restart(&mut self);
    /// Step `j` of a chunk: set the inputs, step, read the outputs.
    fn step(&mut self, j: usize);
}

/// The plant API as the orchestrator drives it.
struct Native {
    id: &'static str,
    plant: mujoco_plant::Plant,
    initial: mujoco_plant::PlantState,
    outs: Vec<f64>,
}

impl Stepper for Native {
    fn restart(&mut self) {
        self.plant.restore_state(&self.initial).unwrap();
    }
    fn step(&mut self, j: usize) {
        for i in 0..self.plant.inputs().len() {
            self.plant.set_input(i, input(self.id, j, i));
        }
        self.plant.step().unwrap();
        self.outs.copy_from_slice(self.plant.output_values());
        black_box(&self.outs);
    }
}

/// A master's check of a call's status: anything but fmi2OK stops the benchmark (a benchmark
/// of calls that fail would time the error path).
fn ok(status: fmi2Status, call: &str) {
    if status != FMI2_OK {
        let name = status_name(status).unwrap_or("an undefined status");
        panic!("{call} returned {name} ({status})");
    }
}

/// What a master does each step, through the exported C functions.
struct Fmu {
    id: &'static str,
    c: fmi2Component,
    _callbacks: Box<fmi2CallbackFunctions>,
    initial: fmi2FMUstate,
    inputs: Vec<u32>,
    outputs: Vec<u32>,
    ins: Vec<f64>,
    outs: Vec<f64>,
    t: f64,
    h: f64,
}

impl Fmu {
    fn new(spec: &registry::PlantSpec, info: &fmi2_export::model::ModelInfo) -> Fmu {
        let vrs = |causality| -> Vec<u32> {
            info.variables
                .iter()
                .filter(|v| v.causality == causality)
                .map(|v| v.vr)
                .collect()
        };
        let (inputs, outputs) = (vrs(Causality::Input), vrs(Causality::Output));
        let callbacks = Box::new(fmi2CallbackFunctions {
            logger: None,
            allocate_memory: None,
            free_memory: None,
            step_finished: None,
            component_environment: std::ptr::null_mut(),
        });
        let guid = CString::new(description::default_guid(info)).unwrap();
        let uri = CString::new(file_uri(&models_dir())).unwrap();
        let c = unsafe {
            fmi2Instantiate(
                c"bench".as_ptr(),
                FMI2_CO_SIMULATION,
                guid.as_ptr(),
                uri.as_ptr(),
                &*callbacks,
                FMI2_FALSE,
                FMI2_FALSE,
            )
        };
        assert!(
            !c.is_null(),
            "{}: fmi2Instantiate failed",
            spec.model_identifier
        );
        let mut initial: fmi2FMUstate = std::ptr::null_mut();
        unsafe {
            assert_eq!(fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0), FMI2_OK);
            assert_eq!(fmi2EnterInitializationMode(c), FMI2_OK);
            assert_eq!(fmi2ExitInitializationMode(c), FMI2_OK);
            assert_eq!(fmi2GetFMUstate(c, &mut initial), FMI2_OK);
        }
        Fmu {
            id: spec.model_identifier,
            c,
            _callbacks: callbacks,
            initial,
            ins: vec![0.0; inputs.len()],
            outs: vec![0.0; outputs.len()],
            inputs,
            outputs,
            t: 0.0,
            h: info.default_step,
        }
    }
}

impl Drop for Fmu {
    fn drop(&mut self) {
        unsafe { fmi2FreeInstance(self.c) };
    }
}

impl Stepper for Fmu {
    fn restart(&mut self) {
        assert_eq!(unsafe { fmi2SetFMUstate(self.c, self.initial) }, FMI2_OK);
        self.t = 0.0;
    }
    fn step(&mut self, j: usize) {
        for (i, u) in self.ins.iter_mut().enumerate() {
            *u = input(self.id, j, i);
        }
        unsafe {
            let (c, n, m) = (self.c, self.inputs.len(), self.outputs.len());
            ok(
                fmi2SetReal(c, self.inputs.as_ptr(), n, self.ins.as_ptr()),
                "fmi2SetReal",
            );
            ok(fmi2DoStep(c, self.t, self.h, FMI2_TRUE), "fmi2DoStep");
            ok(
                fmi2GetReal(c, self.outputs.as_ptr(), m, self.outs.as_mut_ptr()),
                "fmi2GetReal",
            );
        }
        self.t += self.h;
        black_box(&self.outs);
    }
}

/// Times `iters` steps in chunks of `CHUNK`, restarting (untimed) at the start of every chunk;
/// `k` (the step within the chunk) persists across criterion's samples.
fn chunked(iters: u64, k: &mut usize, s: &mut impl Stepper) -> Duration {
    let mut total = Duration::ZERO;
    let mut left = iters as usize;
    while left > 0 {
        if *k == CHUNK {
            s.restart();
            *k = 0;
        }
        let n = left.min(CHUNK - *k);
        let start = Instant::now();
        for j in *k..*k + n {
            s.step(j);
        }
        total += start.elapsed();
        *k += n;
        left -= n;
    }
    total
}

/// One whole chunk from the initial state, timed.
fn chunk(s: &mut impl Stepper) -> Duration {
    s.restart();
    let start = Instant::now();
    for j in 0..CHUNK {
        s.step(j);
    }
    start.elapsed()
}

/// Criterion's measurement of `s` as `name` in `group`; returns its time per step.
fn measure(
    group: &mut criterion::BenchmarkGroup<'_, criterion::measurement::WallTime>,
    name: &str,
    s: &mut impl Stepper,
) -> Duration {
    let mut samples = Samples::default();
    let mut k = CHUNK;
    group.bench_function(name, |b| {
        b.iter_custom(|iters| {
            let d = chunked(iters, &mut k, s);
            samples.0.push((iters, d));
            d
        })
    });
    samples.per_iter()
}

/// Per plant: criterion's time per step (native, FMU) and the best chunk of each over
/// `ROUNDS` interleaved rounds (robust against load from other processes on a shared machine).
struct Result {
    native: Duration,
    fmu: Duration,
    best_native: Duration,
    best_fmu: Duration,
}

/// Interleaved rounds after criterion's runs.
const ROUNDS: usize = 15;

fn bench_plant(c: &mut Criterion, spec: &registry::PlantSpec, rounds: usize) -> Result {
    let dir = models_dir();
    let info = registry::describe(spec, &dir).unwrap();
    let plant = plant_fmu::model::build(&dir.join(spec.file), |b| b).unwrap();
    assert_eq!(plant.comm_step(), info.default_step);
    let mut native = Native {
        id: spec.model_identifier,
        initial: plant.save_state(),
        outs: vec![0.0; plant.outputs().len()],
        plant,
    };
    let mut fmu = Fmu::new(spec, &info);
    let mut group = c.benchmark_group(spec.model_identifier);
    let native_time = measure(&mut group, "native Plant::step", &mut native);
    let fmu_time = measure(&mut group, "fmi2SetReal+DoStep+GetReal", &mut fmu);
    group.finish();
    let (mut best_native, mut best_fmu) = (Duration::MAX, Duration::MAX);
    for round in 0..rounds {
        let (n, f) = if round % 2 == 0 {
            let n = chunk(&mut native);
            (n, chunk(&mut fmu))
        } else {
            let f = chunk(&mut fmu);
            (chunk(&mut native), f)
        };
        best_native = best_native.min(n / CHUNK as u32);
        best_fmu = best_fmu.min(f / CHUNK as u32);
    }
    unsafe { fmi2FreeFMUstate(fmu.c, &mut fmu.initial) };
    Result {
        native: native_time,
        fmu: fmu_time,
        best_native,
        best_fmu,
    }
}

fn main() {
    let mut c = Criterion::default()
        .sample_size(SAMPLE_SIZE)
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(2))
        .configure_from_args();
    // `cargo bench` passes --bench; `cargo test --benches` does not, and criterion then runs
    // each routine once as a smoke test: no interleaved rounds, no table.
    let benching = std::env::args().any(|a| a == "--bench");
    let results: Vec<_> = PLANTS
        .iter()
        .map(|spec| bench_plant(&mut c, spec, if benching { ROUNDS } else { 0 }))
        .collect();
    c.final_summary();
    if !benching {
        return;
    }
    let us = |d: Duration| d.as_secs_f64() * 1e6;
    println!(
        "\nµs per communication step (criterion estimate; best {CHUNK}-step chunk of {ROUNDS} interleaved rounds)"
    );
    println!(
        "{:<16} {:>8} {:>10} {:>10} {:>11} {:>11} {:>11} {:>11}",
        "plant", "substeps", "native", "FMU", "native/FMU", "best nat.", "best FMU", "native/FMU"
    );
    for (spec, r) in PLANTS.iter().zip(results) {
        let substeps = plant_fmu::model::build(&models_dir().join(spec.file), |b| b)
            .unwrap()
            .substeps();
        println!(
            "{:<16} {substeps:>8} {:>10.3} {:>10.3} {:>11.3} {:>11.3} {:>11.3} {:>11.3}",
            spec.model_identifier,
            us(r.native),
            us(r.fmu),
            r.native.as_secs_f64() / r.fmu.as_secs_f64(),
            us(r.best_native),
            us(r.best_fmu),
            r.best_native.as_secs_f64() / r.best_fmu.as_secs_f64(),
        );
    }
}

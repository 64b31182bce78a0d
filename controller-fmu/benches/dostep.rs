//! Cost of one communication step per controller: `fmi2DoStep` through the C API (with and
//! without the Set/Get calls a master makes around it) against calling the controller directly.
//!
//! Every status is checked as a master checks it (a non-OK status panics, naming the call and the
//! status): a benchmark of calls that fail would time the error path.
//!
//! `cargo bench -p controller-fmu --bench dostep`

// Benchmark set-up code: a failed unwrap is a broken benchmark, reported at once.
#![allow(clippy::unwrap_used)]

use std::ffi::CString;
use std::hint::black_box;

use controller_fmu::capi::*;
use controller_fmu::controller::ControllerInfo;
use controller_fmu::description;
use controller_fmu::fmi2::*;
use controller_fmu::registry::{self, CONTROLLERS};
use controller_fmu::variables::Causality;
use criterion::{Criterion, criterion_group, criterion_main};

struct Instance(fmi2Component);

/// A master's check of a call's status: anything but fmi2OK stops the benchmark.
fn ok(status: fmi2Status, call: &str) {
    if status != FMI2_OK {
        let name = status_name(status).unwrap_or("an undefined status");
        panic!("{call} returned {name} ({status})");
    }
}

impl Drop for Instance {
    fn drop(&mut self) {
        unsafe { fmi2FreeInstance(self.0) };
    }
}

fn instantiate(info: &ControllerInfo, overrides: &[(&str, f64)]) -> Instance {
    let cb = Box::leak(Box::new(fmi2CallbackFunctions {
        logger: None,
        allocate_memory: None,
        free_memory: None,
        step_finished: None,
        component_environment: std::ptr::null_mut(),
    }));
    let guid = CString::new(description::default_guid(info)).unwrap();
    let c = unsafe {
        fmi2Instantiate(
            c"bench".as_ptr(),
            FMI2_CO_SIMULATION,
            guid.as_ptr(),
            std::ptr::null(),
            cb,
            0,
            0,
        )
    };
    assert!(!c.is_null());
    for (name, value) in overrides {
        let v = info.variable(name).unwrap();
        let st = match v.kind {
            controller_fmu::variables::Kind::Integer => unsafe {
                fmi2SetInteger(c, &v.vr, 1, &(*value as i32))
            },
            _ => unsafe { fmi2SetReal(c, &v.vr, 1, value) },
        };
        ok(st, &format!("fmi2Set of {name}"));
    }
    unsafe {
        ok(
            fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0),
            "fmi2SetupExperiment",
        );
        ok(
            fmi2EnterInitializationMode(c),
            "fmi2EnterInitializationMode",
        );
        ok(fmi2ExitInitializationMode(c), "fmi2ExitInitializationMode");
    }
    Instance(c)
}

fn bench_controller(c: &mut Criterion, label: &str, id: &str, overrides: &[(&str, f64)]) {
    let info = registry::find(id).unwrap();
    let h = info.default_step;
    let inputs: Vec<u32> = info
        .variables
        .iter()
        .filter(|v| v.causality == Causality::Input)
        .map(|v| v.vr)
        .collect();
    let outputs: Vec<u32> = info.outputs().map(|v| v.vr).collect();
    let mut group = c.benchmark_group(label);

    let fmu = instantiate(info, overrides);
    let mut t = 0.0;
    group.bench_function("fmi2DoStep", |b| {
        b.iter(|| {
            ok(unsafe { fmi2DoStep(fmu.0, t, h, 1) }, "fmi2DoStep");
            t += h;
        })
    });

    let fmu = instantiate(info, overrides);
    let mut t = 0.0;
    let mut x = 0.0f64;
    let mut ins = vec![0.0; inputs.len()];
    let mut outs = vec![0.0; outputs.len()];
    group.bench_function("SetReal+DoStep+GetReal", |b| {
        b.iter(|| {
            x = (x + 0.001).fract();
            ins.iter_mut().for_each(|v| *v = x);
            unsafe {
                ok(
                    fmi2SetReal(fmu.0, inputs.as_ptr(), inputs.len(), ins.as_ptr()),
                    "fmi2SetReal",
                );
                ok(fmi2DoStep(fmu.0, t, h, 1), "fmi2DoStep");
                ok(
                    fmi2GetReal(fmu.0, outputs.as_ptr(), outputs.len(), outs.as_mut_ptr()),
                    "fmi2GetReal",
                );
            }
            t += h;
            black_box(outs[0])
        })
    });

    let mut values = info.start_values();
    for (name, value) in overrides {
        values[info.variable(name).unwrap().vr as usize] = *value;
    }
    let mut ctl = info.new.make();
    ctl.configure(&mut values).unwrap();
    ctl.initialize(&values);
    group.bench_function("Rust step+outputs", |b| {
        b.iter(|| {
            ctl.step(black_box(&values), h).unwrap();
            ctl.outputs(&mut values);
            black_box(values[outputs[0] as usize])
        })
    });
    group.finish();
}

fn benches(c: &mut Criterion) {
    for info in CONTROLLERS {
        bench_controller(c, &info.model_identifier, &info.model_identifier, &[]);
    }
    bench_controller(c, "fopd_gl_memory_100", "fopd", &[("memory", 100.0)]);
    bench_controller(c, "fopd_oustaloup", "fopd", &[("method", 1.0)]);
}

criterion_group! {
    name = dostep;
    config = Criterion::default().warm_up_time(std::time::Duration::from_millis(300)).measurement_time(std::time::Duration::from_secs(1)).sample_size(30);
    targets = benches
}
criterion_main!(dostep);

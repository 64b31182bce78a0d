//! Cost of one communication step per controller: `fmi2DoStep` and `fmi3DoStep` through the C
//! APIs (with and without the Set/Get calls a master makes around them) against calling the
//! controller directly. Both APIs drive the same instance type, so the FMI 3 figures measure
//! only its own layer (the table, the nValues and type checks, the DoStep out-arguments).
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

struct Instance3(fmi2_export::fmi3::abi::fmi3Instance);

impl Drop for Instance3 {
    fn drop(&mut self) {
        unsafe { controller_fmu::capi3::fmi3FreeInstance(self.0) };
    }
}

/// The FMI 3 counterpart of [`instantiate`]: in Step Mode with `overrides` set.
fn instantiate3(info: &ControllerInfo, overrides: &[(&str, f64)]) -> Instance3 {
    use controller_fmu::capi3::*;
    let token = CString::new(fmi2_export::fmi3::description::default_token(info)).unwrap();
    let c = unsafe {
        fmi3InstantiateCoSimulation(
            c"bench".as_ptr(),
            token.as_ptr(),
            std::ptr::null(),
            false,
            false,
            false,
            false,
            std::ptr::null(),
            0,
            std::ptr::null_mut(),
            None,
            None,
        )
    };
    assert!(!c.is_null());
    for (name, value) in overrides {
        let v = info.variable(name).unwrap();
        let st = match v.kind {
            controller_fmu::variables::Kind::Integer => unsafe {
                fmi3SetInt32(c, &v.vr, 1, &(*value as i32), 1)
            },
            _ => unsafe { fmi3SetFloat64(c, &v.vr, 1, value, 1) },
        };
        ok(st, &format!("fmi3Set of {name}"));
    }
    unsafe {
        ok(
            fmi3EnterInitializationMode(c, false, 0.0, 0.0, false, 0.0),
            "fmi3EnterInitializationMode",
        );
        ok(fmi3ExitInitializationMode(c), "fmi3ExitInitializationMode");
    }
    Instance3(c)
}

/// One `fmi3DoStep` as a master calls it, its out-arguments checked.
fn do_step3(c: fmi2_export::fmi3::abi::fmi3Instance, t: f64, h: f64) {
    let (mut event, mut terminate, mut early, mut last) = (false, false, false, 0.0);
    let status = unsafe {
        controller_fmu::capi3::fmi3DoStep(
            c,
            t,
            h,
            true,
            &mut event,
            &mut terminate,
            &mut early,
            &mut last,
        )
    };
    ok(status, "fmi3DoStep");
    assert!(!(event || terminate || early));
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

    let fmu3 = instantiate3(info, overrides);
    let mut t = 0.0;
    group.bench_function("fmi3DoStep", |b| {
        b.iter(|| {
            do_step3(fmu3.0, t, h);
            t += h;
        })
    });

    let fmu3 = instantiate3(info, overrides);
    let mut t = 0.0;
    let mut x = 0.0f64;
    let mut ins = vec![0.0; inputs.len()];
    let mut outs = vec![0.0; outputs.len()];
    group.bench_function("SetFloat64+DoStep+GetFloat64", |b| {
        b.iter(|| {
            x = (x + 0.001).fract();
            ins.iter_mut().for_each(|v| *v = x);
            unsafe {
                use controller_fmu::capi3::{fmi3GetFloat64, fmi3SetFloat64};
                let (i, o) = (inputs.len(), outputs.len());
                ok(
                    fmi3SetFloat64(fmu3.0, inputs.as_ptr(), i, ins.as_ptr(), i),
                    "fmi3SetFloat64",
                );
                do_step3(fmu3.0, t, h);
                ok(
                    fmi3GetFloat64(fmu3.0, outputs.as_ptr(), o, outs.as_mut_ptr(), o),
                    "fmi3GetFloat64",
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

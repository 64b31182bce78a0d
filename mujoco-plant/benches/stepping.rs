//! MuJoCo steps per second through the plant API against raw mujoco-rs stepping of the same
//! model with the same substeps, in the same run.
//!
//! Raw = set `ctrl`, `mj_step` x substeps (what a bare simulation loop does, outputs stale).
//! Plant = `set_input` for every input + `Plant::step` (end-of-step outputs, failure checks,
//! disturbances and delays when configured). The ratio is printed at the end:
//!
//!     cargo bench -p mujoco-plant --bench stepping

use std::hint::black_box;
use std::path::PathBuf;
use std::time::{Duration, Instant};

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use mujoco_plant::Plant;
use mujoco_rs::prelude::{MjData, MjModel};

const MODELS: [&str; 4] = [
    "crane3d.xml",
    "neuroarm.xml",
    "neuroarm_torque.xml",
    "beam.xml",
];

fn path(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../models")
        .join(name)
}

fn plant(name: &str) -> Plant {
    match Plant::builder(path(name)).build() {
        Ok(p) => p,
        Err(e) => panic!("{e}"),
    }
}

fn raw(name: &str) -> MjData<Box<MjModel>> {
    match MjModel::from_xml(path(name)) {
        Ok(m) => MjData::new(Box::new(m)),
        Err(e) => panic!("{e}"),
    }
}

/// A small input that keeps every model moving but bounded for long runs.
fn input(k: u64, i: usize) -> f64 {
    0.1 * ((k as f64) * 0.01 + i as f64).sin()
}

fn step_raw(data: &mut MjData<Box<MjModel>>, substeps: usize, k: u64) {
    for (i, c) in data.ctrl_mut().iter_mut().enumerate() {
        *c = input(k, i);
    }
    for _ in 0..substeps {
        data.step();
    }
}

fn step_plant(p: &mut Plant, k: u64) {
    for i in 0..p.inputs().len() {
        p.set_input(i, input(k, i));
    }
    if let Err(e) = p.step() {
        panic!("{e}");
    }
}

fn benches(c: &mut Criterion) {
    for name in MODELS {
        let mut p = plant(name);
        let substeps = p.substeps();
        let mut r = raw(name);
        let mut group = c.benchmark_group(name);
        group.throughput(Throughput::Elements(substeps as u64));
        let mut k = 0u64;
        group.bench_function("raw mujoco-rs", |b| {
            b.iter(|| {
                k += 1;
                step_raw(black_box(&mut r), substeps, k);
            })
        });
        group.bench_function("plant API", |b| {
            b.iter(|| {
                k += 1;
                step_plant(black_box(&mut p), k);
            })
        });
        group.finish();
    }
}

/// Interleaved timing of both loops (ten 0.2 s slices each), best slice, as steps/s and ratio.
fn ratios(_: &mut Criterion) {
    println!("\nMuJoCo steps/s, plant API vs raw mujoco-rs (same model, same substeps):");
    for name in MODELS {
        let mut p = plant(name);
        let substeps = p.substeps();
        let mut r = raw(name);
        let (mut best_raw, mut best_plant) = (0.0f64, 0.0f64);
        let mut k = 0;
        for _ in 0..10 {
            let rate = |f: &mut dyn FnMut()| {
                let start = Instant::now();
                let mut n = 0u64;
                while start.elapsed() < Duration::from_millis(200) {
                    f();
                    n += 1;
                }
                (n * substeps as u64) as f64 / start.elapsed().as_secs_f64()
            };
            best_raw = best_raw.max(rate(&mut || {
                k += 1;
                step_raw(&mut r, substeps, k)
            }));
            best_plant = best_plant.max(rate(&mut || {
                k += 1;
                step_plant(&mut p, k)
            }));
        }
        println!(
            "  {name:22} substeps {substeps:2}: raw {best_raw:10.0}/s, plant {best_plant:10.0}/s, ratio {:.3}",
            best_plant / best_raw
        );
    }
}

criterion_group! {
    name = stepping;
    config = Criterion::default().sample_size(20).measurement_time(Duration::from_secs(2)).warm_up_time(Duration::from_millis(500));
    targets = benches, ratios
}
criterion_main!(stepping);

//! Speed of the orchestrated loop against raw MuJoCo stepping, in one process.
//!
//! Baseline: mujoco-rs stepping the same model with the same substeps and nothing else. Then the
//! plant API alone, the full engine (PI FMU through the C API + recording) without telemetry,
//! and with Zenoh telemetry publishing every frame (with and without a subscriber). Reports
//! steps/s and the ratio to the baseline; the architecture's target is ≥ 0.8 for the engine.
//!
//! Run: `cargo bench -p orchestrator --bench loop_speed` (needs `cargo fmu` first).

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use mujoco_plant::Plant;
use mujoco_rs::prelude::{MjData, MjModel};
use orchestrator::engine::{Engine, Recording};
use orchestrator::scenario::Scenario;

const STOP_TIME: f64 = 60.0;
const REPEATS: usize = 5;

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .map(Path::to_path_buf)
        .unwrap_or_default()
}

/// Best of `REPEATS` wall times of `f`.
fn best(mut f: impl FnMut()) -> Duration {
    (0..REPEATS)
        .map(|_| {
            let t = Instant::now();
            f();
            t.elapsed()
        })
        .min()
        .unwrap_or_default()
}

fn scenario(telemetry: bool, port: u16) -> Scenario {
    let mut s =
        Scenario::load(repo().join("scenarios/crane_pi.toml")).unwrap_or_else(|e| panic!("{e}"));
    s.run.stop_time = STOP_TIME;
    s.telemetry.enabled = telemetry;
    s.telemetry.listen = vec![format!("tcp/127.0.0.1:{port}")];
    s
}

fn run_engine(s: &Scenario, telemetry: Option<&mut orchestrator::telemetry::Telemetry>) {
    let mut engine = Engine::new(s, false).unwrap_or_else(|e| panic!("{e:#}"));
    let mut rec = Recording::default();
    match telemetry {
        Some(t) => engine.run(&mut rec, &mut |k, row| t.publish(k, row)),
        None => engine.run(&mut rec, &mut |_, _| {}),
    }
    .unwrap_or_else(|e| panic!("{e:#}"));
}

fn main() {
    let fmu = repo().join("target/fmu/pi.fmu");
    assert!(
        fmu.is_file(),
        "{} missing: run `cargo fmu` first",
        fmu.display()
    );
    let s = scenario(false, 0);
    let model_path = s.plant.model.clone();
    let step = s.run.step;
    let steps = (STOP_TIME / step).round() as usize;

    let plant = Plant::builder(&model_path)
        .comm_step(step)
        .build()
        .unwrap_or_else(|e| panic!("{e}"));
    let substeps = plant.substeps();
    drop(plant);

    let raw = best(|| {
        let model = MjModel::from_xml(&model_path).unwrap_or_else(|e| panic!("{e}"));
        let mut data = MjData::new(&model);
        for k in 0..steps {
            data.ctrl_mut()[0] = if k % 200 < 100 { 0.5 } else { -0.5 };
            for _ in 0..substeps {
                data.step();
            }
        }
    });
    let plant_api = best(|| {
        let mut plant = Plant::builder(&model_path)
            .comm_step(step)
            .build()
            .unwrap_or_else(|e| panic!("{e}"));
        let ux = plant.input_index("ux").unwrap_or_else(|e| panic!("{e}"));
        for k in 0..steps {
            plant.set_input(ux, if k % 200 < 100 { 0.5 } else { -0.5 });
            plant.step().unwrap_or_else(|e| panic!("{e}"));
        }
    });
    let engine = best(|| run_engine(&s, None));

    let port = 17_447;
    let st = scenario(true, port);
    let names: Vec<String> = {
        let e = Engine::new(&st, false).unwrap_or_else(|e| panic!("{e:#}"));
        e.signals().iter().map(|x| x.name.clone()).collect()
    };
    let mut telemetry =
        orchestrator::telemetry::Telemetry::start(&st.telemetry, "bench", &names, "{}".into())
            .unwrap_or_else(|e| panic!("{e:#}"));
    let with_telemetry = best(|| run_engine(&st, Some(&mut telemetry)));
    // A subscriber in the same process, over loopback TCP, on its own session.
    let mut sub_cfg = st.telemetry.clone();
    sub_cfg.listen = vec![];
    sub_cfg.connect = vec![format!("tcp/127.0.0.1:{port}")];
    let sub_session = zenoh::Wait::wait(zenoh::open(
        orchestrator::telemetry::zenoh_config(&sub_cfg).unwrap_or_else(|e| panic!("{e:#}")),
    ))
    .unwrap_or_else(|e| panic!("{e}"));
    let received = std::sync::Arc::new(std::sync::atomic::AtomicU64::new(0));
    let counter = received.clone();
    let _sub = zenoh::Wait::wait(
        sub_session
            .declare_subscriber("cosim/bench/frame")
            .callback(move |_| {
                counter.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
            }),
    )
    .unwrap_or_else(|e| panic!("{e}"));
    let matched = telemetry.wait_for_subscriber(Duration::from_secs(10));
    let with_subscriber = best(|| run_engine(&st, Some(&mut telemetry)));
    std::thread::sleep(Duration::from_millis(300));

    let rate = |d: Duration| steps as f64 / d.as_secs_f64();
    println!(
        "loop_speed: crane3d.xml, {steps} communication steps of {step} s × {substeps} MuJoCo substeps, best of {REPEATS}"
    );
    println!("{:<44} {:>12} {:>8}", "variant", "steps/s", "ratio");
    for (name, d) in [
        ("raw mujoco-rs (baseline)", raw),
        ("plant API", plant_api),
        ("engine: PI FMU + recording", engine),
        ("engine + Zenoh telemetry, no subscriber", with_telemetry),
        ("engine + Zenoh telemetry, 1 subscriber", with_subscriber),
    ] {
        println!(
            "{name:<44} {:>12.0} {:>8.3}",
            rate(d),
            raw.as_secs_f64() / d.as_secs_f64()
        );
    }
    println!(
        "subscriber matched: {matched}; frames received: {} of {}",
        received.load(std::sync::atomic::Ordering::Relaxed),
        (steps + 1) * REPEATS
    );
}

//! Speed of the orchestrated loop against raw MuJoCo stepping, in one process.
//!
//! Baseline: mujoco-rs stepping the same model with the same substeps and nothing else. Then the
//! plant API alone, the full engine (PI FMU through the C API + the observers of `cosim run`:
//! CSV streamed to a file, metrics spill, plot decimation) without telemetry, and with Zenoh
//! telemetry publishing every frame (with and without a subscriber). Each engine variant is
//! timed from the first step to the last row handed to the observers (not the CSV's last write,
//! the metrics' passes or the SVG after the loop). Reports steps/s and the ratio to the
//! baseline; the architecture's target is ≥ 0.8 for the engine.
//!
//! Run: `cargo bench -p cosim-run --bench loop_speed` (needs `cargo fmu` first).

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use cosim_core::engine::Engine;
use cosim_core::observer::{Observer, RecordingError};
use cosim_live::telemetry::{Telemetry, zenoh_config};
use cosim_outputs::csv::CsvWriter;
use cosim_outputs::metrics::{MetricsRecorder, metric_specs};
use cosim_outputs::plot::{Panel, PlotRecorder};
use cosim_scenario::Scenario;
use mujoco_plant::Plant;
use mujoco_rs::prelude::{MjData, MjModel};
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use zenoh::Wait;

const STOP_TIME: f64 = 60.0;
const REPEATS: usize = 5;

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .and_then(Path::parent)
        .map(Path::to_path_buf)
        .unwrap_or_default()
}

/// Best time of each variant over `REPEATS` rounds; the variants take turns within a round,
/// so a slow spell of the machine does not favour one of them. Each variant times its own
/// stepping loop only (loading a model or unpacking an FMU is not part of the loop).
fn best_of_rounds(variants: &mut [&mut dyn FnMut() -> Duration]) -> Vec<Duration> {
    let mut best = vec![Duration::MAX; variants.len()];
    for _ in 0..REPEATS {
        for (b, f) in best.iter_mut().zip(variants.iter_mut()) {
            *b = (*b).min(f());
        }
    }
    best
}

fn scenario(telemetry: bool, port: u16) -> Scenario {
    let mut s =
        Scenario::load(repo().join("scenarios/crane_pi.toml")).unwrap_or_else(|e| panic!("{e}"));
    s.run.stop_time = STOP_TIME;
    s.telemetry.enabled = telemetry;
    s.telemetry.listen = vec![format!("tcp/127.0.0.1:{port}")];
    s
}

/// Notes when it saw the last row: the end of the loop, before the observers finish.
struct LastRow(Option<Instant>);

impl Observer for LastRow {
    fn step(&mut self, _step: u64, _values: &[f64]) -> Result<(), RecordingError> {
        self.0 = Some(Instant::now());
        Ok(())
    }
}

fn run_engine(s: &Scenario, telemetry: Option<&mut Telemetry>) -> Duration {
    let mut engine = Engine::from_system(&s.system(), false).unwrap_or_else(|e| panic!("{e:#}"));
    let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
    let mut csv = CsvWriter::new(dir.path().join("signals.csv"));
    let mut metrics = MetricsRecorder::new(metric_specs(s), dir.path());
    let panels = vec![
        Panel {
            title: "x".into(),
            signals: vec!["ref.x".into(), "plant.x".into()],
        },
        Panel {
            title: "inputs".into(),
            signals: vec!["plant.ux".into(), "plant.uy".into(), "plant.uz".into()],
        },
    ];
    let mut plot = PlotRecorder::new(panels, dir.path().join("plot.svg"));
    let mut last = LastRow(None);
    let mut observers: Vec<&mut dyn Observer> = vec![&mut csv, &mut metrics, &mut plot];
    if let Some(t) = telemetry {
        observers.push(t);
    }
    observers.push(&mut last);
    let t = Instant::now();
    engine
        .run(&mut observers)
        .unwrap_or_else(|e| panic!("{e:#}"));
    drop(observers);
    last.0.map_or(Duration::MAX, |end| end - t)
}

fn main() {
    let fmu = repo().join("target/fmu/pi.fmu");
    assert!(
        fmu.is_file(),
        "{} missing: run `cargo fmu` first",
        fmu.display()
    );
    let s = scenario(false, 0);
    let model_path = s
        .plant
        .as_ref()
        .map(|p| p.model.clone())
        .unwrap_or_else(|| panic!("crane_pi.toml has a [plant]"));
    let step = s.run.step;
    let steps = (STOP_TIME / step).round() as usize;
    let substeps = Plant::builder(&model_path)
        .comm_step(step)
        .build()
        .unwrap_or_else(|e| panic!("{e}"))
        .substeps();

    let mut raw = || {
        let model = MjModel::from_xml(&model_path).unwrap_or_else(|e| panic!("{e}"));
        let mut data = MjData::new(&model);
        let t = Instant::now();
        for k in 0..steps {
            data.ctrl_mut()[0] = if k % 200 < 100 { 0.5 } else { -0.5 };
            for _ in 0..substeps {
                data.step();
            }
        }
        t.elapsed()
    };
    let mut plant_api = || {
        let mut plant = Plant::builder(&model_path)
            .comm_step(step)
            .build()
            .unwrap_or_else(|e| panic!("{e}"));
        let ux = plant.input_index("ux").unwrap_or_else(|e| panic!("{e}"));
        let t = Instant::now();
        for k in 0..steps {
            plant.set_input(ux, if k % 200 < 100 { 0.5 } else { -0.5 });
            plant.step().unwrap_or_else(|e| panic!("{e}"));
        }
        t.elapsed()
    };
    let mut engine = || run_engine(&s, None);

    // Two telemetry sessions for the whole benchmark: one nobody subscribes to, one watched by
    // a subscriber in this process over loopback TCP (its own session).
    let port = 17_447;
    let st = scenario(true, port);
    let names: Vec<String> = Engine::from_system(&st.system(), false)
        .unwrap_or_else(|e| panic!("{e:#}"))
        .signals()
        .iter()
        .map(|x| x.name.clone())
        .collect();
    let mut watched = Telemetry::start(&st.telemetry, "bench", &names, "{}".into())
        .unwrap_or_else(|e| panic!("{e:#}"));
    let mut quiet_cfg = st.telemetry.clone();
    quiet_cfg.listen = vec![format!("tcp/127.0.0.1:{}", port + 1)];
    let mut unwatched = Telemetry::start(&quiet_cfg, "bench-unwatched", &names, "{}".into())
        .unwrap_or_else(|e| panic!("{e:#}"));
    let mut sub_cfg = st.telemetry.clone();
    sub_cfg.listen = vec![];
    sub_cfg.connect = vec![format!("tcp/127.0.0.1:{port}")];
    let sub_session = zenoh::open(zenoh_config(&sub_cfg).unwrap_or_else(|e| panic!("{e:#}")))
        .wait()
        .unwrap_or_else(|e| panic!("{e}"));
    let received = Arc::new(AtomicU64::new(0));
    let counter = received.clone();
    let _sub = sub_session
        .declare_subscriber("cosim/bench/frame")
        .callback(move |_| {
            counter.fetch_add(1, Ordering::Relaxed);
        })
        .wait()
        .unwrap_or_else(|e| panic!("{e}"));
    let matched = watched.wait_for_subscriber(Duration::from_secs(10));
    let mut with_unwatched = || run_engine(&st, Some(&mut unwatched));
    let mut with_watched = || run_engine(&st, Some(&mut watched));

    let times = best_of_rounds(&mut [
        &mut raw,
        &mut plant_api,
        &mut engine,
        &mut with_unwatched,
        &mut with_watched,
    ]);
    std::thread::sleep(Duration::from_millis(300));
    let rate = |d: Duration| steps as f64 / d.as_secs_f64();
    println!(
        "loop_speed: crane3d.xml, {steps} communication steps of {step} s × {substeps} MuJoCo substeps, best of {REPEATS} rounds"
    );
    println!("{:<44} {:>12} {:>8}", "variant", "steps/s", "ratio");
    let names = [
        "raw mujoco-rs (baseline)",
        "plant API",
        "engine: PI FMU + streamed recording",
        "engine + Zenoh telemetry, no subscriber",
        "engine + Zenoh telemetry, 1 subscriber",
    ];
    for (name, d) in names.iter().zip(&times) {
        println!(
            "{name:<44} {:>12.0} {:>8.3}",
            rate(*d),
            times[0].as_secs_f64() / d.as_secs_f64()
        );
    }
    println!(
        "subscriber matched: {matched}; frames received: {} of {}",
        received.load(Ordering::Relaxed),
        (steps + 1) * REPEATS
    );
}

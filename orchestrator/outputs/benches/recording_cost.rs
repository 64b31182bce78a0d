//! What recording `run.mcap` costs on a wide system, against the JSON recording it replaced,
//! as a ratio in one run.
//!
//! The system is a chain of 100 components of 3 signals each (301 columns with `time`, the
//! shape of the 100-FMU SSP chain of `scripts/bench-ssp.py`), 10 000 rows. Two recorders, each
//! timed from its first row to its file closed (so a writer thread joined at the end counts):
//!
//! - `protobuf`: [`McapRecorder`], as `cosim run` records: rows copied to its writer thread,
//!   one `cosim.Signals` protobuf message per row, through the Foxglove SDK's MCAP sink;
//! - `json`: the recording it replaced, rebuilt here as the baseline: one JSON message per
//!   component per row (serde_json's shortest round-trip numbers), written on the calling
//!   thread by the `mcap` crate with the same zstd chunks.
//!
//! The two take turns, `ROUNDS` times; each figure is the best. Prints µs per row, the file
//! sizes and the ratio json / protobuf.
//!
//! Run: `cargo bench -p cosim-outputs --bench recording_cost` (not a test: a timing, best taken
//! on a quiet machine). Without cargo bench's `--bench` argument (a test runner listing or
//! running every target) it does nothing.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::Path;
use std::time::{Duration, Instant};

use cosim_core::engine::Signal;
use cosim_core::observer::{Observer, Outcome, RecordingError};
use cosim_outputs::mcap::McapRecorder;

const COMPONENTS: usize = 100;
const SIGNALS_PER_COMPONENT: usize = 3;
const ROWS: usize = 10_000;
const ROUNDS: usize = 5;

fn signals() -> Vec<Signal> {
    let signal = |name: String, unit: &str| Signal {
        name,
        unit: unit.into(),
        description: String::new(),
    };
    let mut out = vec![signal("time".into(), "s")];
    for c in 0..COMPONENTS {
        for (v, unit) in ["u", "y", "x"].iter().zip(["1", "1", "1"]) {
            out.push(signal(format!("pi_{c}.{v}"), unit));
        }
    }
    out
}

/// Row `k`: time and values that change every row (as a running system's do).
fn row(k: usize, out: &mut Vec<f64>) {
    out.clear();
    let t = k as f64 * 1e-3;
    out.push(t);
    for j in 1..=COMPONENTS * SIGNALS_PER_COMPONENT {
        out.push((t * j as f64).sin() * 1e-3 * j as f64);
    }
}

fn protobuf(signals: &[Signal], path: &Path) -> Duration {
    let started = Instant::now();
    record(signals, path).unwrap_or_else(|e| panic!("{e}"));
    started.elapsed()
}

fn record(signals: &[Signal], path: &Path) -> Result<(), RecordingError> {
    let mut recorder = McapRecorder::new(path, &serde_json::json!({ "name": "bench" }));
    let mut values = Vec::new();
    recorder.start(signals)?;
    for k in 0..ROWS {
        row(k, &mut values);
        recorder.step(k as u64, &values)?;
    }
    recorder.finish(&Outcome::Finished)?;
    recorder.close(&[], "finished")
}

/// The JSON recording `run.mcap` had: a channel per component, `{"time":…,"<var>":…}`.
fn json(signals: &[Signal], path: &Path) -> Duration {
    let started = Instant::now();
    let file = File::create(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut writer = mcap::WriteOptions::new()
        .compression(Some(mcap::Compression::Zstd))
        .profile("")
        .create(BufWriter::with_capacity(1 << 16, file))
        .unwrap_or_else(|e| panic!("{e}"));
    let mut ids = Vec::new();
    for c in 0..COMPONENTS {
        let schema = writer
            .add_schema(&format!("cosim.pi_{c}"), "jsonschema", b"{}")
            .unwrap_or_else(|e| panic!("{e}"));
        ids.push(
            writer
                .add_channel(schema, &format!("/pi_{c}"), "json", &BTreeMap::new())
                .unwrap_or_else(|e| panic!("{e}")),
        );
    }
    let keys: Vec<String> = signals[1..]
        .iter()
        .map(|s| {
            let field = s.name.split_once('.').map_or(s.name.as_str(), |(_, f)| f);
            serde_json::to_string(field).unwrap_or_default()
        })
        .collect();
    let (mut values, mut buffer) = (Vec::new(), Vec::new());
    for k in 0..ROWS {
        row(k, &mut values);
        let t = values[0];
        let ns = (t * 1e9).round() as u64;
        for (c, id) in ids.iter().enumerate() {
            buffer.clear();
            buffer.extend_from_slice(b"{\"time\":");
            let _ = serde_json::to_writer(&mut buffer, &t);
            for j in c * SIGNALS_PER_COMPONENT..(c + 1) * SIGNALS_PER_COMPONENT {
                buffer.push(b',');
                buffer.extend_from_slice(keys[j].as_bytes());
                buffer.push(b':');
                let _ = serde_json::to_writer(&mut buffer, &values[1 + j]);
            }
            buffer.push(b'}');
            writer
                .write_to_known_channel(
                    &mcap::records::MessageHeader {
                        channel_id: *id,
                        sequence: k as u32,
                        log_time: ns,
                        publish_time: ns,
                    },
                    &buffer,
                )
                .unwrap_or_else(|e| panic!("{e}"));
        }
    }
    writer.finish().unwrap_or_else(|e| panic!("{e}"));
    started.elapsed()
}

fn main() {
    if !std::env::args().any(|a| a == "--bench") {
        return;
    }
    let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
    let signals = signals();
    let (new_path, old_path) = (
        dir.path().join("protobuf.mcap"),
        dir.path().join("json.mcap"),
    );
    let (mut best_new, mut best_old) = (Duration::MAX, Duration::MAX);
    for _ in 0..ROUNDS {
        best_new = best_new.min(protobuf(&signals, &new_path));
        best_old = best_old.min(json(&signals, &old_path));
    }
    let size = |p: &Path| std::fs::metadata(p).map_or(0, |m| m.len()) as f64 / 1e6;
    let per_row = |d: Duration| d.as_secs_f64() * 1e6 / ROWS as f64;
    println!(
        "{COMPONENTS} components x {SIGNALS_PER_COMPONENT} signals, {ROWS} rows, best of {ROUNDS}:"
    );
    println!(
        "  protobuf (McapRecorder, Foxglove SDK): {:8.2} µs/row, {:6.2} MB",
        per_row(best_new),
        size(&new_path)
    );
    println!(
        "  json (the replaced recording):         {:8.2} µs/row, {:6.2} MB",
        per_row(best_old),
        size(&old_path)
    );
    println!(
        "  json / protobuf: {:.2}x",
        best_old.as_secs_f64() / best_new.as_secs_f64()
    );
}

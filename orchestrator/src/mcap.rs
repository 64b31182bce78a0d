//! `run.mcap`: the run's signals as MCAP, the log format that Foxglove, PlotJuggler and Rerun
//! open. Written by the maintained `mcap` crate, while the run goes (an observer), beside
//! `signals.csv`.
//!
//! Layout:
//! - one channel per component (`/plant`, `/pi_x`, `/ref`, …), topic `/<component>`, message
//!   encoding `json`, schema `cosim.<component>` (JSON Schema): one message per communication
//!   step, `{"time": t, "<variable>": value, …}`, a non-finite value as `null`. The schema
//!   gives every field's unit (`"unit"`, and `"description": "… [unit]"`); the channel metadata
//!   repeats them as `unit.<variable>`;
//! - the run's metadata (scenario, signals with units, components, algorithm) as the MCAP
//!   metadata record `run`, written at the start;
//! - the metrics at the end: a message on `/metrics` at the last time, and the metadata record
//!   `metrics`.
//!
//! Message times are simulation times: `log_time` and `publish_time` are the communication
//! point's time in nanoseconds, which only increases.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

use crate::engine::Signal;
use crate::metrics::StepMetrics;
use crate::observer::{Observer, Outcome, RecordingError};
use crate::rows::{BlockSink, FlushPolicy, RowThread};

/// One component's channel: its id and, per field, its JSON key (quoted once, here) and bus
/// index.
#[derive(Debug)]
struct Channel {
    id: u16,
    fields: Vec<(String, usize)>,
}

/// The writer thread's side: the MCAP writer and how a row maps onto the channels.
struct McapSink {
    path: PathBuf,
    writer: mcap::Writer<BufWriter<File>>,
    channels: Vec<Channel>,
    metrics_channel: u16,
    time: usize,
    sequence: u32,
    last_time_ns: u64,
    buffer: Vec<u8>,
}

/// The MCAP observer (see the module documentation). The loop copies rows; a writer thread
/// ([`crate::rows`]) formats the JSON messages and writes the file.
pub struct McapRecorder {
    path: PathBuf,
    metadata: BTreeMap<String, String>,
    rows: Option<RowThread<McapSink>>,
    /// The sink back from the thread once the run ended, for [`McapRecorder::close`].
    done: Option<McapSink>,
}

impl std::fmt::Debug for McapRecorder {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("McapRecorder")
            .field("path", &self.path)
            .finish_non_exhaustive()
    }
}

fn mcap_error(path: &Path, what: &str, e: mcap::McapError) -> RecordingError {
    RecordingError::Writer(format!("{what} '{}': {e}", path.display()))
}

impl McapRecorder {
    /// Writes `path`; `run` is the run's metadata (as `run.json` holds it), stored as the MCAP
    /// metadata record `run`, one entry per top-level key (values as JSON).
    pub fn new(path: impl Into<PathBuf>, run: &serde_json::Value) -> Self {
        let metadata = run
            .as_object()
            .map(|o| {
                o.iter()
                    .map(|(k, v)| {
                        let text = match v {
                            serde_json::Value::String(s) => s.clone(),
                            other => other.to_string(),
                        };
                        (k.clone(), text)
                    })
                    .collect()
            })
            .unwrap_or_default();
        Self {
            path: path.into(),
            metadata,
            rows: None,
            done: None,
        }
    }

    /// The file written.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Writes the metrics (a `/metrics` message at the last time and the metadata record
    /// `metrics`) and the file's summary. Call once the run has ended.
    pub fn close(&mut self, metrics: &[StepMetrics], outcome: &str) -> Result<(), RecordingError> {
        if let Some(mut r) = self.rows.take() {
            self.done = r.finish()?;
        }
        let Some(mut sink) = self.done.take() else {
            return Ok(());
        };
        let path = sink.path.clone();
        let body = serde_json::json!({ "outcome": outcome, "metrics": metrics });
        let bytes = serde_json::to_vec(&body).unwrap_or_default();
        let w = &mut sink.writer;
        w.write_to_known_channel(
            &mcap::records::MessageHeader {
                channel_id: sink.metrics_channel,
                sequence: sink.sequence,
                log_time: sink.last_time_ns,
                publish_time: sink.last_time_ns,
            },
            &bytes,
        )
        .map_err(|e| mcap_error(&path, "writing the metrics to", e))?;
        w.write_metadata(&mcap::records::Metadata {
            name: "metrics".into(),
            metadata: BTreeMap::from([
                ("outcome".to_string(), outcome.to_string()),
                (
                    "metrics".to_string(),
                    serde_json::to_string(metrics).unwrap_or_default(),
                ),
            ]),
        })
        .map_err(|e| mcap_error(&path, "writing the metrics to", e))?;
        w.finish().map_err(|e| mcap_error(&path, "finishing", e))?;
        Ok(())
    }

    fn open(&mut self, signals: &[Signal]) -> Result<(), RecordingError> {
        let path = self.path.clone();
        let file = File::create(&path)
            .map_err(|e| RecordingError::io(format!("cannot create '{}'", path.display()), e))?;
        let mut w = mcap::WriteOptions::new()
            .compression(None)
            .profile("")
            .library(concat!("cosim ", env!("CARGO_PKG_VERSION")))
            .create(BufWriter::with_capacity(1 << 16, file))
            .map_err(|e| mcap_error(&path, "cannot start", e))?;
        let err = |e| mcap_error(&path, "writing", e);
        w.write_metadata(&mcap::records::Metadata {
            name: "run".into(),
            metadata: std::mem::take(&mut self.metadata),
        })
        .map_err(err)?;
        let time = signals.iter().position(|s| s.name == "time").unwrap_or(0);
        let mut channels = Vec::new();
        // Components in the order their first signal appears.
        let mut components: Vec<(String, Vec<(String, usize)>)> = Vec::new();
        for (i, s) in signals.iter().enumerate() {
            let Some((component, field)) = s.name.split_once('.') else {
                continue;
            };
            match components.iter_mut().find(|(c, _)| c == component) {
                Some((_, fields)) => fields.push((field.to_string(), i)),
                None => components.push((component.to_string(), vec![(field.to_string(), i)])),
            }
        }
        for (component, fields) in components {
            let schema = schema_of(&component, &fields, signals);
            let schema_id = w
                .add_schema(
                    &format!("cosim.{component}"),
                    "jsonschema",
                    schema.as_bytes(),
                )
                .map_err(err)?;
            let metadata: BTreeMap<String, String> = fields
                .iter()
                .map(|(f, i)| (format!("unit.{f}"), signals[*i].unit.clone()))
                .collect();
            let id = w
                .add_channel(schema_id, &format!("/{component}"), "json", &metadata)
                .map_err(err)?;
            // Field names are MJCF and FMU variable names: quote them as JSON does, once.
            let fields = fields
                .into_iter()
                .map(|(f, i)| (serde_json::to_string(&f).unwrap_or_default(), i))
                .collect();
            channels.push(Channel { id, fields });
        }
        let metrics_schema = serde_json::json!({
            "title": "cosim.metrics",
            "description": "The run's outcome and its step-response metrics (as run.json's)",
            "type": "object",
            "properties": {
                "outcome": { "type": "string" },
                "metrics": { "type": "array", "items": { "type": "object" } }
            },
            "required": ["outcome", "metrics"]
        });
        let schema_id = w
            .add_schema(
                "cosim.metrics",
                "jsonschema",
                metrics_schema.to_string().as_bytes(),
            )
            .map_err(err)?;
        let metrics_channel = w
            .add_channel(schema_id, "/metrics", "json", &BTreeMap::new())
            .map_err(err)?;
        let sink = McapSink {
            path: path.clone(),
            writer: w,
            channels,
            metrics_channel,
            time,
            sequence: 0,
            last_time_ns: 0,
            buffer: Vec::new(),
        };
        self.rows = Some(RowThread::start(
            sink,
            signals.len(),
            FlushPolicy::default(),
            "cosim-mcap",
            format!("'{}'", path.display()),
        )?);
        Ok(())
    }
}

/// The JSON Schema of one component's messages.
fn schema_of(component: &str, fields: &[(String, usize)], signals: &[Signal]) -> String {
    let mut properties = serde_json::Map::new();
    properties.insert(
        "time".into(),
        serde_json::json!({ "type": "number", "unit": "s", "description": "simulation time [s]" }),
    );
    for (field, i) in fields {
        let s = &signals[*i];
        let description = if s.description.is_empty() {
            format!("{} [{}]", s.name, s.unit)
        } else {
            format!("{} [{}]", s.description, s.unit)
        };
        properties.insert(
            field.clone(),
            serde_json::json!({
                "type": ["number", "null"],
                "unit": s.unit,
                "description": description,
            }),
        );
    }
    let mut required: Vec<String> = vec!["time".into()];
    required.extend(fields.iter().map(|(f, _)| f.clone()));
    serde_json::json!({
        "title": format!("cosim.{component}"),
        "description": format!("The signals of component '{component}' at one communication point"),
        "type": "object",
        "properties": properties,
        "required": required,
        "additionalProperties": false,
    })
    .to_string()
}

impl McapSink {
    fn row(&mut self, values: &[f64]) -> Result<(), RecordingError> {
        let t = values[self.time];
        let ns = (t * 1e9).round().max(0.0) as u64;
        self.last_time_ns = ns;
        for c in &self.channels {
            self.buffer.clear();
            self.buffer.extend_from_slice(b"{\"time\":");
            push_number(&mut self.buffer, t);
            for (key, i) in &c.fields {
                self.buffer.push(b',');
                self.buffer.extend_from_slice(key.as_bytes());
                self.buffer.push(b':');
                push_number(&mut self.buffer, values[*i]);
            }
            self.buffer.push(b'}');
            self.writer
                .write_to_known_channel(
                    &mcap::records::MessageHeader {
                        channel_id: c.id,
                        sequence: self.sequence,
                        log_time: ns,
                        publish_time: ns,
                    },
                    &self.buffer,
                )
                .map_err(|e| mcap_error(&self.path, "writing", e))?;
        }
        self.sequence = self.sequence.wrapping_add(1);
        Ok(())
    }
}

impl BlockSink for McapSink {
    fn write(&mut self, rows: &[f64], columns: usize) -> Result<(), RecordingError> {
        for row in rows.chunks_exact(columns) {
            self.row(row)?;
        }
        Ok(())
    }
}

impl Observer for McapRecorder {
    fn start(&mut self, signals: &[Signal]) -> Result<(), RecordingError> {
        self.open(signals)
    }

    fn step(&mut self, _step: u64, values: &[f64]) -> Result<(), RecordingError> {
        match self.rows.as_mut() {
            Some(r) => r.push(values),
            None => Ok(()),
        }
    }

    fn finish(&mut self, _outcome: &Outcome) -> Result<(), RecordingError> {
        // Every row written; the metrics, computed by another observer's `finish`, come with
        // [`McapRecorder::close`].
        if let Some(mut r) = self.rows.take() {
            self.done = r.finish()?;
        }
        Ok(())
    }
}

/// A number as JSON, as serde_json writes it (the shortest text that reads back to the same
/// f64); `null` if not finite.
fn push_number(out: &mut Vec<u8>, x: f64) {
    if x.is_finite() {
        // Writing into a Vec cannot fail.
        let _ = serde_json::to_writer(&mut *out, &x);
    } else {
        out.extend_from_slice(b"null");
    }
}

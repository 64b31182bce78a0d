//! `run.mcap`: the run's signals as MCAP, the log format that Foxglove, PlotJuggler and Rerun
//! open. Written by the maintained `mcap` crate, while the run goes (an observer), beside
//! `signals.csv`.
//!
//! Layout: the channels of [`crate::channels`] (one per component, the native plant's 3D
//! scene, the metrics at the end), and the run's metadata (scenario, signals with units,
//! components, algorithm) as the MCAP metadata record `run`, written at the start; the metrics
//! also as the metadata record `metrics`.
//!
//! Message times are simulation times: `log_time` and `publish_time` are the communication
//! point's time in nanoseconds, which only increases.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

use crate::channels::RunChannels;
use crate::engine::Signal;
use crate::metrics::StepMetrics;
use crate::observer::{Observer, Outcome, Pose, RecordingError};
use crate::rows::{BlockSink, FlushPolicy, RowThread};

/// The writer thread's side: the MCAP writer and the channels a row becomes.
struct McapSink {
    path: PathBuf,
    writer: mcap::Writer<BufWriter<File>>,
    channels: RunChannels,
    /// MCAP channel id per [`RunChannels::specs`] entry.
    ids: Vec<u16>,
    sequence: u32,
    last_time_ns: u64,
    buffer: Vec<u8>,
}

/// The file open, its channels not yet: they wait for the scene and the first pose.
struct Opened {
    writer: mcap::Writer<BufWriter<File>>,
    signals: Vec<Signal>,
    scene: Option<mujoco_plant::Scene>,
}

/// The MCAP observer (see the module documentation). The loop copies rows; a writer thread
/// ([`crate::rows`]) formats the JSON messages and writes the file.
pub struct McapRecorder {
    path: PathBuf,
    metadata: BTreeMap<String, String>,
    /// Record the native plant's 3D scene.
    draw: bool,
    opened: Option<Opened>,
    /// A scene is recorded: a row is the bus (at `step`) and the pose (at `pose`).
    drawn: bool,
    /// The row being assembled, with a scene.
    row: Vec<f64>,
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
            draw: true,
            opened: None,
            drawn: false,
            row: Vec::new(),
            rows: None,
            done: None,
        }
    }

    /// Whether to record the native plant's 3D scene (on by default).
    pub fn with_scene(mut self, draw: bool) -> Self {
        self.draw = draw;
        self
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
        let bytes = RunChannels::metrics_message(metrics, outcome);
        let w = &mut sink.writer;
        w.write_to_known_channel(
            &mcap::records::MessageHeader {
                channel_id: sink.ids[sink.channels.metrics_channel()],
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
        let mut writer = mcap::WriteOptions::new()
            // zstd chunks: the JSON messages shrink some tenfold (a 20 s NeuroArm run with its
            // scene: 44 MB uncompressed); every MCAP reader decompresses zstd.
            .compression(Some(mcap::Compression::Zstd))
            .profile("")
            .library(concat!("cosim ", env!("CARGO_PKG_VERSION")))
            .create(BufWriter::with_capacity(1 << 16, file))
            .map_err(|e| mcap_error(&path, "cannot start", e))?;
        writer
            .write_metadata(&mcap::records::Metadata {
                name: "run".into(),
                metadata: std::mem::take(&mut self.metadata),
            })
            .map_err(|e| mcap_error(&path, "writing", e))?;
        self.opened = Some(Opened {
            writer,
            signals: signals.to_vec(),
            scene: None,
        });
        Ok(())
    }

    /// The channels, the geometry message and the writer thread: at the first row (`qpos`'s
    /// length comes with the first pose).
    fn begin(&mut self, qpos_len: usize) -> Result<(), RecordingError> {
        let Some(Opened {
            mut writer,
            signals,
            scene,
        }) = self.opened.take()
        else {
            return Ok(());
        };
        let path = self.path.clone();
        let err = |e| mcap_error(&path, "writing", e);
        let channels = RunChannels::new(&signals, scene.as_ref(), qpos_len);
        let mut ids = Vec::new();
        for spec in channels.specs() {
            let schema_id = writer
                .add_schema(&spec.schema_name, "jsonschema", spec.schema.as_bytes())
                .map_err(err)?;
            ids.push(
                writer
                    .add_channel(schema_id, &spec.topic, "json", &spec.metadata)
                    .map_err(err)?,
            );
        }
        if let Some((c, message)) = channels.geometry() {
            writer
                .write_to_known_channel(
                    &mcap::records::MessageHeader {
                        channel_id: ids[c],
                        sequence: 0,
                        log_time: 0,
                        publish_time: 0,
                    },
                    message,
                )
                .map_err(err)?;
        }
        let columns = channels.columns();
        let sink = McapSink {
            path: path.clone(),
            writer,
            channels,
            ids,
            sequence: 0,
            last_time_ns: 0,
            buffer: Vec::new(),
        };
        self.rows = Some(RowThread::start(
            sink,
            columns,
            FlushPolicy::default(),
            "cosim-mcap",
            format!("'{}'", path.display()),
        )?);
        Ok(())
    }
}

impl McapSink {
    fn row(&mut self, row: &[f64]) -> Result<(), RecordingError> {
        let ns = self.channels.time_ns(row);
        self.last_time_ns = ns;
        let (writer, ids, path, sequence) =
            (&mut self.writer, &self.ids, &self.path, self.sequence);
        self.channels.encode(
            row,
            &mut self.buffer,
            |_| true,
            |c, bytes| {
                writer
                    .write_to_known_channel(
                        &mcap::records::MessageHeader {
                            channel_id: ids[c],
                            sequence,
                            log_time: ns,
                            publish_time: ns,
                        },
                        bytes,
                    )
                    .map_err(|e| mcap_error(path, "writing", e))
            },
        )?;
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

    fn wants_scene(&self) -> bool {
        self.draw
    }

    fn scene(&mut self, scene: &mujoco_plant::Scene) -> Result<(), RecordingError> {
        if let Some(o) = self.opened.as_mut() {
            o.scene = Some(scene.clone());
            self.drawn = true;
        }
        Ok(())
    }

    fn step(&mut self, _step: u64, values: &[f64]) -> Result<(), RecordingError> {
        if self.drawn {
            // The row is complete with the pose, which comes next.
            self.row.clear();
            self.row.extend_from_slice(values);
            return Ok(());
        }
        if self.rows.is_none() {
            self.begin(0)?;
        }
        match self.rows.as_mut() {
            Some(r) => r.push(values),
            None => Ok(()),
        }
    }

    fn pose(&mut self, _step: u64, pose: &Pose) -> Result<(), RecordingError> {
        if !self.drawn {
            return Ok(());
        }
        if self.rows.is_none() {
            self.begin(pose.qpos.len())?;
        }
        self.row.extend_from_slice(&pose.qpos);
        self.row.extend_from_slice(&pose.bodies);
        match self.rows.as_mut() {
            Some(r) => r.push(&self.row),
            None => Ok(()),
        }
    }

    fn finish(&mut self, _outcome: &Outcome) -> Result<(), RecordingError> {
        // A run that ended before its first row still gets its channels.
        if self.opened.is_some() {
            self.begin(0)?;
        }
        // Every row written; the metrics, computed by another observer's `finish`, come with
        // [`McapRecorder::close`].
        if let Some(mut r) = self.rows.take() {
            self.done = r.finish()?;
        }
        Ok(())
    }
}

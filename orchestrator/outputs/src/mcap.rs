//! `run.mcap`: the run's signals as MCAP, the log format that Foxglove, PlotJuggler and Rerun
//! open. Written by the Foxglove SDK's MCAP writer, while the run goes (an observer), beside
//! `signals.csv`.
//!
//! Layout: the channels of [`crate::channels`] (the signals, the native plant's 3D scene, the
//! metrics at the end), and the run's metadata (scenario, signals with units, components,
//! algorithm) as the MCAP metadata record `run`, written at the start; the metrics also as the
//! metadata record `metrics`.
//!
//! Message times are simulation times: `log_time` and `publish_time` are the communication
//! point's time in nanoseconds, which only increases.
//!
//! The loop only copies rows; a writer thread ([`crate::rows`], lossless) encodes them and logs
//! them on the SDK's channels, whose MCAP sink writes them to the file on that same thread.
//! The SDK's channels do not report a sink's write errors, so [`McapRecorder::close`] reads the
//! finished file's summary back and fails unless it counts every message logged.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use foxglove::{ChannelBuilder, Context, McapWriterHandle, PartialMetadata, RawChannel};

use crate::channels::{Assembled, RowAssembler, RunChannels};
use crate::metrics::StepMetrics;
use crate::rows::{BlockSink, FlushPolicy, RowThread};
use cosim_core::engine::Signal;
use cosim_core::observer::{Observer, Outcome, Pose, RecordingError};

/// The file open: the SDK's context (of this recording alone) and its MCAP sink.
struct Opened {
    context: Arc<Context>,
    handle: McapWriterHandle<BufWriter<File>>,
}

/// The writer thread's side: the channels a row becomes, on the SDK's channels.
struct McapSink {
    path: PathBuf,
    file: Opened,
    channels: RunChannels,
    /// The SDK channel per [`RunChannels::specs`] entry.
    raw: Vec<Arc<RawChannel>>,
    /// Messages logged, for the check at the end.
    logged: u64,
    last_time_ns: u64,
    buffer: Vec<u8>,
}

/// The MCAP observer (see the module documentation).
pub struct McapRecorder {
    path: PathBuf,
    metadata: BTreeMap<String, String>,
    /// Record the native plant's 3D scene.
    draw: bool,
    /// The file open, its channels not yet made (they wait for the first row).
    opened: Option<Opened>,
    rows_in: RowAssembler,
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

fn mcap_error(path: &Path, what: &str, e: foxglove::FoxgloveError) -> RecordingError {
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
            rows_in: RowAssembler::default(),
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
        let Some(sink) = self.done.take() else {
            return Ok(());
        };
        let path = sink.path;
        sink.raw[sink.channels.metrics_channel()].log_with_meta(
            &RunChannels::metrics_message(metrics, outcome),
            PartialMetadata::with_log_time(sink.last_time_ns),
        );
        let logged = sink.logged + 1;
        let handle = sink.file.handle;
        handle
            .write_metadata(
                "metrics",
                BTreeMap::from([
                    ("outcome".to_string(), outcome.to_string()),
                    (
                        "metrics".to_string(),
                        serde_json::to_string(metrics).unwrap_or_default(),
                    ),
                ]),
            )
            .map_err(|e| mcap_error(&path, "writing the metrics to", e))?;
        handle
            .close()
            .map_err(|e| mcap_error(&path, "finishing", e))?
            .into_inner()
            .map_err(|e| {
                RecordingError::io(format!("cannot write '{}'", path.display()), e.into_error())
            })?;
        drop(sink.file.context);
        check_written(&path, logged)
    }

    fn open(&mut self, signals: &[Signal]) -> Result<(), RecordingError> {
        let path = self.path.clone();
        let file = File::create(&path)
            .map_err(|e| RecordingError::io(format!("cannot create '{}'", path.display()), e))?;
        let context = Context::new();
        let options = foxglove::McapWriteOptions::new()
            // zstd chunks: every MCAP reader decompresses zstd.
            .compression(Some(foxglove::McapCompression::Zstd))
            .profile("")
            .library(concat!("cosim ", env!("CARGO_PKG_VERSION")));
        let handle = foxglove::McapWriter::with_options(options)
            .context(&context)
            .create(BufWriter::with_capacity(1 << 16, file))
            .map_err(|e| mcap_error(&path, "cannot start", e))?;
        handle
            .write_metadata("run", std::mem::take(&mut self.metadata))
            .map_err(|e| mcap_error(&path, "writing", e))?;
        self.opened = Some(Opened { context, handle });
        self.rows_in.start(signals);
        Ok(())
    }
}

/// The channels, the geometry message and the writer thread: at the first row.
fn begin(
    path: &Path,
    opened: &mut Option<Opened>,
    rows: &mut Option<RowThread<McapSink>>,
    channels: RunChannels,
) -> Result<(), RecordingError> {
    let Some(file) = opened.take() else {
        return Ok(());
    };
    let path = path.to_path_buf();
    let raw = channels
        .specs()
        .iter()
        .map(|spec| {
            ChannelBuilder::new(spec.topic.clone())
                .context(&file.context)
                .message_encoding(spec.message_encoding.clone())
                .schema(spec.sdk_schema())
                .metadata(spec.metadata.clone())
                .build_raw()
                .map_err(|e| mcap_error(&path, "writing", e))
        })
        .collect::<Result<Vec<_>, _>>()?;
    let mut logged = 0;
    if let Some((c, message)) = channels.geometry() {
        raw[c].log_with_meta(message, PartialMetadata::with_log_time(0u64));
        logged += 1;
    }
    let columns = channels.columns();
    let sink = McapSink {
        path: path.clone(),
        file,
        channels,
        raw,
        logged,
        last_time_ns: 0,
        buffer: Vec::new(),
    };
    *rows = Some(RowThread::start(
        sink,
        columns,
        FlushPolicy::default(),
        "cosim-mcap",
        format!("'{}'", path.display()),
    )?);
    Ok(())
}

impl McapSink {
    fn row(&mut self, row: &[f64]) {
        let ns = self.channels.time_ns(row);
        self.last_time_ns = ns;
        let (raw, logged) = (&self.raw, &mut self.logged);
        let _ = self.channels.encode(
            row,
            &mut self.buffer,
            |_| true,
            |c, bytes| {
                raw[c].log_with_meta(bytes, PartialMetadata::with_log_time(ns));
                *logged += 1;
                Ok::<(), std::convert::Infallible>(())
            },
        );
    }
}

/// Fails unless the file at `path` holds `logged` messages, by its summary's statistics. Only
/// the footer and the summary section are read (mcap's sans-io summary reader, fed from the
/// file), so the check's memory does not grow with the run.
fn check_written(path: &Path, logged: u64) -> Result<(), RecordingError> {
    use mcap::sans_io::{SummaryReadEvent, SummaryReader, SummaryReaderOptions};
    use std::io::{Read as _, Seek as _};
    let read_back = |e| RecordingError::io(format!("cannot read back '{}'", path.display()), e);
    let not_mcap = |e: mcap::McapError| {
        RecordingError::Writer(format!(
            "'{}' is not a whole MCAP file: {e}",
            path.display()
        ))
    };
    let mut file = File::open(path).map_err(read_back)?;
    let size = file.metadata().map_err(read_back)?.len();
    let mut reader =
        SummaryReader::new_with_options(SummaryReaderOptions::default().with_file_size(size));
    while let Some(event) = reader.next_event() {
        match event.map_err(not_mcap)? {
            SummaryReadEvent::ReadRequest(n) => {
                let read = file.read(reader.insert(n)).map_err(read_back)?;
                reader.notify_read(read);
            }
            SummaryReadEvent::SeekRequest(to) => {
                let pos = file.seek(to).map_err(read_back)?;
                reader.notify_seeked(pos);
            }
        }
    }
    let written = reader
        .finish()
        .and_then(|s| s.stats)
        .map(|s| s.message_count);
    if written == Some(logged) {
        Ok(())
    } else {
        Err(RecordingError::Writer(format!(
            "'{}' holds {} of the {logged} messages logged (is the disk full?)",
            path.display(),
            written.map_or_else(|| "no count".to_string(), |n| n.to_string()),
        )))
    }
}

impl BlockSink for McapSink {
    fn write(&mut self, rows: &[f64], columns: usize) -> Result<(), RecordingError> {
        for row in rows.chunks_exact(columns) {
            self.row(row);
        }
        Ok(())
    }
}

/// The recorder's file side, apart from its [`RowAssembler`] (whose row it takes while
/// borrowed).
struct Output<'a> {
    path: &'a Path,
    opened: &'a mut Option<Opened>,
    rows: &'a mut Option<RowThread<McapSink>>,
}

impl Output<'_> {
    fn push(self, row: Option<Assembled<'_>>) -> Result<(), RecordingError> {
        let Some(Assembled { row, channels }) = row else {
            return Ok(());
        };
        if let Some(c) = channels {
            begin(self.path, self.opened, self.rows, c)?;
        }
        match self.rows.as_mut() {
            Some(r) => r.push(row),
            None => Ok(()),
        }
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
        self.rows_in.scene(scene);
        Ok(())
    }

    fn step(&mut self, _step: u64, values: &[f64]) -> Result<(), RecordingError> {
        let out = Output {
            path: &self.path,
            opened: &mut self.opened,
            rows: &mut self.rows,
        };
        out.push(self.rows_in.step(values))
    }

    fn pose(&mut self, _step: u64, pose: &Pose) -> Result<(), RecordingError> {
        let out = Output {
            path: &self.path,
            opened: &mut self.opened,
            rows: &mut self.rows,
        };
        out.push(self.rows_in.pose(pose))
    }

    fn finish(&mut self, _outcome: &Outcome) -> Result<(), RecordingError> {
        // A run that ended before its first row still gets its channels.
        if let Some(c) = self.rows_in.unmade() {
            begin(&self.path, &mut self.opened, &mut self.rows, c)?;
        }
        // Every row written; the metrics, computed by another observer's `finish`, come with
        // [`McapRecorder::close`].
        if let Some(mut r) = self.rows.take() {
            self.done = r.finish()?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn signals() -> Vec<Signal> {
        ["time", "plant.x"]
            .iter()
            .map(|n| Signal {
                name: (*n).into(),
                unit: "m".into(),
                description: String::new(),
            })
            .collect()
    }

    /// Records `rows` rows of (time, x) and closes the file.
    fn record(path: &Path, rows: u64) -> Result<(), RecordingError> {
        let mut r = McapRecorder::new(path, &serde_json::json!({ "name": "t" }));
        r.start(&signals())?;
        for k in 0..rows {
            r.step(k, &[k as f64 * 0.5, -(k as f64)])?;
        }
        r.finish(&Outcome::Finished)?;
        r.close(&[], "finished")
    }

    #[test]
    fn a_closed_recording_holds_every_row_and_the_metrics() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("run.mcap");
        record(&path, 2500).unwrap();
        // The reference: the mcap crate's own reading of the whole file.
        let bytes = std::fs::read(&path).unwrap();
        let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
        let stats = summary.stats.unwrap();
        // Per row /signals and /ros2/signals; /metrics once.
        assert_eq!(stats.message_count, 2 * 2500 + 1);
        let topics: Vec<_> = summary.channels.values().map(|c| c.topic.clone()).collect();
        assert_eq!(topics.len(), 3, "{topics:?}");
        let times: Vec<u64> = mcap::MessageStream::new(&bytes)
            .unwrap()
            .filter_map(|m| m.ok())
            .filter(|m| m.channel.topic == "/signals")
            .map(|m| m.log_time)
            .collect();
        assert_eq!(
            times,
            (0..2500).map(|k| k * 500_000_000).collect::<Vec<_>>()
        );
    }

    #[test]
    fn a_file_short_of_the_messages_logged_fails_the_check_naming_it() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("run.mcap");
        record(&path, 10).unwrap();
        assert!(check_written(&path, 21).is_ok());
        let e = check_written(&path, 22).unwrap_err().to_string();
        assert!(e.contains("run.mcap") && e.contains("21 of the 22"), "{e}");
        // A file cut short is no MCAP file at all.
        let bytes = std::fs::read(&path).unwrap();
        std::fs::write(&path, &bytes[..bytes.len() / 2]).unwrap();
        let e = check_written(&path, 21).unwrap_err().to_string();
        assert!(e.contains("run.mcap"), "{e}");
    }
}

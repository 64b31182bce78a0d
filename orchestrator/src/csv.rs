//! `signals.csv`, streamed while the run goes: header `name [unit]`, one line per communication
//! point, values in Rust's shortest round-trip form (`{}`: parsing gives back the exact f64).
//!
//! The run loop only copies each row into a block; a writer thread formats the blocks and
//! appends them to the file. Flush policy: a block goes to the writer when it holds
//! [`FlushPolicy::rows`] rows (1024) or, checked at every communication point, when
//! [`FlushPolicy::interval`] (0.5 s) of wall time has passed since the last one, whichever comes
//! first; the writer appends each block with one `write` of whole lines as soon as it has
//! formatted it. So if the process dies (an FMU crashes, SIGKILL), the file is a valid CSV up to
//! the last block written: at most 1024 rows or about 0.5 s of the run are lost. (A kill that
//! lands inside that `write` itself, some microseconds every half second, can leave the last line
//! cut: a reader of a killed run's file should drop a last line without its newline.) The header
//! is written before the first step. At most [`BLOCKS_IN_FLIGHT`] blocks wait for the writer
//! (the loop waits when the writer falls behind), so memory does not grow with the run. No
//! `fsync`: the data is in the kernel's page cache, which survives the process, not a power
//! cut.

use std::fmt::Write as _;
use std::fs::File;
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::sync::mpsc::{Receiver, SyncSender, TryRecvError};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use crate::engine::Signal;
use crate::observer::{Observer, Outcome, RecordingError};

/// Blocks handed to the writer thread and not yet written, at most.
pub const BLOCKS_IN_FLIGHT: usize = 2;

/// When rows go from the loop to the file; see the module documentation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FlushPolicy {
    /// Hand a block to the writer once it holds this many rows.
    pub rows: usize,
    /// …or once this much wall time has passed since the last hand-over.
    pub interval: Duration,
}

impl Default for FlushPolicy {
    fn default() -> Self {
        Self {
            rows: 1024,
            interval: Duration::from_millis(500),
        }
    }
}

/// The CSV header line (without the line end): `name [unit]` per signal.
pub fn header(signals: &[Signal]) -> String {
    signals
        .iter()
        .map(|s| format!("{} [{}]", s.name, s.unit))
        .collect::<Vec<_>>()
        .join(",")
}

/// Appends one CSV line (with its `\n`) of `row` to `out`.
pub fn push_line(out: &mut String, row: &[f64]) {
    for (j, v) in row.iter().enumerate() {
        if j > 0 {
            out.push(',');
        }
        // Writing into a String cannot fail.
        let _ = write!(out, "{v}");
    }
    out.push('\n');
}

struct Writer {
    blocks: SyncSender<Vec<f64>>,
    spare: Receiver<Vec<f64>>,
    thread: JoinHandle<Result<(), RecordingError>>,
}

/// Streams the bus to a CSV file; an [`Observer`].
pub struct CsvWriter {
    path: PathBuf,
    policy: FlushPolicy,
    columns: usize,
    block: Vec<f64>,
    last_handover: Instant,
    writer: Option<Writer>,
    rows: u64,
}

impl std::fmt::Debug for CsvWriter {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("CsvWriter")
            .field("path", &self.path)
            .field("rows", &self.rows)
            .finish_non_exhaustive()
    }
}

impl CsvWriter {
    /// A writer of `path` (created, or truncated, by `start`) with the default flush policy.
    pub fn new(path: impl Into<PathBuf>) -> Self {
        Self::with_policy(path, FlushPolicy::default())
    }

    pub fn with_policy(path: impl Into<PathBuf>, policy: FlushPolicy) -> Self {
        Self {
            path: path.into(),
            policy: FlushPolicy {
                rows: policy.rows.max(1),
                ..policy
            },
            columns: 0,
            block: Vec::new(),
            last_handover: Instant::now(),
            writer: None,
            rows: 0,
        }
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Rows handed to the writer so far (all of them are in the file after `finish`).
    pub fn rows(&self) -> u64 {
        self.rows
    }

    fn hand_over(&mut self) -> Result<(), RecordingError> {
        if self.block.is_empty() {
            return Ok(());
        }
        let Some(writer) = &self.writer else {
            return Ok(());
        };
        let next = match writer.spare.try_recv() {
            Ok(v) => v,
            Err(TryRecvError::Empty | TryRecvError::Disconnected) => {
                Vec::with_capacity(self.block.capacity())
            }
        };
        let full = std::mem::replace(&mut self.block, next);
        let sent = writer.blocks.send(full).is_ok();
        if !sent {
            // The writer stopped: its error says why.
            return Err(self.join().err().unwrap_or_else(|| {
                RecordingError::Writer(format!("{}: the writer stopped", self.path.display()))
            }));
        }
        self.last_handover = Instant::now();
        Ok(())
    }

    /// Waits for the writer thread to write what it was given and close the file.
    fn join(&mut self) -> Result<(), RecordingError> {
        let Some(writer) = self.writer.take() else {
            return Ok(());
        };
        drop(writer.blocks);
        writer.thread.join().unwrap_or_else(|_| {
            Err(RecordingError::Writer(format!(
                "{}: the writer thread panicked",
                self.path.display()
            )))
        })
    }
}

impl Observer for CsvWriter {
    fn start(&mut self, signals: &[Signal]) -> Result<(), RecordingError> {
        let what = |doing: &str| format!("{doing} '{}'", self.path.display());
        let mut file =
            File::create(&self.path).map_err(|e| RecordingError::io(what("cannot create"), e))?;
        file.write_all((header(signals) + "\n").as_bytes())
            .map_err(|e| RecordingError::io(what("writing"), e))?;
        self.columns = signals.len().max(1);
        self.block = Vec::with_capacity(self.policy.rows * self.columns);
        self.rows = 0;
        let (blocks, incoming) = std::sync::mpsc::sync_channel::<Vec<f64>>(BLOCKS_IN_FLIGHT);
        let (recycle, spare) = std::sync::mpsc::sync_channel::<Vec<f64>>(BLOCKS_IN_FLIGHT + 1);
        let columns = self.columns;
        let path = self.path.clone();
        let thread = std::thread::Builder::new()
            .name("cosim-csv".into())
            .spawn(move || {
                let mut text = String::new();
                for mut block in incoming {
                    text.clear();
                    for row in block.chunks_exact(columns) {
                        push_line(&mut text, row);
                    }
                    file.write_all(text.as_bytes()).map_err(|e| {
                        RecordingError::io(format!("writing '{}'", path.display()), e)
                    })?;
                    block.clear();
                    let _ = recycle.try_send(block);
                }
                Ok(())
            })
            .map_err(|e| RecordingError::io("cannot start the CSV writer thread", e))?;
        self.writer = Some(Writer {
            blocks,
            spare,
            thread,
        });
        self.last_handover = Instant::now();
        Ok(())
    }

    fn step(&mut self, _step: u64, values: &[f64]) -> Result<(), RecordingError> {
        self.block.extend_from_slice(values);
        self.rows += 1;
        if self.block.len() >= self.policy.rows * self.columns
            || self.last_handover.elapsed() >= self.policy.interval
        {
            self.hand_over()?;
        }
        Ok(())
    }

    fn finish(&mut self, _outcome: &Outcome) -> Result<(), RecordingError> {
        self.hand_over()?;
        self.join()
    }
}

impl Drop for CsvWriter {
    fn drop(&mut self) {
        let _ = self.hand_over();
        let _ = self.join();
    }
}

/// Reads a CSV written by [`CsvWriter`] back, row by row, holding one line at a time: the
/// header's column names and an iterator over the rows' values.
pub fn read_rows(
    path: &Path,
) -> std::io::Result<(Vec<String>, impl Iterator<Item = std::io::Result<Vec<f64>>>)> {
    use std::io::BufRead;
    let mut lines = std::io::BufReader::new(File::open(path)?).lines();
    let header = lines.next().transpose()?.unwrap_or_default();
    let names = header.split(',').map(str::to_string).collect();
    let rows = lines.map(|line| {
        line?
            .split(',')
            .map(|v| {
                v.parse::<f64>().map_err(|e| {
                    std::io::Error::new(std::io::ErrorKind::InvalidData, format!("{v:?}: {e}"))
                })
            })
            .collect()
    });
    Ok((names, rows))
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    fn signals(n: usize) -> Vec<Signal> {
        (0..n)
            .map(|i| Signal {
                name: format!("s{i}"),
                unit: "1".into(),
                description: String::new(),
            })
            .collect()
    }

    /// Every row reaches the file in order, in shortest round-trip form, whatever the blocks.
    #[test]
    fn rows_round_trip_through_small_blocks() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("s.csv");
        let mut w = CsvWriter::with_policy(
            &path,
            FlushPolicy {
                rows: 3,
                interval: Duration::from_secs(60),
            },
        );
        w.start(&signals(2)).unwrap();
        let values: Vec<[f64; 2]> = (0..100)
            .map(|k| [k as f64 * 0.1, (k as f64).sin() * 1e-9])
            .collect();
        for (k, row) in values.iter().enumerate() {
            w.step(k as u64, row).unwrap();
        }
        w.finish(&Outcome::Finished).unwrap();
        let (names, rows) = read_rows(&path).unwrap();
        assert_eq!(names, ["s0 [1]", "s1 [1]"]);
        let rows: Vec<Vec<f64>> = rows.map(Result::unwrap).collect();
        assert_eq!(rows.len(), 100);
        for (got, want) in rows.iter().zip(&values) {
            assert_eq!(got.as_slice(), want.as_slice());
        }
        assert_eq!(w.rows(), 100);
    }

    /// The time rule: a block goes out after the interval even when it is far from full.
    #[test]
    fn rows_reach_the_file_after_the_interval() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("s.csv");
        let mut w = CsvWriter::with_policy(
            &path,
            FlushPolicy {
                rows: 1_000_000,
                interval: Duration::from_millis(20),
            },
        );
        w.start(&signals(1)).unwrap();
        w.step(0, &[1.5]).unwrap();
        std::thread::sleep(Duration::from_millis(30));
        w.step(1, &[2.5]).unwrap();
        let deadline = Instant::now() + Duration::from_secs(10);
        while std::fs::read_to_string(&path).unwrap() != "s0 [1]\n1.5\n2.5\n" {
            assert!(Instant::now() < deadline, "rows not written");
            std::thread::sleep(Duration::from_millis(5));
        }
        w.finish(&Outcome::Finished).unwrap();
    }
}

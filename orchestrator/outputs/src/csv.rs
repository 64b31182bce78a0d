//! `signals.csv`, streamed while the run goes: header `name [unit]`, one line per communication
//! point, values in Rust's shortest round-trip form (`{}`: parsing gives back the exact f64).
//!
//! The run loop only copies each row; a writer thread formats the blocks and appends them to the
//! file ([`crate::rows`] says when: at least every 100 ms of wall time, whatever the loop does).
//! The writer appends each block with one `write` of whole lines as soon as it has formatted it.
//! So if the process dies (an FMU crashes, SIGKILL), the file is a valid CSV up to the last block
//! written: at most about 100 ms of the run are lost. (A kill that lands inside that `write`
//! itself, some microseconds every tenth of a second, can leave the last line cut: a reader of a
//! killed run's file should drop a last line without its newline.) A write that fails (a full
//! disk, a file-size limit) is cut back to the last whole line, so the file stays a valid CSV of
//! the rows before it, and the error says so. The header is written before the first step. No
//! `fsync`: the data is in the kernel's page cache, which survives the process, not a power cut.

pub use crate::rows::FlushPolicy;
use crate::rows::{BlockSink, FlushSlot, RowThread};
use cosim_core::engine::Signal;
use cosim_core::observer::{Observer, Outcome, RecordingError};
use std::fmt::Write as _;
use std::fs::File;
use std::io::Write as _;
use std::path::{Path, PathBuf};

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

/// Formats blocks of rows as CSV lines, in the writer thread.
struct CsvSink {
    file: File,
    path: PathBuf,
    text: String,
    /// Bytes of whole lines in the file, and the time (first column) of its last row.
    len: u64,
    last_time: Option<f64>,
}

impl BlockSink for CsvSink {
    fn write(&mut self, rows: &[f64], columns: usize) -> Result<(), RecordingError> {
        self.text.clear();
        for row in rows.chunks_exact(columns) {
            push_line(&mut self.text, row);
        }
        match self.file.write_all(self.text.as_bytes()) {
            Ok(()) => {
                self.len += self.text.len() as u64;
                self.last_time = rows.chunks_exact(columns).last().map(|r| r[0]);
                Ok(())
            }
            Err(e) => Err(self.cut_back(e)),
        }
    }
}

impl CsvSink {
    /// After a failed write: the file is cut back to its last whole line (a full disk takes
    /// part of a `write`), and the error says what the file holds and what to do.
    fn cut_back(&mut self, e: std::io::Error) -> RecordingError {
        let cut = self.file.set_len(self.len);
        let holds = match (cut, self.last_time) {
            (Err(_), _) => "its last line may be cut".to_string(),
            (Ok(()), Some(t)) => format!("it holds the rows up to t = {t} s, each whole"),
            (Ok(()), None) => "it holds the header only".to_string(),
        };
        let fix = full_disk_fix(&e);
        RecordingError::io(
            format!("writing '{}' ({holds}{fix})", self.path.display()),
            e,
        )
    }
}

/// The fix to name after a write that failed because the disk is full (ENOSPC) or the file
/// reached the process's size limit (EFBIG); nothing for other errors.
fn full_disk_fix(e: &std::io::Error) -> &'static str {
    if matches!(e.raw_os_error(), Some(libc::ENOSPC | libc::EFBIG)) {
        "; fix: free space on that disk (or raise the file-size limit, `ulimit -f`), or write \
         the results elsewhere with --out"
    } else {
        ""
    }
}

/// Streams the bus to a CSV file; an [`Observer`].
#[derive(Debug)]
pub struct CsvWriter {
    path: PathBuf,
    policy: FlushPolicy,
    rows: Option<RowThread<CsvSink>>,
    written: u64,
    flusher: FlushSlot,
}

impl CsvWriter {
    /// A writer of `path` (created, or truncated, by `start`) with the default flush policy.
    pub fn new(path: impl Into<PathBuf>) -> Self {
        Self::with_policy(path, FlushPolicy::default())
    }

    pub fn with_policy(path: impl Into<PathBuf>, policy: FlushPolicy) -> Self {
        Self {
            path: path.into(),
            policy,
            rows: None,
            written: 0,
            flusher: FlushSlot::default(),
        }
    }

    /// Where the writer's [`crate::rows::Flusher`] appears once the run started: another thread
    /// can then make every row pushed so far reach the file (a stop while the loop is blocked).
    pub fn flush_slot(&self) -> FlushSlot {
        self.flusher.clone()
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Rows handed to the writer so far (all of them are in the file after `finish`).
    pub fn rows(&self) -> u64 {
        self.rows.as_ref().map_or(self.written, RowThread::rows)
    }
}

impl Observer for CsvWriter {
    fn start(&mut self, signals: &[Signal]) -> Result<(), RecordingError> {
        let what = |doing: &str| format!("{doing} '{}'", self.path.display());
        let mut file =
            File::create(&self.path).map_err(|e| RecordingError::io(what("cannot create"), e))?;
        file.write_all((header(signals) + "\n").as_bytes())
            .map_err(|e| {
                let fix = full_disk_fix(&e);
                RecordingError::io(format!("{} (no row written{fix})", what("writing")), e)
            })?;
        let sink = CsvSink {
            file,
            path: self.path.clone(),
            text: String::new(),
            len: (header(signals).len() + 1) as u64,
            last_time: None,
        };
        let rows = RowThread::start(
            sink,
            signals.len(),
            self.policy,
            "cosim-csv",
            format!("'{}'", self.path.display()),
        )?;
        self.flusher.set(rows.flusher());
        self.rows = Some(rows);
        Ok(())
    }

    fn step(&mut self, _step: u64, values: &[f64]) -> Result<(), RecordingError> {
        match self.rows.as_mut() {
            Some(r) => r.push(values),
            None => Ok(()),
        }
    }

    fn finish(&mut self, _outcome: &Outcome) -> Result<(), RecordingError> {
        if let Some(mut r) = self.rows.take() {
            self.written = r.rows();
            r.finish()?;
        }
        Ok(())
    }
}

/// Why [`read_rows`] could not read a CSV back.
#[derive(Debug, thiserror::Error)]
pub enum ReadError {
    #[error(transparent)]
    Io(#[from] std::io::Error),
    /// A field that is not a number, quoted as it was written.
    #[error("{value:?}: {source}")]
    Value {
        value: String,
        #[source]
        source: std::num::ParseFloatError,
    },
}

/// One row of values read back, or why it could not be.
pub type Row = Result<Vec<f64>, ReadError>;

/// Reads a CSV written by [`CsvWriter`] back, row by row, holding one line at a time: the
/// header's column names and an iterator over the rows' values.
pub fn read_rows(path: &Path) -> Result<(Vec<String>, impl Iterator<Item = Row>), ReadError> {
    use std::io::BufRead;
    let mut lines = std::io::BufReader::new(File::open(path)?).lines();
    let header = lines.next().transpose()?.unwrap_or_default();
    let names = header.split(',').map(str::to_string).collect();
    let rows = lines.map(|line| {
        line?
            .split(',')
            .map(|v| {
                v.parse::<f64>().map_err(|source| ReadError::Value {
                    value: v.to_string(),
                    source,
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
    use std::time::{Duration, Instant};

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
                ..FlushPolicy::FILE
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

    /// The time rule: the writer writes what was pushed after the interval, even when the
    /// block is far from full and the loop pushes nothing more (it is blocked).
    #[test]
    fn rows_reach_the_file_after_the_interval_without_another_push() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("s.csv");
        let mut w = CsvWriter::with_policy(
            &path,
            FlushPolicy {
                rows: 1_000_000,
                interval: Duration::from_millis(20),
                ..FlushPolicy::FILE
            },
        );
        w.start(&signals(1)).unwrap();
        w.step(0, &[1.5]).unwrap();
        w.step(1, &[2.5]).unwrap();
        let deadline = Instant::now() + Duration::from_secs(10);
        while std::fs::read_to_string(&path).unwrap() != "s0 [1]\n1.5\n2.5\n" {
            assert!(Instant::now() < deadline, "rows not written");
            std::thread::sleep(Duration::from_millis(5));
        }
        w.finish(&Outcome::Finished).unwrap();
    }

    /// Another thread makes every row pushed so far reach the file, at once (the interval is a
    /// minute), and learns how many.
    #[test]
    fn a_flush_from_another_thread_writes_every_row_pushed() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("s.csv");
        let mut w = CsvWriter::with_policy(
            &path,
            FlushPolicy {
                rows: 1_000_000,
                interval: Duration::from_secs(60),
                ..FlushPolicy::FILE
            },
        );
        let slot = w.flush_slot();
        assert!(slot.get().is_none());
        w.start(&signals(1)).unwrap();
        for k in 0..5 {
            w.step(k, &[k as f64]).unwrap();
        }
        let flusher = slot.get().unwrap().clone();
        let (all, rows) = std::thread::spawn(move || flusher.flush(Duration::from_secs(30)))
            .join()
            .unwrap();
        assert!(all);
        assert_eq!(rows, 5);
        assert_eq!(
            std::fs::read_to_string(&path).unwrap(),
            "s0 [1]\n0\n1\n2\n3\n4\n"
        );
        w.finish(&Outcome::Finished).unwrap();
    }
}

//! Rows of the bus, handed from the run loop to a writer thread in blocks: the loop only copies
//! each row; the thread formats and writes (the CSV of [`crate::csv`], the MCAP of
//! [`crate::mcap`]). One mechanism, so every file written while the run goes has the same
//! flush policy and the same bound on memory.
//!
//! Flush policy: a block goes to the writer when it holds [`FlushPolicy::rows`] rows (1024) or,
//! checked at every communication point, when [`FlushPolicy::interval`] (0.5 s) of wall time has
//! passed since the last one, whichever comes first. At most [`FlushPolicy::blocks`] blocks
//! (2 for files) wait for the writer (the loop waits when the writer falls behind), so memory
//! does not grow with the run; written blocks are recycled. A lossy policy
//! ([`FlushPolicy::lossy`], for live viewers) never waits: a block the writer has no room for is
//! dropped, and counted ([`RowThread::dropped`]); its headroom is its number of blocks.

use std::sync::mpsc::{Receiver, SyncSender, TryRecvError};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use cosim_core::observer::RecordingError;

/// When rows go from the loop to the writer; see the module documentation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FlushPolicy {
    /// Hand a block to the writer once it holds this many rows.
    pub rows: usize,
    /// …or once this much wall time has passed since the last hand-over.
    pub interval: Duration,
    /// Drop a block rather than wait for the writer (files never do: they must be whole).
    pub lossy: bool,
    /// Blocks handed to the writer and not yet written, at most: the bound on memory, and for a
    /// lossy policy how long the writer may stall before rows are dropped.
    pub blocks: usize,
}

impl FlushPolicy {
    /// A file's: blocks of 1024 rows or 0.5 s, two in flight, never lossy.
    pub const FILE: Self = Self {
        rows: 1024,
        interval: Duration::from_millis(500),
        lossy: false,
        blocks: 2,
    };
}

impl Default for FlushPolicy {
    fn default() -> Self {
        Self::FILE
    }
}

/// What the writer thread does with each block: `rows` holds whole rows of `columns` values.
pub trait BlockSink: Send + 'static {
    fn write(&mut self, rows: &[f64], columns: usize) -> Result<(), RecordingError>;
}

struct Writer<S> {
    blocks: SyncSender<Vec<f64>>,
    spare: Receiver<Vec<f64>>,
    thread: JoinHandle<Result<S, RecordingError>>,
}

/// The loop's side: collects rows and hands blocks to the thread that owns the sink.
pub struct RowThread<S> {
    what: String,
    policy: FlushPolicy,
    columns: usize,
    block: Vec<f64>,
    last_handover: Instant,
    writer: Option<Writer<S>>,
    rows: u64,
    /// Rows dropped by a lossy policy.
    dropped: u64,
}

impl<S> std::fmt::Debug for RowThread<S> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RowThread")
            .field("what", &self.what)
            .field("rows", &self.rows)
            .finish_non_exhaustive()
    }
}

impl<S: BlockSink> RowThread<S> {
    /// Starts the thread `name` writing into `sink`; `what` names the file in errors.
    pub fn start(
        sink: S,
        columns: usize,
        policy: FlushPolicy,
        name: &str,
        what: String,
    ) -> Result<Self, RecordingError> {
        let columns = columns.max(1);
        let policy = FlushPolicy {
            rows: policy.rows.max(1),
            blocks: policy.blocks.max(1),
            ..policy
        };
        let (blocks, incoming) = std::sync::mpsc::sync_channel::<Vec<f64>>(policy.blocks);
        let (recycle, spare) = std::sync::mpsc::sync_channel::<Vec<f64>>(policy.blocks + 1);
        let thread = std::thread::Builder::new()
            .name(name.into())
            .spawn(move || {
                yield_to_the_loop();
                let mut sink = sink;
                for mut block in incoming {
                    sink.write(&block, columns)?;
                    block.clear();
                    // A full recycling queue only means a new block gets allocated.
                    let _ = recycle.try_send(block);
                }
                Ok(sink)
            })
            .map_err(|e| RecordingError::io(format!("cannot start the writer of {what}"), e))?;
        Ok(Self {
            what,
            policy,
            columns,
            block: Vec::with_capacity(policy.rows * columns),
            last_handover: Instant::now(),
            writer: Some(Writer {
                blocks,
                spare,
                thread,
            }),
            rows: 0,
            dropped: 0,
        })
    }

    /// Rows pushed so far.
    pub fn rows(&self) -> u64 {
        self.rows
    }

    /// Rows a lossy policy dropped because the writer lagged.
    pub fn dropped(&self) -> u64 {
        self.dropped
    }

    /// Copies one row; hands the block over when the policy says so.
    pub fn push(&mut self, values: &[f64]) -> Result<(), RecordingError> {
        self.block.extend_from_slice(values);
        self.rows += 1;
        if self.block.len() >= self.policy.rows * self.columns
            || self.last_handover.elapsed() >= self.policy.interval
        {
            self.hand_over()?;
        }
        Ok(())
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
        if self.policy.lossy {
            let rows = (self.block.len() / self.columns) as u64;
            let full = std::mem::replace(&mut self.block, next);
            match writer.blocks.try_send(full) {
                Ok(()) => {}
                Err(std::sync::mpsc::TrySendError::Full(mut block)) => {
                    self.dropped += rows;
                    block.clear();
                    self.block = block;
                }
                Err(std::sync::mpsc::TrySendError::Disconnected(_)) => {
                    return Err(self.stopped());
                }
            }
            self.last_handover = Instant::now();
            return Ok(());
        }
        let full = std::mem::replace(&mut self.block, next);
        if writer.blocks.send(full).is_err() {
            // The writer stopped: its error says why.
            return Err(self.stopped());
        }
        self.last_handover = Instant::now();
        Ok(())
    }

    /// The writer's own error, once it stopped.
    fn stopped(&mut self) -> RecordingError {
        match self.join() {
            Err(e) => e,
            Ok(_) => RecordingError::Writer(format!("{}: the writer stopped", self.what)),
        }
    }

    /// Hands over what is left, waits for the thread to write it and returns the sink
    /// (`None` if it was returned already).
    pub fn finish(&mut self) -> Result<Option<S>, RecordingError> {
        self.hand_over()?;
        self.join()
    }

    fn join(&mut self) -> Result<Option<S>, RecordingError> {
        let Some(writer) = self.writer.take() else {
            return Ok(None);
        };
        drop(writer.blocks);
        match writer.thread.join() {
            Ok(r) => r.map(Some),
            Err(_) => Err(RecordingError::Writer(format!(
                "{}: the writer thread panicked",
                self.what
            ))),
        }
    }
}

/// Lowers the calling thread's scheduling priority (Linux: nice +5), so that on a machine with
/// fewer cores than busy threads the run loop gets the CPU first and the threads that only
/// record and serve it take what is left. A file writer that then lags holds the loop back
/// through its bounded queue anyway; a live feed drops.
pub fn yield_to_the_loop() {
    #[cfg(target_os = "linux")]
    // SAFETY: gettid and setpriority take no pointers; a failure leaves the priority as it was.
    unsafe {
        let tid = libc::gettid();
        let _ = libc::setpriority(libc::PRIO_PROCESS, tid as libc::id_t, 5);
    }
}

impl<S> Drop for RowThread<S> {
    fn drop(&mut self) {
        // What was pushed reaches the file even when the run ends by an error.
        if let Some(writer) = self.writer.take() {
            if !self.block.is_empty() {
                let _ = writer.blocks.send(std::mem::take(&mut self.block));
            }
            drop(writer.blocks);
            let _ = writer.thread.join();
        }
    }
}

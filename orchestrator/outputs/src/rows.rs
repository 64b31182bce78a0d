//! Rows of the bus, handed from the run loop to a writer thread in blocks: the loop only copies
//! each row; the thread formats and writes (the CSV of [`crate::csv`], the MCAP of
//! [`crate::mcap`]). One mechanism, so every file written while the run goes has the same
//! flush policy and the same bound on memory.
//!
//! Flush policy: the loop appends each row to the pending block; a block that holds
//! [`FlushPolicy::rows`] rows (1024) is queued for the writer at once. The writer does not wait
//! for the loop: it wakes at least every [`FlushPolicy::interval`] (100 ms) of wall time and
//! writes what is queued and what is pending, so the rows reach the file however the loop fares
//! — also while a component's call blocks it, and up to 100 ms before the process dies. The
//! flush is time-driven: the loop reads no clock per row, it takes one uncontended lock. At most
//! [`FlushPolicy::blocks`] full blocks (2 for files) wait for the writer (the loop waits when the
//! writer falls behind), so memory does not grow with the run; written blocks are recycled. A
//! lossy policy ([`FlushPolicy::lossy`], for live viewers) never waits: a full block the writer
//! has no room for is dropped, and counted ([`RowThread::dropped`]); its headroom is its number
//! of blocks. [`Flusher`] lets another thread write everything pushed so far and wait for it
//! (a stop request while the loop is blocked).

use std::collections::VecDeque;
use std::sync::{Arc, Condvar, Mutex, MutexGuard};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use cosim_core::observer::RecordingError;

/// When rows go from the loop to the writer; see the module documentation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FlushPolicy {
    /// Queue a block for the writer once it holds this many rows.
    pub rows: usize,
    /// The writer writes what the loop pushed at least this often, whatever the loop does.
    pub interval: Duration,
    /// Drop a block rather than wait for the writer (files never do: they must be whole).
    pub lossy: bool,
    /// Blocks queued for the writer and not yet written, at most: the bound on memory, and for a
    /// lossy policy how long the writer may stall before rows are dropped.
    pub blocks: usize,
}

impl FlushPolicy {
    /// A file's: blocks of 1024 rows, written at least every 100 ms, two in flight, never lossy.
    pub const FILE: Self = Self {
        rows: 1024,
        interval: Duration::from_millis(100),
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

/// What the loop and the writer share, under one lock.
#[derive(Debug, Default)]
struct State {
    /// The rows pushed since the last block was queued or taken.
    pending: Vec<f64>,
    /// Full blocks, oldest first.
    queued: VecDeque<Vec<f64>>,
    /// Written blocks, for reuse.
    spare: Vec<Vec<f64>>,
    /// Rows pushed, rows written, rows a lossy policy dropped.
    pushed: u64,
    written: u64,
    dropped: u64,
    /// Someone waits in [`Flusher::flush`]: write now.
    flush: bool,
    /// The loop is done (finish or drop): write the rest and end.
    closed: bool,
    /// The sink failed; the thread's result says why.
    failed: bool,
}

#[derive(Debug, Default)]
struct Shared {
    state: Mutex<State>,
    /// The writer waits here for work (a full block, a flush, the close).
    work: Condvar,
    /// The loop and [`Flusher::flush`] wait here for the writer's progress.
    progress: Condvar,
}

impl Shared {
    fn lock(&self) -> MutexGuard<'_, State> {
        // A panic under this lock leaves plain data: the state is still consistent.
        self.state
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner)
    }
}

/// Lets another thread than the loop make everything pushed so far reach the sink.
#[derive(Debug, Clone)]
pub struct Flusher(Arc<Shared>);

/// Where a [`Flusher`] appears once its writer started: cloned before the run (by whoever may
/// need to flush while the loop is blocked), filled by the writer's `start`.
#[derive(Debug, Clone, Default)]
pub struct FlushSlot(Arc<std::sync::OnceLock<Flusher>>);

impl FlushSlot {
    /// Fills the slot (a second writer started on the same slot is ignored: the first one stays).
    pub fn set(&self, flusher: Flusher) {
        let _ = self.0.set(flusher);
    }

    /// The writer's flusher, once it started.
    pub fn get(&self) -> Option<&Flusher> {
        self.0.get()
    }
}

impl Flusher {
    /// Asks the writer to write every row pushed so far and waits until it did, at most
    /// `timeout`: whether it did, and how many rows are written.
    pub fn flush(&self, timeout: Duration) -> (bool, u64) {
        let deadline = Instant::now() + timeout;
        let mut st = self.0.lock();
        let target = st.pushed;
        st.flush = true;
        self.0.work.notify_all();
        while st.written + st.dropped < target && !st.failed {
            let left = deadline.saturating_duration_since(Instant::now());
            if left.is_zero() {
                break;
            }
            st = match self.0.progress.wait_timeout(st, left) {
                Ok((g, _)) => g,
                Err(p) => p.into_inner().0,
            };
        }
        (st.written + st.dropped >= target, st.written)
    }

    /// Rows pushed so far.
    pub fn pushed(&self) -> u64 {
        self.0.lock().pushed
    }
}

/// The loop's side: collects rows and hands blocks to the thread that owns the sink.
pub struct RowThread<S> {
    what: String,
    policy: FlushPolicy,
    columns: usize,
    shared: Arc<Shared>,
    thread: Option<JoinHandle<Result<S, RecordingError>>>,
    rows: u64,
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
        let shared = Arc::new(Shared::default());
        shared.lock().pending.reserve(policy.rows * columns);
        let writer = Arc::clone(&shared);
        let interval = policy.interval;
        let thread = std::thread::Builder::new()
            .name(name.into())
            .spawn(move || {
                yield_to_the_loop();
                write_until_closed(sink, &writer, (columns, policy.rows * columns), interval)
            })
            .map_err(|e| RecordingError::io(format!("cannot start the writer of {what}"), e))?;
        Ok(Self {
            what,
            policy,
            columns,
            shared,
            thread: Some(thread),
            rows: 0,
        })
    }

    /// Rows pushed so far.
    pub fn rows(&self) -> u64 {
        self.rows
    }

    /// Rows a lossy policy dropped because the writer lagged.
    pub fn dropped(&self) -> u64 {
        self.shared.lock().dropped
    }

    /// A handle that makes the rows pushed so far reach the sink from another thread.
    pub fn flusher(&self) -> Flusher {
        Flusher(Arc::clone(&self.shared))
    }

    /// Copies one row; queues the block once it is full.
    pub fn push(&mut self, values: &[f64]) -> Result<(), RecordingError> {
        let full = self.policy.rows * self.columns;
        let mut st = self.shared.lock();
        if st.failed {
            drop(st);
            return Err(self.stopped());
        }
        st.pending.extend_from_slice(values);
        st.pushed += 1;
        self.rows += 1;
        if st.pending.len() < full {
            return Ok(());
        }
        if self.policy.lossy && st.queued.len() >= self.policy.blocks {
            st.dropped += (st.pending.len() / self.columns) as u64;
            st.pending.clear();
            return Ok(());
        }
        while st.queued.len() >= self.policy.blocks && !st.failed {
            st = match self.shared.progress.wait(st) {
                Ok(g) => g,
                Err(p) => p.into_inner(),
            };
        }
        if st.failed {
            drop(st);
            return Err(self.stopped());
        }
        let next = st.spare.pop().unwrap_or_else(|| Vec::with_capacity(full));
        let block = std::mem::replace(&mut st.pending, next);
        st.queued.push_back(block);
        self.shared.work.notify_one();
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
        self.join()
    }

    fn join(&mut self) -> Result<Option<S>, RecordingError> {
        let Some(thread) = self.thread.take() else {
            return Ok(None);
        };
        self.shared.lock().closed = true;
        self.shared.work.notify_all();
        match thread.join() {
            Ok(r) => r.map(Some),
            Err(_) => Err(RecordingError::Writer(format!(
                "{}: the writer thread panicked",
                self.what
            ))),
        }
    }
}

/// The writer thread: writes each full block as soon as it is queued, and what is pending at
/// least every `interval` (at once on a flush request or the close); ends once the loop closed
/// and everything is written, or when the sink failed. Between those wake-ups it does not touch
/// the lock, so the loop pushes uncontended.
fn write_until_closed<S: BlockSink>(
    mut sink: S,
    shared: &Shared,
    (columns, block_len): (usize, usize),
    interval: Duration,
) -> Result<S, RecordingError> {
    let mut last = Instant::now();
    let mut st = shared.lock();
    loop {
        let due = st.closed || st.flush || last.elapsed() >= interval;
        let mut batch: Vec<Vec<f64>> = st.queued.drain(..).collect();
        if due {
            if !st.pending.is_empty() {
                let next = st
                    .spare
                    .pop()
                    .unwrap_or_else(|| Vec::with_capacity(block_len));
                batch.push(std::mem::replace(&mut st.pending, next));
            }
            st.flush = false;
            last = Instant::now();
        }
        if batch.is_empty() {
            if st.closed {
                return Ok(sink);
            }
            let wait = interval.saturating_sub(last.elapsed());
            st = match shared.work.wait_timeout(st, wait) {
                Ok((g, _)) => g,
                Err(p) => p.into_inner().0,
            };
            continue;
        }
        drop(st);
        let mut result = Ok(());
        let mut rows = 0;
        for block in &batch {
            result = sink.write(block, columns);
            if result.is_err() {
                break;
            }
            rows += (block.len() / columns) as u64;
        }
        st = shared.lock();
        st.written += rows;
        if let Err(e) = result {
            st.failed = true;
            shared.progress.notify_all();
            return Err(e);
        }
        for mut block in batch {
            block.clear();
            if st.spare.len() < SPARE_BLOCKS {
                st.spare.push(block);
            }
        }
        shared.progress.notify_all();
    }
}

/// Written blocks kept for reuse, at most.
const SPARE_BLOCKS: usize = 4;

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
        if let Some(thread) = self.thread.take() {
            self.shared.lock().closed = true;
            self.shared.work.notify_all();
            let _ = thread.join();
        }
    }
}

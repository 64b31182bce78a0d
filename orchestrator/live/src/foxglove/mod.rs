//! Live: a Foxglove WebSocket server (`cosim run --foxglove [ADDR]`) that serves the channels
//! of `run.mcap` ([`cosim_outputs::channels`]) while the run goes. Foxglove (*Open connection* →
//! *Foxglove WebSocket*, `ws://127.0.0.1:8765`) and PlotJuggler (its *Foxglove WebSocket*
//! source) connect to it.
//!
//! The simulation thread only copies a row into a block ([`cosim_outputs::rows`], lossy), and only
//! while some client subscribes; a feeder thread encodes each row once per subscribed channel
//! and offers the messages to the clients' queues ([`server`]). Whatever does not fit, in the row queue or a
//! client's queue, is dropped and counted, never waited for: a slow client does not slow the
//! loop, and the end-of-run report says what it missed. A client that subscribes to
//! `/scene/geometry` late still gets the geometry, when it subscribes.
//!
//! The protocol is `foxglove.websocket.v1` in the `foxglove` SDK's message types ([`protocol`]);
//! the transport is this crate's, over `tokio-tungstenite`, rather than the SDK's server, whose
//! per-client queues drop the oldest messages without counting them (its `send_lossy` keeps
//! the count to itself), so that a slow client's losses are reported.

pub mod protocol;
pub mod server;

use std::sync::Arc;
use std::time::Duration;

use cosim_core::observer::{Observer, Outcome, Pose, RecordingError};
use cosim_outputs::channels::RunChannels;
use cosim_outputs::metrics::StepMetrics;
use cosim_outputs::rows::{BlockSink, FlushPolicy, RowThread};
pub use server::{Server, ServerStats};

/// The default address of `--foxglove`.
pub const DEFAULT_ADDRESS: &str = "127.0.0.1:8765";
/// The default live rate (`--foxglove-rate`), rows per second of wall time.
pub const DEFAULT_RATE: f64 = 1000.0;

#[derive(Debug, thiserror::Error)]
pub enum FoxgloveError {
    #[error(
        "--foxglove {address}: cannot listen there ({source}); give a free HOST:PORT, e.g. \
         --foxglove 127.0.0.1:8766"
    )]
    Bind {
        address: String,
        #[source]
        source: std::io::Error,
    },
    #[error("cannot start the Foxglove server's thread: {0}")]
    Runtime(#[source] std::io::Error),
    #[error(transparent)]
    Advertise(#[from] protocol::AdvertiseError),
}

/// What the live server did, for the end-of-run report.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct LiveReport {
    pub address: std::net::SocketAddr,
    pub stats: ServerStats,
    /// Rows the feeder could not keep up with (each would have been a message per
    /// subscribed channel).
    pub rows_dropped: u64,
    /// Rows left out by the live rate limit ([`RateLimit`]), not lost: they are in run.mcap.
    pub rows_thinned: u64,
}

impl std::fmt::Display for LiveReport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "Foxglove server ws://{}: {} client(s), {} messages sent, {} dropped for slow \
             clients",
            self.address, self.stats.clients, self.stats.sent, self.stats.dropped
        )?;
        if self.rows_thinned > 0 {
            write!(
                f,
                ", {} rows above the live rate not served (run.mcap has them)",
                self.rows_thinned
            )?;
        }
        if self.rows_dropped > 0 {
            write!(
                f,
                ", {} rows not served (the feeder lagged)",
                self.rows_dropped
            )?;
        }
        Ok(())
    }
}

/// The feeder thread's side: each block of rows encoded and offered to the clients.
struct LiveSink {
    server: Arc<Server>,
    channels: Arc<RunChannels>,
    buffer: Vec<u8>,
}

impl BlockSink for LiveSink {
    fn write(&mut self, rows: &[f64], columns: usize) -> Result<(), RecordingError> {
        for row in rows.chunks_exact(columns) {
            self.server
                .publish_row(&self.channels, row, &mut self.buffer);
        }
        Ok(())
    }
}

/// Live rows go to the feeder in blocks of at most 32 rows or 20 ms (a 50 Hz refresh, and a
/// thread wake-up per block rather than per row), dropped when the feeder lags.
const LIVE_POLICY: FlushPolicy = FlushPolicy {
    rows: 32,
    interval: Duration::from_millis(20),
    lossy: true,
    blocks: 2,
};

/// The live observer (see the module documentation).
pub struct FoxgloveLive {
    server: Arc<Server>,
    channels: Arc<RunChannels>,
    feeder: Option<RowThread<LiveSink>>,
    /// The row being assembled: the bus at `step`, then the pose at `pose`.
    row: Vec<f64>,
    drawn: bool,
    rows_dropped: u64,
    rate: RateLimit,
    /// The last row's time, for the metrics message.
    last_ns: u64,
}

/// At most `rate` rows per second of wall time go live, in bursts of up to a tenth of a second
/// (a token bucket): a paced run below the rate is served whole, an unpaced one is thinned to
/// what a viewer can draw instead of costing the machine a client's full-speed reading.
#[derive(Debug, Clone, Copy)]
pub struct RateLimit {
    /// Rows per second; 0 serves every row.
    rate: f64,
    tokens: f64,
    last: Option<std::time::Instant>,
    thinned: u64,
}

impl RateLimit {
    pub fn new(rate: f64) -> Self {
        Self {
            rate,
            tokens: (rate / 10.0).max(1.0),
            last: None,
            thinned: 0,
        }
    }

    /// Whether this row goes out.
    fn admit(&mut self) -> bool {
        self.admit_at(std::time::Instant::now())
    }

    /// Whether a row offered at `now` goes out (the clock is a parameter so that the rule can
    /// be tested without depending on how fast the test runs).
    fn admit_at(&mut self, now: std::time::Instant) -> bool {
        if self.rate <= 0.0 {
            return true;
        }
        if let Some(last) = self.last {
            let cap = (self.rate / 10.0).max(1.0);
            self.tokens =
                (self.tokens + now.duration_since(last).as_secs_f64() * self.rate).min(cap);
        }
        self.last = Some(now);
        if self.tokens >= 1.0 {
            self.tokens -= 1.0;
            true
        } else {
            self.thinned += 1;
            false
        }
    }
}

impl std::fmt::Debug for FoxgloveLive {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("FoxgloveLive")
            .field("server", &self.server)
            .finish_non_exhaustive()
    }
}

impl FoxgloveLive {
    /// Starts the server on `address` (`HOST:PORT`) and advertises the run's channels: a
    /// client may connect and subscribe before the first step.
    /// `rate` is the live rate limit in rows per second of wall time (0: every row).
    pub fn bind(
        address: &str,
        name: &str,
        channels: RunChannels,
        rate: f64,
    ) -> Result<Self, FoxgloveError> {
        let server = Arc::new(Server::bind(address, name)?);
        server.advertise(channels.specs(), channels.geometry())?;
        let channels = Arc::new(channels);
        let sink = LiveSink {
            server: Arc::clone(&server),
            channels: Arc::clone(&channels),
            buffer: Vec::new(),
        };
        let feeder = RowThread::start(
            sink,
            channels.columns(),
            LIVE_POLICY,
            "cosim-foxglove-feed",
            "the Foxglove feed".into(),
        )
        .map_err(|e| FoxgloveError::Runtime(std::io::Error::other(e.to_string())))?;
        Ok(Self {
            server,
            drawn: channels.geometry().is_some(),
            channels,
            feeder: Some(feeder),
            row: Vec::new(),
            rows_dropped: 0,
            rate: RateLimit::new(rate),
            last_ns: 0,
        })
    }

    pub fn address(&self) -> std::net::SocketAddr {
        self.server.address()
    }

    /// Whether a client subscribes to a channel.
    pub fn has_subscribers(&self) -> bool {
        self.server.has_subscribers()
    }

    /// Serves the metrics, lets the clients' queues drain (up to `grace`) and stops.
    pub fn close(mut self, metrics: &[StepMetrics], outcome: &str, grace: Duration) -> LiveReport {
        self.stop_feeder();
        self.server.publish(
            self.channels.metrics_channel(),
            self.last_ns,
            &RunChannels::metrics_message(metrics, outcome),
        );
        let address = self.server.address();
        let stats = match Arc::try_unwrap(self.server) {
            Ok(server) => server.shutdown(grace),
            Err(server) => server.stats(),
        };
        LiveReport {
            address,
            stats,
            rows_dropped: self.rows_dropped,
            rows_thinned: self.rate.thinned,
        }
    }

    fn stop_feeder(&mut self) {
        if let Some(mut f) = self.feeder.take() {
            self.rows_dropped = f.dropped();
            let _ = f.finish();
        }
    }

    /// Hands the assembled row to the feeder, if anyone listens.
    fn offer(&mut self) {
        self.last_ns = self.channels.time_ns(&self.row);
        if !self.server.has_subscribers() || !self.rate.admit() {
            return;
        }
        if let Some(f) = self.feeder.as_mut() {
            // A lossy feeder does not fail but by its thread's end: then there is no one to
            // serve, and the run goes on.
            let _ = f.push(&self.row);
        }
    }
}

impl Observer for FoxgloveLive {
    fn wants_scene(&self) -> bool {
        self.drawn
    }

    fn step(&mut self, _step: u64, values: &[f64]) -> Result<(), RecordingError> {
        self.row.clear();
        self.row.extend_from_slice(values);
        if !self.drawn {
            self.offer();
        }
        Ok(())
    }

    fn pose(&mut self, _step: u64, pose: &Pose) -> Result<(), RecordingError> {
        self.row.extend_from_slice(&pose.qpos);
        self.row.extend_from_slice(&pose.bodies);
        self.offer();
        Ok(())
    }

    fn finish(&mut self, _outcome: &Outcome) -> Result<(), RecordingError> {
        self.stop_feeder();
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::RateLimit;

    use std::time::{Duration, Instant};

    #[test]
    fn the_live_rate_admits_a_burst_then_thins() {
        let start = Instant::now();
        let mut r = RateLimit::new(1000.0);
        // 10 000 rows offered at one instant, far faster than 1 kHz: the burst, a tenth of a
        // second's worth, goes out and the rest is thinned.
        let admitted = (0..10_000).filter(|_| r.admit_at(start)).count();
        assert_eq!(admitted, 100);
        assert_eq!(r.thinned, 10_000 - 100);
        // 20 ms later the bucket holds 20 rows' worth: 20 go out, the 21st does not.
        let later = start + Duration::from_millis(20);
        let admitted = (0..100).filter(|_| r.admit_at(later)).count();
        assert_eq!(admitted, 20);
        // A pause longer than the burst refills only up to the burst.
        let much_later = later + Duration::from_secs(10);
        let admitted = (0..10_000).filter(|_| r.admit_at(much_later)).count();
        assert_eq!(admitted, 100);
        let mut all = RateLimit::new(0.0);
        assert!((0..10_000).all(|_| all.admit_at(start)), "0: every row");
        assert!(all.admit(), "the wall clock's admit applies the same rule");
    }
}

//! Zenoh telemetry of a running scenario.
//!
//! Key expressions (prefix `cosim` by default, `<run>` = the scenario name):
//! - `cosim/<run>/meta`   — JSON: run metadata (scenario, step, signal names and units, frame
//!   layout). Put once at start and answered by a queryable for late subscribers (`z_get`).
//! - `cosim/<run>/frame`  — one sample per communication step, binary little-endian:
//!   `u64 step index`, then one `f64` per signal in the order of `meta.signals` (the first
//!   signal is `time` in s). Encoding `application/octet-stream;cosim-frame-v1`.
//! - `cosim/<run>/signal/<name>` — with `per_signal = true`: two little-endian `f64`, time and
//!   value.
//! - `cosim/<run>/status` — JSON `{"state": "running" | "finished" | "interrupted" | "failed",
//!   ...}`.
//!
//! Publishing is non-blocking for the loop: the loop copies each row into a block
//! ([`cosim_outputs::rows`], lossy) and a thread of its own puts the frames, so neither Zenoh nor
//! a slow subscriber slows the co-simulation loop. That thread puts with congestion control
//! `Block`: Zenoh never drops a frame silently (with `Drop` it would after 1 ms without a free
//! batch, which a busy machine reaches), a slow subscriber holds back only the thread, and a
//! subscriber that takes nothing for 5 s is disconnected by Zenoh (its
//! `congestion_control/block/wait_before_close`). Frames are lost only where they are counted:
//! when the thread lags by more than its queue, the blocks the loop cannot hand over are dropped
//! ([`Telemetry::dropped`]; the final status carries the count as `dropped_frames`). Frames
//! carry their step index, so a receiver sees any gap. A block goes out at 32 rows or 1 ms, so a
//! paced run's frames leave at once.

use std::time::{Duration, Instant};

use zenoh::Wait;
use zenoh::bytes::Encoding;
use zenoh::qos::CongestionControl;

use cosim_core::observer::RecordingError;
use cosim_outputs::rows::{BlockSink, FlushPolicy, RowThread};
use cosim_scenario::TelemetrySection;

pub use crate::FRAME_SCHEMA;

/// Why telemetry could not start or close; each message starts with `telemetry:`.
#[derive(Debug, thiserror::Error)]
pub enum TelemetryError {
    /// A Zenoh configuration value that Zenoh rejects.
    #[error("telemetry: invalid Zenoh setting {key} = {value}: {reason}")]
    InvalidSetting {
        key: String,
        value: String,
        reason: String,
    },
    /// The endpoints could not be written as JSON.
    #[error(transparent)]
    Json(#[from] serde_json::Error),
    /// The session could not be opened (typically: the port is taken).
    #[error(
        "telemetry: cannot open a Zenoh session (listen {listen:?}, connect {connect:?}): \
         {reason}; pick another port with --listen or turn telemetry off with --no-telemetry"
    )]
    Open {
        listen: Vec<String>,
        connect: Vec<String>,
        reason: String,
    },
    /// A publisher or queryable could not be declared (`what` names it).
    #[error("telemetry: cannot declare {what}: {reason}")]
    Declare { what: String, reason: String },
    /// The metadata could not be put.
    #[error("telemetry: cannot put {key}: {reason}")]
    Put { key: String, reason: String },
    /// Closing the session failed.
    #[error("telemetry: closing the Zenoh session")]
    Close {
        #[source]
        source: zenoh::Error,
    },
}

type Result<T, E = TelemetryError> = std::result::Result<T, E>;

/// An open telemetry session for one run.
pub struct Telemetry {
    session: zenoh::Session,
    /// A publisher of the frame key kept for its matching status
    /// ([`Telemetry::wait_for_subscriber`]); the frames go out through the publishing
    /// thread's own.
    frame: zenoh::pubsub::Publisher<'static>,
    rows: Option<RowThread<FrameSink>>,
    /// Frames the publishing thread had no room for, kept once the thread is done.
    dropped: u64,
    /// The row handed on: the step index, then the bus.
    row: Vec<f64>,
    status_key: String,
    meta_key: String,
    meta_json: String,
    _meta: zenoh::query::Queryable<()>,
}

/// The publishing thread's side: every row of a block put as a frame.
struct FrameSink {
    frame: zenoh::pubsub::Publisher<'static>,
    per_signal: Vec<zenoh::pubsub::Publisher<'static>>,
    buffer: Vec<u8>,
}

impl BlockSink for FrameSink {
    fn write(&mut self, rows: &[f64], columns: usize) -> Result<(), RecordingError> {
        for row in rows.chunks_exact(columns) {
            // The step index travels as an f64: exact up to 2^53 steps.
            let (step, values) = (row[0] as u64, &row[1..]);
            encode_frame(&mut self.buffer, step, values);
            // Errors are not fatal to the run: telemetry is an observer.
            let _ = self.frame.put(self.buffer.as_slice()).wait();
            if !self.per_signal.is_empty() {
                let t = values.first().copied().unwrap_or(0.0);
                for (publisher, v) in self.per_signal.iter().zip(values) {
                    let mut b = [0u8; 16];
                    b[..8].copy_from_slice(&t.to_le_bytes());
                    b[8..].copy_from_slice(&v.to_le_bytes());
                    let _ = publisher.put(b.to_vec()).wait();
                }
            }
        }
        Ok(())
    }
}

/// Frames go to the publishing thread in blocks of 32 rows or 1 ms, whichever comes first,
/// and are dropped (the step index shows the gap, [`Telemetry::dropped`] counts them) rather
/// than waited for. 64 blocks in flight let the thread, which puts with congestion control
/// `Block`, stall for 2 048 frames (2 s of a 1 kHz run) before one is dropped: on a busy
/// machine the thread (niced below the loop) lags by tens of milliseconds.
const FRAME_POLICY: FlushPolicy = FlushPolicy {
    rows: 32,
    interval: Duration::from_millis(1),
    lossy: true,
    blocks: 64,
};

impl std::fmt::Debug for Telemetry {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Telemetry")
            .field("status_key", &self.status_key)
            .finish_non_exhaustive()
    }
}

/// Builds the Zenoh configuration from the scenario's telemetry section.
pub fn zenoh_config(cfg: &TelemetrySection) -> Result<zenoh::Config> {
    let mut config = zenoh::Config::default();
    let set = |config: &mut zenoh::Config, key: &str, value: String| {
        config
            .insert_json5(key, &value)
            .map_err(|e| TelemetryError::InvalidSetting {
                key: key.to_string(),
                value,
                reason: e.to_string(),
            })
    };
    set(&mut config, "mode", format!("{:?}", cfg.mode))?;
    set(
        &mut config,
        "listen/endpoints",
        serde_json::to_string(&cfg.listen)?,
    )?;
    set(
        &mut config,
        "connect/endpoints",
        serde_json::to_string(&cfg.connect)?,
    )?;
    set(
        &mut config,
        "scouting/multicast/enabled",
        cfg.multicast_scouting.to_string(),
    )?;
    if cfg.timestamps {
        set(&mut config, "timestamping/enabled", "true".into())?;
    }
    if let Some(tls) = &cfg.tls {
        let path = |p: &std::path::Path| serde_json::to_string(&p.display().to_string());
        let (cert, key, ca) = (
            path(&tls.certificate)?,
            path(&tls.private_key)?,
            path(&tls.root_ca)?,
        );
        for (k, v) in [
            ("listen_certificate", &cert),
            ("listen_private_key", &key),
            ("connect_certificate", &cert),
            ("connect_private_key", &key),
            ("root_ca_certificate", &ca),
        ] {
            set(&mut config, &format!("transport/link/tls/{k}"), v.clone())?;
        }
        set(
            &mut config,
            "transport/link/tls/enable_mtls",
            tls.mutual.to_string(),
        )?;
    }
    Ok(config)
}

/// Opens the Zenoh session. A peer whose listen endpoint is taken (another `cosim run` on this
/// machine listens there) joins that run's network instead: it connects to the endpoint and
/// listens on a free port of the same address, so subscribers of the first run see both runs,
/// each under its own key.
fn open_session(cfg: &TelemetrySection) -> Result<zenoh::Session> {
    for endpoint in cfg.listen.iter().chain(&cfg.connect) {
        if let Some(warning) = exposure_warning(endpoint) {
            eprintln!("cosim: warning: {warning}");
        }
    }
    let open = |cfg: &TelemetrySection| -> Result<zenoh::Session> {
        zenoh::open(zenoh_config(cfg)?)
            .wait()
            .map_err(|e| TelemetryError::Open {
                listen: cfg.listen.clone(),
                connect: cfg.connect.clone(),
                reason: e.to_string(),
            })
    };
    match open(cfg) {
        Err(TelemetryError::Open { reason, .. })
            if cfg.mode == "peer" && !cfg.listen.is_empty() && reason.contains("in use") =>
        {
            let mut joined = cfg.clone();
            joined.connect.extend(cfg.listen.iter().cloned());
            joined.listen = cfg.listen.iter().map(|e| any_port(e)).collect();
            eprintln!(
                "cosim: note: {} is taken (another cosim run?): joining its Zenoh network",
                cfg.listen.join(", ")
            );
            open(&joined)
        }
        other => other,
    }
}

/// A warning for an endpoint that leaves the machine unencrypted: a `tcp/` or `udp/` endpoint
/// whose host is not a loopback address (`127.x`, `::1`, `localhost`).
pub fn exposure_warning(endpoint: &str) -> Option<String> {
    let (proto, rest) = endpoint.split_once('/')?;
    if !matches!(proto, "tcp" | "udp" | "ws") {
        return None;
    }
    let host = rest
        .rsplit_once(':')
        .map_or(rest, |(h, _)| h)
        .trim_start_matches('[')
        .trim_end_matches(']');
    let loopback = host == "localhost"
        || host
            .parse::<std::net::IpAddr>()
            .is_ok_and(|ip| ip.is_loopback());
    (!loopback).then(|| {
        format!(
            "Zenoh endpoint {endpoint} is not on loopback and not encrypted: anyone on that \
             network can read and publish this run's keys (keep to 127.0.0.1, or use TLS)"
        )
    })
}

/// `tcp/127.0.0.1:7447` → `tcp/127.0.0.1:0` (a free port chosen by the system).
fn any_port(endpoint: &str) -> String {
    match endpoint.rsplit_once(':') {
        Some((address, port)) if port.chars().all(|c| c.is_ascii_digit()) => format!("{address}:0"),
        _ => endpoint.to_string(),
    }
}

impl Telemetry {
    /// Opens the session, declares the publishers and the metadata queryable, and puts the
    /// metadata once.
    pub fn start(
        cfg: &TelemetrySection,
        run: &str,
        signal_names: &[String],
        meta_json: String,
    ) -> Result<Self> {
        let session = open_session(cfg)?;
        let base = format!("{}/{run}", cfg.prefix);
        let frame_publisher = || {
            session
                .declare_publisher(format!("{base}/frame"))
                .encoding(Encoding::APPLICATION_OCTET_STREAM.with_schema(FRAME_SCHEMA))
                .congestion_control(CongestionControl::Block)
                .wait()
                .map_err(|e| TelemetryError::Declare {
                    what: format!("{base}/frame"),
                    reason: e.to_string(),
                })
        };
        let frame = frame_publisher()?;
        let mut per_signal = Vec::new();
        if cfg.per_signal {
            for name in signal_names {
                let publisher = session
                    .declare_publisher(format!("{base}/signal/{name}"))
                    .encoding(Encoding::APPLICATION_OCTET_STREAM)
                    .congestion_control(CongestionControl::Block)
                    .wait()
                    .map_err(|e| TelemetryError::Declare {
                        what: format!("{base}/signal/{name}"),
                        reason: e.to_string(),
                    })?;
                per_signal.push(publisher);
            }
        }
        let meta_key = format!("{base}/meta");
        let reply_key = meta_key.clone();
        let reply_json = meta_json.clone();
        let meta = session
            .declare_queryable(&meta_key)
            .callback(move |query| {
                let _ = query
                    .reply(&reply_key, reply_json.clone())
                    .encoding(Encoding::APPLICATION_JSON)
                    .wait();
            })
            .wait()
            .map_err(|e| TelemetryError::Declare {
                what: format!("the queryable {meta_key}"),
                reason: e.to_string(),
            })?;
        session
            .put(&meta_key, meta_json.clone())
            .encoding(Encoding::APPLICATION_JSON)
            .wait()
            .map_err(|e| TelemetryError::Put {
                key: meta_key.clone(),
                reason: e.to_string(),
            })?;
        let status_key = format!("{base}/status");
        let sink = FrameSink {
            frame: frame_publisher()?,
            per_signal,
            buffer: Vec::new(),
        };
        let rows = RowThread::start(
            sink,
            1 + signal_names.len(),
            FRAME_POLICY,
            "cosim-zenoh",
            format!("{base}/frame"),
        )
        .map_err(|e| TelemetryError::Declare {
            what: format!("the publishing thread of {base}/frame"),
            reason: e.to_string(),
        })?;
        let telemetry = Self {
            session,
            frame,
            rows: Some(rows),
            dropped: 0,
            row: Vec::new(),
            status_key,
            meta_key,
            meta_json,
            _meta: meta,
        };
        telemetry.status(&serde_json::json!({ "state": "running" }));
        Ok(telemetry)
    }

    /// Waits until a subscriber matches the frame key, or `timeout` passes. Returns whether one did.
    /// On a match the metadata is put again: a subscriber that was not connected at start
    /// receives it before the first frame.
    pub fn wait_for_subscriber(&self, timeout: Duration) -> bool {
        self.wait_for_subscriber_until(timeout, &cosim_core::interrupt::StopFlag::default())
    }

    /// As [`wait_for_subscriber`](Self::wait_for_subscriber), giving up early on a stop request.
    pub fn wait_for_subscriber_until(
        &self,
        timeout: Duration,
        stop: &cosim_core::interrupt::StopFlag,
    ) -> bool {
        let deadline = Instant::now() + timeout;
        loop {
            if self
                .frame
                .matching_status()
                .wait()
                .map(|s| s.matching())
                .unwrap_or(false)
            {
                let _ = self
                    .session
                    .put(&self.meta_key, self.meta_json.clone())
                    .encoding(Encoding::APPLICATION_JSON)
                    .wait();
                return true;
            }
            if Instant::now() >= deadline || stop.requested().is_some() {
                return false;
            }
            std::thread::sleep(Duration::from_millis(20));
        }
    }

    /// Hands one frame to the publishing thread.
    pub fn publish(&mut self, step: u64, values: &[f64]) {
        self.row.clear();
        self.row.push(step as f64);
        self.row.extend_from_slice(values);
        if let Some(r) = self.rows.as_mut() {
            // A lossy block thread fails only once its thread is gone: then nothing is
            // published, and the run goes on.
            let _ = r.push(&self.row);
        }
    }

    /// Frames not published because the publishing thread lagged by more than its queue: the
    /// only frames a subscriber can miss while it keeps up (see the module documentation).
    pub fn dropped(&self) -> u64 {
        self.dropped + self.rows.as_ref().map_or(0, RowThread::dropped)
    }

    /// Publishes the frames handed on so far (after it, [`Telemetry::dropped`] is final).
    pub fn flush(&mut self) {
        if let Some(mut r) = self.rows.take() {
            let _ = r.finish();
            self.dropped += r.dropped();
        }
    }

    /// Puts a status JSON on `…/status`.
    pub fn status(&self, status: &serde_json::Value) {
        let _ = self
            .session
            .put(&self.status_key, status.to_string())
            .encoding(Encoding::APPLICATION_JSON)
            .wait();
    }

    /// Closes the session (flushing what was published).
    pub fn close(mut self) -> Result<()> {
        self.flush();
        self.session
            .close()
            .wait()
            .map_err(|source| TelemetryError::Close { source })
    }
}

/// Publishes each row as a frame. The final status, which carries the run's metrics, is put by
/// whoever computes them ([`cosim_run::execute`], through [`Telemetry::status`]), so
/// `finish` puts nothing.
impl cosim_core::observer::Observer for Telemetry {
    fn step(
        &mut self,
        step: u64,
        values: &[f64],
    ) -> Result<(), cosim_core::observer::RecordingError> {
        self.publish(step, values);
        Ok(())
    }

    fn finish(
        &mut self,
        _outcome: &cosim_core::observer::Outcome,
    ) -> Result<(), cosim_core::observer::RecordingError> {
        // Every frame out before the final status.
        self.flush();
        Ok(())
    }
}

/// Frame layout `cosim-frame-v1`: u64 LE step index, then f64 LE values.
pub fn encode_frame(buffer: &mut Vec<u8>, step: u64, values: &[f64]) {
    buffer.clear();
    buffer.reserve(8 + 8 * values.len());
    buffer.extend_from_slice(&step.to_le_bytes());
    for v in values {
        buffer.extend_from_slice(&v.to_le_bytes());
    }
}

/// Inverse of [`encode_frame`]; `None` for a payload that is not a whole frame.
pub fn decode_frame(bytes: &[u8]) -> Option<(u64, Vec<f64>)> {
    if bytes.len() < 8 || !(bytes.len() - 8).is_multiple_of(8) {
        return None;
    }
    let step = u64::from_le_bytes(bytes[..8].try_into().ok()?);
    let values = bytes[8..]
        .chunks_exact(8)
        .map(|c| f64::from_le_bytes([c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7]]))
        .collect();
    Some((step, values))
}

#[cfg(test)]
mod tests {
    #[test]
    fn endpoints_off_loopback_without_tls_are_warned_of() {
        use super::exposure_warning;
        for quiet in [
            "tcp/127.0.0.1:7447",
            "tcp/[::1]:7447",
            "tcp/localhost:7447",
            "tls/10.0.0.2:7447",
        ] {
            assert_eq!(exposure_warning(quiet), None, "{quiet}");
        }
        for loud in [
            "tcp/0.0.0.0:7447",
            "tcp/10.0.0.2:7447",
            "udp/192.168.1.5:7447",
        ] {
            assert!(
                exposure_warning(loud).is_some_and(|w| w.contains(loud)),
                "{loud}"
            );
        }
    }

    use super::*;

    #[test]
    fn frame_round_trip() {
        let mut b = Vec::new();
        encode_frame(&mut b, 42, &[0.5, -1.25, f64::MAX]);
        assert_eq!(b.len(), 32);
        assert_eq!(decode_frame(&b), Some((42, vec![0.5, -1.25, f64::MAX])));
        assert_eq!(decode_frame(&b[..31]), None);
    }
}

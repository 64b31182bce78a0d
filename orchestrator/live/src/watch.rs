//! Watching a running system from another process: subscribes to a run's metadata, frames and
//! status on Zenoh (`<prefix>/<run>/meta|frame|status`) and hands them over one at a time, as
//! `cosim watch` prints them. A run already going answers the metadata query.

use std::sync::mpsc::{self, Receiver, RecvTimeoutError};
use std::time::Duration;

use zenoh::Wait;

use crate::telemetry::{TelemetryError, decode_frame, zenoh_config};
use cosim_scenario::TelemetrySection;

/// One message of a watched run.
#[derive(Debug, Clone, PartialEq)]
pub enum Message {
    /// The run's metadata (its signals with units, the step, …), as JSON.
    Meta(serde_json::Value),
    /// Communication point k and the bus.
    Frame(u64, Vec<f64>),
    /// The run's state (`running`, `finished`, `failed`, `interrupted`), as JSON.
    Status(serde_json::Value),
}

/// Why a run could not be watched.
#[derive(Debug, thiserror::Error)]
pub enum WatchError {
    #[error(transparent)]
    Config(#[from] TelemetryError),
    #[error("cannot open a Zenoh session ({endpoints:?}): {message}")]
    Open {
        endpoints: Vec<String>,
        message: String,
    },
    #[error("cannot subscribe to {key}: {message}")]
    Subscribe { key: String, message: String },
}

/// A subscription to one run.
pub struct Watcher {
    session: zenoh::Session,
    base: String,
    rx: Receiver<Message>,
    _subscribers: Vec<zenoh::pubsub::Subscriber<()>>,
}

impl std::fmt::Debug for Watcher {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Watcher")
            .field("base", &self.base)
            .finish_non_exhaustive()
    }
}

impl Watcher {
    /// Opens a Zenoh session as `cfg` says and subscribes to run `run` under `prefix`; asks a
    /// run already going for its metadata.
    pub fn open(cfg: &TelemetrySection, prefix: &str, run: &str) -> Result<Self, WatchError> {
        let session = zenoh::open(zenoh_config(cfg)?)
            .wait()
            .map_err(|e| WatchError::Open {
                endpoints: cfg.connect.clone(),
                message: e.to_string(),
            })?;
        let base = format!("{prefix}/{run}");
        let (tx, rx) = mpsc::channel();
        let mut subscribers = Vec::new();
        for suffix in ["meta", "frame", "status"] {
            let key = format!("{base}/{suffix}");
            let tx = tx.clone();
            let subscriber = session
                .declare_subscriber(&key)
                .callback(move |sample| {
                    let bytes = sample.payload().to_bytes();
                    let msg = match suffix {
                        "frame" => decode_frame(&bytes).map(|(k, v)| Message::Frame(k, v)),
                        "meta" => serde_json::from_slice(&bytes).ok().map(Message::Meta),
                        _ => serde_json::from_slice(&bytes).ok().map(Message::Status),
                    };
                    if let Some(m) = msg {
                        let _ = tx.send(m);
                    }
                })
                .wait()
                .map_err(|e| WatchError::Subscribe {
                    key: key.clone(),
                    message: e.to_string(),
                })?;
            subscribers.push(subscriber);
        }
        let watcher = Self {
            session,
            base,
            rx,
            _subscribers: subscribers,
        };
        if let Some(meta) = watcher.query_meta() {
            let _ = tx.send(Message::Meta(meta));
        }
        Ok(watcher)
    }

    /// The next message, waiting up to `timeout`.
    pub fn recv_timeout(&self, timeout: Duration) -> Result<Message, RecvTimeoutError> {
        self.rx.recv_timeout(timeout)
    }

    /// Asks the run for its metadata (the queryable on `<base>/meta`), waiting up to 2 s.
    pub fn query_meta(&self) -> Option<serde_json::Value> {
        let replies = self
            .session
            .get(format!("{}/meta", self.base))
            .timeout(Duration::from_secs(2))
            .wait()
            .ok()?;
        while let Ok(reply) = replies.recv() {
            if let Ok(sample) = reply.result()
                && let Ok(meta) = serde_json::from_slice(&sample.payload().to_bytes())
            {
                return Some(meta);
            }
        }
        None
    }
}

//! The WebSocket server: an accept loop and one task per client on a small tokio runtime of
//! its own, so that nothing here runs on the simulation's thread.
//!
//! Each client has two queues: a control queue (`serverInfo`, `advertise`, the geometry for a
//! late subscriber; small and unbounded) and a data queue of [`DATA_QUEUE`] messages. Messages
//! are offered to the data queue with `try_send`: when a client reads too slowly the queue
//! fills and what does not fit is dropped and counted, so a slow client never slows the run.

use std::net::SocketAddr;
use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex, MutexGuard};
use std::time::{Duration, Instant};

use futures_util::{SinkExt as _, StreamExt as _};
use tokio::sync::mpsc;
use tokio_tungstenite::tungstenite::Message;
use tokio_tungstenite::tungstenite::handshake::server::{ErrorResponse, Request, Response};
use tokio_tungstenite::tungstenite::http::HeaderValue;

use super::FoxgloveError;
use super::protocol::{self, ClientOp};
use cosim_outputs::channels::{ChannelSpec, RunChannels};

/// Messages written to a client at most per flush.
const BATCH: usize = 256;

/// Messages a client's data queue holds before newer ones are dropped (a few seconds of a
/// 1 kHz run with its scene).
pub const DATA_QUEUE: usize = 8192;

/// What the server serves once the run's channels are known.
#[derive(Debug)]
struct Published {
    advertise: String,
    /// The geometry channel and its one message, sent to each subscriber when it subscribes.
    geometry: Option<(usize, Vec<u8>)>,
    channels: usize,
}

struct ClientEntry {
    id: u64,
    control: mpsc::UnboundedSender<Message>,
    data: mpsc::Sender<Message>,
    /// (subscription id, channel index).
    subscriptions: Vec<(u32, usize)>,
}

#[derive(Default)]
struct State {
    published: Option<Published>,
    clients: Vec<ClientEntry>,
    next_id: u64,
}

/// Counts for the end-of-run report.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct ServerStats {
    /// Clients that connected.
    pub clients: u64,
    /// Messages handed to clients' queues.
    pub sent: u64,
    /// Messages dropped because a client's queue was full.
    pub dropped: u64,
}

struct Shared {
    name: String,
    session: String,
    state: Mutex<State>,
    clients: AtomicU64,
    sent: AtomicU64,
    dropped: AtomicU64,
    /// Subscriptions of all clients, kept apart from the state so that the loop's check takes
    /// no lock.
    subscriptions: AtomicUsize,
}

impl Shared {
    fn state(&self) -> MutexGuard<'_, State> {
        // A panicking client task cannot leave the state half-changed in a way that matters
        // (every change is one push or retain): go on with it.
        self.state
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner)
    }

    /// Recounts the subscriptions after a change of `state`.
    fn recount(&self, state: &State) {
        let n = state.clients.iter().map(|c| c.subscriptions.len()).sum();
        self.subscriptions.store(n, Ordering::Relaxed);
    }
}

/// A running server (see the module documentation).
pub struct Server {
    address: SocketAddr,
    shared: Arc<Shared>,
    runtime: Option<tokio::runtime::Runtime>,
}

impl std::fmt::Debug for Server {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Server")
            .field("address", &self.address)
            .finish_non_exhaustive()
    }
}

impl Server {
    /// Listens on `address` (`HOST:PORT`; port 0 picks a free one).
    pub fn bind(address: &str, name: &str) -> Result<Self, FoxgloveError> {
        let bind = |source| FoxgloveError::Bind {
            address: address.to_string(),
            source,
        };
        let listener = std::net::TcpListener::bind(address).map_err(bind)?;
        listener.set_nonblocking(true).map_err(bind)?;
        let local = listener.local_addr().map_err(bind)?;
        let runtime = tokio::runtime::Builder::new_multi_thread()
            .worker_threads(1)
            .thread_name("cosim-foxglove")
            .on_thread_start(cosim_outputs::rows::yield_to_the_loop)
            .enable_all()
            .build()
            .map_err(FoxgloveError::Runtime)?;
        let session = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(0, |d| d.as_millis());
        let shared = Arc::new(Shared {
            name: name.to_string(),
            session: format!("{name}-{session}"),
            state: Mutex::new(State::default()),
            clients: AtomicU64::new(0),
            sent: AtomicU64::new(0),
            dropped: AtomicU64::new(0),
            subscriptions: AtomicUsize::new(0),
        });
        let listener = {
            let _guard = runtime.enter();
            tokio::net::TcpListener::from_std(listener).map_err(bind)?
        };
        runtime.spawn(accept(listener, Arc::clone(&shared)));
        Ok(Self {
            address: local,
            shared,
            runtime: Some(runtime),
        })
    }

    /// The address it listens on.
    pub fn address(&self) -> SocketAddr {
        self.address
    }

    /// Announces the run's channels to the clients connected and to those to come.
    pub fn advertise(
        &self,
        specs: &[ChannelSpec],
        geometry: Option<(usize, &[u8])>,
    ) -> Result<(), FoxgloveError> {
        let published = Published {
            advertise: protocol::advertise(specs)?,
            geometry: geometry.map(|(c, m)| (c, m.to_vec())),
            channels: specs.len(),
        };
        let mut state = self.shared.state();
        for c in &state.clients {
            let _ = c.control.send(Message::text(published.advertise.clone()));
        }
        state.published = Some(published);
        Ok(())
    }

    /// Whether any client subscribes to anything (a cheap check before copying a row).
    pub fn has_subscribers(&self) -> bool {
        self.shared.subscriptions.load(Ordering::Relaxed) > 0
    }

    /// Encodes a row's messages for the channels someone subscribes to and offers each to
    /// its subscribers' queues.
    pub fn publish_row(&self, channels: &RunChannels, row: &[f64], buffer: &mut Vec<u8>) {
        let ns = channels.time_ns(row);
        let state = self.shared.state();
        let wanted = |c: usize| {
            state
                .clients
                .iter()
                .any(|cl| cl.subscriptions.iter().any(|&(_, ch)| ch == c))
        };
        let _ = channels.encode(row, buffer, wanted, |c, bytes| {
            self.offer(&state, c, ns, bytes);
            Ok::<(), std::convert::Infallible>(())
        });
    }

    /// Offers one message of channel `c` to its subscribers.
    pub fn publish(&self, c: usize, log_time_ns: u64, bytes: &[u8]) {
        let state = self.shared.state();
        self.offer(&state, c, log_time_ns, bytes);
    }

    fn offer(&self, state: &State, c: usize, ns: u64, bytes: &[u8]) {
        for client in &state.clients {
            for &(sub, _) in client.subscriptions.iter().filter(|(_, ch)| *ch == c) {
                let frame = Message::binary(protocol::message_data(sub, ns, bytes));
                match client.data.try_send(frame) {
                    Ok(()) => self.shared.sent.fetch_add(1, Ordering::Relaxed),
                    Err(mpsc::error::TrySendError::Full(_)) => {
                        self.shared.dropped.fetch_add(1, Ordering::Relaxed)
                    }
                    Err(mpsc::error::TrySendError::Closed(_)) => 0,
                };
            }
        }
    }

    pub fn stats(&self) -> ServerStats {
        ServerStats {
            clients: self.shared.clients.load(Ordering::Relaxed),
            sent: self.shared.sent.load(Ordering::Relaxed),
            dropped: self.shared.dropped.load(Ordering::Relaxed),
        }
    }

    /// Lets the clients' queues drain for up to `grace`, closes every connection and stops.
    pub fn shutdown(mut self, grace: Duration) -> ServerStats {
        let until = Instant::now() + grace;
        while Instant::now() < until {
            let drained = self
                .shared
                .state()
                .clients
                .iter()
                .all(|c| c.data.capacity() == c.data.max_capacity());
            if drained {
                break;
            }
            std::thread::sleep(Duration::from_millis(10));
        }
        for c in &self.shared.state().clients {
            let _ = c.control.send(Message::Close(None));
        }
        if let Some(rt) = self.runtime.take() {
            // Let the close frames go out; a stalled client's task is then dropped.
            std::thread::sleep(Duration::from_millis(50));
            rt.shutdown_timeout(Duration::from_millis(200));
        }
        self.stats()
    }
}

impl Drop for Server {
    fn drop(&mut self) {
        if let Some(rt) = self.runtime.take() {
            rt.shutdown_background();
        }
    }
}

async fn accept(listener: tokio::net::TcpListener, shared: Arc<Shared>) {
    loop {
        let Ok((stream, _)) = listener.accept().await else {
            continue;
        };
        let _ = stream.set_nodelay(true);
        tokio::spawn(serve(stream, Arc::clone(&shared)));
    }
}

/// Accepts the `foxglove.websocket.v1` subprotocol when the client asks for it.
#[allow(clippy::result_large_err)] // tungstenite's callback type
fn subprotocol(request: &Request, mut response: Response) -> Result<Response, ErrorResponse> {
    let asks = request
        .headers()
        .get_all("Sec-WebSocket-Protocol")
        .iter()
        .filter_map(|v| v.to_str().ok())
        .flat_map(|v| v.split(','))
        .any(|p| p.trim() == protocol::SUBPROTOCOL);
    if asks {
        response.headers_mut().insert(
            "Sec-WebSocket-Protocol",
            HeaderValue::from_static(protocol::SUBPROTOCOL),
        );
    }
    Ok(response)
}

async fn serve(stream: tokio::net::TcpStream, shared: Arc<Shared>) {
    let Ok(ws) = tokio_tungstenite::accept_hdr_async(stream, subprotocol).await else {
        return;
    };
    let (mut sink, mut source) = ws.split();
    let (control, mut control_rx) = mpsc::unbounded_channel();
    let (data, mut data_rx) = mpsc::channel(DATA_QUEUE);
    let id = {
        let mut state = shared.state();
        let id = state.next_id;
        state.next_id += 1;
        let _ = control.send(Message::text(protocol::server_info(
            &shared.name,
            &shared.session,
        )));
        if let Some(p) = &state.published {
            let _ = control.send(Message::text(p.advertise.clone()));
        }
        state.clients.push(ClientEntry {
            id,
            control: control.clone(),
            data,
            subscriptions: Vec::new(),
        });
        id
    };
    shared.clients.fetch_add(1, Ordering::Relaxed);
    loop {
        tokio::select! {
            biased;
            m = control_rx.recv() => {
                let Some(m) = m else { break };
                let close = matches!(m, Message::Close(_));
                if sink.send(m).await.is_err() || close {
                    break;
                }
            }
            m = source.next() => match m {
                Some(Ok(Message::Text(text))) => on_request(&shared, id, &control, text.as_str()),
                Some(Ok(Message::Close(_)) | Err(_)) | None => break,
                Some(Ok(_)) => {}
            },
            m = data_rx.recv() => {
                let Some(m) = m else { break };
                // Whatever else is queued goes out in the same write: one system call per
                // batch, not per message.
                let mut batch = sink.feed(m).await.is_ok();
                let mut more = 0;
                while batch && more < BATCH {
                    match data_rx.try_recv() {
                        Ok(m) => batch = sink.feed(m).await.is_ok(),
                        Err(_) => break,
                    }
                    more += 1;
                }
                if !batch || sink.flush().await.is_err() {
                    break;
                }
            }
        }
    }
    let mut state = shared.state();
    state.clients.retain(|c| c.id != id);
    shared.recount(&state);
}

/// A client's request: subscriptions change; a subscriber of the geometry gets it at once.
fn on_request(shared: &Shared, id: u64, control: &mpsc::UnboundedSender<Message>, text: &str) {
    let mut state = shared.state();
    let geometry = state.published.as_ref().and_then(|p| p.geometry.clone());
    let channels = state.published.as_ref().map_or(0, |p| p.channels);
    let Some(client) = state.clients.iter_mut().find(|c| c.id == id) else {
        return;
    };
    match protocol::parse_client(text) {
        Ok(ClientOp::Subscribe(subs)) => {
            for (sub, channel) in subs {
                let Some(c) = usize::try_from(channel)
                    .ok()
                    .and_then(|ch| ch.checked_sub(1))
                    .filter(|&c| c < channels)
                else {
                    let _ = control.send(Message::text(protocol::warning(&format!(
                        "no channel {channel}"
                    ))));
                    continue;
                };
                client.subscriptions.retain(|&(s, _)| s != sub);
                client.subscriptions.push((sub, c));
                if let Some((_, message)) = geometry.as_ref().filter(|(g, _)| *g == c) {
                    // The geometry is sent once at time 0: a late subscriber gets it now.
                    let _ = control.send(Message::binary(protocol::message_data(sub, 0, message)));
                }
            }
        }
        Ok(ClientOp::Unsubscribe(ids)) => client.subscriptions.retain(|(s, _)| !ids.contains(s)),
        Ok(ClientOp::Unsupported) => {
            let _ = control.send(Message::text(protocol::warning(
                "cosim offers subscriptions only (no parameters, services or assets)",
            )));
        }
        Err(e) => {
            let _ = control.send(Message::text(protocol::error(&format!(
                "not a client message: {e}"
            ))));
        }
    }
    shared.recount(&state);
}

//! How frames travel between a master and a host. One trait, so that a transport over the
//! network (Zenoh, for hosts on other machines) plugs in beside the Unix socket of a child
//! process: the client ([`crate::client`]) sees round trips, a timeout and a lost peer, never
//! the medium.

use std::io::{self, Read};
use std::os::fd::AsRawFd;
use std::os::unix::net::UnixStream;
use std::time::Duration;

use crate::protocol::{MIN_BODY, frame_length};

/// Why a round trip did not bring a reply.
#[derive(Debug, thiserror::Error)]
pub enum TransportError {
    /// The peer is gone: the connection closed or broke.
    #[error("the connection to the host closed ({0})")]
    Closed(io::Error),
    /// No reply within the timeout.
    #[error("no reply within {0:?}")]
    TimedOut(Duration),
    #[error("a reply frame of {0} bytes is not a frame of this protocol")]
    Garbled(usize),
}

/// A channel of frames to one host.
pub trait Transport: Send + std::fmt::Debug {
    /// Sends `request` (one whole frame) and reads the reply's body (what follows its length)
    /// into `reply`, waiting at most the timeout for it.
    fn round_trip(&mut self, request: &[u8], reply: &mut Vec<u8>) -> Result<(), TransportError>;
}

/// Frames over a Unix stream socket (the master's end of a child's socket pair).
#[derive(Debug)]
pub struct SocketTransport {
    stream: UnixStream,
    timeout: Duration,
}

impl SocketTransport {
    pub fn new(stream: UnixStream, timeout: Duration) -> io::Result<Self> {
        stream.set_read_timeout(Some(timeout))?;
        Ok(Self { stream, timeout })
    }
}

/// Writes all of `buf` without raising SIGPIPE when the peer is gone (MSG_NOSIGNAL): a dead
/// host is an error of the call, not a signal that ends the master.
pub fn send_all(stream: &UnixStream, mut buf: &[u8]) -> io::Result<()> {
    while !buf.is_empty() {
        // SAFETY: `buf` is a live slice of its length; the descriptor is the stream's.
        let n = unsafe {
            libc::send(
                stream.as_raw_fd(),
                buf.as_ptr().cast(),
                buf.len(),
                libc::MSG_NOSIGNAL,
            )
        };
        if n < 0 {
            let e = io::Error::last_os_error();
            if e.kind() == io::ErrorKind::Interrupted {
                continue;
            }
            return Err(e);
        }
        buf = &buf[n as usize..];
    }
    Ok(())
}

/// Reads one frame's body into `body`; `Ok(false)` at a clean end of the stream before it.
pub fn read_frame(stream: &mut UnixStream, body: &mut Vec<u8>) -> io::Result<bool> {
    let mut head = [0u8; 4];
    match stream.read_exact(&mut head) {
        Ok(()) => {}
        Err(e) if e.kind() == io::ErrorKind::UnexpectedEof => return Ok(false),
        Err(e) => return Err(e),
    }
    let n = frame_length(head);
    body.resize(n, 0);
    stream.read_exact(body)?;
    Ok(true)
}

impl Transport for SocketTransport {
    fn round_trip(&mut self, request: &[u8], reply: &mut Vec<u8>) -> Result<(), TransportError> {
        send_all(&self.stream, request).map_err(TransportError::Closed)?;
        match read_frame(&mut self.stream, reply) {
            Ok(true) if reply.len() >= MIN_BODY => Ok(()),
            Ok(true) => Err(TransportError::Garbled(reply.len())),
            Ok(false) => Err(TransportError::Closed(io::ErrorKind::UnexpectedEof.into())),
            Err(e)
                if matches!(
                    e.kind(),
                    io::ErrorKind::WouldBlock | io::ErrorKind::TimedOut
                ) =>
            {
                Err(TransportError::TimedOut(self.timeout))
            }
            Err(e) => Err(TransportError::Closed(e)),
        }
    }
}

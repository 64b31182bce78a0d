//! The host process: spawned with one end of a Unix socket pair as its fd 3 and a shared page
//! (a memfd) as its fd 4, in a process group of its own (a terminal's Ctrl-C goes to the
//! master, which stops the run in order; the host must not die of it first) and with
//! `PR_SET_PDEATHSIG` (a master killed by SIGKILL takes its hosts with it: nothing is left
//! running). The page holds the FMI call the host is in ([`HostCall`]), written by the host
//! before each call with one store and read by the master only when the host died or hangs, so
//! the failure names the function without a message the dead process could not send.

use std::ffi::OsString;
use std::io;
use std::os::fd::{AsRawFd, FromRawFd, OwnedFd, RawFd};
use std::os::unix::net::UnixStream;
use std::os::unix::process::{CommandExt, ExitStatusExt};
use std::path::PathBuf;
use std::process::{Child, Command, ExitStatus};
use std::ptr::NonNull;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::{Duration, Instant};

use crate::protocol::HostCall;

/// The host's socket and call page, as it finds them.
pub const SOCKET_FD: RawFd = 3;
pub const PAGE_FD: RawFd = 4;
/// The bytes of the call page.
const PAGE_BYTES: usize = 8;

/// How to start a host: the program and its arguments (`cosim host`, or `cosim-host`).
#[derive(Debug, Clone)]
pub struct HostCommand {
    pub program: PathBuf,
    pub args: Vec<OsString>,
}

impl HostCommand {
    pub fn new(program: impl Into<PathBuf>, args: &[&str]) -> Self {
        Self {
            program: program.into(),
            args: args.iter().map(OsString::from).collect(),
        }
    }
}

/// A shared mapping of the page: the master's view and the host's.
#[derive(Debug)]
pub struct CallPage {
    word: NonNull<AtomicU64>,
}

// SAFETY: the mapping is shared memory accessed only through the atomic.
unsafe impl Send for CallPage {}
// SAFETY: as above.
unsafe impl Sync for CallPage {}

impl CallPage {
    /// Maps the page of `fd` (read and write, shared).
    pub fn map(fd: RawFd) -> io::Result<Self> {
        // SAFETY: a fresh mapping of PAGE_BYTES of a file of that size; checked for failure.
        let ptr = unsafe {
            libc::mmap(
                std::ptr::null_mut(),
                PAGE_BYTES,
                libc::PROT_READ | libc::PROT_WRITE,
                libc::MAP_SHARED,
                fd,
                0,
            )
        };
        if ptr == libc::MAP_FAILED {
            return Err(io::Error::last_os_error());
        }
        NonNull::new(ptr.cast::<AtomicU64>())
            .map(|word| Self { word })
            .ok_or_else(|| io::Error::other("mmap returned null"))
    }

    fn word(&self) -> &AtomicU64 {
        // SAFETY: the mapping lives as long as self, is page-aligned and 8 bytes long.
        unsafe { self.word.as_ref() }
    }

    pub fn set(&self, call: HostCall) {
        self.word().store(call as u64, Ordering::Release);
    }

    pub fn get(&self) -> HostCall {
        HostCall::of(self.word().load(Ordering::Acquire))
    }
}

impl Drop for CallPage {
    fn drop(&mut self) {
        // SAFETY: the mapping made in `map`, unmapped once.
        unsafe {
            libc::munmap(self.word.as_ptr().cast(), PAGE_BYTES);
        }
    }
}

/// A new memfd of one word.
fn page_file() -> io::Result<OwnedFd> {
    // SAFETY: a C string literal; the result is checked.
    let fd = unsafe { libc::memfd_create(c"cosim-host-call".as_ptr(), libc::MFD_CLOEXEC) };
    if fd < 0 {
        return Err(io::Error::last_os_error());
    }
    // SAFETY: a descriptor just created and owned by nobody else.
    let fd = unsafe { OwnedFd::from_raw_fd(fd) };
    // SAFETY: a valid descriptor.
    if unsafe { libc::ftruncate(fd.as_raw_fd(), PAGE_BYTES as libc::off_t) } != 0 {
        return Err(io::Error::last_os_error());
    }
    Ok(fd)
}

/// A copy of `fd` numbered above the ones the child is given, close-on-exec: dup2 in the
/// child then cannot overwrite one of its own sources.
fn high_copy(fd: RawFd) -> io::Result<OwnedFd> {
    // SAFETY: a valid descriptor; the result is checked.
    let copy = unsafe { libc::fcntl(fd, libc::F_DUPFD_CLOEXEC, 10) };
    if copy < 0 {
        return Err(io::Error::last_os_error());
    }
    // SAFETY: a descriptor just created.
    Ok(unsafe { OwnedFd::from_raw_fd(copy) })
}

/// How a host process ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Death {
    Signal(i32),
    Exit(i32),
    /// Still running when asked, so it was killed (SIGKILL).
    Killed,
}

impl std::fmt::Display for Death {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Signal(s) => write!(f, "died by {}", signal_name(*s)),
            Self::Exit(code) => write!(f, "exited with status {code}"),
            Self::Killed => write!(f, "stopped answering and was killed"),
        }
    }
}

/// `SIGSEGV`, `SIGABRT`, …: the signals an FMU dies of, by name.
pub fn signal_name(signal: i32) -> String {
    let name = match signal {
        libc::SIGSEGV => "SIGSEGV",
        libc::SIGABRT => "SIGABRT",
        libc::SIGBUS => "SIGBUS",
        libc::SIGFPE => "SIGFPE",
        libc::SIGILL => "SIGILL",
        libc::SIGKILL => "SIGKILL",
        libc::SIGTERM => "SIGTERM",
        libc::SIGINT => "SIGINT",
        libc::SIGPIPE => "SIGPIPE",
        libc::SIGTRAP => "SIGTRAP",
        n => return format!("signal {n}"),
    };
    name.to_string()
}

/// A running host process, with the master's view of its call page.
#[derive(Debug)]
pub struct HostProcess {
    child: Child,
    page: CallPage,
    ended: Option<ExitStatus>,
}

impl HostProcess {
    /// Starts `command` as a host; returns it and the master's end of the socket.
    pub fn spawn(command: &HostCommand) -> io::Result<(Self, UnixStream)> {
        let (ours, theirs) = UnixStream::pair()?;
        let page_fd = page_file()?;
        let page = CallPage::map(page_fd.as_raw_fd())?;
        page.set(HostCall::Idle);
        let socket = high_copy(theirs.as_raw_fd())?;
        let shared = high_copy(page_fd.as_raw_fd())?;
        drop(theirs);
        let (socket_fd, page_src) = (socket.as_raw_fd(), shared.as_raw_fd());
        let mut cmd = Command::new(&command.program);
        cmd.args(&command.args).process_group(0);
        // SAFETY: only async-signal-safe calls (dup2, prctl, getppid) between fork and exec.
        unsafe {
            cmd.pre_exec(move || {
                if libc::dup2(socket_fd, SOCKET_FD) < 0 || libc::dup2(page_src, PAGE_FD) < 0 {
                    return Err(io::Error::last_os_error());
                }
                if libc::prctl(libc::PR_SET_PDEATHSIG, libc::SIGKILL) != 0 {
                    return Err(io::Error::last_os_error());
                }
                // The master may have died before the prctl: then nobody is waiting.
                if libc::getppid() == 1 {
                    return Err(io::Error::other("the master ended before its host started"));
                }
                Ok(())
            });
        }
        let child = cmd.spawn()?;
        drop((socket, shared));
        Ok((
            Self {
                child,
                page,
                ended: None,
            },
            ours,
        ))
    }

    pub fn pid(&self) -> u32 {
        self.child.id()
    }

    /// The FMI call the host marked last.
    pub fn call(&self) -> HostCall {
        self.page.get()
    }

    /// How it ended, waiting up to `grace` for it to end by itself; killed after that.
    pub fn end(&mut self, grace: Duration) -> Death {
        let deadline = Instant::now() + grace;
        let status = loop {
            if let Some(s) = self.ended {
                break Some(s);
            }
            match self.child.try_wait() {
                Ok(Some(s)) => self.ended = Some(s),
                Ok(None) if Instant::now() < deadline => {
                    std::thread::sleep(Duration::from_millis(2));
                }
                _ => break None,
            }
        };
        match status {
            Some(s) => death(s),
            None => {
                self.kill();
                Death::Killed
            }
        }
    }

    /// Kills it (SIGKILL) and reaps it.
    pub fn kill(&mut self) {
        if self.ended.is_none() {
            let _ = self.child.kill();
            self.ended = self.child.wait().ok();
        }
    }
}

fn death(status: ExitStatus) -> Death {
    match (status.signal(), status.code()) {
        (Some(s), _) => Death::Signal(s),
        (None, Some(c)) => Death::Exit(c),
        (None, None) => Death::Killed,
    }
}

impl Drop for HostProcess {
    fn drop(&mut self) {
        self.kill();
    }
}

//! FMUs hosted out of process. A component with `host = "process"` runs in a child process
//! of its own ([`process`]), which loads the FMU with fmi-import and serves the engine's calls
//! over a Unix socket pair ([`server`], the protocol in [`protocol`] and
//! `docs/hosting-protocol.md`); the master steps it through the core's component trait like
//! any other ([`client::HostedComponent`]). A crash or a hang of the FMU then ends the host,
//! not the master: the run fails cleanly naming the component, the FMI function, how it died
//! and the time, or, with `on_fault = "restore"`, goes on from the component's last snapshot.
//!
//! The core knows nothing of this: the run layer hands the engine [`ProcessHosts`], which the
//! engine asks for every FMU whose host is not `local`. The transport is a trait
//! ([`transport::Transport`]) so that a host on another machine can plug in beside the socket.

pub mod client;
pub mod codec;
pub mod process;
pub mod protocol;
pub mod server;
pub mod transport;

pub use client::HostedComponent;
pub use process::HostCommand;
pub use server::{ServeError, serve_inherited};

use cosim_core::engine::{Component, ComponentError, ComponentHosts, HostedFmu};

/// The host names this crate serves.
pub const PROCESS: &str = "process";

/// Hosts FMUs in child processes started with one command (`cosim host`, or the `cosim-host`
/// executable).
#[derive(Debug, Clone)]
pub struct ProcessHosts {
    command: HostCommand,
}

impl ProcessHosts {
    pub fn new(command: HostCommand) -> Self {
        Self { command }
    }
}

impl ComponentHosts for ProcessHosts {
    fn host(&self, fmu: &HostedFmu<'_>) -> Result<Box<dyn Component>, ComponentError> {
        match fmu.hosting.host.as_str() {
            PROCESS => Ok(Box::new(HostedComponent::start(&self.command, fmu)?)),
            other => Err(ComponentError::Unsupported(format!(
                "host = \"{other}\" is not a host of this build: write host = \"local\" (in \
                 this process) or host = \"process\" (a child process of its own)"
            ))),
        }
    }
}

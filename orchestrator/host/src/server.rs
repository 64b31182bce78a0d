//! The host's side: reads requests from its socket, makes them calls on the FMU component the
//! in-process engine would have made ([`cosim_core::engine::fmu_component`]), and answers. It
//! marks each FMI call on the call page before making it, so that the master can name the
//! function this process died or hangs in.

use std::io;
use std::os::fd::FromRawFd;
use std::os::unix::net::UnixStream;
use std::sync::Arc;

use cosim_core::engine::{Component, ComponentError, FmuSetup, Group, fmu_component};
use fmi_import::Fmu;

use crate::process::{CallPage, PAGE_FD, SOCKET_FD};
use crate::protocol::{ErrorKind, FrameError, HostCall, Open, Reply, Request};
use crate::transport::{read_frame, send_all};

/// Why a host ended other than by the master's `Close`.
#[derive(Debug, thiserror::Error)]
pub enum ServeError {
    #[error(
        "cosim-host serves a master over fd {SOCKET_FD} and its call page on fd {PAGE_FD}, \
         which it was not given ({0}); it is started by `cosim run` for a component with \
         host = \"process\", not by hand"
    )]
    NotStarted(io::Error),
    #[error("the connection to the master broke: {0}")]
    Connection(io::Error),
}

/// Serves the master that started this process (fd 3 and 4), until it closes the instance or
/// the connection.
pub fn serve_inherited() -> Result<(), ServeError> {
    // SAFETY: F_GETFD only asks whether fd 3 is open.
    if unsafe { libc::fcntl(SOCKET_FD, libc::F_GETFD) } < 0 {
        return Err(ServeError::NotStarted(io::Error::last_os_error()));
    }
    let page = CallPage::map(PAGE_FD).map_err(ServeError::NotStarted)?;
    // SAFETY: fd 3 is open (checked above) and was given to this process for this alone.
    let stream = unsafe { UnixStream::from_raw_fd(SOCKET_FD) };
    serve(stream, &page)
}

/// The component served and the buffers of the step's outputs.
struct Served {
    component: Box<dyn Component>,
    feedthrough: Vec<f64>,
    delayed: Vec<f64>,
    // Dropped after the component: the library outlives the instance.
    _fmu: Arc<Fmu>,
}

fn serve(mut stream: UnixStream, page: &CallPage) -> Result<(), ServeError> {
    let mut body = Vec::new();
    let mut out = Vec::new();
    let mut served: Option<Served> = None;
    loop {
        if !read_frame(&mut stream, &mut body).map_err(ServeError::Connection)? {
            return Ok(());
        }
        let (reply, close) = match Request::decode(&body) {
            Ok(Request::Close) => {
                page.set(HostCall::Free);
                served = None;
                (Reply::Done, true)
            }
            Ok(Request::Open(open)) => match open_component(&open, page) {
                Ok((s, reply)) => {
                    served = Some(s);
                    (reply, false)
                }
                Err(reply) => (reply, false),
            },
            Ok(req) => match served.as_mut() {
                Some(s) => (answer(s, req, page), false),
                None => (
                    failed(ErrorKind::Protocol, "a request before Open".to_string()),
                    false,
                ),
            },
            Err(e @ FrameError::Version { .. }) => {
                (failed(ErrorKind::Version, e.to_string()), false)
            }
            Err(e) => (failed(ErrorKind::Protocol, e.to_string()), false),
        };
        page.set(HostCall::Idle);
        reply.encode(&mut out);
        send_all(&stream, &out).map_err(ServeError::Connection)?;
        if close {
            drop(served);
            return Ok(());
        }
    }
}

fn failed(kind: ErrorKind, message: String) -> Reply {
    Reply::Failed { kind, message }
}

fn open_component(open: &Open, page: &CallPage) -> Result<(Served, Reply), Reply> {
    page.set(HostCall::Load);
    let fmu = Fmu::load(&open.fmu)
        .map(Arc::new)
        .map_err(|e| failed(ErrorKind::Setup, e.to_string()))?;
    let setup = FmuSetup {
        instance: &open.instance,
        start: open.start,
        stop: open.stop,
        debug_logging: open.debug_logging,
        parameters: &open.parameters,
        inputs: &open.inputs,
        outputs: &open.outputs,
    };
    let component = fmu_component(Arc::clone(&fmu), &setup)
        .map_err(|e| failed(ErrorKind::Setup, e.to_string()))?;
    let md = fmu.model_description();
    let reply = Reply::Opened {
        library: format!("{}.so", md.model_identifier),
        can_serialize: md.can_get_and_set_state && md.can_serialize_state,
    };
    let n = |ft: bool| open.outputs.iter().filter(|(_, f)| *f == ft).count();
    let served = Served {
        component,
        feedthrough: vec![0.0; n(true)],
        delayed: vec![0.0; n(false)],
        _fmu: fmu,
    };
    Ok((served, reply))
}

/// The reply to one call on the component.
fn answer(s: &mut Served, req: Request<'_>, page: &CallPage) -> Reply {
    match call(s, req, page) {
        Ok(reply) => reply,
        Err(e) => {
            let kind = match &e {
                ComponentError::Fmi(_) => ErrorKind::Fmi,
                ComponentError::UnknownVariable(_) => ErrorKind::UnknownVariable,
                _ => ErrorKind::Unsupported,
            };
            failed(kind, e.to_string())
        }
    }
}

fn call(s: &mut Served, req: Request<'_>, page: &CallPage) -> Result<Reply, ComponentError> {
    let c = &mut s.component;
    Ok(match req {
        Request::SetInputs(v) => {
            page.set(HostCall::SetInputs);
            c.set_inputs(&v)?;
            Reply::Done
        }
        Request::Step {
            t,
            h,
            inputs,
            snapshot,
        } => {
            let snapshot = if snapshot {
                page.set(HostCall::SaveState);
                match c.save_state(true)? {
                    cosim_core::engine::ComponentState::Fmu(fmi_import::SavedState::Bytes(b)) => {
                        Some(b)
                    }
                    _ => {
                        return Err(ComponentError::Unsupported(
                            "the FMU did not serialize its state (canSerializeFMUstate)".into(),
                        ));
                    }
                }
            } else {
                None
            };
            if let Some(v) = inputs {
                page.set(HostCall::SetInputs);
                c.set_inputs(&v)?;
            }
            page.set(HostCall::DoStep);
            let status = c.do_step(t, h)?;
            page.set(HostCall::GetOutputs);
            c.get_outputs(Group::Feedthrough, &mut s.feedthrough)?;
            c.get_outputs(Group::Delayed, &mut s.delayed)?;
            Reply::Stepped {
                status,
                feedthrough: s.feedthrough.clone(),
                delayed: s.delayed.clone(),
                snapshot,
            }
        }
        Request::GetOutputs(group) => {
            page.set(HostCall::GetOutputs);
            let buf = match group {
                Group::Feedthrough => &mut s.feedthrough,
                Group::Delayed => &mut s.delayed,
            };
            c.get_outputs(group, buf)?;
            Reply::Values(buf.clone())
        }
        Request::ExitInitializationMode => {
            page.set(HostCall::ExitInitializationMode);
            c.exit_initialization_mode()?;
            Reply::Done
        }
        Request::Terminate => {
            page.set(HostCall::Terminate);
            c.terminate()?;
            Reply::Done
        }
        Request::GetVariable(name) => {
            page.set(HostCall::GetVariable);
            Reply::Value(c.get_variable(&name)?)
        }
        Request::SetVariable(name, v) => {
            page.set(HostCall::SetVariable);
            c.set_variable(&name, v)?;
            Reply::Done
        }
        Request::SaveState { serialize } => {
            page.set(HostCall::SaveState);
            Reply::State(c.save_state(serialize)?)
        }
        Request::RestoreState(state) => {
            page.set(HostCall::RestoreState);
            c.restore_state(&state)?;
            Reply::Done
        }
        Request::Open(_) | Request::Close => Reply::Failed {
            kind: ErrorKind::Protocol,
            message: "Open and Close are handled before the component".into(),
        },
    })
}

//! The master's side of one hosted FMU: a [`Component`] whose calls are round trips to its
//! host process.
//!
//! **One round trip per step.** `set_inputs` only keeps the values; `do_step` sends them with
//! the step ([`Request::Step`]) and the reply brings both groups of outputs, which the
//! following `get_outputs` read without asking. Any other call first sends inputs still
//! pending and makes the kept outputs stale, so every value is the one the in-process
//! component would give.
//!
//! **Faults.** A host that dies (a signal, an exit) or does not answer within `call_timeout`
//! (killed then) is lost: the call fails with [`ComponentError::Lost`], naming the component,
//! the library, how it died, the FMI function it was in (from the call page) and the time; the
//! engine ends the run there and `run.json` says `fmu-crashed` or `fmu-hung`.
//!
//! **Recovery** (`on_fault = "restore"`). The component, not the system, is restored, and
//! exactly: every `snapshot_every` seconds of simulated time the step's request asks the host
//! to serialize the FMU's state first (`fmi2SerializeFMUstate`, in the same round trip), and
//! from then on every request that changes the FMU's state (inputs, steps, set variables) is
//! kept as the frame that was sent. When the host is lost, a new one is started, the FMU
//! instantiated with the same parameters, the snapshot deserialized into it, and the kept
//! frames sent again in order: a deterministic FMU is then where the lost one was before the
//! failed call, which is retried once. The other components never see it: they get the same
//! outputs at the same steps, so the rows are those of an undisturbed run. Restoring the whole
//! system instead would re-run every other component's steps too, for nothing, and would need
//! every component to save its state. An FMU whose state cannot be serialized cannot be
//! restored this way; `on_fault = "restore"` refuses it before the run.

use std::borrow::Cow;
use std::time::Duration;

use cosim_core::engine::{
    Component, ComponentError, ComponentState, Fault, Group, HostedFmu, StepStatus,
};
use cosim_core::system::model::OnFault;
use fmi_import::FmiError;

use crate::process::{HostCommand, HostProcess};
use crate::protocol::{ErrorKind, Open, Reply, Request};
use crate::transport::{SocketTransport, Transport, TransportError};

/// How long a host that is asked to close (or that died) may take to end before it is killed.
const END_GRACE: Duration = Duration::from_secs(2);

/// A host process and the channel to it.
#[derive(Debug)]
struct Link {
    process: HostProcess,
    transport: Box<dyn Transport>,
}

/// What the messages say about the component.
#[derive(Debug, Clone)]
struct Names {
    component: String,
    fmu: String,
    library: String,
}

/// A lost host: the fault and the sentence about it.
#[derive(Debug, Clone)]
struct Loss {
    fault: Fault,
    message: String,
}

/// `1.00`: two decimals where they say it all, else every digit.
fn time(t: f64) -> String {
    let two = format!("{t:.2}");
    if two.parse::<f64>().ok() == Some(t) {
        two
    } else {
        t.to_string()
    }
}

impl Link {
    fn start(command: &HostCommand, timeout: Duration) -> Result<Self, std::io::Error> {
        let (process, stream) = HostProcess::spawn(command)?;
        let transport = Box::new(SocketTransport::new(stream, timeout)?);
        Ok(Self { process, transport })
    }

    /// One round trip; a failed one is the host lost, with how and where.
    fn round_trip(
        &mut self,
        frame: &[u8],
        reply: &mut Vec<u8>,
        names: &Names,
        t: f64,
    ) -> Result<(), Loss> {
        let error = match self.transport.round_trip(frame, reply) {
            Ok(()) => return Ok(()),
            Err(e) => e,
        };
        let call = self.process.call().fmi2_name();
        let pid = self.process.pid();
        let lib = &names.library;
        Err(match error {
            TransportError::TimedOut(timeout) => {
                self.process.kill();
                Loss {
                    fault: Fault::Hung,
                    message: format!(
                        "{lib} hangs: {call} at t = {} s has not returned within the call \
                         timeout of {} s, so its host process {pid} was killed; fix: the FMU, \
                         or a longer call_timeout if it is merely slow",
                        time(t),
                        timeout.as_secs_f64()
                    ),
                }
            }
            TransportError::Closed(_) | TransportError::Garbled(_) => {
                let death = self.process.end(END_GRACE);
                Loss {
                    fault: Fault::Crashed,
                    message: format!(
                        "{lib} {death} in {call} at t = {} s (host process {pid})",
                        time(t)
                    ),
                }
            }
        })
    }
}

/// What `on_fault = "restore"` keeps.
#[derive(Debug)]
struct Recovery {
    every: f64,
    /// The communication point from which the next step takes a snapshot.
    next: f64,
    /// The last snapshot: its time and the FMU's serialized state.
    snapshot: Option<(f64, Vec<u8>)>,
    /// The state-changing frames sent since the snapshot (since `Open` before the first).
    log: Vec<Vec<u8>>,
    count: u32,
}

/// An FMU in a host process, as the engine steps it.
#[derive(Debug)]
pub struct HostedComponent {
    names: Names,
    command: HostCommand,
    open: Open,
    timeout: Duration,
    link: Option<Link>,
    /// Set once the host is lost for good: every later call fails with it.
    lost: Option<Loss>,
    request: Vec<u8>,
    reply: Vec<u8>,
    inputs: Vec<f64>,
    pending: bool,
    feedthrough: Vec<f64>,
    delayed: Vec<f64>,
    /// Whether the outputs above are the FMU's current ones (after a step, before any call).
    fresh: bool,
    /// The communication point the FMU is at, for messages.
    now: f64,
    recovery: Option<Recovery>,
}

fn unsupported(message: String) -> ComponentError {
    ComponentError::Unsupported(message)
}

impl HostedComponent {
    /// Starts a host with `command` and makes the component there: loaded, instantiated, in
    /// initialization mode with its parameters set.
    pub fn start(command: &HostCommand, fmu: &HostedFmu<'_>) -> Result<Self, ComponentError> {
        let s = &fmu.setup;
        let md = fmu.fmu.model_description();
        let file = fmu.fmu.path();
        if fmu.hosting.on_fault == OnFault::Restore
            && !(md.can_get_and_set_state && md.can_serialize_state)
        {
            return Err(unsupported(format!(
                "on_fault = \"restore\" needs an FMU that can serialize its state \
                 (canGetAndSetFMUstate and canSerializeFMUstate), and '{}' cannot: set \
                 on_fault = \"fail\"",
                file.display()
            )));
        }
        let timeout = Duration::try_from_secs_f64(fmu.hosting.call_timeout).map_err(|_| {
            unsupported(format!(
                "call_timeout = {}: a positive number of seconds",
                fmu.hosting.call_timeout
            ))
        })?;
        let names = Names {
            component: s.instance.to_string(),
            fmu: file.file_name().map_or_else(
                || file.display().to_string(),
                |f| f.to_string_lossy().into(),
            ),
            library: format!("{}.so", md.model_identifier),
        };
        let open = Open {
            fmu: file.to_string_lossy().into_owned(),
            instance: s.instance.to_string(),
            start: s.start,
            stop: s.stop,
            debug_logging: s.debug_logging,
            parameters: s.parameters.to_vec(),
            inputs: s.inputs.to_vec(),
            outputs: s.outputs.to_vec(),
        };
        let n = |ft: bool| s.outputs.iter().filter(|(_, f)| *f == ft).count();
        let mut me = Self {
            command: command.clone(),
            timeout,
            link: None,
            lost: None,
            request: Vec::new(),
            reply: Vec::new(),
            inputs: vec![0.0; s.inputs.len()],
            pending: false,
            feedthrough: vec![0.0; n(true)],
            delayed: vec![0.0; n(false)],
            fresh: false,
            now: s.start,
            recovery: (fmu.hosting.on_fault == OnFault::Restore).then(|| Recovery {
                every: fmu.hosting.snapshot_every,
                next: s.start,
                snapshot: None,
                log: Vec::new(),
                count: 0,
            }),
            names,
            open,
        };
        me.link = Some(me.connect().map_err(|l| me.lose(l))?);
        Ok(me)
    }

    /// A new host with the FMU opened in it.
    fn connect(&mut self) -> Result<Link, Loss> {
        let mut link = Link::start(&self.command, self.timeout).map_err(|e| Loss {
            fault: Fault::Crashed,
            message: format!(
                "its host process could not be started ({}: {e})",
                self.command.program.display()
            ),
        })?;
        let mut frame = Vec::new();
        Request::Open(Cow::Borrowed(&self.open)).encode(&mut frame);
        link.round_trip(&frame, &mut self.reply, &self.names, self.now)?;
        match Reply::decode(&self.reply) {
            Ok(Reply::Opened { library, .. }) => {
                self.names.library = library;
                Ok(link)
            }
            Ok(Reply::Failed { message, .. }) => Err(Loss {
                fault: Fault::Crashed,
                message: format!("its host could not open the FMU: {message}"),
            }),
            other => Err(Loss {
                fault: Fault::Crashed,
                message: format!("its host answered Open with {other:?}"),
            }),
        }
    }

    /// The error of a lost host, kept for every later call.
    fn lose(&mut self, loss: Loss) -> ComponentError {
        self.link = None;
        let message = format!(
            "component '{}' ({}, hosted in a process): {}",
            self.names.component, self.names.fmu, loss.message
        );
        self.lost = Some(Loss {
            fault: loss.fault,
            message: message.clone(),
        });
        ComponentError::Lost {
            fault: loss.fault,
            message,
        }
    }

    /// Sends the request in `self.request`, recovering once where asked; the reply's message.
    fn exchange(&mut self) -> Result<Reply, ComponentError> {
        if let Some(l) = &self.lost {
            return Err(ComponentError::Lost {
                fault: l.fault,
                message: l.message.clone(),
            });
        }
        let Some(link) = self.link.as_mut() else {
            return Err(unsupported("the component's host is closed".into()));
        };
        let result = link.round_trip(&self.request, &mut self.reply, &self.names, self.now);
        let result = match result {
            Err(loss) if self.recovery.is_some() => self.recover(&loss).and_then(|()| {
                let link = self.link.as_mut().ok_or_else(|| loss.clone())?;
                link.round_trip(&self.request, &mut self.reply, &self.names, self.now)
                    .map_err(|again| Loss {
                        fault: again.fault,
                        message: format!(
                            "{}; restored from its snapshot after {}, it failed again when \
                             the call was retried",
                            again.message, loss.message
                        ),
                    })
            }),
            r => r,
        };
        if let Err(loss) = result {
            return Err(self.lose(loss));
        }
        let reply = Reply::decode(&self.reply)
            .map_err(|e| unsupported(format!("its host's reply did not decode: {e}")))?;
        if let Reply::Failed { kind, message } = reply {
            return Err(match kind {
                ErrorKind::Fmi => ComponentError::Fmi(FmiError::Usage(message)),
                ErrorKind::UnknownVariable => ComponentError::UnknownVariable(message),
                _ => ComponentError::Unsupported(message),
            });
        }
        Ok(reply)
    }

    /// A new host in the state the lost one was in before the failed call.
    fn recover(&mut self, loss: &Loss) -> Result<(), Loss> {
        if let Some(mut old) = self.link.take() {
            old.process.kill();
        }
        let failed = |what: String| Loss {
            fault: loss.fault,
            message: format!("{}; the restore failed: {what}", loss.message),
        };
        let mut link = self.connect().map_err(|l| failed(l.message))?;
        let Some(rec) = self.recovery.as_mut() else {
            return Err(failed("no recovery was asked for".into()));
        };
        let mut frames: Vec<Cow<'_, [u8]>> = Vec::new();
        if let Some((_, state)) = &rec.snapshot {
            let state = ComponentState::Fmu(fmi_import::SavedState::Bytes(state.clone()));
            for req in [
                Request::ExitInitializationMode,
                Request::RestoreState(Cow::Owned(state)),
            ] {
                let mut f = Vec::new();
                req.encode(&mut f);
                frames.push(Cow::Owned(f));
            }
        }
        frames.extend(rec.log.iter().map(|f| Cow::Borrowed(f.as_slice())));
        let mut reply = Vec::new();
        for f in &frames {
            link.round_trip(f, &mut reply, &self.names, self.now)
                .map_err(|l| failed(l.message))?;
            if let Ok(Reply::Failed { message, .. }) = Reply::decode(&reply) {
                return Err(failed(message));
            }
        }
        rec.count += 1;
        let from = rec.snapshot.as_ref().map_or_else(
            || "its start".to_string(),
            |(t, _)| format!("t = {} s", time(*t)),
        );
        eprintln!(
            "cosim: component '{}': {}; restarted its host (process {}), restored its snapshot \
             of {from} and replayed {} calls: recovery {}",
            self.names.component,
            loss.message,
            link.process.pid(),
            rec.log.len(),
            rec.count
        );
        self.link = Some(link);
        Ok(())
    }

    /// Encodes `req`, sends it and keeps its frame for a replay when it changes the state.
    fn call(&mut self, req: &Request<'_>) -> Result<Reply, ComponentError> {
        if !matches!(req, Request::Step { .. } | Request::SetInputs(_)) {
            self.flush()?;
        }
        self.fresh = false;
        req.encode(&mut self.request);
        let reply = self.exchange()?;
        if let Some(rec) = self.recovery.as_mut()
            && req.changes_state()
        {
            if let Reply::Stepped {
                snapshot: Some(state),
                ..
            } = &reply
            {
                rec.snapshot = Some((self.now, state.clone()));
                rec.next = self.now + rec.every;
                rec.log.clear();
            }
            rec.log.push(self.request.clone());
        }
        Ok(reply)
    }

    /// Sends inputs set and not yet sent with a step.
    fn flush(&mut self) -> Result<(), ComponentError> {
        if self.pending {
            self.pending = false;
            let inputs = std::mem::take(&mut self.inputs);
            let result = self.call(&Request::SetInputs(Cow::Borrowed(&inputs)));
            self.inputs = inputs;
            result?;
        }
        Ok(())
    }

    fn done(reply: Reply) -> Result<(), ComponentError> {
        match reply {
            Reply::Done => Ok(()),
            other => Err(unexpected(&other)),
        }
    }

    /// How often its host was restored after a fault.
    pub fn recoveries(&self) -> u32 {
        self.recovery.as_ref().map_or(0, |r| r.count)
    }
}

fn unexpected(reply: &Reply) -> ComponentError {
    unsupported(format!("its host answered with an unexpected {reply:?}"))
}

impl Component for HostedComponent {
    fn set_inputs(&mut self, values: &[f64]) -> Result<(), ComponentError> {
        self.inputs.copy_from_slice(values);
        self.pending = true;
        self.fresh = false;
        Ok(())
    }

    fn get_outputs(&mut self, group: Group, out: &mut [f64]) -> Result<(), ComponentError> {
        if !self.fresh || self.pending {
            let values = match self.call(&Request::GetOutputs(group))? {
                Reply::Values(v) => v,
                other => return Err(unexpected(&other)),
            };
            out.copy_from_slice(&values);
            return Ok(());
        }
        let kept = match group {
            Group::Feedthrough => &self.feedthrough,
            Group::Delayed => &self.delayed,
        };
        out.copy_from_slice(kept);
        Ok(())
    }

    fn exit_initialization_mode(&mut self) -> Result<(), ComponentError> {
        let reply = self.call(&Request::ExitInitializationMode)?;
        Self::done(reply)
    }

    fn do_step(&mut self, t: f64, h: f64) -> Result<StepStatus, ComponentError> {
        self.now = t;
        let snapshot = self
            .recovery
            .as_ref()
            .is_some_and(|r| t + h / 2.0 >= r.next);
        let pending = std::mem::take(&mut self.pending);
        let inputs = std::mem::take(&mut self.inputs);
        let reply = self.call(&Request::Step {
            t,
            h,
            inputs: pending.then_some(Cow::Borrowed(&inputs)),
            snapshot,
        });
        self.inputs = inputs;
        match reply? {
            Reply::Stepped {
                status,
                feedthrough,
                delayed,
                ..
            } => {
                self.feedthrough = feedthrough;
                self.delayed = delayed;
                self.fresh = true;
                self.now = t + h;
                Ok(status)
            }
            other => Err(unexpected(&other)),
        }
    }

    fn terminate(&mut self) -> Result<(), ComponentError> {
        let reply = self.call(&Request::Terminate)?;
        Self::done(reply)
    }

    fn get_variable(&mut self, name: &str) -> Result<f64, ComponentError> {
        match self.call(&Request::GetVariable(Cow::Borrowed(name)))? {
            Reply::Value(v) => Ok(v),
            other => Err(unexpected(&other)),
        }
    }

    fn set_variable(&mut self, name: &str, value: f64) -> Result<(), ComponentError> {
        let reply = self.call(&Request::SetVariable(Cow::Borrowed(name), value))?;
        Self::done(reply)
    }

    fn save_state(&mut self, serialize: bool) -> Result<ComponentState, ComponentError> {
        match self.call(&Request::SaveState { serialize })? {
            Reply::State(s) => Ok(s),
            other => Err(unexpected(&other)),
        }
    }

    fn restore_state(&mut self, state: &ComponentState) -> Result<(), ComponentError> {
        let reply = self.call(&Request::RestoreState(Cow::Borrowed(state)))?;
        Self::done(reply)
    }

    fn recoveries(&self) -> u32 {
        HostedComponent::recoveries(self)
    }
}

impl Drop for HostedComponent {
    /// Frees the instance in its host (fmi2FreeInstance), then waits for the host to end, and
    /// kills it if it does not: no host outlives its component.
    fn drop(&mut self) {
        if let Some(mut link) = self.link.take() {
            let mut frame = Vec::new();
            Request::Close.encode(&mut frame);
            let _ = link.transport.round_trip(&frame, &mut self.reply);
            link.process.end(END_GRACE);
        }
    }
}

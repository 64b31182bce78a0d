//! The messages between a master and a host (`docs/hosting-protocol.md`): one request, one
//! reply, each in one frame. A frame is `u32` length (of what follows), `u16` protocol version,
//! `u8` message tag, then the message's fields ([`crate::codec`]). A host answers a request of
//! another version with [`ErrorKind::Version`] and nothing else.
//!
//! The requests are the calls the engine makes on a component ([`cosim_core::engine::Component`])
//! plus the instance's life ([`Request::Open`], [`Request::Close`]). One communication step is
//! one round trip: [`Request::Step`] carries the step's inputs and answers with both groups of
//! outputs, which the master then reads without asking again.

use std::borrow::Cow;

use cosim_core::engine::{ComponentState, Group, StepStatus};
use cosim_core::system::model::ParameterValue;
use fmi_import::SavedState;
use fmi_import::Termination;

use crate::codec::{CodecError, Reader, Writer};

/// The protocol's version: a frame of another is refused.
pub const VERSION: u16 = 1;

/// Bytes of the frame header after the length: version and tag.
const HEADER: usize = 4 + 2 + 1;

/// How to make the hosted component: the FMU and [`cosim_core::engine::FmuSetup`]'s fields.
#[derive(Debug, Clone, PartialEq)]
pub struct Open {
    /// The `.fmu` file, as the master names it (the host unpacks it itself).
    pub fmu: String,
    pub instance: String,
    pub start: f64,
    pub stop: f64,
    pub debug_logging: bool,
    pub parameters: Vec<(String, ParameterValue)>,
    pub inputs: Vec<String>,
    pub outputs: Vec<(String, bool)>,
}

/// A request from the master.
#[derive(Debug, Clone, PartialEq)]
pub enum Request<'a> {
    Open(Cow<'a, Open>),
    SetInputs(Cow<'a, [f64]>),
    /// Sets `inputs` (when given), steps from `t` by `h` and reads every output; with
    /// `snapshot`, first saves the state serialized (for `on_fault = "restore"`).
    Step {
        t: f64,
        h: f64,
        inputs: Option<Cow<'a, [f64]>>,
        snapshot: bool,
    },
    GetOutputs(Group),
    ExitInitializationMode,
    Terminate,
    GetVariable(Cow<'a, str>),
    SetVariable(Cow<'a, str>, f64),
    SaveState {
        serialize: bool,
    },
    RestoreState(Cow<'a, ComponentState>),
    /// Frees the instance (fmi2FreeInstance); the host then ends.
    Close,
}

/// What a request failed with, by kind, with the host's message.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ErrorKind {
    /// An FMI call failed (the message is fmi-import's).
    Fmi = 1,
    /// A request the component cannot serve.
    Unsupported = 2,
    /// A variable the FMU does not have.
    UnknownVariable = 3,
    /// The FMU could not be loaded or instantiated, or a parameter not set.
    Setup = 4,
    /// A request out of order (before `Open`) or a frame that did not decode.
    Protocol = 5,
    /// A frame of another protocol version.
    Version = 6,
}

/// A reply of the host.
#[derive(Debug, Clone, PartialEq)]
pub enum Reply {
    Done,
    /// The component is ready: the FMU's binary, for messages, and whether its state can be
    /// serialized (what `on_fault = "restore"` needs).
    Opened {
        library: String,
        can_serialize: bool,
    },
    Stepped {
        status: StepStatus,
        feedthrough: Vec<f64>,
        delayed: Vec<f64>,
        snapshot: Option<Vec<u8>>,
    },
    Values(Vec<f64>),
    Value(f64),
    State(ComponentState),
    Failed {
        kind: ErrorKind,
        message: String,
    },
}

/// Why a frame is not a message of this protocol.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum FrameError {
    #[error("a frame of protocol version {theirs}, this side speaks version {VERSION}")]
    Version { theirs: u16 },
    #[error(transparent)]
    Codec(#[from] CodecError),
}

/// Starts a frame in `buf` (cleared): a length to patch, the version and the tag.
fn begin(buf: &mut Vec<u8>, tag: u8) -> Writer<'_> {
    buf.clear();
    let mut w = Writer(buf);
    w.u32(0);
    w.u16(VERSION);
    w.u8(tag);
    w
}

/// Writes the frame's length into its first four bytes.
fn finish(buf: &mut [u8]) {
    let n = u32::try_from(buf.len() - 4).unwrap_or(u32::MAX);
    buf[..4].copy_from_slice(&n.to_le_bytes());
}

/// The tag and a reader of the fields, after the length (which the transport has read).
fn open_frame(body: &[u8]) -> Result<(u8, Reader<'_>), FrameError> {
    let mut r = Reader::new(body);
    let version = r.u16()?;
    if version != VERSION {
        return Err(FrameError::Version { theirs: version });
    }
    Ok((r.u8()?, r))
}

/// The length a frame's first four bytes give: how many bytes follow.
pub fn frame_length(head: [u8; 4]) -> usize {
    u32::from_le_bytes(head) as usize
}

/// At least a header follows the length of every frame.
pub const MIN_BODY: usize = HEADER - 4;

fn group_code(g: Group) -> u8 {
    match g {
        Group::Feedthrough => 0,
        Group::Delayed => 1,
    }
}

fn group_of(r: &mut Reader<'_>) -> Result<Group, CodecError> {
    match r.u8()? {
        0 => Ok(Group::Feedthrough),
        1 => Ok(Group::Delayed),
        tag => Err(CodecError::Tag { what: "group", tag }),
    }
}

fn put_parameter(w: &mut Writer<'_>, v: ParameterValue) {
    match v {
        ParameterValue::Bool(b) => {
            w.u8(0);
            w.bool(b);
        }
        ParameterValue::Integer(i) => {
            w.u8(1);
            w.i64(i);
        }
        ParameterValue::Real(x) => {
            w.u8(2);
            w.f64(x);
        }
    }
}

fn parameter(r: &mut Reader<'_>) -> Result<ParameterValue, CodecError> {
    Ok(match r.u8()? {
        0 => ParameterValue::Bool(r.bool()?),
        1 => ParameterValue::Integer(r.i64()?),
        2 => ParameterValue::Real(r.f64()?),
        tag => {
            return Err(CodecError::Tag {
                what: "parameter",
                tag,
            });
        }
    })
}

fn put_state(w: &mut Writer<'_>, s: &ComponentState) {
    match s {
        ComponentState::Fmu(SavedState::Bytes(b)) => {
            w.u8(0);
            w.bytes(b);
        }
        ComponentState::Fmu(SavedState::Handle { instance, slot }) => {
            w.u8(1);
            w.u64(*instance);
            w.u64(*slot as u64);
        }
        ComponentState::Plant(x) => {
            w.u8(2);
            w.f64s(x);
        }
    }
}

fn state(r: &mut Reader<'_>) -> Result<ComponentState, CodecError> {
    Ok(match r.u8()? {
        0 => ComponentState::Fmu(SavedState::Bytes(r.bytes()?.to_vec())),
        1 => ComponentState::Fmu(SavedState::Handle {
            instance: r.u64()?,
            slot: usize::try_from(r.u64()?).unwrap_or(usize::MAX),
        }),
        2 => ComponentState::Plant(r.f64s()?),
        tag => return Err(CodecError::Tag { what: "state", tag }),
    })
}

impl Request<'_> {
    /// Encodes the request as one frame into `buf`.
    pub fn encode(&self, buf: &mut Vec<u8>) {
        let tag = self.tag();
        let mut w = begin(buf, tag);
        match self {
            Self::Open(o) => {
                w.str(&o.fmu);
                w.str(&o.instance);
                w.f64(o.start);
                w.f64(o.stop);
                w.bool(o.debug_logging);
                w.length(o.parameters.len());
                for (name, v) in &o.parameters {
                    w.str(name);
                    put_parameter(&mut w, *v);
                }
                w.length(o.inputs.len());
                for name in &o.inputs {
                    w.str(name);
                }
                w.length(o.outputs.len());
                for (name, ft) in &o.outputs {
                    w.str(name);
                    w.bool(*ft);
                }
            }
            Self::SetInputs(v) => w.f64s(v),
            Self::Step {
                t,
                h,
                inputs,
                snapshot,
            } => {
                w.f64(*t);
                w.f64(*h);
                w.bool(*snapshot);
                match inputs {
                    Some(v) => {
                        w.u8(1);
                        w.f64s(v);
                    }
                    None => w.u8(0),
                }
            }
            Self::GetOutputs(g) => w.u8(group_code(*g)),
            Self::ExitInitializationMode | Self::Terminate | Self::Close => {}
            Self::GetVariable(name) => w.str(name),
            Self::SetVariable(name, v) => {
                w.str(name);
                w.f64(*v);
            }
            Self::SaveState { serialize } => w.bool(*serialize),
            Self::RestoreState(s) => put_state(&mut w, s),
        }
        finish(buf);
    }

    fn tag(&self) -> u8 {
        match self {
            Self::Open(_) => 1,
            Self::SetInputs(_) => 2,
            Self::Step { .. } => 3,
            Self::GetOutputs(_) => 4,
            Self::ExitInitializationMode => 5,
            Self::Terminate => 6,
            Self::GetVariable(_) => 7,
            Self::SetVariable(..) => 8,
            Self::SaveState { .. } => 9,
            Self::RestoreState(_) => 10,
            Self::Close => 11,
        }
    }

    /// Whether the request changes the component's state: what a restore replays.
    pub fn changes_state(&self) -> bool {
        !matches!(
            self,
            Self::GetOutputs(_) | Self::GetVariable(_) | Self::SaveState { .. } | Self::Close
        )
    }
}

impl Request<'static> {
    /// Decodes a frame's body (what follows its length).
    pub fn decode(body: &[u8]) -> Result<Self, FrameError> {
        let (tag, mut r) = open_frame(body)?;
        let req = match tag {
            1 => {
                let fmu = r.string()?;
                let instance = r.string()?;
                let (start, stop, debug_logging) = (r.f64()?, r.f64()?, r.bool()?);
                let n = r.length()?;
                let mut parameters = Vec::new();
                for _ in 0..n {
                    parameters.push((r.string()?, parameter(&mut r)?));
                }
                let n = r.length()?;
                let mut inputs = Vec::new();
                for _ in 0..n {
                    inputs.push(r.string()?);
                }
                let n = r.length()?;
                let mut outputs = Vec::new();
                for _ in 0..n {
                    outputs.push((r.string()?, r.bool()?));
                }
                Self::Open(Cow::Owned(Open {
                    fmu,
                    instance,
                    start,
                    stop,
                    debug_logging,
                    parameters,
                    inputs,
                    outputs,
                }))
            }
            2 => Self::SetInputs(Cow::Owned(r.f64s()?)),
            3 => {
                let (t, h, snapshot) = (r.f64()?, r.f64()?, r.bool()?);
                let inputs = match r.u8()? {
                    0 => None,
                    _ => Some(Cow::Owned(r.f64s()?)),
                };
                Self::Step {
                    t,
                    h,
                    inputs,
                    snapshot,
                }
            }
            4 => Self::GetOutputs(group_of(&mut r)?),
            5 => Self::ExitInitializationMode,
            6 => Self::Terminate,
            7 => Self::GetVariable(Cow::Owned(r.string()?)),
            8 => Self::SetVariable(Cow::Owned(r.string()?), r.f64()?),
            9 => Self::SaveState {
                serialize: r.bool()?,
            },
            10 => Self::RestoreState(Cow::Owned(state(&mut r)?)),
            11 => Self::Close,
            tag => {
                return Err(CodecError::Tag {
                    what: "request",
                    tag,
                }
                .into());
            }
        };
        r.end()?;
        Ok(req)
    }
}

impl ErrorKind {
    const ALL: [Self; 6] = [
        Self::Fmi,
        Self::Unsupported,
        Self::UnknownVariable,
        Self::Setup,
        Self::Protocol,
        Self::Version,
    ];

    fn of(code: u8) -> Result<Self, CodecError> {
        Self::ALL
            .into_iter()
            .find(|k| *k as u8 == code)
            .ok_or(CodecError::Tag {
                what: "error",
                tag: code,
            })
    }
}

impl Reply {
    /// Encodes the reply as one frame into `buf`.
    pub fn encode(&self, buf: &mut Vec<u8>) {
        let tag = match self {
            Self::Done => 1,
            Self::Opened { .. } => 2,
            Self::Stepped { .. } => 3,
            Self::Values(_) => 4,
            Self::Value(_) => 5,
            Self::State(_) => 6,
            Self::Failed { .. } => 7,
        };
        let mut w = begin(buf, tag);
        match self {
            Self::Done => {}
            Self::Opened {
                library,
                can_serialize,
            } => {
                w.str(library);
                w.bool(*can_serialize);
            }
            Self::Stepped {
                status,
                feedthrough,
                delayed,
                snapshot,
            } => {
                match status {
                    StepStatus::Completed => w.u8(0),
                    StepStatus::Terminated(t) => {
                        w.u8(1);
                        w.str(&t.reason);
                        w.opt_f64(t.last_successful_time);
                    }
                }
                w.f64s(feedthrough);
                w.f64s(delayed);
                match snapshot {
                    Some(b) => {
                        w.u8(1);
                        w.bytes(b);
                    }
                    None => w.u8(0),
                }
            }
            Self::Values(v) => w.f64s(v),
            Self::Value(v) => w.f64(*v),
            Self::State(s) => put_state(&mut w, s),
            Self::Failed { kind, message } => {
                w.u8(*kind as u8);
                w.str(message);
            }
        }
        finish(buf);
    }

    /// Decodes a frame's body (what follows its length).
    pub fn decode(body: &[u8]) -> Result<Self, FrameError> {
        let (tag, mut r) = open_frame(body)?;
        let reply = match tag {
            1 => Self::Done,
            2 => Self::Opened {
                library: r.string()?,
                can_serialize: r.bool()?,
            },
            3 => {
                let status = match r.u8()? {
                    0 => StepStatus::Completed,
                    1 => StepStatus::Terminated(Termination {
                        reason: r.string()?,
                        last_successful_time: r.opt_f64()?,
                    }),
                    tag => {
                        return Err(CodecError::Tag {
                            what: "status",
                            tag,
                        }
                        .into());
                    }
                };
                let feedthrough = r.f64s()?;
                let delayed = r.f64s()?;
                let snapshot = match r.u8()? {
                    0 => None,
                    _ => Some(r.bytes()?.to_vec()),
                };
                Self::Stepped {
                    status,
                    feedthrough,
                    delayed,
                    snapshot,
                }
            }
            4 => Self::Values(r.f64s()?),
            5 => Self::Value(r.f64()?),
            6 => Self::State(state(&mut r)?),
            7 => Self::Failed {
                kind: ErrorKind::of(r.u8()?)?,
                message: r.string()?,
            },
            tag => return Err(CodecError::Tag { what: "reply", tag }.into()),
        };
        r.end()?;
        Ok(reply)
    }
}

/// The FMI function(s) a host is in, as it marks them for the master to read when it dies or
/// hangs ([`crate::process`]'s call page).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum HostCall {
    Idle = 0,
    Load = 1,
    SetInputs = 2,
    DoStep = 3,
    GetOutputs = 4,
    ExitInitializationMode = 5,
    Terminate = 6,
    GetVariable = 7,
    SetVariable = 8,
    SaveState = 9,
    RestoreState = 10,
    Free = 11,
}

impl HostCall {
    /// Every call, at the index of its code.
    const ALL: [Self; 12] = [
        Self::Idle,
        Self::Load,
        Self::SetInputs,
        Self::DoStep,
        Self::GetOutputs,
        Self::ExitInitializationMode,
        Self::Terminate,
        Self::GetVariable,
        Self::SetVariable,
        Self::SaveState,
        Self::RestoreState,
        Self::Free,
    ];

    /// The call of a code; an unknown code reads as between calls.
    pub fn of(code: u64) -> Self {
        usize::try_from(code)
            .ok()
            .and_then(|i| Self::ALL.get(i).copied())
            .unwrap_or(Self::Idle)
    }

    /// The FMI 2.0 function(s) behind it.
    pub fn fmi2_name(self) -> &'static str {
        match self {
            Self::Idle => "no FMI call (between calls)",
            Self::Load => {
                "loading it (fmi2Instantiate, fmi2SetupExperiment, fmi2EnterInitializationMode, \
                 its parameters)"
            }
            Self::SetInputs => "fmi2SetReal/Integer/Boolean (its inputs)",
            Self::DoStep => "fmi2DoStep",
            Self::GetOutputs => "fmi2GetReal/Integer/Boolean (its outputs)",
            Self::ExitInitializationMode => "fmi2ExitInitializationMode",
            Self::Terminate => "fmi2Terminate",
            Self::GetVariable => "fmi2GetReal/Integer/Boolean (a variable)",
            Self::SetVariable => "fmi2SetReal/Integer/Boolean (a variable)",
            Self::SaveState => "fmi2GetFMUstate/fmi2SerializeFMUstate",
            Self::RestoreState => "fmi2DeSerializeFMUstate/fmi2SetFMUstate",
            Self::Free => "fmi2FreeInstance",
        }
    }
}

#[cfg(test)]
mod tests;

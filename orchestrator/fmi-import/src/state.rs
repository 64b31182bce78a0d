//! FMU states (FMI 2.0 §2.1.8, FMI 3.0 §2.3.6): the six functions that save, restore and
//! serialize an instance's complete state, resolved together or not at all, the saved state as
//! the importer hands it out, and [`States`], which drives them for an instance of either
//! version.
//!
//! An FMU that declares `canGetAndSetFMUstate` (FMI 3: `canGetAndSetFMUState`) can save a state
//! and be put back into it; one that also declares `canSerializeFMUstate` can turn a saved
//! state into bytes, which outlive the instance (a snapshot written to disk, a state moved to a
//! fresh instance). A state that cannot be serialized stays an FMU-owned handle: only the
//! instance that saved it can restore it, and the instance frees it when it is freed.
//!
//! The FMI 3 functions have the FMI 2 shapes with other names: `fmi3Instance` and
//! `fmi3FMUState` are `void *` as `fmi2Component` and `fmi2FMUstate` are, `fmi3Byte` is
//! `uint8_t` where `fmi2Byte` is `char` (the same size, passed by pointer), and the status is
//! an `int` enum in both. So one set of function types serves both.

use fmi2_abi::{
    fmi2Component, fmi2DeSerializeFMUstateTYPE, fmi2FMUstate, fmi2FreeFMUstateTYPE,
    fmi2GetFMUstateTYPE, fmi2SerializeFMUstateTYPE, fmi2SerializedFMUstateSizeTYPE,
    fmi2SetFMUstateTYPE,
};

use crate::FmiError;
use crate::call::{Calls, State, Version};

/// Gives every instance of the process its own number, so a state handle is never restored
/// into an instance that did not save it.
static NEXT_ID: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(1);

/// The entry points of FMU states.
#[derive(Debug, Clone, Copy)]
pub(crate) struct StateFunctions {
    pub(crate) get: fmi2GetFMUstateTYPE,
    pub(crate) set: fmi2SetFMUstateTYPE,
    pub(crate) free: fmi2FreeFMUstateTYPE,
    pub(crate) size: fmi2SerializedFMUstateSizeTYPE,
    pub(crate) serialize: fmi2SerializeFMUstateTYPE,
    pub(crate) deserialize: fmi2DeSerializeFMUstateTYPE,
}

impl StateFunctions {
    /// All six symbols of `version`, or `None` when any is missing (the FMU then cannot save
    /// states; the call that needs one says so).
    pub(crate) fn resolve(library: &libloading::Library, version: &Version) -> Option<Self> {
        let [get, set, free, size, serialize, deserialize] =
            version.state_functions.map(|n| format!("{n}\0"));
        // SAFETY: each symbol is read as its fmi2FunctionTypes.h type, which is also the ABI
        // of its fmi3FunctionTypes.h counterpart (see the module documentation).
        unsafe {
            Some(Self {
                get: *library.get(get.as_bytes()).ok()?,
                set: *library.get(set.as_bytes()).ok()?,
                free: *library.get(free.as_bytes()).ok()?,
                size: *library.get(size.as_bytes()).ok()?,
                serialize: *library.get(serialize.as_bytes()).ok()?,
                deserialize: *library.get(deserialize.as_bytes()).ok()?,
            })
        }
    }
}

/// A state saved by [`crate::Instance::save_state`].
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum SavedState {
    /// The FMU's serialized bytes: restorable into any instance of the same FMU.
    Bytes(Vec<u8>),
    /// A state the FMU keeps (it cannot serialize): restorable only into the instance that
    /// saved it, identified by `instance`.
    Handle { instance: u64, slot: usize },
}

/// The FMU states of one instance: its capability, the functions and the handles it keeps.
pub(crate) struct States {
    id: u64,
    functions: Option<StateFunctions>,
    can_save: bool,
    can_serialize: bool,
    /// States saved as handles (the FMU cannot serialize), freed with the instance.
    saved: Vec<fmi2FMUstate>,
}

/// States in which a state may be saved or restored (the same in FMI 2 and FMI 3 without
/// event mode).
const STATEFUL: [State; 4] = [
    State::Instantiated,
    State::InitializationMode,
    State::StepComplete,
    State::Terminated,
];

impl States {
    /// `can_save`, `can_serialize`: the description's flags.
    pub(crate) fn new(
        functions: Option<StateFunctions>,
        can_save: bool,
        can_serialize: bool,
    ) -> Self {
        Self {
            id: NEXT_ID.fetch_add(1, std::sync::atomic::Ordering::Relaxed),
            functions,
            can_save,
            can_serialize,
            saved: Vec::new(),
        }
    }

    /// Whether a saved state can be serialized to bytes.
    pub(crate) fn can_serialize(&self) -> bool {
        self.can_serialize && self.functions.is_some()
    }

    fn functions(&self, calls: &Calls, function: &'static str) -> Result<StateFunctions, FmiError> {
        match self.functions {
            Some(f) if self.can_save => Ok(f),
            _ => Err(FmiError::Usage(format!(
                "{function}: instance '{}' cannot save its state: its FMU does not declare \
                 {}=\"true\" (or lacks the FMU-state functions)",
                calls.name, calls.version.state_flags[0]
            ))),
        }
    }

    /// Saves the complete state of `component`: as bytes when the FMU can serialize it
    /// (`serialize` and the flag), else as a handle kept here.
    pub(crate) fn save(
        &mut self,
        calls: &mut Calls,
        component: fmi2Component,
        serialize: bool,
    ) -> Result<SavedState, FmiError> {
        let [get, _, free, ..] = calls.version.state_functions;
        let f = self.functions(calls, get)?;
        let mut handle: fmi2FMUstate = std::ptr::null_mut();
        // SAFETY: the component is live; a null handle asks the FMU for a new state.
        calls.call(get, &STATEFUL, || unsafe {
            (f.get)(component, &mut handle)
        })?;
        if !(serialize && self.can_serialize) {
            self.saved.push(handle);
            return Ok(SavedState::Handle {
                instance: self.id,
                slot: self.saved.len() - 1,
            });
        }
        let bytes = Self::serialize(f, calls, component, handle);
        // SAFETY: the handle came from the get above and is freed once.
        let status = unsafe { (f.free)(component, &mut handle) };
        let bytes = bytes?;
        calls.check(free, status)?;
        Ok(SavedState::Bytes(bytes))
    }

    fn serialize(
        f: StateFunctions,
        calls: &mut Calls,
        component: fmi2Component,
        handle: fmi2FMUstate,
    ) -> Result<Vec<u8>, FmiError> {
        let [.., size_name, serialize_name, _] = calls.version.state_functions;
        let mut size = 0usize;
        // SAFETY: the component and the handle are live.
        let status = unsafe { (f.size)(component, handle, &mut size) };
        calls.check(size_name, status)?;
        let mut bytes = vec![0u8; size];
        // SAFETY: `bytes` has the `size` bytes the FMU asked for.
        let status = unsafe { (f.serialize)(component, handle, bytes.as_mut_ptr().cast(), size) };
        calls.check(serialize_name, status)?;
        Ok(bytes)
    }

    /// Puts `component` back into a saved state.
    pub(crate) fn restore(
        &mut self,
        calls: &mut Calls,
        component: fmi2Component,
        saved: &SavedState,
    ) -> Result<(), FmiError> {
        let [_, set, free, _, _, deserialize] = calls.version.state_functions;
        calls.expect(set, &STATEFUL)?;
        let f = self.functions(calls, set)?;
        match saved {
            SavedState::Handle { instance, slot } => {
                let handle = match self.saved.get(*slot) {
                    Some(h) if *instance == self.id => *h,
                    _ => {
                        return Err(FmiError::Usage(format!(
                            "{set}: the state was saved by another instance than '{}', and \
                             its FMU cannot serialize states ({})",
                            calls.name, calls.version.state_flags[1]
                        )));
                    }
                };
                // SAFETY: the handle is one this component saved and has not freed.
                let status = unsafe { (f.set)(component, handle) };
                calls.check(set, status)
            }
            SavedState::Bytes(bytes) => {
                let mut handle: fmi2FMUstate = std::ptr::null_mut();
                // SAFETY: `bytes` is a live slice of its length; a null handle asks for a new
                // state.
                let status = unsafe {
                    (f.deserialize)(component, bytes.as_ptr().cast(), bytes.len(), &mut handle)
                };
                calls.check(deserialize, status)?;
                // SAFETY: the handle came from the deserialization above.
                let status = unsafe { (f.set)(component, handle) };
                // SAFETY: freed once, whatever the set returned.
                let freed = unsafe { (f.free)(component, &mut handle) };
                calls.check(set, status)?;
                calls.check(free, freed)
            }
        }
    }

    /// Frees the kept handles; called before the instance is freed.
    pub(crate) fn free_all(&mut self, component: fmi2Component) {
        if let Some(f) = self.functions {
            for mut s in self.saved.drain(..) {
                // SAFETY: each handle came from this component's get, freed once.
                unsafe { (f.free)(component, &mut s) };
            }
        }
    }
}

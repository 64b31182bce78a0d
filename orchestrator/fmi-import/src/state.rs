//! FMU states (FMI 2.0 §2.1.8): the six functions that save, restore and serialize an
//! instance's complete state, resolved together or not at all, and the saved state as the
//! importer hands it out.
//!
//! An FMU that declares `canGetAndSetFMUstate` can save a state and be put back into it; one
//! that also declares `canSerializeFMUstate` can turn a saved state into bytes, which outlive
//! the instance (a snapshot written to disk, a state moved to a fresh instance). A state that
//! cannot be serialized stays an FMU-owned handle: only the instance that saved it can restore
//! it, and the instance frees it when it is freed.

use fmi2_abi::{
    fmi2DeSerializeFMUstateTYPE, fmi2FreeFMUstateTYPE, fmi2GetFMUstateTYPE,
    fmi2SerializeFMUstateTYPE, fmi2SerializedFMUstateSizeTYPE, fmi2SetFMUstateTYPE,
};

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
    /// All six symbols, or `None` when any is missing (the FMU then cannot save states; the
    /// call that needs one says so).
    pub(crate) fn resolve(library: &libloading::Library) -> Option<Self> {
        // SAFETY: each symbol is read as its fmi2FunctionTypes.h type.
        unsafe {
            Some(Self {
                get: *library.get(b"fmi2GetFMUstate\0").ok()?,
                set: *library.get(b"fmi2SetFMUstate\0").ok()?,
                free: *library.get(b"fmi2FreeFMUstate\0").ok()?,
                size: *library.get(b"fmi2SerializedFMUstateSize\0").ok()?,
                serialize: *library.get(b"fmi2SerializeFMUstate\0").ok()?,
                deserialize: *library.get(b"fmi2DeSerializeFMUstate\0").ok()?,
            })
        }
    }
}

/// A state saved by [`crate::Instance::save_state`].
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum SavedState {
    /// `fmi2SerializeFMUstate`'s bytes: restorable into any instance of the same FMU.
    Bytes(Vec<u8>),
    /// A state the FMU keeps (it cannot serialize): restorable only into the instance that
    /// saved it, identified by `instance`.
    Handle { instance: u64, slot: usize },
}

//! A loaded FMU binary with the FMI 2.0 functions the importer calls, resolved once at load.

use std::path::Path;

use fmi2_abi::{
    fmi2DoStepTYPE, fmi2EnterInitializationModeTYPE, fmi2ExitInitializationModeTYPE,
    fmi2FreeInstanceTYPE, fmi2GetBooleanStatusTYPE, fmi2GetBooleanTYPE, fmi2GetIntegerTYPE,
    fmi2GetRealStatusTYPE, fmi2GetRealTYPE, fmi2GetVersionTYPE, fmi2InstantiateTYPE, fmi2ResetTYPE,
    fmi2SetBooleanTYPE, fmi2SetDebugLoggingTYPE, fmi2SetIntegerTYPE, fmi2SetRealTYPE,
    fmi2SetupExperimentTYPE, fmi2TerminateTYPE,
};

use crate::state::StateFunctions;

/// The resolved entry points. The `libloading::Library` is kept so the pointers stay valid.
pub struct Library {
    pub(crate) instantiate: fmi2InstantiateTYPE,
    pub(crate) free_instance: fmi2FreeInstanceTYPE,
    pub(crate) set_debug_logging: fmi2SetDebugLoggingTYPE,
    pub(crate) setup_experiment: fmi2SetupExperimentTYPE,
    pub(crate) enter_initialization_mode: fmi2EnterInitializationModeTYPE,
    pub(crate) exit_initialization_mode: fmi2ExitInitializationModeTYPE,
    pub(crate) terminate: fmi2TerminateTYPE,
    pub(crate) reset: fmi2ResetTYPE,
    pub(crate) get_real: fmi2GetRealTYPE,
    pub(crate) get_integer: fmi2GetIntegerTYPE,
    pub(crate) get_boolean: fmi2GetBooleanTYPE,
    pub(crate) set_real: fmi2SetRealTYPE,
    pub(crate) set_integer: fmi2SetIntegerTYPE,
    pub(crate) set_boolean: fmi2SetBooleanTYPE,
    pub(crate) do_step: fmi2DoStepTYPE,
    /// `fmi2GetBooleanStatus` and `fmi2GetRealStatus`, asked after a step returned fmi2Discard
    /// whether the FMU ended the simulation and when. Optional: a binary without them cannot
    /// say so, and its Discard is then an error like any other.
    pub(crate) get_boolean_status: Option<fmi2GetBooleanStatusTYPE>,
    pub(crate) get_real_status: Option<fmi2GetRealStatusTYPE>,
    /// The FMU-state functions, when the binary exports all six (an FMU that declares
    /// `canGetAndSetFMUstate="false"` need not).
    pub(crate) state: Option<StateFunctions>,
    pub(crate) version: String,
    _library: libloading::Library,
}

impl std::fmt::Debug for Library {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Library")
            .field("version", &self.version)
            .finish_non_exhaustive()
    }
}

impl Library {
    /// Loads the shared object and resolves every function the importer needs; a missing symbol
    /// is a load error naming it.
    pub fn load(binary: &Path) -> Result<Self, libloading::Error> {
        // SAFETY: loading an FMU runs its initialisers; that is inherent to importing an FMU.
        let library = unsafe { libloading::Library::new(binary)? };
        // SAFETY: each symbol is read as its fmi2FunctionTypes.h type, from the declarations the
        // exporter's signatures are checked against.
        unsafe {
            let get_version: fmi2GetVersionTYPE = *library.get(b"fmi2GetVersion\0")?;
            let version_ptr = get_version();
            let version = if version_ptr.is_null() {
                String::new()
            } else {
                std::ffi::CStr::from_ptr(version_ptr)
                    .to_string_lossy()
                    .into_owned()
            };
            Ok(Self {
                instantiate: *library.get(b"fmi2Instantiate\0")?,
                free_instance: *library.get(b"fmi2FreeInstance\0")?,
                set_debug_logging: *library.get(b"fmi2SetDebugLogging\0")?,
                setup_experiment: *library.get(b"fmi2SetupExperiment\0")?,
                enter_initialization_mode: *library.get(b"fmi2EnterInitializationMode\0")?,
                exit_initialization_mode: *library.get(b"fmi2ExitInitializationMode\0")?,
                terminate: *library.get(b"fmi2Terminate\0")?,
                reset: *library.get(b"fmi2Reset\0")?,
                get_real: *library.get(b"fmi2GetReal\0")?,
                get_integer: *library.get(b"fmi2GetInteger\0")?,
                get_boolean: *library.get(b"fmi2GetBoolean\0")?,
                set_real: *library.get(b"fmi2SetReal\0")?,
                set_integer: *library.get(b"fmi2SetInteger\0")?,
                set_boolean: *library.get(b"fmi2SetBoolean\0")?,
                do_step: *library.get(b"fmi2DoStep\0")?,
                get_boolean_status: library.get(b"fmi2GetBooleanStatus\0").ok().map(|f| *f),
                get_real_status: library.get(b"fmi2GetRealStatus\0").ok().map(|f| *f),
                state: StateFunctions::resolve(&library, &crate::call::FMI2),
                version,
                _library: library,
            })
        }
    }
}

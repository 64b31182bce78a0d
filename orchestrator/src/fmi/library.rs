//! A loaded FMU binary with the FMI 2.0 functions the importer calls, resolved once at load.

use std::path::Path;

use super::types::*;

/// The resolved entry points. The `libloading::Library` is kept so the pointers stay valid.
pub struct Library {
    pub(crate) instantiate: InstantiateFn,
    pub(crate) free_instance: FreeInstanceFn,
    pub(crate) set_debug_logging: SetDebugLoggingFn,
    pub(crate) setup_experiment: SetupExperimentFn,
    pub(crate) enter_initialization_mode: ComponentFn,
    pub(crate) exit_initialization_mode: ComponentFn,
    pub(crate) terminate: ComponentFn,
    pub(crate) reset: ComponentFn,
    pub(crate) get_real: GetRealFn,
    pub(crate) set_real: SetRealFn,
    pub(crate) set_integer: SetIntegerFn,
    pub(crate) set_boolean: SetBooleanFn,
    pub(crate) do_step: DoStepFn,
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
        // SAFETY: each symbol is cast to the type fmi2FunctionTypes.h gives it.
        unsafe {
            let get_version: GetVersionFn = *library.get(b"fmi2GetVersion\0")?;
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
                set_real: *library.get(b"fmi2SetReal\0")?,
                set_integer: *library.get(b"fmi2SetInteger\0")?,
                set_boolean: *library.get(b"fmi2SetBoolean\0")?,
                do_step: *library.get(b"fmi2DoStep\0")?,
                version,
                _library: library,
            })
        }
    }
}

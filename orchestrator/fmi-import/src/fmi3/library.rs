//! An FMI 3.0 binary with the functions a Co-Simulation master calls, resolved once.

use std::path::Path;

use crate::state::StateFunctions;

use super::abi::{
    fmi3DoStepTYPE, fmi3EnterInitializationModeTYPE, fmi3FreeInstanceTYPE, fmi3GetTYPE,
    fmi3GetVersionTYPE, fmi3InstanceTYPE, fmi3InstantiateCoSimulationTYPE, fmi3SetTYPE,
};

/// `fmi3Get<T>` and `fmi3Set<T>` of one C type.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Access<T> {
    pub(crate) get: fmi3GetTYPE<T>,
    pub(crate) set: fmi3SetTYPE<T>,
}

/// The resolved entry points. The `libloading::Library` is kept so the pointers stay valid.
#[derive(Debug)]
pub struct Library3 {
    pub(crate) instantiate: fmi3InstantiateCoSimulationTYPE,
    pub(crate) free_instance: fmi3FreeInstanceTYPE,
    pub(crate) enter_initialization_mode: fmi3EnterInitializationModeTYPE,
    pub(crate) exit_initialization_mode: fmi3InstanceTYPE,
    pub(crate) terminate: fmi3InstanceTYPE,
    pub(crate) do_step: fmi3DoStepTYPE,
    pub(crate) float64: Access<f64>,
    pub(crate) float32: Access<f32>,
    pub(crate) int8: Access<i8>,
    pub(crate) uint8: Access<u8>,
    pub(crate) int16: Access<i16>,
    pub(crate) uint16: Access<u16>,
    pub(crate) int32: Access<i32>,
    pub(crate) uint32: Access<u32>,
    pub(crate) int64: Access<i64>,
    pub(crate) uint64: Access<u64>,
    pub(crate) boolean: Access<bool>,
    /// The FMU-state functions, when the binary exports all six.
    pub(crate) state: Option<StateFunctions>,
    pub version: String,
    _library: libloading::Library,
}

impl Library3 {
    /// Loads the shared object and resolves the functions; a missing one is an error naming it.
    pub fn load(path: &Path) -> Result<Self, libloading::Error> {
        // SAFETY: loading runs the FMU's initialisers, which is what loading an FMU means.
        let library = unsafe { libloading::Library::new(path)? };
        macro_rules! symbol {
            ($name:expr) => {
                // SAFETY: each symbol is read as its fmi3FunctionTypes.h type.
                unsafe { *library.get(format!("{}\0", $name).as_bytes())? }
            };
        }
        macro_rules! access {
            ($t:literal) => {
                Access {
                    get: symbol!(format!("fmi3Get{}", $t)),
                    set: symbol!(format!("fmi3Set{}", $t)),
                }
            };
        }
        let get_version: fmi3GetVersionTYPE = symbol!("fmi3GetVersion");
        // SAFETY: fmi3GetVersion takes nothing and returns a static string (or NULL).
        let version = unsafe {
            let p = get_version();
            if p.is_null() {
                String::new()
            } else {
                std::ffi::CStr::from_ptr(p).to_string_lossy().into_owned()
            }
        };
        Ok(Self {
            instantiate: symbol!("fmi3InstantiateCoSimulation"),
            free_instance: symbol!("fmi3FreeInstance"),
            enter_initialization_mode: symbol!("fmi3EnterInitializationMode"),
            exit_initialization_mode: symbol!("fmi3ExitInitializationMode"),
            terminate: symbol!("fmi3Terminate"),
            do_step: symbol!("fmi3DoStep"),
            float64: access!("Float64"),
            float32: access!("Float32"),
            int8: access!("Int8"),
            uint8: access!("UInt8"),
            int16: access!("Int16"),
            uint16: access!("UInt16"),
            int32: access!("Int32"),
            uint32: access!("UInt32"),
            int64: access!("Int64"),
            uint64: access!("UInt64"),
            boolean: access!("Boolean"),
            state: StateFunctions::resolve(&library, &crate::call::FMI3),
            version,
            _library: library,
        })
    }
}

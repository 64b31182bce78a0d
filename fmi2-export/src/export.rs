//! [`export_fmi2!`]: a family's cdylib exports the C API with one line.
//!
//! The `fmi2*` implementations live in [`crate::capi`] without `#[no_mangle]`, so that linking
//! this library (for its packager, say) never puts FMI symbols into a binary. A family's cdylib
//! invokes the macro once; it defines every function of the standard under its C name, each
//! forwarding to the implementation, `fmi2Instantiate` with the family's model lookup, and
//! proves every signature against `fmi2-abi` ([`fmi2_abi::assert_exports!`]).

/// Exports the FMI 2.0 C API for the [`Family`](crate::model::Family) `$family`, as a public
/// module `capi` of the calling crate (Rust code can call the functions in-process, as a master
/// would, e.g. in tests).
///
/// ```ignore
/// fmi2_export::export_fmi2!(crate::registry::Controllers);
/// ```
#[macro_export]
macro_rules! export_fmi2 {
    ($family:ty) => {
        /// The exported FMI 2.0 C API of this FMU family (see `fmi2_export::capi`).
        #[allow(clippy::missing_safety_doc)]
        pub mod capi {
            use $crate::fmi2::*;

            /// `fmi2Instantiate` for this family.
            ///
            /// # Safety
            /// The FMI 2.0 contract for `fmi2Instantiate`.
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2Instantiate(
                instance_name: fmi2String,
                fmu_type: fmi2Type,
                fmu_guid: fmi2String,
                fmu_resource_location: fmi2String,
                functions: *const fmi2CallbackFunctions,
                visible: fmi2Boolean,
                logging_on: fmi2Boolean,
            ) -> fmi2Component {
                // SAFETY: the caller's FMI contract, forwarded unchanged.
                unsafe {
                    $crate::capi::instantiate::<$family>(
                        instance_name,
                        fmu_type,
                        fmu_guid,
                        fmu_resource_location,
                        functions,
                        visible,
                        logging_on,
                    )
                }
            }

            $crate::__forward! {
            fmi2GetTypesPlatform() -> *const ::std::ffi::c_char;
            fmi2GetVersion() -> *const ::std::ffi::c_char;
            fmi2FreeInstance(c: fmi2Component);
            fmi2SetDebugLogging(c: fmi2Component, logging_on: fmi2Boolean, n: usize, categories: *const fmi2String) -> fmi2Status;
            fmi2SetupExperiment(c: fmi2Component, tolerance_defined: fmi2Boolean, tolerance: fmi2Real, start_time: fmi2Real, stop_time_defined: fmi2Boolean, stop_time: fmi2Real) -> fmi2Status;
            fmi2GetReal(c: fmi2Component, vr: *const fmi2ValueReference, nvr: usize, value: *mut fmi2Real) -> fmi2Status;
            fmi2GetInteger(c: fmi2Component, vr: *const fmi2ValueReference, nvr: usize, value: *mut fmi2Integer) -> fmi2Status;
            fmi2GetBoolean(c: fmi2Component, vr: *const fmi2ValueReference, nvr: usize, value: *mut fmi2Boolean) -> fmi2Status;
            fmi2GetString(c: fmi2Component, vr: *const fmi2ValueReference, nvr: usize, value: *mut fmi2String) -> fmi2Status;
            fmi2SetReal(c: fmi2Component, vr: *const fmi2ValueReference, nvr: usize, value: *const fmi2Real) -> fmi2Status;
            fmi2SetInteger(c: fmi2Component, vr: *const fmi2ValueReference, nvr: usize, value: *const fmi2Integer) -> fmi2Status;
            fmi2SetBoolean(c: fmi2Component, vr: *const fmi2ValueReference, nvr: usize, value: *const fmi2Boolean) -> fmi2Status;
            fmi2SetString(c: fmi2Component, vr: *const fmi2ValueReference, nvr: usize, value: *const fmi2String) -> fmi2Status;
            fmi2GetFMUstate(c: fmi2Component, state: *mut fmi2FMUstate) -> fmi2Status;
            fmi2SetFMUstate(c: fmi2Component, state: fmi2FMUstate) -> fmi2Status;
            fmi2FreeFMUstate(c: fmi2Component, state: *mut fmi2FMUstate) -> fmi2Status;
            fmi2SerializedFMUstateSize(c: fmi2Component, state: fmi2FMUstate, size: *mut usize) -> fmi2Status;
            fmi2SerializeFMUstate(c: fmi2Component, state: fmi2FMUstate, bytes: *mut fmi2Byte, size: usize) -> fmi2Status;
            fmi2DeSerializeFMUstate(c: fmi2Component, bytes: *const fmi2Byte, size: usize, state: *mut fmi2FMUstate) -> fmi2Status;
            fmi2GetDirectionalDerivative(c: fmi2Component, unknown: *const fmi2ValueReference, n_unknown: usize, known: *const fmi2ValueReference, n_known: usize, dv_known: *const fmi2Real, dv_unknown: *mut fmi2Real) -> fmi2Status;
            fmi2SetRealInputDerivatives(c: fmi2Component, vr: *const fmi2ValueReference, nvr: usize, order: *const fmi2Integer, value: *const fmi2Real) -> fmi2Status;
            fmi2GetRealOutputDerivatives(c: fmi2Component, vr: *const fmi2ValueReference, nvr: usize, order: *const fmi2Integer, value: *mut fmi2Real) -> fmi2Status;
            fmi2DoStep(c: fmi2Component, current_communication_point: fmi2Real, communication_step_size: fmi2Real, no_set_fmu_state_prior_to_current_point: fmi2Boolean) -> fmi2Status;
            fmi2CancelStep(c: fmi2Component) -> fmi2Status;
            fmi2GetStatus(c: fmi2Component, kind: fmi2StatusKind, value: *mut fmi2Status) -> fmi2Status;
            fmi2GetRealStatus(c: fmi2Component, kind: fmi2StatusKind, value: *mut fmi2Real) -> fmi2Status;
            fmi2GetIntegerStatus(c: fmi2Component, kind: fmi2StatusKind, value: *mut fmi2Integer) -> fmi2Status;
            fmi2GetBooleanStatus(c: fmi2Component, kind: fmi2StatusKind, value: *mut fmi2Boolean) -> fmi2Status;
            fmi2GetStringStatus(c: fmi2Component, kind: fmi2StatusKind, value: *mut fmi2String) -> fmi2Status;
            fmi2EnterInitializationMode(c: fmi2Component) -> fmi2Status;
            fmi2ExitInitializationMode(c: fmi2Component) -> fmi2Status;
            fmi2Terminate(c: fmi2Component) -> fmi2Status;
            fmi2Reset(c: fmi2Component) -> fmi2Status;
            fmi2EnterEventMode(c: fmi2Component) -> fmi2Status;
            fmi2NewDiscreteStates(c: fmi2Component, event_info: *mut fmi2EventInfo) -> fmi2Status;
            fmi2EnterContinuousTimeMode(c: fmi2Component) -> fmi2Status;
            fmi2CompletedIntegratorStep(c: fmi2Component,  no_set_prior: fmi2Boolean, enter_event_mode: *mut fmi2Boolean, terminate_simulation: *mut fmi2Boolean) -> fmi2Status;
            fmi2SetTime(c: fmi2Component, time: fmi2Real) -> fmi2Status;
            fmi2SetContinuousStates(c: fmi2Component, x: *const fmi2Real, nx: usize) -> fmi2Status;
            fmi2GetDerivatives(c: fmi2Component, dx: *mut fmi2Real, nx: usize) -> fmi2Status;
            fmi2GetEventIndicators(c: fmi2Component, indicators: *mut fmi2Real, ni: usize) -> fmi2Status;
            fmi2GetContinuousStates(c: fmi2Component, x: *mut fmi2Real, nx: usize) -> fmi2Status;
            fmi2GetNominalsOfContinuousStates(c: fmi2Component, x_nominal: *mut fmi2Real, nx: usize) -> fmi2Status;
            }

            // Every function of the standard is defined here, with the signature the importer
            // calls it by.
            $crate::fmi2::assert_exports!();
        }
    };
}

/// Defines `#[no_mangle]` functions that forward to the same-named implementations in
/// [`crate::capi`]. Implementation detail of [`export_fmi2!`].
#[doc(hidden)]
#[macro_export]
macro_rules! __forward {
    ($($name:ident($($arg:ident: $ty:ty),*) $(-> $ret:ty)?;)*) => {
        $(
            #[doc = concat!("`", stringify!($name), "` (see `fmi2_export::capi`).")]
            ///
            /// # Safety
            /// The FMI 2.0 contract of this function.
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn $name($($arg: $ty),*) $(-> $ret)? {
                // SAFETY: the caller's FMI contract, forwarded unchanged.
                unsafe { $crate::capi::$name($($arg),*) }
            }
        )*
    };
}

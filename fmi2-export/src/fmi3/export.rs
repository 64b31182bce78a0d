//! [`export_fmi3!`]: the `fmi3*` symbols of a family's cdylib, as [`crate::export_fmi2!`]
//! makes the `fmi2*` ones.

/// Exports the FMI 3.0 C API for the [`Family`](crate::model::Family) `$family`, as a public
/// module `capi3` of the calling crate, and proves every signature against `fmi3-abi`.
///
/// ```ignore
/// fmi2_export::export_fmi3!(crate::registry::Controllers);
/// ```
#[macro_export]
macro_rules! export_fmi3 {
    ($family:ty) => {
        /// The exported FMI 3.0 C API of this FMU family (see `fmi2_export::fmi3::capi`).
        #[allow(clippy::missing_safety_doc)]
        pub mod capi3 {
            use $crate::fmi3::abi::*;

            /// `fmi3InstantiateCoSimulation` for this family.
            ///
            /// # Safety
            /// The FMI 3.0 contract for `fmi3InstantiateCoSimulation`.
            #[unsafe(no_mangle)]
            #[allow(clippy::too_many_arguments)]
            pub unsafe extern "C" fn fmi3InstantiateCoSimulation(
                instance_name: fmi3String,
                instantiation_token: fmi3String,
                resource_path: fmi3String,
                visible: fmi3Boolean,
                logging_on: fmi3Boolean,
                event_mode_used: fmi3Boolean,
                early_return_allowed: fmi3Boolean,
                required_intermediate_variables: *const fmi3ValueReference,
                n_required_intermediate_variables: usize,
                instance_environment: fmi3InstanceEnvironment,
                log_message: Option<fmi3LogMessageCallback>,
                intermediate_update: Option<fmi3IntermediateUpdateCallback>,
            ) -> fmi3Instance {
                // SAFETY: the caller's FMI contract, forwarded unchanged.
                unsafe {
                    $crate::fmi3::capi::instantiate_co_simulation::<$family>(
                        instance_name,
                        instantiation_token,
                        resource_path,
                        visible,
                        logging_on,
                        event_mode_used,
                        early_return_allowed,
                        required_intermediate_variables,
                        n_required_intermediate_variables,
                        instance_environment,
                        log_message,
                        intermediate_update,
                    )
                }
            }

            $crate::__forward3! {
            fmi3GetVersion() -> *const ::std::ffi::c_char;
            fmi3SetDebugLogging(i: fmi3Instance, on: fmi3Boolean, n: usize, categories: *const fmi3String) -> fmi3Status;
            fmi3InstantiateModelExchange(name: fmi3String, token: fmi3String, resources: fmi3String, visible: fmi3Boolean, on: fmi3Boolean, env: fmi3InstanceEnvironment, log: Option<fmi3LogMessageCallback>) -> fmi3Instance;
            fmi3InstantiateScheduledExecution(name: fmi3String, token: fmi3String, resources: fmi3String, visible: fmi3Boolean, on: fmi3Boolean, env: fmi3InstanceEnvironment, log: Option<fmi3LogMessageCallback>, clock: Option<fmi3ClockUpdateCallback>, lock: Option<fmi3LockPreemptionCallback>, unlock: Option<fmi3UnlockPreemptionCallback>) -> fmi3Instance;
            fmi3FreeInstance(i: fmi3Instance);
            fmi3EnterInitializationMode(i: fmi3Instance, td: fmi3Boolean, tol: fmi3Float64, start: fmi3Float64, sd: fmi3Boolean, stop: fmi3Float64) -> fmi3Status;
            fmi3ExitInitializationMode(i: fmi3Instance) -> fmi3Status;
            fmi3EnterEventMode(i: fmi3Instance) -> fmi3Status;
            fmi3Terminate(i: fmi3Instance) -> fmi3Status;
            fmi3Reset(i: fmi3Instance) -> fmi3Status;
            fmi3GetFloat32(i: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, v: *mut fmi3Float32, n: usize) -> fmi3Status;
            fmi3GetFloat64(i: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, v: *mut fmi3Float64, n: usize) -> fmi3Status;
            fmi3GetInt8(i: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, v: *mut fmi3Int8, n: usize) -> fmi3Status;
            fmi3GetUInt8(i: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, v: *mut fmi3UInt8, n: usize) -> fmi3Status;
            fmi3GetInt16(i: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, v: *mut fmi3Int16, n: usize) -> fmi3Status;
            fmi3GetUInt16(i: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, v: *mut fmi3UInt16, n: usize) -> fmi3Status;
            fmi3GetInt32(i: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, v: *mut fmi3Int32, n: usize) -> fmi3Status;
            fmi3GetUInt32(i: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, v: *mut fmi3UInt32, n: usize) -> fmi3Status;
            fmi3GetInt64(i: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, v: *mut fmi3Int64, n: usize) -> fmi3Status;
            fmi3GetUInt64(i: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, v: *mut fmi3UInt64, n: usize) -> fmi3Status;
            fmi3GetBoolean(i: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, v: *mut fmi3Boolean, n: usize) -> fmi3Status;
            fmi3GetString(i: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, v: *mut fmi3String, n: usize) -> fmi3Status;
            fmi3GetBinary(i: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, sizes: *mut usize, v: *mut fmi3Binary, n: usize) -> fmi3Status;
            fmi3GetClock(i: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, v: *mut fmi3Clock) -> fmi3Status;
            fmi3SetFloat32(i: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, v: *const fmi3Float32, n: usize) -> fmi3Status;
            fmi3SetFloat64(i: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, v: *const fmi3Float64, n: usize) -> fmi3Status;
            fmi3SetInt8(i: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, v: *const fmi3Int8, n: usize) -> fmi3Status;
            fmi3SetUInt8(i: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, v: *const fmi3UInt8, n: usize) -> fmi3Status;
            fmi3SetInt16(i: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, v: *const fmi3Int16, n: usize) -> fmi3Status;
            fmi3SetUInt16(i: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, v: *const fmi3UInt16, n: usize) -> fmi3Status;
            fmi3SetInt32(i: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, v: *const fmi3Int32, n: usize) -> fmi3Status;
            fmi3SetUInt32(i: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, v: *const fmi3UInt32, n: usize) -> fmi3Status;
            fmi3SetInt64(i: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, v: *const fmi3Int64, n: usize) -> fmi3Status;
            fmi3SetUInt64(i: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, v: *const fmi3UInt64, n: usize) -> fmi3Status;
            fmi3SetBoolean(i: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, v: *const fmi3Boolean, n: usize) -> fmi3Status;
            fmi3SetString(i: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, v: *const fmi3String, n: usize) -> fmi3Status;
            fmi3SetBinary(i: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, sizes: *const usize, v: *const fmi3Binary, n: usize) -> fmi3Status;
            fmi3SetClock(i: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, v: *const fmi3Clock) -> fmi3Status;
            fmi3GetNumberOfVariableDependencies(i: fmi3Instance, vr: fmi3ValueReference, n: *mut usize) -> fmi3Status;
            fmi3GetVariableDependencies(i: fmi3Instance, dependent: fmi3ValueReference, ed: *mut usize, independents: *mut fmi3ValueReference, ei: *mut usize, kinds: *mut fmi3DependencyKind, n: usize) -> fmi3Status;
            fmi3GetFMUState(i: fmi3Instance, s: *mut fmi3FMUState) -> fmi3Status;
            fmi3SetFMUState(i: fmi3Instance, s: fmi3FMUState) -> fmi3Status;
            fmi3FreeFMUState(i: fmi3Instance, s: *mut fmi3FMUState) -> fmi3Status;
            fmi3SerializedFMUStateSize(i: fmi3Instance, s: fmi3FMUState, size: *mut usize) -> fmi3Status;
            fmi3SerializeFMUState(i: fmi3Instance, s: fmi3FMUState, bytes: *mut fmi3Byte, size: usize) -> fmi3Status;
            fmi3DeserializeFMUState(i: fmi3Instance, bytes: *const fmi3Byte, size: usize, s: *mut fmi3FMUState) -> fmi3Status;
            fmi3GetDirectionalDerivative(i: fmi3Instance, u: *const fmi3ValueReference, nu: usize, k: *const fmi3ValueReference, nk: usize, seed: *const fmi3Float64, ns: usize, sens: *mut fmi3Float64, nsens: usize) -> fmi3Status;
            fmi3GetAdjointDerivative(i: fmi3Instance, u: *const fmi3ValueReference, nu: usize, k: *const fmi3ValueReference, nk: usize, seed: *const fmi3Float64, ns: usize, sens: *mut fmi3Float64, nsens: usize) -> fmi3Status;
            fmi3EnterConfigurationMode(i: fmi3Instance) -> fmi3Status;
            fmi3ExitConfigurationMode(i: fmi3Instance) -> fmi3Status;
            fmi3GetIntervalDecimal(i: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, v: *mut fmi3Float64, q: *mut fmi3IntervalQualifier) -> fmi3Status;
            fmi3GetIntervalFraction(i: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, c: *mut fmi3UInt64, r: *mut fmi3UInt64, q: *mut fmi3IntervalQualifier) -> fmi3Status;
            fmi3GetShiftDecimal(i: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, v: *mut fmi3Float64) -> fmi3Status;
            fmi3GetShiftFraction(i: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, c: *mut fmi3UInt64, r: *mut fmi3UInt64) -> fmi3Status;
            fmi3SetIntervalDecimal(i: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, v: *const fmi3Float64) -> fmi3Status;
            fmi3SetIntervalFraction(i: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, c: *const fmi3UInt64, r: *const fmi3UInt64) -> fmi3Status;
            fmi3SetShiftDecimal(i: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, v: *const fmi3Float64) -> fmi3Status;
            fmi3SetShiftFraction(i: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, c: *const fmi3UInt64, r: *const fmi3UInt64) -> fmi3Status;
            fmi3EvaluateDiscreteStates(i: fmi3Instance) -> fmi3Status;
            fmi3UpdateDiscreteStates(i: fmi3Instance, a: *mut fmi3Boolean, b: *mut fmi3Boolean, c: *mut fmi3Boolean, d: *mut fmi3Boolean, e: *mut fmi3Boolean, t: *mut fmi3Float64) -> fmi3Status;
            fmi3EnterContinuousTimeMode(i: fmi3Instance) -> fmi3Status;
            fmi3CompletedIntegratorStep(i: fmi3Instance, ns: fmi3Boolean, e: *mut fmi3Boolean, t: *mut fmi3Boolean) -> fmi3Status;
            fmi3SetTime(i: fmi3Instance, t: fmi3Float64) -> fmi3Status;
            fmi3SetContinuousStates(i: fmi3Instance, x: *const fmi3Float64, n: usize) -> fmi3Status;
            fmi3GetContinuousStateDerivatives(i: fmi3Instance, x: *mut fmi3Float64, n: usize) -> fmi3Status;
            fmi3GetEventIndicators(i: fmi3Instance, x: *mut fmi3Float64, n: usize) -> fmi3Status;
            fmi3GetContinuousStates(i: fmi3Instance, x: *mut fmi3Float64, n: usize) -> fmi3Status;
            fmi3GetNominalsOfContinuousStates(i: fmi3Instance, x: *mut fmi3Float64, n: usize) -> fmi3Status;
            fmi3GetNumberOfEventIndicators(i: fmi3Instance, n: *mut usize) -> fmi3Status;
            fmi3GetNumberOfContinuousStates(i: fmi3Instance, n: *mut usize) -> fmi3Status;
            fmi3EnterStepMode(i: fmi3Instance) -> fmi3Status;
            fmi3GetOutputDerivatives(i: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, o: *const fmi3Int32, v: *mut fmi3Float64, n: usize) -> fmi3Status;
            fmi3DoStep(i: fmi3Instance, t: fmi3Float64, h: fmi3Float64, ns: fmi3Boolean, e: *mut fmi3Boolean, term: *mut fmi3Boolean, early: *mut fmi3Boolean, last: *mut fmi3Float64) -> fmi3Status;
            fmi3ActivateModelPartition(i: fmi3Instance, clock: fmi3ValueReference, t: fmi3Float64) -> fmi3Status;
            }

            // Every function of fmi3Functions.h is defined here, with its C signature.
            $crate::fmi3::abi::assert_exports!();
        }
    };
}

/// Defines `#[no_mangle]` functions that forward to the same-named implementations in
/// [`crate::fmi3::capi`]. Implementation detail of [`export_fmi3!`].
#[doc(hidden)]
#[macro_export]
macro_rules! __forward3 {
    ($($name:ident($($arg:ident: $ty:ty),*) $(-> $ret:ty)?;)*) => {
        $(
            #[doc = concat!("`", stringify!($name), "` (see `fmi2_export::fmi3::capi`).")]
            ///
            /// # Safety
            /// The FMI 3.0 contract of this function.
            #[unsafe(no_mangle)]
            #[allow(clippy::too_many_arguments)]
            pub unsafe extern "C" fn $name($($arg: $ty),*) $(-> $ret)? {
                // SAFETY: the caller's FMI contract, forwarded unchanged.
                unsafe { $crate::fmi3::capi::$name($($arg),*) }
            }
        )*
    };
}

//! The function types of `fmi2FunctionTypes.h`, as Rust function-pointer types.
//!
//! C declares `typedef fmi2Status fmi2DoStepTYPE(...)`, a function type, and the pointer is
//! `fmi2DoStepTYPE*`; in Rust a function pointer is the type itself and never null, so a
//! nullable entry point is `Option<fmi2DoStepTYPE>`. The importer resolves symbols as these types
//! with libloading; the exporter checks its definitions against them with [`assert_exports!`].
//!
//! The list is written once, in the macro call below, which produces both the types and the
//! exporter's check, so a function cannot be added to one and forgotten in the other.

#![allow(non_camel_case_types)]

use crate::types::*;

macro_rules! fmi2_functions {
    ($($(#[$doc:meta])* $name:ident: $ty:ident = fn($($arg:ty),* $(,)?) $(-> $ret:ty)?;)*) => {
        $(
            $(#[$doc])*
            pub type $ty = unsafe extern "C" fn($($arg),*) $(-> $ret)?;
        )*

        /// Checks at compile time that the calling module defines every function of the
        /// FMI 2.0 standard (Common, Model Exchange and Co-Simulation) with exactly the C
        /// signature of `fmi2FunctionTypes.h`.
        ///
        /// Exporter-side use: invoke it once, with no arguments, in the module that holds the
        /// `#[unsafe(no_mangle)] extern "C" fn fmi2*` definitions. A missing function is an
        /// unresolved name and a wrong argument or return type a type mismatch, both compile
        /// errors, instead of a master that refuses the FMU for a lacking symbol or calls it with
        /// the wrong stack layout. (A safe `extern "C" fn` also passes: it coerces to the unsafe
        /// pointer type.)
        #[macro_export]
        macro_rules! assert_exports {
            () => {
                $(const _: Option<$crate::$ty> = Some($name);)*
            };
        }
    };
}

fmi2_functions! {
    // Common functions.
    /// `fmi2GetTypesPlatform`: `"default"` for the standard's types.
    fmi2GetTypesPlatform: fmi2GetTypesPlatformTYPE = fn() -> *const fmi2Char;
    /// `fmi2GetVersion`: `"2.0"`.
    fmi2GetVersion: fmi2GetVersionTYPE = fn() -> *const fmi2Char;
    /// `fmi2SetDebugLogging(c, loggingOn, nCategories, categories[])`.
    fmi2SetDebugLogging: fmi2SetDebugLoggingTYPE =
        fn(fmi2Component, fmi2Boolean, usize, *const fmi2String) -> fmi2Status;
    /// `fmi2Instantiate(instanceName, fmuType, fmuGUID, fmuResourceLocation, functions, visible,
    /// loggingOn)`.
    fmi2Instantiate: fmi2InstantiateTYPE = fn(
        fmi2String,
        fmi2Type,
        fmi2String,
        fmi2String,
        *const fmi2CallbackFunctions,
        fmi2Boolean,
        fmi2Boolean,
    ) -> fmi2Component;
    /// `fmi2FreeInstance(c)`.
    fmi2FreeInstance: fmi2FreeInstanceTYPE = fn(fmi2Component);
    /// `fmi2SetupExperiment(c, toleranceDefined, tolerance, startTime, stopTimeDefined,
    /// stopTime)`.
    fmi2SetupExperiment: fmi2SetupExperimentTYPE = fn(
        fmi2Component,
        fmi2Boolean,
        fmi2Real,
        fmi2Real,
        fmi2Boolean,
        fmi2Real,
    ) -> fmi2Status;
    /// `fmi2EnterInitializationMode(c)`.
    fmi2EnterInitializationMode: fmi2EnterInitializationModeTYPE = fn(fmi2Component) -> fmi2Status;
    /// `fmi2ExitInitializationMode(c)`.
    fmi2ExitInitializationMode: fmi2ExitInitializationModeTYPE = fn(fmi2Component) -> fmi2Status;
    /// `fmi2Terminate(c)`.
    fmi2Terminate: fmi2TerminateTYPE = fn(fmi2Component) -> fmi2Status;
    /// `fmi2Reset(c)`.
    fmi2Reset: fmi2ResetTYPE = fn(fmi2Component) -> fmi2Status;
    /// `fmi2GetReal(c, vr[], nvr, value[])`.
    fmi2GetReal: fmi2GetRealTYPE =
        fn(fmi2Component, *const fmi2ValueReference, usize, *mut fmi2Real) -> fmi2Status;
    /// `fmi2GetInteger(c, vr[], nvr, value[])`.
    fmi2GetInteger: fmi2GetIntegerTYPE =
        fn(fmi2Component, *const fmi2ValueReference, usize, *mut fmi2Integer) -> fmi2Status;
    /// `fmi2GetBoolean(c, vr[], nvr, value[])`.
    fmi2GetBoolean: fmi2GetBooleanTYPE =
        fn(fmi2Component, *const fmi2ValueReference, usize, *mut fmi2Boolean) -> fmi2Status;
    /// `fmi2GetString(c, vr[], nvr, value[])`.
    fmi2GetString: fmi2GetStringTYPE =
        fn(fmi2Component, *const fmi2ValueReference, usize, *mut fmi2String) -> fmi2Status;
    /// `fmi2SetReal(c, vr[], nvr, value[])`.
    fmi2SetReal: fmi2SetRealTYPE =
        fn(fmi2Component, *const fmi2ValueReference, usize, *const fmi2Real) -> fmi2Status;
    /// `fmi2SetInteger(c, vr[], nvr, value[])`.
    fmi2SetInteger: fmi2SetIntegerTYPE =
        fn(fmi2Component, *const fmi2ValueReference, usize, *const fmi2Integer) -> fmi2Status;
    /// `fmi2SetBoolean(c, vr[], nvr, value[])`.
    fmi2SetBoolean: fmi2SetBooleanTYPE =
        fn(fmi2Component, *const fmi2ValueReference, usize, *const fmi2Boolean) -> fmi2Status;
    /// `fmi2SetString(c, vr[], nvr, value[])`.
    fmi2SetString: fmi2SetStringTYPE =
        fn(fmi2Component, *const fmi2ValueReference, usize, *const fmi2String) -> fmi2Status;
    /// `fmi2GetFMUstate(c, &state)`.
    fmi2GetFMUstate: fmi2GetFMUstateTYPE = fn(fmi2Component, *mut fmi2FMUstate) -> fmi2Status;
    /// `fmi2SetFMUstate(c, state)`.
    fmi2SetFMUstate: fmi2SetFMUstateTYPE = fn(fmi2Component, fmi2FMUstate) -> fmi2Status;
    /// `fmi2FreeFMUstate(c, &state)`.
    fmi2FreeFMUstate: fmi2FreeFMUstateTYPE = fn(fmi2Component, *mut fmi2FMUstate) -> fmi2Status;
    /// `fmi2SerializedFMUstateSize(c, state, &size)`.
    fmi2SerializedFMUstateSize: fmi2SerializedFMUstateSizeTYPE =
        fn(fmi2Component, fmi2FMUstate, *mut usize) -> fmi2Status;
    /// `fmi2SerializeFMUstate(c, state, bytes[], size)`.
    fmi2SerializeFMUstate: fmi2SerializeFMUstateTYPE =
        fn(fmi2Component, fmi2FMUstate, *mut fmi2Byte, usize) -> fmi2Status;
    /// `fmi2DeSerializeFMUstate(c, bytes[], size, &state)`.
    fmi2DeSerializeFMUstate: fmi2DeSerializeFMUstateTYPE =
        fn(fmi2Component, *const fmi2Byte, usize, *mut fmi2FMUstate) -> fmi2Status;
    /// `fmi2GetDirectionalDerivative(c, vUnknown_ref[], nUnknown, vKnown_ref[], nKnown,
    /// dvKnown[], dvUnknown[])`.
    fmi2GetDirectionalDerivative: fmi2GetDirectionalDerivativeTYPE = fn(
        fmi2Component,
        *const fmi2ValueReference,
        usize,
        *const fmi2ValueReference,
        usize,
        *const fmi2Real,
        *mut fmi2Real,
    ) -> fmi2Status;

    // Model Exchange functions.
    /// `fmi2EnterEventMode(c)`.
    fmi2EnterEventMode: fmi2EnterEventModeTYPE = fn(fmi2Component) -> fmi2Status;
    /// `fmi2NewDiscreteStates(c, &eventInfo)`.
    fmi2NewDiscreteStates: fmi2NewDiscreteStatesTYPE =
        fn(fmi2Component, *mut fmi2EventInfo) -> fmi2Status;
    /// `fmi2EnterContinuousTimeMode(c)`.
    fmi2EnterContinuousTimeMode: fmi2EnterContinuousTimeModeTYPE = fn(fmi2Component) -> fmi2Status;
    /// `fmi2CompletedIntegratorStep(c, noSetFMUStatePriorToCurrentPoint, &enterEventMode,
    /// &terminateSimulation)`.
    fmi2CompletedIntegratorStep: fmi2CompletedIntegratorStepTYPE =
        fn(fmi2Component, fmi2Boolean, *mut fmi2Boolean, *mut fmi2Boolean) -> fmi2Status;
    /// `fmi2SetTime(c, time)`.
    fmi2SetTime: fmi2SetTimeTYPE = fn(fmi2Component, fmi2Real) -> fmi2Status;
    /// `fmi2SetContinuousStates(c, x[], nx)`.
    fmi2SetContinuousStates: fmi2SetContinuousStatesTYPE =
        fn(fmi2Component, *const fmi2Real, usize) -> fmi2Status;
    /// `fmi2GetDerivatives(c, derivatives[], nx)`.
    fmi2GetDerivatives: fmi2GetDerivativesTYPE =
        fn(fmi2Component, *mut fmi2Real, usize) -> fmi2Status;
    /// `fmi2GetEventIndicators(c, eventIndicators[], ni)`.
    fmi2GetEventIndicators: fmi2GetEventIndicatorsTYPE =
        fn(fmi2Component, *mut fmi2Real, usize) -> fmi2Status;
    /// `fmi2GetContinuousStates(c, x[], nx)`.
    fmi2GetContinuousStates: fmi2GetContinuousStatesTYPE =
        fn(fmi2Component, *mut fmi2Real, usize) -> fmi2Status;
    /// `fmi2GetNominalsOfContinuousStates(c, x_nominal[], nx)`.
    fmi2GetNominalsOfContinuousStates: fmi2GetNominalsOfContinuousStatesTYPE =
        fn(fmi2Component, *mut fmi2Real, usize) -> fmi2Status;

    // Co-Simulation functions.
    /// `fmi2SetRealInputDerivatives(c, vr[], nvr, order[], value[])`.
    fmi2SetRealInputDerivatives: fmi2SetRealInputDerivativesTYPE = fn(
        fmi2Component,
        *const fmi2ValueReference,
        usize,
        *const fmi2Integer,
        *const fmi2Real,
    ) -> fmi2Status;
    /// `fmi2GetRealOutputDerivatives(c, vr[], nvr, order[], value[])`.
    fmi2GetRealOutputDerivatives: fmi2GetRealOutputDerivativesTYPE = fn(
        fmi2Component,
        *const fmi2ValueReference,
        usize,
        *const fmi2Integer,
        *mut fmi2Real,
    ) -> fmi2Status;
    /// `fmi2DoStep(c, currentCommunicationPoint, communicationStepSize,
    /// noSetFMUStatePriorToCurrentPoint)`.
    fmi2DoStep: fmi2DoStepTYPE = fn(fmi2Component, fmi2Real, fmi2Real, fmi2Boolean) -> fmi2Status;
    /// `fmi2CancelStep(c)`.
    fmi2CancelStep: fmi2CancelStepTYPE = fn(fmi2Component) -> fmi2Status;
    /// `fmi2GetStatus(c, kind, &value)`.
    fmi2GetStatus: fmi2GetStatusTYPE =
        fn(fmi2Component, fmi2StatusKind, *mut fmi2Status) -> fmi2Status;
    /// `fmi2GetRealStatus(c, kind, &value)`.
    fmi2GetRealStatus: fmi2GetRealStatusTYPE =
        fn(fmi2Component, fmi2StatusKind, *mut fmi2Real) -> fmi2Status;
    /// `fmi2GetIntegerStatus(c, kind, &value)`.
    fmi2GetIntegerStatus: fmi2GetIntegerStatusTYPE =
        fn(fmi2Component, fmi2StatusKind, *mut fmi2Integer) -> fmi2Status;
    /// `fmi2GetBooleanStatus(c, kind, &value)`.
    fmi2GetBooleanStatus: fmi2GetBooleanStatusTYPE =
        fn(fmi2Component, fmi2StatusKind, *mut fmi2Boolean) -> fmi2Status;
    /// `fmi2GetStringStatus(c, kind, &value)`.
    fmi2GetStringStatus: fmi2GetStringStatusTYPE =
        fn(fmi2Component, fmi2StatusKind, *mut fmi2String) -> fmi2Status;
}

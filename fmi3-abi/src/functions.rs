//! The 75 function types of `fmi3FunctionTypes.h`, as Rust function-pointer types.
//!
//! As in `fmi2-abi`, the list is written once, in the macro call below, which produces the
//! types, the exporter's compile-time check ([`assert_exports!`](crate::assert_exports)) and
//! [`FUNCTION_NAMES`], so a function cannot be added to one and forgotten in another. Pointer
//! arguments the standard declares as arrays are pointers here; nullable callbacks are `Option`.

#![allow(non_camel_case_types)]

use crate::types::*;

macro_rules! fmi3_functions {
    ($($(#[$doc:meta])* $name:ident: $ty:ident = fn($($arg:ty),* $(,)?) $(-> $ret:ty)?;)*) => {
        $(
            $(#[$doc])*
            pub type $ty = unsafe extern "C" fn($($arg),*) $(-> $ret)?;
        )*

        /// The C names of every function `fmi3Functions.h` declares, in its order: what an
        /// FMU's shared library must export (FMI 3.0 §2.5, interface types it does not
        /// support included).
        pub const FUNCTION_NAMES: &[&str] = &[$(stringify!($name)),*];

        /// Checks at compile time that the calling module defines every function of
        /// `fmi3Functions.h` with exactly its C signature (see `fmi2_abi::assert_exports!`).
        #[macro_export]
        macro_rules! assert_exports {
            () => {
                $(const _: Option<$crate::$ty> = Some($name);)*
            };
        }
    };
}

fmi3_functions! {
    // Inquire version and set debug logging.
    /// `fmi3GetVersion`: `"3.0"`.
    fmi3GetVersion: fmi3GetVersionTYPE = fn() -> *const fmi3Char;
    /// `fmi3SetDebugLogging(instance, loggingOn, nCategories, categories[])`.
    fmi3SetDebugLogging: fmi3SetDebugLoggingTYPE =
        fn(fmi3Instance, fmi3Boolean, usize, *const fmi3String) -> fmi3Status;
    // Creation and destruction of instances.
    /// `fmi3InstantiateModelExchange(instanceName, instantiationToken, resourcePath, visible,
    /// loggingOn, instanceEnvironment, logMessage)`.
    fmi3InstantiateModelExchange: fmi3InstantiateModelExchangeTYPE = fn(
        fmi3String, fmi3String, fmi3String, fmi3Boolean, fmi3Boolean,
        fmi3InstanceEnvironment, Option<fmi3LogMessageCallback>,
    ) -> fmi3Instance;
    /// `fmi3InstantiateCoSimulation(instanceName, instantiationToken, resourcePath, visible,
    /// loggingOn, eventModeUsed, earlyReturnAllowed, requiredIntermediateVariables[],
    /// nRequiredIntermediateVariables, instanceEnvironment, logMessage, intermediateUpdate)`.
    fmi3InstantiateCoSimulation: fmi3InstantiateCoSimulationTYPE = fn(
        fmi3String, fmi3String, fmi3String, fmi3Boolean, fmi3Boolean, fmi3Boolean, fmi3Boolean,
        *const fmi3ValueReference, usize, fmi3InstanceEnvironment,
        Option<fmi3LogMessageCallback>, Option<fmi3IntermediateUpdateCallback>,
    ) -> fmi3Instance;
    /// `fmi3InstantiateScheduledExecution(instanceName, instantiationToken, resourcePath,
    /// visible, loggingOn, instanceEnvironment, logMessage, clockUpdate, lockPreemption,
    /// unlockPreemption)`.
    fmi3InstantiateScheduledExecution: fmi3InstantiateScheduledExecutionTYPE = fn(
        fmi3String, fmi3String, fmi3String, fmi3Boolean, fmi3Boolean,
        fmi3InstanceEnvironment, Option<fmi3LogMessageCallback>,
        Option<fmi3ClockUpdateCallback>, Option<fmi3LockPreemptionCallback>,
        Option<fmi3UnlockPreemptionCallback>,
    ) -> fmi3Instance;
    /// `fmi3FreeInstance(instance)`.
    fmi3FreeInstance: fmi3FreeInstanceTYPE = fn(fmi3Instance);
    // Enter and exit initialization mode, enter event mode, terminate and reset.
    /// `fmi3EnterInitializationMode(instance, toleranceDefined, tolerance, startTime,
    /// stopTimeDefined, stopTime)`.
    fmi3EnterInitializationMode: fmi3EnterInitializationModeTYPE = fn(
        fmi3Instance, fmi3Boolean, fmi3Float64, fmi3Float64, fmi3Boolean, fmi3Float64,
    ) -> fmi3Status;
    /// `fmi3ExitInitializationMode(instance)`.
    fmi3ExitInitializationMode: fmi3ExitInitializationModeTYPE = fn(fmi3Instance) -> fmi3Status;
    /// `fmi3EnterEventMode(instance)`.
    fmi3EnterEventMode: fmi3EnterEventModeTYPE = fn(fmi3Instance) -> fmi3Status;
    /// `fmi3Terminate(instance)`.
    fmi3Terminate: fmi3TerminateTYPE = fn(fmi3Instance) -> fmi3Status;
    /// `fmi3Reset(instance)`.
    fmi3Reset: fmi3ResetTYPE = fn(fmi3Instance) -> fmi3Status;
    // Getting variable values: (instance, vr[], nvr, values[], nValues).
    /// `fmi3GetFloat32`.
    fmi3GetFloat32: fmi3GetFloat32TYPE =
        fn(fmi3Instance, *const fmi3ValueReference, usize, *mut fmi3Float32, usize) -> fmi3Status;
    /// `fmi3GetFloat64`.
    fmi3GetFloat64: fmi3GetFloat64TYPE =
        fn(fmi3Instance, *const fmi3ValueReference, usize, *mut fmi3Float64, usize) -> fmi3Status;
    /// `fmi3GetInt8`.
    fmi3GetInt8: fmi3GetInt8TYPE =
        fn(fmi3Instance, *const fmi3ValueReference, usize, *mut fmi3Int8, usize) -> fmi3Status;
    /// `fmi3GetUInt8`.
    fmi3GetUInt8: fmi3GetUInt8TYPE =
        fn(fmi3Instance, *const fmi3ValueReference, usize, *mut fmi3UInt8, usize) -> fmi3Status;
    /// `fmi3GetInt16`.
    fmi3GetInt16: fmi3GetInt16TYPE =
        fn(fmi3Instance, *const fmi3ValueReference, usize, *mut fmi3Int16, usize) -> fmi3Status;
    /// `fmi3GetUInt16`.
    fmi3GetUInt16: fmi3GetUInt16TYPE =
        fn(fmi3Instance, *const fmi3ValueReference, usize, *mut fmi3UInt16, usize) -> fmi3Status;
    /// `fmi3GetInt32`.
    fmi3GetInt32: fmi3GetInt32TYPE =
        fn(fmi3Instance, *const fmi3ValueReference, usize, *mut fmi3Int32, usize) -> fmi3Status;
    /// `fmi3GetUInt32`.
    fmi3GetUInt32: fmi3GetUInt32TYPE =
        fn(fmi3Instance, *const fmi3ValueReference, usize, *mut fmi3UInt32, usize) -> fmi3Status;
    /// `fmi3GetInt64`.
    fmi3GetInt64: fmi3GetInt64TYPE =
        fn(fmi3Instance, *const fmi3ValueReference, usize, *mut fmi3Int64, usize) -> fmi3Status;
    /// `fmi3GetUInt64`.
    fmi3GetUInt64: fmi3GetUInt64TYPE =
        fn(fmi3Instance, *const fmi3ValueReference, usize, *mut fmi3UInt64, usize) -> fmi3Status;
    /// `fmi3GetBoolean`.
    fmi3GetBoolean: fmi3GetBooleanTYPE =
        fn(fmi3Instance, *const fmi3ValueReference, usize, *mut fmi3Boolean, usize) -> fmi3Status;
    /// `fmi3GetString`.
    fmi3GetString: fmi3GetStringTYPE =
        fn(fmi3Instance, *const fmi3ValueReference, usize, *mut fmi3String, usize) -> fmi3Status;
    /// `fmi3GetBinary(instance, vr[], nvr, valueSizes[], values[], nValues)`.
    fmi3GetBinary: fmi3GetBinaryTYPE = fn(
        fmi3Instance, *const fmi3ValueReference, usize, *mut usize, *mut fmi3Binary, usize,
    ) -> fmi3Status;
    /// `fmi3GetClock(instance, vr[], nvr, values[])`.
    fmi3GetClock: fmi3GetClockTYPE =
        fn(fmi3Instance, *const fmi3ValueReference, usize, *mut fmi3Clock) -> fmi3Status;
    // Setting variable values.
    /// `fmi3SetFloat32`.
    fmi3SetFloat32: fmi3SetFloat32TYPE =
        fn(fmi3Instance, *const fmi3ValueReference, usize, *const fmi3Float32, usize) -> fmi3Status;
    /// `fmi3SetFloat64`.
    fmi3SetFloat64: fmi3SetFloat64TYPE =
        fn(fmi3Instance, *const fmi3ValueReference, usize, *const fmi3Float64, usize) -> fmi3Status;
    /// `fmi3SetInt8`.
    fmi3SetInt8: fmi3SetInt8TYPE =
        fn(fmi3Instance, *const fmi3ValueReference, usize, *const fmi3Int8, usize) -> fmi3Status;
    /// `fmi3SetUInt8`.
    fmi3SetUInt8: fmi3SetUInt8TYPE =
        fn(fmi3Instance, *const fmi3ValueReference, usize, *const fmi3UInt8, usize) -> fmi3Status;
    /// `fmi3SetInt16`.
    fmi3SetInt16: fmi3SetInt16TYPE =
        fn(fmi3Instance, *const fmi3ValueReference, usize, *const fmi3Int16, usize) -> fmi3Status;
    /// `fmi3SetUInt16`.
    fmi3SetUInt16: fmi3SetUInt16TYPE =
        fn(fmi3Instance, *const fmi3ValueReference, usize, *const fmi3UInt16, usize) -> fmi3Status;
    /// `fmi3SetInt32`.
    fmi3SetInt32: fmi3SetInt32TYPE =
        fn(fmi3Instance, *const fmi3ValueReference, usize, *const fmi3Int32, usize) -> fmi3Status;
    /// `fmi3SetUInt32`.
    fmi3SetUInt32: fmi3SetUInt32TYPE =
        fn(fmi3Instance, *const fmi3ValueReference, usize, *const fmi3UInt32, usize) -> fmi3Status;
    /// `fmi3SetInt64`.
    fmi3SetInt64: fmi3SetInt64TYPE =
        fn(fmi3Instance, *const fmi3ValueReference, usize, *const fmi3Int64, usize) -> fmi3Status;
    /// `fmi3SetUInt64`.
    fmi3SetUInt64: fmi3SetUInt64TYPE =
        fn(fmi3Instance, *const fmi3ValueReference, usize, *const fmi3UInt64, usize) -> fmi3Status;
    /// `fmi3SetBoolean`.
    fmi3SetBoolean: fmi3SetBooleanTYPE =
        fn(fmi3Instance, *const fmi3ValueReference, usize, *const fmi3Boolean, usize) -> fmi3Status;
    /// `fmi3SetString`.
    fmi3SetString: fmi3SetStringTYPE =
        fn(fmi3Instance, *const fmi3ValueReference, usize, *const fmi3String, usize) -> fmi3Status;
    /// `fmi3SetBinary(instance, vr[], nvr, valueSizes[], values[], nValues)`.
    fmi3SetBinary: fmi3SetBinaryTYPE = fn(
        fmi3Instance, *const fmi3ValueReference, usize, *const usize, *const fmi3Binary, usize,
    ) -> fmi3Status;
    /// `fmi3SetClock(instance, vr[], nvr, values[])`.
    fmi3SetClock: fmi3SetClockTYPE =
        fn(fmi3Instance, *const fmi3ValueReference, usize, *const fmi3Clock) -> fmi3Status;
    // Getting variable dependency information.
    /// `fmi3GetNumberOfVariableDependencies(instance, vr, *nDependencies)`.
    fmi3GetNumberOfVariableDependencies: fmi3GetNumberOfVariableDependenciesTYPE =
        fn(fmi3Instance, fmi3ValueReference, *mut usize) -> fmi3Status;
    /// `fmi3GetVariableDependencies(instance, dependent, elementIndicesOfDependent[],
    /// independents[], elementIndicesOfIndependents[], dependencyKinds[], nDependencies)`.
    fmi3GetVariableDependencies: fmi3GetVariableDependenciesTYPE = fn(
        fmi3Instance, fmi3ValueReference, *mut usize, *mut fmi3ValueReference, *mut usize,
        *mut fmi3DependencyKind, usize,
    ) -> fmi3Status;
    // Getting and setting the internal FMU state.
    /// `fmi3GetFMUState(instance, *FMUState)`.
    fmi3GetFMUState: fmi3GetFMUStateTYPE = fn(fmi3Instance, *mut fmi3FMUState) -> fmi3Status;
    /// `fmi3SetFMUState(instance, FMUState)`.
    fmi3SetFMUState: fmi3SetFMUStateTYPE = fn(fmi3Instance, fmi3FMUState) -> fmi3Status;
    /// `fmi3FreeFMUState(instance, *FMUState)`.
    fmi3FreeFMUState: fmi3FreeFMUStateTYPE = fn(fmi3Instance, *mut fmi3FMUState) -> fmi3Status;
    /// `fmi3SerializedFMUStateSize(instance, FMUState, *size)`.
    fmi3SerializedFMUStateSize: fmi3SerializedFMUStateSizeTYPE =
        fn(fmi3Instance, fmi3FMUState, *mut usize) -> fmi3Status;
    /// `fmi3SerializeFMUState(instance, FMUState, serializedState[], size)`.
    fmi3SerializeFMUState: fmi3SerializeFMUStateTYPE =
        fn(fmi3Instance, fmi3FMUState, *mut fmi3Byte, usize) -> fmi3Status;
    /// `fmi3DeserializeFMUState(instance, serializedState[], size, *FMUState)`.
    fmi3DeserializeFMUState: fmi3DeserializeFMUStateTYPE =
        fn(fmi3Instance, *const fmi3Byte, usize, *mut fmi3FMUState) -> fmi3Status;
    // Getting partial derivatives.
    /// `fmi3GetDirectionalDerivative(instance, unknowns[], nUnknowns, knowns[], nKnowns,
    /// seed[], nSeed, sensitivity[], nSensitivity)`.
    fmi3GetDirectionalDerivative: fmi3GetDirectionalDerivativeTYPE = fn(
        fmi3Instance, *const fmi3ValueReference, usize, *const fmi3ValueReference, usize,
        *const fmi3Float64, usize, *mut fmi3Float64, usize,
    ) -> fmi3Status;
    /// `fmi3GetAdjointDerivative` (arguments as the directional derivative's).
    fmi3GetAdjointDerivative: fmi3GetAdjointDerivativeTYPE = fn(
        fmi3Instance, *const fmi3ValueReference, usize, *const fmi3ValueReference, usize,
        *const fmi3Float64, usize, *mut fmi3Float64, usize,
    ) -> fmi3Status;
    // Entering and exiting the Configuration or Reconfiguration Mode.
    /// `fmi3EnterConfigurationMode(instance)`.
    fmi3EnterConfigurationMode: fmi3EnterConfigurationModeTYPE = fn(fmi3Instance) -> fmi3Status;
    /// `fmi3ExitConfigurationMode(instance)`.
    fmi3ExitConfigurationMode: fmi3ExitConfigurationModeTYPE = fn(fmi3Instance) -> fmi3Status;
    // Clock related functions.
    /// `fmi3GetIntervalDecimal(instance, vr[], nvr, intervals[], qualifiers[])`.
    fmi3GetIntervalDecimal: fmi3GetIntervalDecimalTYPE = fn(
        fmi3Instance, *const fmi3ValueReference, usize, *mut fmi3Float64,
        *mut fmi3IntervalQualifier,
    ) -> fmi3Status;
    /// `fmi3GetIntervalFraction(instance, vr[], nvr, counters[], resolutions[], qualifiers[])`.
    fmi3GetIntervalFraction: fmi3GetIntervalFractionTYPE = fn(
        fmi3Instance, *const fmi3ValueReference, usize, *mut fmi3UInt64, *mut fmi3UInt64,
        *mut fmi3IntervalQualifier,
    ) -> fmi3Status;
    /// `fmi3GetShiftDecimal(instance, vr[], nvr, shifts[])`.
    fmi3GetShiftDecimal: fmi3GetShiftDecimalTYPE =
        fn(fmi3Instance, *const fmi3ValueReference, usize, *mut fmi3Float64) -> fmi3Status;
    /// `fmi3GetShiftFraction(instance, vr[], nvr, counters[], resolutions[])`.
    fmi3GetShiftFraction: fmi3GetShiftFractionTYPE = fn(
        fmi3Instance, *const fmi3ValueReference, usize, *mut fmi3UInt64, *mut fmi3UInt64,
    ) -> fmi3Status;
    /// `fmi3SetIntervalDecimal(instance, vr[], nvr, intervals[])`.
    fmi3SetIntervalDecimal: fmi3SetIntervalDecimalTYPE =
        fn(fmi3Instance, *const fmi3ValueReference, usize, *const fmi3Float64) -> fmi3Status;
    /// `fmi3SetIntervalFraction(instance, vr[], nvr, counters[], resolutions[])`.
    fmi3SetIntervalFraction: fmi3SetIntervalFractionTYPE = fn(
        fmi3Instance, *const fmi3ValueReference, usize, *const fmi3UInt64, *const fmi3UInt64,
    ) -> fmi3Status;
    /// `fmi3SetShiftDecimal(instance, vr[], nvr, shifts[])`.
    fmi3SetShiftDecimal: fmi3SetShiftDecimalTYPE =
        fn(fmi3Instance, *const fmi3ValueReference, usize, *const fmi3Float64) -> fmi3Status;
    /// `fmi3SetShiftFraction(instance, vr[], nvr, counters[], resolutions[])`.
    fmi3SetShiftFraction: fmi3SetShiftFractionTYPE = fn(
        fmi3Instance, *const fmi3ValueReference, usize, *const fmi3UInt64, *const fmi3UInt64,
    ) -> fmi3Status;
    /// `fmi3EvaluateDiscreteStates(instance)`.
    fmi3EvaluateDiscreteStates: fmi3EvaluateDiscreteStatesTYPE = fn(fmi3Instance) -> fmi3Status;
    /// `fmi3UpdateDiscreteStates(instance, *discreteStatesNeedUpdate, *terminateSimulation,
    /// *nominalsOfContinuousStatesChanged, *valuesOfContinuousStatesChanged,
    /// *nextEventTimeDefined, *nextEventTime)`.
    fmi3UpdateDiscreteStates: fmi3UpdateDiscreteStatesTYPE = fn(
        fmi3Instance, *mut fmi3Boolean, *mut fmi3Boolean, *mut fmi3Boolean, *mut fmi3Boolean,
        *mut fmi3Boolean, *mut fmi3Float64,
    ) -> fmi3Status;
    // Model Exchange.
    /// `fmi3EnterContinuousTimeMode(instance)`.
    fmi3EnterContinuousTimeMode: fmi3EnterContinuousTimeModeTYPE = fn(fmi3Instance) -> fmi3Status;
    /// `fmi3CompletedIntegratorStep(instance, noSetFMUStatePriorToCurrentPoint,
    /// *enterEventMode, *terminateSimulation)`.
    fmi3CompletedIntegratorStep: fmi3CompletedIntegratorStepTYPE =
        fn(fmi3Instance, fmi3Boolean, *mut fmi3Boolean, *mut fmi3Boolean) -> fmi3Status;
    /// `fmi3SetTime(instance, time)`.
    fmi3SetTime: fmi3SetTimeTYPE = fn(fmi3Instance, fmi3Float64) -> fmi3Status;
    /// `fmi3SetContinuousStates(instance, continuousStates[], nContinuousStates)`.
    fmi3SetContinuousStates: fmi3SetContinuousStatesTYPE =
        fn(fmi3Instance, *const fmi3Float64, usize) -> fmi3Status;
    /// `fmi3GetContinuousStateDerivatives(instance, derivatives[], nContinuousStates)`.
    fmi3GetContinuousStateDerivatives: fmi3GetContinuousStateDerivativesTYPE =
        fn(fmi3Instance, *mut fmi3Float64, usize) -> fmi3Status;
    /// `fmi3GetEventIndicators(instance, eventIndicators[], nEventIndicators)`.
    fmi3GetEventIndicators: fmi3GetEventIndicatorsTYPE =
        fn(fmi3Instance, *mut fmi3Float64, usize) -> fmi3Status;
    /// `fmi3GetContinuousStates(instance, continuousStates[], nContinuousStates)`.
    fmi3GetContinuousStates: fmi3GetContinuousStatesTYPE =
        fn(fmi3Instance, *mut fmi3Float64, usize) -> fmi3Status;
    /// `fmi3GetNominalsOfContinuousStates(instance, nominals[], nContinuousStates)`.
    fmi3GetNominalsOfContinuousStates: fmi3GetNominalsOfContinuousStatesTYPE =
        fn(fmi3Instance, *mut fmi3Float64, usize) -> fmi3Status;
    /// `fmi3GetNumberOfEventIndicators(instance, *nEventIndicators)`.
    fmi3GetNumberOfEventIndicators: fmi3GetNumberOfEventIndicatorsTYPE =
        fn(fmi3Instance, *mut usize) -> fmi3Status;
    /// `fmi3GetNumberOfContinuousStates(instance, *nContinuousStates)`.
    fmi3GetNumberOfContinuousStates: fmi3GetNumberOfContinuousStatesTYPE =
        fn(fmi3Instance, *mut usize) -> fmi3Status;
    // Co-Simulation.
    /// `fmi3EnterStepMode(instance)`.
    fmi3EnterStepMode: fmi3EnterStepModeTYPE = fn(fmi3Instance) -> fmi3Status;
    /// `fmi3GetOutputDerivatives(instance, vr[], nvr, orders[], values[], nValues)`.
    fmi3GetOutputDerivatives: fmi3GetOutputDerivativesTYPE = fn(
        fmi3Instance, *const fmi3ValueReference, usize, *const fmi3Int32, *mut fmi3Float64,
        usize,
    ) -> fmi3Status;
    /// `fmi3DoStep(instance, currentCommunicationPoint, communicationStepSize,
    /// noSetFMUStatePriorToCurrentPoint, *eventHandlingNeeded, *terminateSimulation,
    /// *earlyReturn, *lastSuccessfulTime)`.
    fmi3DoStep: fmi3DoStepTYPE = fn(
        fmi3Instance, fmi3Float64, fmi3Float64, fmi3Boolean, *mut fmi3Boolean, *mut fmi3Boolean,
        *mut fmi3Boolean, *mut fmi3Float64,
    ) -> fmi3Status;
    // Scheduled Execution.
    /// `fmi3ActivateModelPartition(instance, clockReference, activationTime)`.
    fmi3ActivateModelPartition: fmi3ActivateModelPartitionTYPE =
        fn(fmi3Instance, fmi3ValueReference, fmi3Float64) -> fmi3Status;
}

#[cfg(test)]
mod tests {
    #[test]
    fn the_header_declares_75_functions() {
        assert_eq!(super::FUNCTION_NAMES.len(), 75);
        let mut names = super::FUNCTION_NAMES.to_vec();
        names.sort_unstable();
        names.dedup();
        assert_eq!(names.len(), 75);
    }
}

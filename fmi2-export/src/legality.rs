//! The one table of legal calls: which `fmi2*` function may be called in which phase.
//!
//! FMI 2.0 CS, section 4.2.4 (the state machine of the slave). The C layer looks every call up
//! here before it touches the instance ([`crate::capi`]), so no function body checks phases on
//! its own and no two functions can disagree about a phase. Rows follow the standard's
//! grouping; `Error` is the state after any fmi2Error (getters, Reset, FMU-state functions and
//! FreeInstance only), and `Fatal` accepts nothing but FreeInstance.

use crate::phase::Phase::{self, *};

/// Every function of the C API that operates on an instance.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[allow(missing_docs)]
pub enum Call {
    SetDebugLogging,
    SetupExperiment,
    EnterInitializationMode,
    ExitInitializationMode,
    Terminate,
    Reset,
    GetReal,
    GetInteger,
    GetBoolean,
    GetString,
    SetReal,
    SetInteger,
    SetBoolean,
    SetString,
    GetFMUstate,
    SetFMUstate,
    FreeFMUstate,
    SerializedFMUstateSize,
    SerializeFMUstate,
    DeSerializeFMUstate,
    GetDirectionalDerivative,
    SetRealInputDerivatives,
    GetRealOutputDerivatives,
    DoStep,
    CancelStep,
    GetStatus,
    GetRealStatus,
    GetIntegerStatus,
    GetBooleanStatus,
    GetStringStatus,
    /// Any Model Exchange function (always an error for a CS-only FMU, in any live phase).
    ModelExchange,
}

/// Phases in which getters work.
const GETTABLE: &[Phase] = &[
    InitializationMode,
    StepComplete,
    StepFailed,
    StepCanceled,
    Terminated,
    Error,
];
/// Phases in which setters work.
const SETTABLE: &[Phase] = &[Instantiated, InitializationMode, StepComplete];
/// Every phase after instantiation except Fatal.
const ANY: &[Phase] = &[
    Instantiated,
    InitializationMode,
    StepComplete,
    StepFailed,
    StepCanceled,
    Terminated,
    Error,
];
/// Phases in which the Get*Status functions work (StepInProgress never persists).
const STATUS: &[Phase] = &[StepComplete, StepFailed, Terminated];
/// Phases in which GetRealOutputDerivatives works.
const OUTPUT_DERIVATIVES: &[Phase] = &[StepComplete, StepFailed, StepCanceled, Terminated];

impl Call {
    /// The phases in which this call is legal.
    pub fn allowed(self) -> &'static [Phase] {
        use Call::*;
        match self {
            SetDebugLogging | Reset | ModelExchange => ANY,
            GetFMUstate | SetFMUstate | FreeFMUstate => ANY,
            SerializedFMUstateSize | SerializeFMUstate | DeSerializeFMUstate => ANY,
            SetupExperiment | EnterInitializationMode => &[Instantiated],
            ExitInitializationMode => &[InitializationMode],
            Terminate => &[StepComplete, StepFailed],
            GetReal | GetInteger | GetBoolean | GetString | GetDirectionalDerivative => GETTABLE,
            SetReal | SetInteger | SetBoolean | SetString | SetRealInputDerivatives => SETTABLE,
            GetRealOutputDerivatives => OUTPUT_DERIVATIVES,
            DoStep => &[StepComplete],
            // Steps are synchronous: there is never a StepInProgress to cancel.
            CancelStep => &[],
            GetStatus | GetRealStatus | GetIntegerStatus | GetBooleanStatus | GetStringStatus => {
                STATUS
            }
        }
    }

    /// Whether the call is legal in `phase`.
    pub fn legal_in(self, phase: Phase) -> bool {
        self.allowed().contains(&phase)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_table_matches_the_standard() {
        // Spot checks against FMI 2.0 CS fig. 8 / table 4.2.4.
        assert!(Call::DoStep.legal_in(StepComplete));
        assert!(!Call::DoStep.legal_in(InitializationMode));
        assert!(Call::SetReal.legal_in(Instantiated));
        assert!(!Call::SetReal.legal_in(Terminated));
        assert!(Call::GetReal.legal_in(Error));
        assert!(!Call::GetReal.legal_in(Instantiated));
        assert!(Call::Reset.legal_in(Error));
        assert!(!Call::ExitInitializationMode.legal_in(Instantiated));
        // Nothing is legal after a fatal error (FreeInstance takes no table entry).
        for call in [Call::Reset, Call::GetReal, Call::SetFMUstate, Call::DoStep] {
            assert!(!call.legal_in(Fatal));
        }
    }
}

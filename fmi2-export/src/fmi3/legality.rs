//! The one table of legal calls for the FMI 3.0 C API: which `fmi3*` function may be called in
//! which phase, and the Step Mode rule, checked in one place ([`check`]) before any function
//! body runs.
//!
//! FMI 3.0 §4.2 (the Co-Simulation state machine without event mode, `hasEventMode="false"`):
//! the phases are [`crate::phase::Phase`]'s, StepComplete being Step Mode. Against the FMI 2
//! table ([`crate::legality`]) the getters are also legal in Instantiated (they return start
//! values), there is no SetupExperiment (EnterInitializationMode takes the experiment), and
//! functions this FMU does not provide are legal in every live phase so that their bodies can
//! say why they fail.

use crate::instance::{Failure, Instance, fail};
use crate::phase::Phase::{self, *};

/// Every function of the FMI 3 C API that operates on an instance, grouped as the table needs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Call {
    /// fmi3SetDebugLogging.
    SetDebugLogging,
    /// fmi3EnterInitializationMode.
    EnterInitializationMode,
    /// fmi3ExitInitializationMode.
    ExitInitializationMode,
    /// fmi3Terminate.
    Terminate,
    /// fmi3Reset.
    Reset,
    /// Any fmi3Get{Type} of variable values.
    Get,
    /// Any fmi3Set{Type} of variable values.
    Set,
    /// The six FMU-state functions.
    FmuState,
    /// fmi3DoStep.
    DoStep,
    /// A function of a feature this FMU does not provide (event mode, clocks, derivatives,
    /// dependencies, configuration mode, Model Exchange, Scheduled Execution): its body fails
    /// with the reason.
    Unsupported,
}

/// Every phase after instantiation except the poisoned one.
const ANY: &[Phase] = &[
    Instantiated,
    InitializationMode,
    StepComplete,
    StepFailed,
    StepCanceled,
    Terminated,
    Error,
];
/// Phases in which getters work (FMI 3: Instantiated too, returning start values).
const GETTABLE: &[Phase] = &[
    Instantiated,
    InitializationMode,
    StepComplete,
    StepFailed,
    Terminated,
    Error,
];
/// Phases in which setters work (FMI 3.0 §4.2: inputs and tunable parameters in Step Mode).
const SETTABLE: &[Phase] = &[Instantiated, InitializationMode, StepComplete];

impl Call {
    /// The phases in which this call is legal.
    pub fn allowed(self) -> &'static [Phase] {
        use Call::*;
        match self {
            SetDebugLogging | Reset | FmuState | Unsupported => ANY,
            EnterInitializationMode => &[Instantiated],
            ExitInitializationMode => &[InitializationMode],
            Terminate => &[StepComplete, StepFailed],
            Get => GETTABLE,
            Set => SETTABLE,
            DoStep => &[StepComplete],
        }
    }
}

/// Whether `call` is legal on `inst` now: its phase is in the table, and a getter does not
/// follow a set of an input in Step Mode without a DoStep in between (FMI 3.0 §4.2: "Calling
/// fmi3Get{VariableType} is not allowed after fmi3Set{VariableType} without calling fmi3DoStep
/// in between"). Sets of tunable parameters, and sets before Step Mode, do not count.
pub fn check(call: Call, inst: &Instance) -> Result<(), Failure> {
    inst.require(call.allowed())?;
    if call == Call::Get && inst.phase() == StepComplete && inst.inputs_set_in_step() {
        return fail(
            "Illegal call sequence. An input was set in Step Mode since the last fmi3DoStep; \
             FMI 3.0 allows no fmi3Get after fmi3Set without fmi3DoStep in between (this FMU \
             has no event mode to recompute outputs in).",
        );
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_table_differs_from_fmi2_where_the_standard_does() {
        assert!(Call::Get.allowed().contains(&Instantiated));
        assert!(!crate::legality::Call::GetReal.legal_in(Instantiated));
        assert!(!Call::DoStep.allowed().contains(&InitializationMode));
        assert!(Call::Set.allowed().contains(&StepComplete));
        assert!(!Call::Set.allowed().contains(&Terminated));
        for call in [Call::Reset, Call::Get, Call::FmuState, Call::DoStep] {
            assert!(!call.allowed().contains(&Fatal));
        }
    }
}

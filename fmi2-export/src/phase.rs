//! The phases of an FMI 2.0 Co-Simulation instance: the states of [`crate::instance`]'s
//! machine, named by the legal-call table ([`crate::legality`]) and stored in snapshots
//! ([`crate::snapshot`]), so they live below all three.

/// The FMI 2.0 CS phases (StepInProgress never persists: DoStep is synchronous).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Phase {
    /// After Instantiate or Reset.
    Instantiated,
    /// Between Enter- and ExitInitializationMode.
    InitializationMode,
    /// Ready for DoStep.
    StepComplete,
    /// A DoStep failed (reserved; failures currently go to `Error`).
    StepFailed,
    /// A step was cancelled (unreachable: no asynchronous steps).
    StepCanceled,
    /// After Terminate.
    Terminated,
    /// After any fmi2Error: getters, Reset, FMU-state functions and FreeInstance only.
    Error,
    /// After a contained panic: FreeInstance only.
    Fatal,
}

//! How a communication step ended, as the FMU reports it: completed, or the simulation ended
//! by the FMU. FMI 2.0 says the latter with fmi2Discard from `fmi2DoStep` followed by
//! `fmi2GetBooleanStatus(fmi2Terminated)` = fmi2True (§4.2.3); FMI 3.0 with the
//! `terminateSimulation` flag of `fmi3DoStep`. Both become [`StepStatus::Terminated`], so the
//! engine ends the run the same way for either.

use crate::logger::LogMessage;

/// The result of a step the FMU did not fail.
#[derive(Debug, Clone, PartialEq)]
pub enum StepStatus {
    Completed,
    /// The FMU ended the simulation: no further step is possible, the run ends at the step's
    /// start.
    Terminated(Termination),
}

/// The FMU's end of the simulation.
#[derive(Debug, Clone, PartialEq)]
pub struct Termination {
    /// What the FMU logged about it (its messages joined), or a sentence saying it logged
    /// nothing.
    pub reason: String,
    /// `fmi2LastSuccessfulTime`, when the FMU answers the inquiry: how far into the step it
    /// got before it ended.
    pub last_successful_time: Option<f64>,
}

impl Termination {
    /// The reason from the FMU's messages about the step.
    pub(crate) fn reason_of(messages: &[LogMessage]) -> String {
        let text: Vec<&str> = messages
            .iter()
            .map(|m| m.message.trim())
            .filter(|m| !m.is_empty())
            .collect();
        if text.is_empty() {
            "the FMU logged no reason".into()
        } else {
            text.join("; ")
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn message(text: &str) -> LogMessage {
        LogMessage {
            status: fmi2_abi::FMI2_DISCARD,
            category: "logStatusDiscard".into(),
            message: text.into(),
        }
    }

    #[test]
    fn the_reason_is_what_the_fmu_logged_or_says_it_logged_nothing() {
        assert_eq!(
            Termination::reason_of(&[message("end reached "), message(""), message("bye")]),
            "end reached; bye"
        );
        assert_eq!(Termination::reason_of(&[]), "the FMU logged no reason");
    }
}

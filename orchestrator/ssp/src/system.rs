//! An SSP system as the engine's [`System`]: what `cosim run system.ssp` runs.
//!
//! - every component becomes [`ComponentKind::Fmu`] with its `source` (an absolute path after
//!   [`super::read::open`]), its parameter bindings in order, and a step multiple of
//!   `osp:StepSizeHint / baseStepSize` (1 without a hint; a hint that is not a whole multiple of
//!   the base step is an error naming the component);
//! - every connection becomes a [`Connection`] from the start connector to the end connector,
//!   with its `ssc:LinearTransformation` as a [`Linear`] transform;
//! - the experiment is `DefaultExperiment startTime`/`stopTime` with the base step of
//!   `osp:FixedStepAlgorithm baseStepSize`. A missing stop time or base step is an error naming
//!   the file and the fix, unless the caller supplies it (`cosim run --stop-time`, `--step`).
//!
//! The algorithm is the caller's (libcosim's fixed-step master is Jacobi; `cosim run` defaults
//! to Gauss–Seidel, `--algorithm jacobi` reproduces libcosim).

use std::path::{Path, PathBuf};

use super::SystemFile;
use cosim_core::system::model::{
    Algorithm, Component, ComponentId, ComponentKind, Connection, Experiment, Linear, PortRef,
    Source, System,
};

/// What the caller supplies or overrides: the stop time and the base step (`None`: the file's).
#[derive(Debug, Clone, Copy, Default)]
pub struct Overrides {
    pub stop: Option<f64>,
    pub step: Option<f64>,
    pub algorithm: Algorithm,
}

/// Why an SSP system cannot be run as it is: each names the file and the fix.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SystemError {
    /// No stop time in the file nor from the caller.
    #[error(
        "{}: the DefaultExperiment has no stopTime; fix: pass --stop-time SECONDS or add \
         stopTime=\"…\" to <ssd:DefaultExperiment>",
        file.display()
    )]
    NoStopTime { file: PathBuf },
    /// No base step in the file nor from the caller.
    #[error(
        "{}: no base step (osp:FixedStepAlgorithm baseStepSize); fix: pass --step SECONDS or \
         add <ssc:Annotation type=\"com.opensimulationplatform\"><osp:Algorithm>\
         <osp:FixedStepAlgorithm baseStepSize=\"…\"/></osp:Algorithm></ssc:Annotation> to \
         <ssd:DefaultExperiment>",
        file.display()
    )]
    NoBaseStep { file: PathBuf },
    /// The base step is not positive and finite.
    #[error("{}: base step {step} s; fix: a positive step (--step)", file.display())]
    BadStep { file: PathBuf, step: f64 },
    /// The stop time is not after the start time.
    #[error(
        "{}: stop time {stop} s is not after the start time {start} s; fix: a later \
         stopTime (--stop-time)",
        file.display()
    )]
    BadStopTime {
        file: PathBuf,
        stop: f64,
        start: f64,
    },
    /// A component's step size hint is not a whole multiple of the base step.
    #[error(
        "{}: component '{component}': osp:StepSizeHint {hint} s is not a whole multiple \
         of the base step {step} s; fix: a hint of k·{step} s",
        file.display()
    )]
    FractionalHint {
        file: PathBuf,
        component: String,
        hint: f64,
        step: f64,
    },
}

/// Relative tolerance for a step size hint to count as a whole multiple of the base step.
const WHOLE: f64 = 1e-9;

/// The system an SSP file describes (`file` names it in errors).
pub fn to_system(
    ssp: &SystemFile,
    file: &Path,
    overrides: Overrides,
) -> Result<System, SystemError> {
    let file_buf = || file.to_path_buf();
    let stop = match overrides.stop.or(ssp.experiment.stop) {
        Some(t) => t,
        None => return Err(SystemError::NoStopTime { file: file_buf() }),
    };
    let step = match overrides.step.or(ssp.experiment.base_step) {
        Some(h) => h,
        None => return Err(SystemError::NoBaseStep { file: file_buf() }),
    };
    let start = ssp.experiment.start;
    if !(step.is_finite() && step > 0.0) {
        return Err(SystemError::BadStep {
            file: file_buf(),
            step,
        });
    }
    if !(stop.is_finite() && stop > start) {
        return Err(SystemError::BadStopTime {
            file: file_buf(),
            stop,
            start,
        });
    }
    let mut components = Vec::with_capacity(ssp.components.len());
    for c in &ssp.components {
        let step_multiple = match c.step_size_hint {
            None => 1,
            Some(hint) => {
                let m = (hint / step).round();
                if !(m >= 1.0
                    && m <= f64::from(u32::MAX)
                    && (hint - m * step).abs() <= WHOLE * hint)
                {
                    return Err(SystemError::FractionalHint {
                        file: file_buf(),
                        component: c.name.clone(),
                        hint,
                        step,
                    });
                }
                m as u32
            }
        };
        components.push(Component {
            id: ComponentId::new(&c.name),
            kind: ComponentKind::Fmu {
                path: c.source.clone(),
                parameters: c.parameters.clone(),
                step_multiple,
                hosting: c.hosting.clone().unwrap_or_default(),
            },
        });
    }
    let connections = ssp
        .connections
        .iter()
        .map(|c| Connection {
            from: Source::Port(PortRef::new(&c.start.0, &c.start.1)),
            to: PortRef::new(&c.end.0, &c.end.1),
            transform: c.transform.map(|l| Linear {
                factor: l.factor,
                offset: l.offset,
            }),
            // Checked by the reader against the .ssd's connectors (suppressUnitConversion).
            check_units: false,
        })
        .collect();
    Ok(System {
        components,
        connections,
        disturbances: Vec::new(),
        experiment: Experiment {
            start,
            stop,
            step,
            algorithm: overrides.algorithm,
        },
    })
}

/// Whether `path` names an SSP (an `.ssp` or `.ssd` file, or a folder holding
/// `SystemStructure.ssd`) rather than a scenario file.
pub fn is_ssp(path: &Path) -> bool {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    matches!(ext.as_deref(), Some("ssp" | "ssd"))
        || (path.is_dir() && path.join(super::read::DEFAULT_SSD).is_file())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate as ssp;
    use crate::Experiment as SspExperiment;
    use std::path::PathBuf;

    fn file(hint: Option<f64>, stop: Option<f64>, base: Option<f64>) -> SystemFile {
        SystemFile {
            name: "s".into(),
            system: "s".into(),
            components: vec![ssp::Component {
                name: "c".into(),
                source: PathBuf::from("/x/c.fmu"),
                connectors: Vec::new(),
                parameters: vec![("Kp".into(), ssp::ParameterValue::Real(2.0))],
                step_size_hint: hint,
                hosting: None,
            }],
            connections: vec![ssp::Connection {
                start: ("c".into(), "y".into()),
                end: ("c".into(), "u".into()),
                transform: Some(ssp::Linear {
                    factor: 2.0,
                    offset: 1.0,
                }),
            }],
            experiment: SspExperiment {
                start: 0.0,
                stop,
                base_step: base,
            },
        }
    }

    #[test]
    fn components_connections_and_experiment() {
        let s = to_system(
            &file(Some(0.03), Some(1.0), Some(0.01)),
            Path::new("a.ssp"),
            Overrides::default(),
        )
        .unwrap_or_else(|e| panic!("{e}"));
        let ComponentKind::Fmu {
            path,
            parameters,
            step_multiple,
            ..
        } = &s.components[0].kind
        else {
            panic!("an FMU")
        };
        assert_eq!((path.as_path(), *step_multiple), (Path::new("/x/c.fmu"), 3));
        assert_eq!(parameters.len(), 1);
        assert_eq!(s.connections[0].to, PortRef::new("c", "u"));
        assert_eq!(
            s.connections[0].transform,
            Some(Linear {
                factor: 2.0,
                offset: 1.0
            })
        );
        assert_eq!((s.experiment.stop, s.experiment.step), (1.0, 0.01));
    }

    #[test]
    fn missing_stop_or_step_and_fractional_hints_are_errors_with_the_fix() {
        let e = to_system(
            &file(None, None, Some(0.01)),
            Path::new("a.ssp"),
            Overrides::default(),
        )
        .unwrap_err()
        .to_string();
        assert!(e.starts_with("a.ssp: ") && e.contains("--stop-time"), "{e}");
        let e = to_system(
            &file(None, Some(1.0), None),
            Path::new("a.ssp"),
            Overrides::default(),
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("--step") && e.contains("baseStepSize"), "{e}");
        let ok = Overrides {
            stop: Some(2.0),
            step: Some(0.1),
            ..Overrides::default()
        };
        assert!(to_system(&file(None, None, None), Path::new("a.ssp"), ok).is_ok());
        let e = to_system(
            &file(Some(0.015), Some(1.0), Some(0.01)),
            Path::new("a.ssp"),
            Overrides::default(),
        )
        .unwrap_err()
        .to_string();
        assert!(
            e.contains("component 'c'") && e.contains("whole multiple"),
            "{e}"
        );
    }
}

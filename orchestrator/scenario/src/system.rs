//! A scenario as the system it describes: the legacy form (`[plant]`, `[[controller]]` with
//! `inputs`/`outputs`, `[[reference]]`, `[[disturbance]]`) and the general form (`[[fmu]]`,
//! `[[component]]`, `[[connection]]`), or a mix, into one [`cosim_core::system::model::System`].
//!
//! Naming: every port is `<component>.<variable>`, which is also its CSV column. The legacy
//! form maps onto it without renaming anything: the native plant is the component `plant`, the
//! references are the outputs of one source component `ref`, a controller is a component of its
//! name.

use cosim_core::system::model::{
    Component, ComponentId, ComponentKind, Connection, Disturbance, Experiment, Linear, PortRef,
    Source, SourceSignal, System,
};

use crate::Scenario;

/// The component name of the legacy `[plant]`.
pub const PLANT: &str = "plant";
/// The component name of the legacy `[[reference]]` entries.
pub const REFERENCES: &str = "ref";

fn source(text: &str) -> Source {
    if text == "time" {
        Source::Time
    } else {
        // Validated by `Scenario::validate`; a malformed one names no component.
        Source::Port(PortRef::parse(text).unwrap_or_else(|| PortRef::new(text, "")))
    }
}

fn port(text: &str) -> PortRef {
    PortRef::parse(text).unwrap_or_else(|| PortRef::new(text, ""))
}

/// The system a (validated) scenario describes. Component order: `ref` (when there are
/// references), `plant` (when there is one), the controllers, the `[[fmu]]` and the
/// `[[component]]` entries, each in file order. Connections: each controller's `inputs` then
/// `outputs` (in key order), controllers in file order, then the `[[connection]]` entries.
pub fn from_scenario(scenario: &Scenario) -> System {
    let mut components = Vec::new();
    let mut connections = Vec::new();
    if !scenario.references.is_empty() {
        components.push(Component {
            id: ComponentId::new(REFERENCES),
            kind: ComponentKind::Source(
                scenario
                    .references
                    .iter()
                    .map(|r| SourceSignal {
                        name: r.name.clone(),
                        unit: r.unit.clone(),
                        signal: r.signal,
                    })
                    .collect(),
            ),
        });
    }
    if let Some(plant) = &scenario.plant {
        components.push(Component {
            id: ComponentId::new(PLANT),
            kind: ComponentKind::NativePlant(Box::new(plant.clone())),
        });
    }
    for c in &scenario.controllers {
        components.push(Component {
            id: ComponentId::new(&c.name),
            kind: ComponentKind::Fmu {
                path: c.fmu.clone(),
                parameters: c.parameters.iter().map(|(k, v)| (k.clone(), *v)).collect(),
                step_multiple: c.step_multiple,
                hosting: c.hosting(),
            },
        });
        for (var, from) in &c.inputs {
            connections.push(Connection {
                from: source(from),
                to: PortRef::new(&c.name, var),
                transform: None,
                check_units: true,
            });
        }
        for (var, to) in &c.outputs {
            connections.push(Connection {
                from: Source::Port(PortRef::new(&c.name, var)),
                to: port(to),
                transform: None,
                check_units: true,
            });
        }
    }
    for f in &scenario.fmus {
        components.push(Component {
            id: ComponentId::new(&f.name),
            kind: ComponentKind::Fmu {
                path: f.path.clone(),
                parameters: f.parameters.iter().map(|(k, v)| (k.clone(), *v)).collect(),
                step_multiple: f.step_multiple,
                hosting: f.hosting(),
            },
        });
    }
    for c in &scenario.components {
        let kind = match (&c.fmu, &c.plant) {
            (_, Some(plant)) => ComponentKind::NativePlant(Box::new(plant.clone())),
            (path, None) => ComponentKind::Fmu {
                path: path.clone().unwrap_or_default(),
                parameters: c.parameters.iter().map(|(k, v)| (k.clone(), *v)).collect(),
                step_multiple: c.step_multiple,
                hosting: Default::default(),
            },
        };
        components.push(Component {
            id: ComponentId::new(&c.name),
            kind,
        });
    }
    for c in &scenario.connections {
        connections.push(Connection {
            from: source(&c.from),
            to: port(&c.to),
            transform: (c.factor.is_some() || c.offset.is_some()).then(|| Linear {
                factor: c.factor.unwrap_or(1.0),
                offset: c.offset.unwrap_or(0.0),
            }),
            check_units: true,
        });
    }
    let disturbances = scenario
        .disturbances
        .iter()
        .map(|d| Disturbance {
            to: port(&d.target),
            signal: d.signal,
        })
        .collect();
    System {
        components,
        connections,
        disturbances,
        experiment: Experiment {
            start: scenario.run.start_time,
            stop: scenario.run.stop_time,
            step: scenario.run.step,
            algorithm: scenario.run.algorithm,
        },
    }
}

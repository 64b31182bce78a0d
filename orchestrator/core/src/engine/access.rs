//! Values by name while a run goes: any bus signal, any variable a component has, inputs set
//! or held between steps. Names are the CSV's: `<component>.<variable>`.

use super::feed::Feed;
use super::{Engine, EngineError, Result, at};

/// Where a name points.
enum Target {
    /// A bound input of unit `unit` (index `input` in its binding order).
    Input { unit: usize, input: usize },
    /// A variable of unit `unit`, reached through the component.
    Variable { unit: usize, variable: String },
    /// A bus signal that is no input of a stepping component (time, outputs, sources).
    Bus(usize),
}

impl Engine {
    fn target(&self, name: &str) -> Result<Target> {
        for (unit, u) in self.units.iter().enumerate() {
            if let Some(variable) = name
                .strip_prefix(u.name.as_str())
                .and_then(|rest| rest.strip_prefix('.'))
            {
                if let Some(input) = u.input_names.iter().position(|n| n == variable) {
                    return Ok(Target::Input { unit, input });
                }
                if let Some(slot) = self.signals.iter().position(|s| s.name == name) {
                    return Ok(Target::Bus(slot));
                }
                return Ok(Target::Variable {
                    unit,
                    variable: variable.to_string(),
                });
            }
        }
        match self.signals.iter().position(|s| s.name == name) {
            Some(slot) => Ok(Target::Bus(slot)),
            None => Err(self.unknown(name)),
        }
    }

    fn unknown(&self, name: &str) -> EngineError {
        EngineError::UnknownName {
            context: format!("'{name}'"),
            message: format!(
                "no such signal or component variable; signals: {}; components: {}",
                self.signals
                    .iter()
                    .map(|s| s.name.as_str())
                    .collect::<Vec<_>>()
                    .join(", "),
                self.unit_names.join(", ")
            ),
        }
    }

    /// The current value of a signal or a component's variable: what the bus holds (the last
    /// row's values, or those published since), or what the component reports.
    pub fn get(&mut self, name: &str) -> Result<f64> {
        match self.target(name)? {
            Target::Bus(slot) => Ok(self.bus[slot]),
            Target::Input { unit, input } => {
                let u = &mut self.units[unit];
                let variable = u.input_names[input].clone();
                u.component
                    .get_variable(&variable)
                    .map_err(at(|| format!("'{name}'")))
            }
            Target::Variable { unit, variable } => self.units[unit]
                .component
                .get_variable(&variable)
                .map_err(at(|| format!("'{name}'"))),
        }
    }

    /// Sets an unconnected input (it then holds that value) or a tunable parameter, between
    /// steps. A connected input is refused: [`Engine::hold_input`] overrides it.
    pub fn set(&mut self, name: &str, value: f64) -> Result<()> {
        match self.target(name)? {
            Target::Input { unit, input } => {
                let feed = &self.units[unit].feeds[input];
                if let Feed::Sum {
                    terms,
                    disturbances,
                    ..
                } = feed
                    && terms.is_empty()
                    && disturbances.is_empty()
                {
                    return self.hold_input(name, value);
                }
                Err(EngineError::Invalid {
                    context: format!("'{name}'"),
                    message: "is fed by a connection: override it (hold_input / \
                              Session::override_input) instead"
                        .into(),
                })
            }
            Target::Variable { unit, variable } => self.units[unit]
                .component
                .set_variable(&variable, value)
                .map_err(at(|| format!("'{name}'"))),
            Target::Bus(_) => Err(EngineError::Invalid {
                context: format!("'{name}'"),
                message: "is an output or a source signal: only inputs and tunable parameters \
                          can be set"
                    .into(),
            }),
        }
    }

    /// Holds a connected (or unconnected) input at `value` from the next step on, until
    /// [`Engine::release_input`]; its applied-input column, if it has one, shows the value.
    pub fn hold_input(&mut self, name: &str, value: f64) -> Result<()> {
        let (unit, input) = self.input(name)?;
        let feed = &mut self.units[unit].feeds[input];
        let column = feed.column();
        let original = std::mem::replace(feed, Feed::Held { value, column });
        if !matches!(original, Feed::Held { .. }) {
            self.held.push(((unit, input), original));
        }
        Ok(())
    }

    /// Gives an input held by [`Engine::hold_input`] back to its connections.
    pub fn release_input(&mut self, name: &str) -> Result<()> {
        let (unit, input) = self.input(name)?;
        let Some(i) = self.held.iter().position(|(at, _)| *at == (unit, input)) else {
            return Err(EngineError::Invalid {
                context: format!("'{name}'"),
                message: "is not held: nothing to release".into(),
            });
        };
        let (_, original) = self.held.swap_remove(i);
        self.units[unit].feeds[input] = original;
        Ok(())
    }

    fn input(&self, name: &str) -> Result<(usize, usize)> {
        match self.target(name)? {
            Target::Input { unit, input } => Ok((unit, input)),
            _ => Err(EngineError::Invalid {
                context: format!("'{name}'"),
                message: "is not an input the engine feeds (an unconnected FMU input is set \
                          with set)"
                    .into(),
            }),
        }
    }
}

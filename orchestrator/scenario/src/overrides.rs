//! `--set key.path=value` overrides of a scenario, applied to the TOML document before it is
//! read, so every key of the format can be overridden (and swept) by one mechanism.
//!
//! Paths are dotted keys. Inside an array of tables (`[[controller]]`, `[[reference]]` …) a
//! segment selects the element whose `name` (or `target`) equals it, or an element by index:
//! `controller.pi_x.parameters.Kp`, `reference.x.signal.final`, `plant.mass_scale.link1`,
//! `run.stop_time`. Values are TOML (`1.5`, `true`, `"text"`, `[0, 0, 0.1]`); anything that is
//! not valid TOML is taken as a string.

use toml::Value;

/// Why an override could not be parsed or applied.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum OverrideError {
    /// `path=` with nothing after the `=` (sweeps).
    #[error("--set {text}: no values after '='")]
    NoValues { text: String },
    /// No `=` in the text.
    #[error("--set {text:?}: write KEY=VALUE, e.g. controller.pi_x.parameters.Kp=20")]
    NotAssignment { text: String },
    /// The key is empty or has an empty segment.
    #[error("--set {text:?}: '{path}' is not a dotted key such as run.stop_time")]
    NotDottedKey { text: String, path: String },
    /// The key does not fit the scenario document.
    #[error("--set {path}: {reason}")]
    Apply { path: String, reason: ApplyError },
}

/// Why a dotted key does not fit the scenario document (the part after `--set <path>: `).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ApplyError {
    /// A segment is missing (an array of tables selected without a key inside it).
    #[error("empty key")]
    EmptyKey,
    /// The key selects into an array of tables the file has no entries of.
    #[error("the scenario has no [[{array}]] entries to select from; add one to the file")]
    NoEntries { array: String },
    /// The key ends at an element of an array of tables.
    #[error("'{array}.{selector}' is a whole table; name a key inside it")]
    WholeTable { array: String, selector: String },
    /// No element of the array has that name (or index).
    #[error("no '{array}' entry named '{selector}' (there are: {})", .names.join(", "))]
    NoEntry {
        array: String,
        selector: String,
        names: Vec<String>,
    },
    /// The key goes through a value that is not a table.
    #[error("'{key}' is a {kind}, not a table")]
    NotATable { key: String, kind: &'static str },
}

type Result<T, E = OverrideError> = std::result::Result<T, E>;

/// One override: a dotted path and the value to put there.
#[derive(Debug, Clone, PartialEq)]
pub struct Override {
    pub path: String,
    pub value: Value,
}

impl std::fmt::Display for Override {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}={}", self.path, self.value)
    }
}

/// Parses `path=value`.
pub fn parse_override(text: &str) -> Result<Override> {
    let (path, value) = split_assignment(text)?;
    Ok(Override {
        path: path.to_string(),
        value: parse_value(value),
    })
}

/// Parses `path=v1,v2,…` (commas inside brackets, braces or quotes do not split).
pub fn parse_sweep(text: &str) -> Result<(String, Vec<Value>)> {
    let (path, values) = split_assignment(text)?;
    let values: Vec<Value> = split_top_level(values)
        .into_iter()
        .map(parse_value)
        .collect();
    if values.is_empty() {
        return Err(OverrideError::NoValues {
            text: text.to_string(),
        });
    }
    Ok((path.to_string(), values))
}

fn split_assignment(text: &str) -> Result<(&str, &str)> {
    let (path, value) = text
        .split_once('=')
        .ok_or_else(|| OverrideError::NotAssignment {
            text: text.to_string(),
        })?;
    let path = path.trim();
    if path.is_empty() || path.split('.').any(str::is_empty) {
        return Err(OverrideError::NotDottedKey {
            text: text.to_string(),
            path: path.to_string(),
        });
    }
    Ok((path, value.trim()))
}

fn parse_value(text: &str) -> Value {
    toml::from_str::<toml::Table>(&format!("v = {text}"))
        .ok()
        .and_then(|mut t| t.remove("v"))
        .unwrap_or_else(|| Value::String(text.to_string()))
}

fn split_top_level(text: &str) -> Vec<&str> {
    let (mut depth, mut quoted, mut start) = (0i32, false, 0);
    let mut parts = Vec::new();
    for (i, c) in text.char_indices() {
        match c {
            '"' => quoted = !quoted,
            '[' | '{' if !quoted => depth += 1,
            ']' | '}' if !quoted => depth -= 1,
            ',' if !quoted && depth == 0 => {
                parts.push(text[start..i].trim());
                start = i + 1;
            }
            _ => {}
        }
    }
    parts.push(text[start..].trim());
    parts.into_iter().filter(|p| !p.is_empty()).collect()
}

/// Applies the overrides to a parsed scenario document. `arrays` lists the dotted paths that
/// are arrays of tables in the format, so that selecting into one the file lacks is reported
/// as such rather than creating a table of that name.
pub fn apply(doc: &mut toml::Table, overrides: &[Override], arrays: &[&str]) -> Result<()> {
    for o in overrides {
        let segments: Vec<&str> = o.path.split('.').collect();
        set(doc, "", &segments, o.value.clone(), arrays).map_err(|reason| {
            OverrideError::Apply {
                path: o.path.clone(),
                reason,
            }
        })?;
    }
    Ok(())
}

fn set(
    table: &mut toml::Table,
    at: &str,
    segments: &[&str],
    value: Value,
    arrays: &[&str],
) -> Result<(), ApplyError> {
    let (first, rest) = segments.split_first().ok_or(ApplyError::EmptyKey)?;
    if rest.is_empty() {
        table.insert((*first).to_string(), value);
        return Ok(());
    }
    let here = if at.is_empty() {
        (*first).to_string()
    } else {
        format!("{at}.{first}")
    };
    if !table.contains_key(*first) && arrays.contains(&here.as_str()) {
        return Err(ApplyError::NoEntries { array: here });
    }
    let entry = table
        .entry((*first).to_string())
        .or_insert_with(|| Value::Table(toml::Table::new()));
    match entry {
        Value::Table(t) => set(t, &here, rest, value, arrays),
        Value::Array(items) => {
            let (selector, rest) = rest.split_first().ok_or(ApplyError::EmptyKey)?;
            let names: Vec<String> = items
                .iter()
                .filter_map(|item| {
                    item.get("name")
                        .or_else(|| item.get("target"))
                        .and_then(Value::as_str)
                })
                .map(str::to_string)
                .collect();
            let found = items.iter_mut().enumerate().find(|(i, item)| {
                selector.parse::<usize>().ok() == Some(*i)
                    || ["name", "target"]
                        .iter()
                        .any(|k| item.get(k).and_then(Value::as_str) == Some(selector))
            });
            match found {
                Some((_, Value::Table(_))) if rest.is_empty() => Err(ApplyError::WholeTable {
                    array: here,
                    selector: (*selector).into(),
                }),
                Some((_, Value::Table(t))) => set(t, &here, rest, value, arrays),
                _ => Err(ApplyError::NoEntry {
                    array: here,
                    selector: (*selector).into(),
                    names,
                }),
            }
        }
        other => Err(ApplyError::NotATable {
            key: here,
            kind: other.type_str(),
        }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn doc() -> toml::Table {
        toml::from_str(
            r#"
            name = "s"
            [run]
            stop_time = 1.0
            [[controller]]
            name = "pi_x"
            parameters = { Kp = 1.0 }
            "#,
        )
        .unwrap()
    }

    fn set_all(d: &mut toml::Table, texts: &[&str], arrays: &[&str]) -> Result<()> {
        let o: Vec<Override> = texts.iter().map(|t| parse_override(t).unwrap()).collect();
        apply(d, &o, arrays)
    }

    #[test]
    fn sets_nested_and_array_entries_by_name() {
        let mut d = doc();
        set_all(
            &mut d,
            &["run.stop_time=5", "controller.pi_x.parameters.Kp=2.5"],
            &[],
        )
        .unwrap();
        assert_eq!(d["run"]["stop_time"].as_integer(), Some(5));
        assert_eq!(d["controller"][0]["parameters"]["Kp"].as_float(), Some(2.5));
        set_all(&mut d, &["controller.0.parameters.Ki=3.0"], &[]).unwrap();
        assert_eq!(d["controller"][0]["parameters"]["Ki"].as_float(), Some(3.0));
    }

    #[test]
    fn unknown_array_entry_lists_the_names() {
        let mut d = doc();
        let e = set_all(&mut d, &["controller.nope.parameters.Kp=1"], &[])
            .unwrap_err()
            .to_string();
        assert!(e.contains("nope") && e.contains("pi_x"), "{e}");
        let e = set_all(&mut d, &["reference.x.signal.final=1"], &["reference"])
            .unwrap_err()
            .to_string();
        assert!(e.contains("no [[reference]] entries"), "{e}");
    }

    #[test]
    fn sweep_values_split_at_top_level_commas_only() {
        let (path, values) = parse_sweep("plant.point_mass.0.pos=[0, 0, 1],[1, 2, 3]").unwrap();
        assert_eq!(path, "plant.point_mass.0.pos");
        assert_eq!(values.len(), 2);
        let (_, v) = parse_sweep("a=1,2.5,true,word").unwrap();
        assert_eq!(
            v,
            [
                Value::Integer(1),
                Value::Float(2.5),
                Value::Boolean(true),
                Value::String("word".into())
            ]
        );
    }
}

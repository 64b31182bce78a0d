//! A sweep plan: the deterministic list of runs (an id and the overrides of each) and the
//! content hash of the scenario they apply to. `cosim sweep plan` writes it; any number of
//! `cosim sweep run --shard I/N`, on any machines, execute it; `cosim sweep merge` checks
//! that every result belongs to it.
//!
//! Two hashes guard it. `scenario_sha256` is the SHA-256 of the scenario file's bytes: a run
//! refuses a plan whose scenario has changed since. `plan_sha256` is the SHA-256 of the plan's
//! content (the scenario hash, the keys and the runs, as compact JSON): every result carries
//! it, so a merge can tell a run of this plan from a run of another, and a damaged or edited
//! plan file is refused.

use std::path::{Path, PathBuf};

use sha2::{Digest, Sha256};
use toml::Value;

use super::StudyError;
use super::design::Design;
use crate::engine::Engine;
use crate::overrides::Override;
use crate::scenario::Scenario;

/// The `format` field of a plan file.
pub const FORMAT: &str = "cosim-sweep-plan";
/// The plan format's version.
pub const VERSION: u32 = 1;

/// A run's overrides in the order of the plan's keys (a JSON object in files). A list, not a
/// map: a plan of 10 000 runs holds 10 000 of them.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Overrides(pub Vec<(String, Value)>);

impl Overrides {
    pub fn get(&self, key: &str) -> Option<&Value> {
        self.0.iter().find(|(k, _)| k == key).map(|(_, v)| v)
    }

    pub fn iter(&self) -> impl Iterator<Item = &(String, Value)> {
        self.0.iter()
    }

    pub fn keys(&self) -> impl Iterator<Item = &String> {
        self.0.iter().map(|(k, _)| k)
    }

    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }
}

impl FromIterator<(String, Value)> for Overrides {
    fn from_iter<I: IntoIterator<Item = (String, Value)>>(iter: I) -> Self {
        Self(iter.into_iter().collect())
    }
}

impl serde::Serialize for Overrides {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeMap;
        let mut map = s.serialize_map(Some(self.0.len()))?;
        for (k, v) in &self.0 {
            map.serialize_entry(k, v)?;
        }
        map.end()
    }
}

impl<'de> serde::Deserialize<'de> for Overrides {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct Visit;
        impl<'de> serde::de::Visitor<'de> for Visit {
            type Value = Overrides;
            fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str("an object of overrides, key to value")
            }
            fn visit_map<A: serde::de::MapAccess<'de>>(
                self,
                mut m: A,
            ) -> Result<Overrides, A::Error> {
                let mut v = Vec::new();
                while let Some(entry) = m.next_entry()? {
                    v.push(entry);
                }
                Ok(Overrides(v))
            }
        }
        d.deserialize_map(Visit)
    }
}

/// One run of a plan.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PlannedRun {
    /// `run-<i>`, or in random designs `nominal` (the scenario with the grid's values but no
    /// random perturbation; `nominal-<g>` per grid point when the grid has several).
    pub id: String,
    /// Key → value, applied as `--set` overrides.
    pub overrides: Overrides,
}

impl PlannedRun {
    pub fn overrides(&self) -> Vec<Override> {
        self.overrides
            .iter()
            .map(|(path, value)| Override {
                path: path.clone(),
                value: value.clone(),
            })
            .collect()
    }
}

/// A sweep plan (see the module documentation).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Plan {
    pub format: String,
    pub version: u32,
    /// The scenario file, absolute.
    pub scenario: PathBuf,
    pub scenario_sha256: String,
    pub plan_sha256: String,
    /// How the runs were made (informative: the runs are what counts).
    pub design: Design,
    /// The varied keys, in the order of the summary's columns.
    pub keys: Vec<String>,
    pub runs: Vec<PlannedRun>,
}

/// What `plan_sha256` covers.
#[derive(serde::Serialize)]
struct Hashed<'a> {
    scenario_sha256: &'a str,
    keys: &'a [String],
    runs: &'a [PlannedRun],
}

impl Plan {
    /// Expands the design for the scenario and checks that every run's overrides load.
    pub fn make(scenario: &Path, design: Design) -> Result<Self, StudyError> {
        let absolute = std::path::absolute(scenario).map_err(|source| StudyError::Read {
            path: scenario.to_path_buf(),
            source,
        })?;
        let scenario_sha256 = file_sha256(&absolute)?;
        let keys = design.keys();
        let mut runs = Vec::new();
        let nominals = design.nominals();
        for (g, values) in nominals.iter().enumerate() {
            runs.push(PlannedRun {
                id: if nominals.len() == 1 {
                    "nominal".into()
                } else {
                    format!("nominal-{g}")
                },
                overrides: keys.iter().cloned().zip(values.iter().cloned()).collect(),
            });
        }
        for (i, values) in design.expand().into_iter().enumerate() {
            runs.push(PlannedRun {
                id: format!("run-{i}"),
                overrides: keys.iter().cloned().zip(values).collect(),
            });
        }
        // Fail at planning, once, on a key or value the scenario does not take: every run's
        // scenario must load, and the first varied one must build (the keys that name bodies,
        // joints, actuators or FMU variables are checked only there; the others vary only
        // values).
        for (k, run) in runs.iter().enumerate() {
            let fail = |message: String| StudyError::Run {
                id: run.id.clone(),
                message,
            };
            let scenario = Scenario::load_with(&absolute, &run.overrides())
                .map_err(|e| fail(e.to_string()))?;
            if k == nominals.len() {
                Engine::from_system(&scenario.system(), false)
                    .map_err(|e| fail(format!("scenario '{}': {e}", absolute.display())))?;
            }
        }
        let mut plan = Self {
            format: FORMAT.into(),
            version: VERSION,
            scenario: absolute,
            scenario_sha256,
            plan_sha256: String::new(),
            design,
            keys,
            runs,
        };
        plan.plan_sha256 = plan.content_hash();
        Ok(plan)
    }

    fn content_hash(&self) -> String {
        let hashed = Hashed {
            scenario_sha256: &self.scenario_sha256,
            keys: &self.keys,
            runs: &self.runs,
        };
        // Serializing strings, numbers and maps with string keys cannot fail.
        let json = serde_json::to_vec(&hashed).unwrap_or_default();
        hex(&Sha256::digest(json))
    }

    /// Writes the plan as pretty JSON, through a temporary file and a rename (several shards
    /// may write the same plan into one shared folder at once).
    pub fn write(&self, path: &Path) -> Result<(), StudyError> {
        let text = serde_json::to_string_pretty(self).unwrap_or_default() + "\n";
        write_atomically(path, text.as_bytes())
    }

    /// Reads and checks a plan file: its format, version and content hash.
    pub fn load(path: &Path) -> Result<Self, StudyError> {
        let bad = |message: String| StudyError::BadPlan {
            path: path.to_path_buf(),
            message,
        };
        let text = std::fs::read_to_string(path).map_err(|source| StudyError::Read {
            path: path.to_path_buf(),
            source,
        })?;
        // The header first, so that another file or version gets its own message; then the
        // plan straight from the text (no JSON tree: a plan may list 10 000 runs).
        #[derive(serde::Deserialize)]
        struct Header {
            format: Option<String>,
            version: Option<serde_json::Value>,
        }
        let header: Header = serde_json::from_str(&text)
            .map_err(|e| bad(format!("not JSON ({e}), so not a sweep plan")))?;
        if header.format.as_deref() != Some(FORMAT) {
            return Err(bad(format!(
                "not a sweep plan (no \"format\": \"{FORMAT}\")"
            )));
        }
        if header.version.as_ref().and_then(serde_json::Value::as_u64) != Some(u64::from(VERSION)) {
            return Err(bad(format!(
                "plan format version {} is not {VERSION}, the version this cosim reads",
                header.version.unwrap_or(serde_json::Value::Null)
            )));
        }
        let plan: Self = serde_json::from_str(&text).map_err(|e| bad(e.to_string()))?;
        if plan.content_hash() != plan.plan_sha256 {
            return Err(bad(
                "its runs do not match its plan_sha256, so it was edited or damaged".into(),
            ));
        }
        Ok(plan)
    }

    /// The scenario file to run: `scenario` if given (a copy elsewhere, on another machine),
    /// else the plan's. Refuses a scenario whose content is not the planned one.
    pub fn check_scenario(
        &self,
        plan_path: &Path,
        scenario: Option<&Path>,
    ) -> Result<PathBuf, StudyError> {
        let path = scenario.map_or_else(|| self.scenario.clone(), Path::to_path_buf);
        let now = file_sha256(&path)?;
        if now != self.scenario_sha256 {
            return Err(StudyError::ScenarioChanged {
                plan: plan_path.to_path_buf(),
                scenario: path,
            });
        }
        Ok(path)
    }
}

/// SHA-256 of a file, in hex.
pub fn file_sha256(path: &Path) -> Result<String, StudyError> {
    let bytes = std::fs::read(path).map_err(|source| StudyError::Read {
        path: path.to_path_buf(),
        source,
    })?;
    Ok(hex(&Sha256::digest(bytes)))
}

fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

/// Writes a file through a temporary one beside it and a rename: a reader, or a process
/// killed meanwhile, sees the old file or the new one, never half of one.
pub fn write_atomically(path: &Path, bytes: &[u8]) -> Result<(), StudyError> {
    let dir = path.parent().unwrap_or(Path::new("."));
    let write = || -> std::io::Result<()> {
        let mut tmp = tempfile::NamedTempFile::new_in(dir)?;
        std::io::Write::write_all(&mut tmp, bytes)?;
        tmp.persist(path).map_err(|e| e.error)?;
        Ok(())
    };
    write().map_err(|source| StudyError::Write {
        path: path.to_path_buf(),
        source,
    })
}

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

use std::io::Write as _;
use std::path::{Path, PathBuf};

use sha2::{Digest, Sha256};
use toml::Value;

use super::StudyError;
use super::design::Design;
use cosim_core::engine::Engine;
use cosim_core::system::model::{ComponentKind, Hosting};
use cosim_scenario::Scenario;
use cosim_scenario::overrides::Override;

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

/// A sweep plan (see the module documentation): its header, and where its runs come from.
/// The runs are never held: a plan of a million runs is streamed, one run at a time, from
/// its design (a plan just made) or from its file (a plan loaded).
#[derive(Debug, Clone)]
pub struct Plan {
    /// The scenario file, absolute.
    pub scenario: PathBuf,
    pub scenario_sha256: String,
    pub plan_sha256: String,
    /// How the runs were made (informative: the runs are what counts).
    pub design: Design,
    /// The varied keys, in the order of the summary's columns.
    pub keys: Vec<String>,
    /// The number of runs.
    pub len: usize,
    source: Source,
}

#[derive(Debug, Clone)]
enum Source {
    /// Expanded from `design` on each pass.
    Design,
    /// Read from this plan file on each pass.
    File(PathBuf),
}

/// The plan file: the header, then the runs (last, so that a reader can hash and hand them
/// on one at a time).
#[derive(serde::Serialize)]
struct Written<'a, R> {
    format: &'a str,
    version: u32,
    scenario: &'a Path,
    scenario_sha256: &'a str,
    plan_sha256: &'a str,
    design: &'a Design,
    keys: &'a [String],
    runs: R,
}

/// What `plan_sha256` covers, as compact JSON:
/// `{"scenario_sha256":…,"keys":[…],"runs":[…]}`.
#[derive(serde::Serialize)]
struct Hashed<'a, R> {
    scenario_sha256: &'a str,
    keys: &'a [String],
    runs: R,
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
        let mut plan = Self {
            scenario: absolute,
            scenario_sha256,
            plan_sha256: String::new(),
            len: design.nominals().count() + design.run_count(),
            design,
            keys,
            source: Source::Design,
        };
        // Fail at planning, once, on a key or value the scenario does not take: every run's
        // scenario must load, and the first varied one must build (the keys that name bodies,
        // joints, actuators or FMU variables are checked only there; the others vary only
        // values).
        let nominals = plan.design.nominals().count();
        for (k, run) in plan.generated().enumerate() {
            let fail = |message: String| StudyError::Run {
                id: run.id.clone(),
                message,
            };
            let scenario = Scenario::load_with(&plan.scenario, &run.overrides())
                .map_err(|e| fail(e.to_string()))?;
            if k == nominals {
                // Built here, in this process, hosted FMUs too (only instantiated: the check
                // steps nothing), so that it needs no host.
                let mut system = scenario.system();
                for c in &mut system.components {
                    if let ComponentKind::Fmu { hosting, .. } = &mut c.kind {
                        *hosting = Hosting::default();
                    }
                }
                Engine::from_system(&system, false)
                    .map_err(|e| fail(format!("scenario '{}': {e}", plan.scenario.display())))?;
            }
        }
        let mut hasher = HashWriter(Sha256::new());
        let hashed = Hashed {
            scenario_sha256: &plan.scenario_sha256,
            keys: &plan.keys,
            runs: SeqFrom::new(plan.generated()),
        };
        // Serializing strings, numbers and maps with string keys into a hash cannot fail.
        let _ = serde_json::to_writer(&mut hasher, &hashed);
        drop(hashed);
        plan.plan_sha256 = hex(&hasher.0.finalize());
        Ok(plan)
    }

    /// The runs of the design, made one at a time: the nominal runs first, then the others.
    fn generated(&self) -> impl Iterator<Item = PlannedRun> + '_ {
        let nominals = self.design.nominals().count();
        let keys = &self.keys;
        let nominal = self
            .design
            .nominals()
            .enumerate()
            .map(move |(g, values)| PlannedRun {
                id: if nominals == 1 {
                    "nominal".into()
                } else {
                    format!("nominal-{g}")
                },
                overrides: keys.iter().cloned().zip(values).collect(),
            });
        let varied = self
            .design
            .value_rows()
            .enumerate()
            .map(|(i, values)| PlannedRun {
                id: format!("run-{i}"),
                overrides: keys.iter().cloned().zip(values).collect(),
            });
        nominal.chain(varied)
    }

    /// Calls `f` with each run and its position in the plan, in plan order, holding one run
    /// at a time. A plan file that no longer matches its hash (changed since it was loaded)
    /// is an error, after the runs it held.
    pub fn each_run(
        &self,
        mut f: impl FnMut(usize, PlannedRun) -> Result<(), StudyError>,
    ) -> Result<(), StudyError> {
        match &self.source {
            Source::Design => self.generated().enumerate().try_for_each(|(k, r)| f(k, r)),
            Source::File(path) => {
                let read = read_plan(path, &mut f)?;
                if read.plan_sha256 != self.plan_sha256 || read.hash != self.plan_sha256 {
                    return Err(StudyError::BadPlan {
                        path: path.clone(),
                        message: "it changed while it was in use".into(),
                    });
                }
                Ok(())
            }
        }
    }

    /// Writes the plan as pretty JSON, run by run, through a temporary file and a rename
    /// (several shards may write the same plan into one shared folder at once).
    pub fn write(&self, path: &Path) -> Result<(), StudyError> {
        let dir = path.parent().unwrap_or(Path::new("."));
        let io = |source| StudyError::Write {
            path: path.to_path_buf(),
            source,
        };
        let mut tmp = tempfile::NamedTempFile::new_in(dir).map_err(io)?;
        match &self.source {
            Source::Design => {
                let written = Written {
                    format: FORMAT,
                    version: VERSION,
                    scenario: &self.scenario,
                    scenario_sha256: &self.scenario_sha256,
                    plan_sha256: &self.plan_sha256,
                    design: &self.design,
                    keys: &self.keys,
                    runs: SeqFrom::new(self.generated()),
                };
                let mut out = std::io::BufWriter::new(tmp.as_file_mut());
                serde_json::to_writer_pretty(&mut out, &written)
                    .map_err(|e| io(std::io::Error::other(e)))?;
                out.write_all(b"\n").map_err(io)?;
                out.flush().map_err(io)?;
            }
            Source::File(from) => {
                let mut src = std::fs::File::open(from).map_err(|source| StudyError::Read {
                    path: from.clone(),
                    source,
                })?;
                std::io::copy(&mut src, tmp.as_file_mut()).map_err(io)?;
            }
        }
        tmp.persist(path).map_err(|e| io(e.error))?;
        Ok(())
    }

    /// Reads and checks a plan file, streaming: its format, version and content hash. Only
    /// the header stays in memory; [`each_run`](Self::each_run) reads the runs again.
    pub fn load(path: &Path) -> Result<Self, StudyError> {
        let read = read_plan(path, &mut |_, _| Ok(()))?;
        let bad = |message: &str| StudyError::BadPlan {
            path: path.to_path_buf(),
            message: message.into(),
        };
        if read.hash != read.plan_sha256 {
            return Err(bad(
                "its runs do not match its plan_sha256, so it was edited or damaged",
            ));
        }
        Ok(Self {
            scenario: read.scenario.ok_or_else(|| bad("it has no \"scenario\""))?,
            scenario_sha256: read.scenario_sha256,
            plan_sha256: read.plan_sha256,
            design: read.design.ok_or_else(|| bad("it has no \"design\""))?,
            keys: read.keys,
            len: read.len,
            source: Source::File(path.to_path_buf()),
        })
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

/// A sequence serialized from an iterator, which it takes on its one serialization: the
/// items are made and written one at a time.
struct SeqFrom<I>(std::cell::RefCell<Option<I>>);

impl<I> SeqFrom<I> {
    fn new(items: I) -> Self {
        Self(std::cell::RefCell::new(Some(items)))
    }
}

impl<I: Iterator<Item = T>, T: serde::Serialize> serde::Serialize for SeqFrom<I> {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeSeq;
        let mut seq = s.serialize_seq(None)?;
        for item in self.0.borrow_mut().take().into_iter().flatten() {
            seq.serialize_element(&item)?;
        }
        seq.end()
    }
}

/// An [`std::io::Write`] into a SHA-256.
struct HashWriter(Sha256);

impl std::io::Write for HashWriter {
    fn write(&mut self, bytes: &[u8]) -> std::io::Result<usize> {
        self.0.update(bytes);
        Ok(bytes.len())
    }

    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

/// A plan file as one streaming pass read it.
#[derive(Default)]
struct ReadPlan {
    scenario: Option<PathBuf>,
    scenario_sha256: String,
    plan_sha256: String,
    design: Option<Design>,
    keys: Vec<String>,
    /// The runs' count and hash (`plan_sha256` as it should be).
    len: usize,
    hash: String,
}

type OnRun<'a> = dyn FnMut(usize, PlannedRun) -> Result<(), StudyError> + 'a;

/// Reads a plan file in one pass, handing each run to `on_run`: the header is checked as it
/// comes (another file or version gets its own message before anything else), the runs are
/// hashed as they pass.
fn read_plan(path: &Path, on_run: &mut OnRun<'_>) -> Result<ReadPlan, StudyError> {
    let file = std::fs::File::open(path).map_err(|source| StudyError::Read {
        path: path.to_path_buf(),
        source,
    })?;
    let mut failure: Option<StudyError> = None;
    let mut de = serde_json::Deserializer::from_reader(std::io::BufReader::new(file));
    let visitor = PlanVisitor {
        path,
        on_run,
        failure: &mut failure,
    };
    let read = serde::Deserializer::deserialize_map(&mut de, visitor).and_then(|r| {
        de.end()?;
        Ok(r)
    });
    match (read, failure) {
        (_, Some(e)) => Err(e),
        (Ok(r), None) => Ok(r),
        (Err(e), None) => Err(StudyError::BadPlan {
            path: path.to_path_buf(),
            message: if e.is_syntax() || e.is_eof() {
                format!("not complete JSON ({e})")
            } else {
                e.to_string()
            },
        }),
    }
}

struct PlanVisitor<'a, 'f> {
    path: &'a Path,
    on_run: &'a mut OnRun<'f>,
    /// A failure of our own (a wrong format, a callback's error), which the serde error that
    /// carries it out of the parser would hide.
    failure: &'a mut Option<StudyError>,
}

impl PlanVisitor<'_, '_> {
    fn fail<E: serde::de::Error>(&mut self, e: StudyError) -> E {
        *self.failure = Some(e);
        E::custom("stopped")
    }

    fn bad<E: serde::de::Error>(&mut self, message: String) -> E {
        let path = self.path.to_path_buf();
        self.fail(StudyError::BadPlan { path, message })
    }
}

impl<'de> serde::de::Visitor<'de> for PlanVisitor<'_, '_> {
    type Value = ReadPlan;

    fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "a sweep plan (a JSON object with \"format\": \"{FORMAT}\")"
        )
    }

    fn visit_map<A: serde::de::MapAccess<'de>>(mut self, mut m: A) -> Result<ReadPlan, A::Error> {
        let mut r = ReadPlan::default();
        let (mut format, mut version) = (false, false);
        let header_checked = |this: &mut Self, format: bool, version: bool| {
            if !format {
                Err(this.bad(format!("not a sweep plan (no \"format\": \"{FORMAT}\")")))
            } else if !version {
                Err(this.bad("it has no \"version\"".into()))
            } else {
                Ok(())
            }
        };
        while let Some(key) = m.next_key::<String>()? {
            match key.as_str() {
                "format" => {
                    let f: serde_json::Value = m.next_value()?;
                    if f.as_str() != Some(FORMAT) {
                        return Err(
                            self.bad(format!("not a sweep plan (no \"format\": \"{FORMAT}\")"))
                        );
                    }
                    format = true;
                }
                "version" => {
                    let v: serde_json::Value = m.next_value()?;
                    if v.as_u64() != Some(u64::from(VERSION)) {
                        return Err(self.bad(format!(
                            "plan format version {v} is not {VERSION}, the version this cosim \
                             reads"
                        )));
                    }
                    version = true;
                }
                "scenario" => r.scenario = Some(m.next_value()?),
                "scenario_sha256" => r.scenario_sha256 = m.next_value()?,
                "plan_sha256" => r.plan_sha256 = m.next_value()?,
                "design" => r.design = Some(m.next_value()?),
                "keys" => r.keys = m.next_value()?,
                "runs" => {
                    header_checked(&mut self, format, version)?;
                    let mut hasher = HashWriter(Sha256::new());
                    let prefix = Hashed {
                        scenario_sha256: &r.scenario_sha256,
                        keys: &r.keys,
                        runs: (),
                    };
                    // `{"scenario_sha256":…,"keys":[…],"runs":null}` less its `null}`.
                    let mut head = serde_json::to_vec(&prefix).unwrap_or_default();
                    head.truncate(head.len().saturating_sub(5));
                    hasher.0.update(&head);
                    hasher.0.update(b"[");
                    let seed = RunsSeed {
                        visitor: &mut self,
                        hasher: &mut hasher,
                        len: 0,
                    };
                    r.len = m.next_value_seed(seed)?;
                    hasher.0.update(b"]}");
                    r.hash = hex(&hasher.0.finalize());
                }
                _ => {
                    m.next_value::<serde::de::IgnoredAny>()?;
                }
            }
        }
        header_checked(&mut self, format, version)?;
        Ok(r)
    }
}

/// The `runs` array: each run hashed (as compact JSON, comma-separated) and handed on.
struct RunsSeed<'v, 'a, 'f> {
    visitor: &'v mut PlanVisitor<'a, 'f>,
    hasher: &'v mut HashWriter,
    len: usize,
}

impl<'de> serde::de::DeserializeSeed<'de> for RunsSeed<'_, '_, '_> {
    type Value = usize;

    fn deserialize<D: serde::Deserializer<'de>>(self, d: D) -> Result<usize, D::Error> {
        d.deserialize_seq(self)
    }
}

impl<'de> serde::de::Visitor<'de> for RunsSeed<'_, '_, '_> {
    type Value = usize;

    fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("a list of runs, each {\"id\": …, \"overrides\": {…}}")
    }

    fn visit_seq<A: serde::de::SeqAccess<'de>>(mut self, mut seq: A) -> Result<usize, A::Error> {
        while let Some(run) = seq.next_element::<PlannedRun>()? {
            if self.len > 0 {
                self.hasher.0.update(b",");
            }
            let _ = serde_json::to_writer(&mut *self.hasher, &run);
            if let Err(e) = (self.visitor.on_run)(self.len, run) {
                return Err(self.visitor.fail(e));
            }
            self.len += 1;
        }
        Ok(self.len)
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

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    fn runs(n: usize) -> Vec<PlannedRun> {
        (0..n)
            .map(|i| PlannedRun {
                id: format!("run-{i}"),
                overrides: [("plant.gain_scale.ux".to_string(), Value::Float(i as f64))]
                    .into_iter()
                    .collect(),
            })
            .collect()
    }

    /// A plan file with these runs and the right hash, pretty or compact.
    fn plan_text(runs: &[PlannedRun], pretty: bool) -> String {
        let keys = vec!["plant.gain_scale.ux".to_string()];
        let hashed = Hashed {
            scenario_sha256: "abc",
            keys: &keys,
            runs,
        };
        let hash = hex(&Sha256::digest(serde_json::to_vec(&hashed).unwrap()));
        let written = Written {
            format: FORMAT,
            version: VERSION,
            scenario: Path::new("/s.toml"),
            scenario_sha256: "abc",
            plan_sha256: &hash,
            design: &Design::default(),
            keys: &keys,
            runs,
        };
        if pretty {
            serde_json::to_string_pretty(&written).unwrap()
        } else {
            serde_json::to_string(&written).unwrap()
        }
    }

    fn load_text(text: &str) -> Result<(Plan, Vec<PlannedRun>), StudyError> {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("plan.json");
        std::fs::write(&path, text).unwrap();
        let plan = Plan::load(&path)?;
        let mut seen = Vec::new();
        plan.each_run(|k, r| {
            assert_eq!(k, seen.len());
            seen.push(r);
            Ok(())
        })?;
        Ok((plan, seen))
    }

    /// The message of the error loading `text` gives.
    fn load_error(text: &str) -> String {
        load_text(text).unwrap_err().to_string()
    }

    #[test]
    fn a_plan_streams_back_as_written_in_any_layout() {
        let want = runs(7);
        for pretty in [true, false] {
            let (plan, got) = load_text(&plan_text(&want, pretty)).unwrap();
            assert_eq!((plan.len, got), (7, want.clone()));
        }
    }

    #[test]
    fn damaged_plans_are_refused_with_the_reason() {
        let text = plan_text(&runs(3), true);
        let e = load_error(&text.replace("\"run-1\"", "\"run-9\""));
        assert!(e.contains("edited or damaged"), "{e}");
        let e = load_error(&text[..text.len() / 2]);
        assert!(e.contains("not complete JSON"), "{e}");
        let e = load_error(&text.replace(FORMAT, "another-format"));
        assert!(e.contains("not a sweep plan"), "{e}");
        let e = load_error(&text.replace("\"version\": 1", "\"version\": 7"));
        assert!(e.contains("version 7 is not 1"), "{e}");
        let e = load_error("[1, 2]");
        assert!(e.contains("a sweep plan"), "{e}");
    }
}

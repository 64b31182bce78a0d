//! Loaded FMUs kept for reuse: a sweep or a repeated run unpacks and loads each FMU file once
//! and instantiates it fresh per run, as libcosim shares one loaded model between its slaves.
//!
//! A file is known by its canonical path, its length and its modification time, so an FMU rewritten in
//! place (`cosim design --fmu`, `cargo fmu`) is loaded anew. An FMU that can be instantiated
//! only once per process (`canBeInstantiatedOnlyOncePerProcess`) is never shared: each use
//! gets its own unpacked copy.

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex, PoisonError};
use std::time::SystemTime;

use fmi_import::{FmiError, Fmu, Instance};

/// What identifies one version of an FMU file.
#[derive(Debug, Clone, PartialEq, Eq)]
struct Stamp {
    len: u64,
    modified: Option<SystemTime>,
}

impl Stamp {
    fn of(path: &Path) -> Option<Self> {
        let meta = std::fs::metadata(path).ok()?;
        Some(Self {
            len: meta.len(),
            modified: meta.modified().ok(),
        })
    }
}

/// The loaded FMUs by file, with the version of the file each was loaded from.
type Loaded = HashMap<PathBuf, (Stamp, Arc<Fmu>)>;

/// A cache of loaded FMUs, shared by clones (and threads: the workers of a sweep).
#[derive(Debug, Clone, Default)]
pub struct FmuCache {
    loaded: Arc<Mutex<Loaded>>,
}

impl FmuCache {
    /// An empty cache.
    pub fn new() -> Self {
        Self::default()
    }

    /// The loaded FMU of `path`: the cached one while the file is unchanged, else loaded now
    /// (and kept, unless it may be instantiated only once per process).
    pub fn get(&self, path: &Path) -> Result<Arc<Fmu>, FmiError> {
        let stamp = Stamp::of(path);
        // One entry per file, however the path spells it (`scenarios/../target/fmu/pi.fmu`).
        let key = std::fs::canonicalize(path).unwrap_or_else(|_| path.to_path_buf());
        // A panic elsewhere while holding the lock leaves the map consistent: entries are
        // inserted whole.
        let mut loaded = self.loaded.lock().unwrap_or_else(PoisonError::into_inner);
        if let (Some(stamp), Some((cached, fmu))) = (&stamp, loaded.get(&key))
            && stamp == cached
        {
            return Ok(Arc::clone(fmu));
        }
        let fmu = Arc::new(Fmu::load(path)?);
        if let Some(stamp) = stamp
            && !fmu.model_description().instantiate_once
        {
            loaded.insert(key, (stamp, Arc::clone(&fmu)));
        }
        Ok(fmu)
    }

    /// How many FMU files are loaded here.
    pub fn len(&self) -> usize {
        self.loaded
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
            .len()
    }

    /// Whether nothing is loaded yet.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// Instances kept between the runs of a sweep, reset through `fmi2Reset` before each reuse
/// (the sweep's `reuse = instance`): a run saves the instantiation, and the FMU's own reset
/// brings back its start values. Not every FMU survives a reset (an access violation, an
/// error in the next `fmi2SetupExperiment`): an FMU whose reset or set-up after a reset fails
/// is instantiated fresh from then on, and the pool says so ([`InstancePool::fallbacks`]).
/// FMI 3.0 instances are never kept (their reset is not wired here): they are instantiated
/// fresh per run, and that is said too.
#[derive(Debug, Clone, Default)]
pub struct InstancePool {
    inner: Arc<Mutex<Pool>>,
}

#[derive(Debug, Default)]
struct Pool {
    /// Idle instances by FMU file (canonical) and instance name.
    idle: HashMap<(PathBuf, String), Vec<Instance>>,
    /// The FMU files instantiated fresh instead, with why, in the order found.
    refused: Vec<(PathBuf, String)>,
}

impl Pool {
    fn refuse(&mut self, key: PathBuf, why: String) {
        if !self.refused.iter().any(|(p, _)| *p == key) {
            self.idle.retain(|(p, _), _| *p != key);
            self.refused.push((key, why));
        }
    }
}

fn canonical(path: &Path) -> PathBuf {
    std::fs::canonicalize(path).unwrap_or_else(|_| path.to_path_buf())
}

impl InstancePool {
    /// An empty pool.
    pub fn new() -> Self {
        Self::default()
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, Pool> {
        // Entries are inserted and removed whole: a panic elsewhere leaves the map consistent.
        self.inner.lock().unwrap_or_else(PoisonError::into_inner)
    }

    /// An idle instance of `fmu` named `name`, reset (state Instantiated), or `None`: none is
    /// idle, or its reset failed (the FMU is then refused, and later calls return `None`).
    pub fn take(&self, fmu: &Fmu, name: &str) -> Option<Instance> {
        let key = canonical(fmu.path());
        let instance = self
            .lock()
            .idle
            .get_mut(&(key.clone(), name.to_owned()))?
            .pop();
        let mut instance = instance?;
        let reset = match &mut instance {
            Instance::Fmi2(i) => i.reset(),
            Instance::Fmi3(_) => return None,
        };
        match reset {
            Ok(()) => Some(instance),
            Err(e) => {
                self.refuse(fmu.path(), &format!("fmi2Reset failed ({e})"));
                None
            }
        }
    }

    /// Keeps `instance` of `fmu` for a later run; FMI 3.0 instances and those of a refused
    /// FMU are dropped (freed) instead.
    pub fn put(&self, fmu: &Fmu, instance: Instance) {
        let key = canonical(fmu.path());
        if matches!(instance, Instance::Fmi3(_)) {
            self.lock().refuse(
                key,
                "it is an FMI 3.0 FMU, whose instances are not reset here".into(),
            );
            return;
        }
        let mut pool = self.lock();
        if pool.refused.iter().any(|(p, _)| *p == key) {
            return;
        }
        let name = instance.name().to_owned();
        pool.idle.entry((key, name)).or_default().push(instance);
    }

    /// Instantiates `fmu` fresh from now on: its reset did not work (`why`).
    pub fn refuse(&self, path: &Path, why: &str) {
        self.lock().refuse(canonical(path), why.to_owned());
    }

    /// How many instances wait for a run.
    pub fn idle(&self) -> usize {
        self.lock().idle.values().map(Vec::len).sum()
    }

    /// One line per FMU instantiated fresh instead of reset, naming the file and why.
    pub fn fallbacks(&self) -> Vec<String> {
        self.lock()
            .refused
            .iter()
            .map(|(path, why)| {
                format!(
                    "FMU '{}' is instantiated fresh per run instead of reset: {why}",
                    path.display()
                )
            })
            .collect()
    }
}

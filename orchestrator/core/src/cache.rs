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

use fmi_import::{FmiError, Fmu};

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

//! Whole-system snapshots: every stepping component's state (FMUs through
//! `fmi2GetFMUstate`/`fmi2SetFMUstate`, serialized where they declare `canSerializeFMUstate`;
//! native plants through their own snapshots), the communication point and the bus. Restoring
//! one and stepping on gives the same rows, to the bit, as the run that saved it.
//!
//! A snapshot also turns into bytes and back ([`Snapshot::to_bytes`]), versioned and checked:
//! a magic, a format version, the bus layout's fingerprint (so a snapshot is refused by a
//! different system), then the point, the bus and each component's state by name.

use fmi_import::SavedState;

use super::component::ComponentState;
use super::{Engine, EngineError, Phase, Result, at};

/// The first bytes of a serialized snapshot.
const MAGIC: &[u8; 8] = b"COSIMSNP";
/// The format's version; a reader refuses any other.
const VERSION: u32 = 1;

/// A whole system's state at one communication point.
#[derive(Debug, Clone, PartialEq)]
pub struct Snapshot {
    layout: u64,
    point: u64,
    bus: Vec<f64>,
    components: Vec<(String, ComponentState)>,
}

/// Why a snapshot could not be written or read.
#[derive(Debug, thiserror::Error)]
pub enum SnapshotError {
    #[error(
        "component '{0}' cannot serialize its state (its FMU does not declare \
         canSerializeFMUstate=\"true\"): keep the snapshot in memory instead"
    )]
    NotSerializable(String),
    #[error("not a cosim snapshot (the bytes do not start with \"COSIMSNP\")")]
    Magic,
    #[error("snapshot format version {0}; this build reads version {VERSION}")]
    Version(u32),
    #[error("snapshot truncated at byte {0}")]
    Truncated(usize),
    #[error("snapshot: {0} trailing bytes after its last component")]
    Trailing(usize),
    #[error("snapshot: component name is not UTF-8")]
    Name,
    #[error("snapshot: unknown state kind {0}")]
    Kind(u8),
}

impl Snapshot {
    /// The communication point it was taken at (the next step starts from there).
    pub fn point(&self) -> u64 {
        self.point
    }

    /// The bus at that point.
    pub fn bus(&self) -> &[f64] {
        &self.bus
    }

    /// The snapshot as bytes (little-endian), for a file or another process.
    pub fn to_bytes(&self) -> Result<Vec<u8>, SnapshotError> {
        let mut out = Vec::new();
        out.extend_from_slice(MAGIC);
        out.extend_from_slice(&VERSION.to_le_bytes());
        out.extend_from_slice(&self.layout.to_le_bytes());
        out.extend_from_slice(&self.point.to_le_bytes());
        put_f64s(&mut out, &self.bus);
        out.extend_from_slice(&(self.components.len() as u64).to_le_bytes());
        for (name, state) in &self.components {
            put_bytes(&mut out, name.as_bytes());
            match state {
                ComponentState::Fmu(SavedState::Bytes(b)) => {
                    out.push(0);
                    put_bytes(&mut out, b);
                }
                ComponentState::Plant(v) => {
                    out.push(1);
                    put_f64s(&mut out, v);
                }
                ComponentState::Fmu(SavedState::Handle { .. }) => {
                    return Err(SnapshotError::NotSerializable(name.clone()));
                }
            }
        }
        Ok(out)
    }

    /// Reads what [`Snapshot::to_bytes`] wrote.
    pub fn from_bytes(bytes: &[u8]) -> Result<Self, SnapshotError> {
        let mut r = Reader { bytes, at: 0 };
        if r.take(MAGIC.len())? != MAGIC {
            return Err(SnapshotError::Magic);
        }
        let version = u32::from_le_bytes(r.array()?);
        if version != VERSION {
            return Err(SnapshotError::Version(version));
        }
        let layout = r.u64()?;
        let point = r.u64()?;
        let bus = r.f64s()?;
        let n = r.u64()?;
        let mut components = Vec::new();
        for _ in 0..n {
            let name = String::from_utf8(r.bytes()?.to_vec()).map_err(|_| SnapshotError::Name)?;
            let state = match r.take(1)?[0] {
                0 => ComponentState::Fmu(SavedState::Bytes(r.bytes()?.to_vec())),
                1 => ComponentState::Plant(r.f64s()?),
                k => return Err(SnapshotError::Kind(k)),
            };
            components.push((name, state));
        }
        if r.at != bytes.len() {
            return Err(SnapshotError::Trailing(bytes.len() - r.at));
        }
        Ok(Self {
            layout,
            point,
            bus,
            components,
        })
    }
}

fn put_bytes(out: &mut Vec<u8>, b: &[u8]) {
    out.extend_from_slice(&(b.len() as u64).to_le_bytes());
    out.extend_from_slice(b);
}

fn put_f64s(out: &mut Vec<u8>, v: &[f64]) {
    out.extend_from_slice(&(v.len() as u64).to_le_bytes());
    for x in v {
        out.extend_from_slice(&x.to_le_bytes());
    }
}

struct Reader<'a> {
    bytes: &'a [u8],
    at: usize,
}

impl<'a> Reader<'a> {
    fn take(&mut self, n: usize) -> Result<&'a [u8], SnapshotError> {
        let end = self
            .at
            .checked_add(n)
            .filter(|&e| e <= self.bytes.len())
            .ok_or(SnapshotError::Truncated(self.at))?;
        let s = &self.bytes[self.at..end];
        self.at = end;
        Ok(s)
    }

    fn array<const N: usize>(&mut self) -> Result<[u8; N], SnapshotError> {
        let mut a = [0u8; N];
        a.copy_from_slice(self.take(N)?);
        Ok(a)
    }

    fn u64(&mut self) -> Result<u64, SnapshotError> {
        Ok(u64::from_le_bytes(self.array()?))
    }

    fn len(&mut self, width: usize) -> Result<usize, SnapshotError> {
        let n = usize::try_from(self.u64()?).map_err(|_| SnapshotError::Truncated(self.at))?;
        if n.saturating_mul(width) > self.bytes.len() - self.at {
            return Err(SnapshotError::Truncated(self.at));
        }
        Ok(n)
    }

    fn bytes(&mut self) -> Result<&'a [u8], SnapshotError> {
        let n = self.len(1)?;
        self.take(n)
    }

    fn f64s(&mut self) -> Result<Vec<f64>, SnapshotError> {
        let n = self.len(8)?;
        (0..n)
            .map(|_| Ok(f64::from_le_bytes(self.array()?)))
            .collect()
    }
}

impl Engine {
    /// A fingerprint of the bus layout (the signals' names and units, in order).
    fn layout(&self) -> u64 {
        // FNV-1a: stable across builds and platforms, unlike `DefaultHasher`.
        let mut h: u64 = 0xcbf2_9ce4_8422_2325;
        for s in &self.signals {
            for b in s.name.bytes().chain([0]).chain(s.unit.bytes()).chain([0]) {
                h = (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3);
            }
        }
        h
    }

    /// The whole system's state now: each component's (FMU states serialized where the FMU
    /// can), the communication point and the bus. A component that cannot save its state is
    /// named in the error.
    pub fn snapshot(&mut self) -> Result<Snapshot> {
        if self.phase == Phase::Ended {
            return Err(self.misuse("snapshot", "the run has ended"));
        }
        let mut components = Vec::with_capacity(self.units.len());
        for u in &mut self.units {
            let name = u.name.clone();
            let state = u
                .component
                .save_state(true)
                .map_err(at(|| format!("snapshot of component '{name}'")))?;
            components.push((name, state));
        }
        Ok(Snapshot {
            layout: self.layout(),
            point: self.k,
            bus: self.bus.clone(),
            components,
        })
    }

    /// Returns the whole system to a snapshot taken of it (or of a system built the same way).
    pub fn restore(&mut self, snapshot: &Snapshot) -> Result<()> {
        if self.phase == Phase::Ended {
            return Err(self.misuse("restore", "the run has ended"));
        }
        if let Some(end) = &self.terminated {
            return Err(self.misuse(
                "restore",
                &format!("the run was {end}, which cannot be undone: build a new session"),
            ));
        }
        let names: Vec<&str> = snapshot
            .components
            .iter()
            .map(|(n, _)| n.as_str())
            .collect();
        if snapshot.layout != self.layout() || names != self.unit_names {
            return Err(EngineError::Invalid {
                context: "restore".into(),
                message: format!(
                    "the snapshot is of another system (components {}; this one has {}, or the \
                     signals differ)",
                    names.join(", "),
                    self.unit_names.join(", ")
                ),
            });
        }
        if snapshot.point > self.steps {
            return Err(self.misuse("restore", "the snapshot is past this run's stop time"));
        }
        for (u, (name, state)) in self.units.iter_mut().zip(&snapshot.components) {
            u.component
                .restore_state(state)
                .map_err(at(|| format!("restore of component '{name}'")))?;
        }
        self.bus.copy_from_slice(&snapshot.bus);
        self.k = snapshot.point;
        Ok(())
    }
}

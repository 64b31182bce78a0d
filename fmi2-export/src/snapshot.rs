//! FMU state snapshots and their byte format.
//!
//! A snapshot holds what determines every future output: the phase, the time bookkeeping, the
//! value array and the model's dynamic state. Discretization caches are not stored; they are
//! recomputed deterministically after a restore.
//!
//! Serialized layout (little-endian), version 1:
//! ```text
//! magic "CFMUSTAT" | u32 version | u32 n + GUID bytes | u8 phase | u8 stop_defined
//! | f64 time | f64 start_time | f64 stop_time | u32 n + n×f64 values | u32 m + m×f64 state
//! | 8 bytes: SHA-256 prefix of everything before
//! ```
//! Fields are written one by one (never a memory image of a struct), so the format does not
//! depend on the compiler's layout; the checksum and the GUID reject corrupted, truncated and
//! foreign bytes before anything is restored.

use sha2::{Digest, Sha256};

use crate::phase::Phase;

const MAGIC: &[u8; 8] = b"CFMUSTAT";
const VERSION: u32 = 1;
const CHECK_LEN: usize = 8;

/// Why bytes are not a serialized state of this FMU.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum SnapshotError {
    /// The bytes do not start with the format's magic.
    #[error("not a serialized state of this FMU (bad magic)")]
    BadMagic,
    /// The bytes end before the format does.
    #[error("serialized state is truncated")]
    Truncated,
    /// Another version of the format.
    #[error("serialized state has format version {version}, this FMU reads {VERSION}")]
    Version {
        /// The version the bytes declare.
        version: u32,
    },
    /// The checksum does not match the content.
    #[error("serialized state is corrupted or truncated (checksum mismatch)")]
    Checksum,
    /// A state of another FMU (or of this one with other start values).
    #[error("serialized state belongs to FMU {theirs}, not {ours}")]
    ForeignGuid {
        /// The GUID the bytes carry.
        theirs: String,
        /// The GUID of the instance.
        ours: String,
    },
    /// The phase byte is not a phase.
    #[error("serialized state has an invalid phase")]
    Phase,
    /// The stop-time flag is neither 0 nor 1.
    #[error("serialized state has an invalid flag")]
    Flag,
    /// Bytes after the last field.
    #[error("serialized state has trailing bytes")]
    TrailingBytes,
}

/// A saved FMU state.
#[derive(Debug, Clone, PartialEq)]
pub struct Snapshot {
    /// State-machine phase at the time of the snapshot.
    pub phase: Phase,
    /// Current communication point.
    pub time: f64,
    /// Start time from SetupExperiment.
    pub start_time: f64,
    /// Stop time, if defined.
    pub stop_time: Option<f64>,
    /// The value array (inputs, parameters, outputs, calculated parameters).
    pub values: Vec<f64>,
    /// The model's dynamic state.
    pub state: Vec<f64>,
}

fn phase_code(p: Phase) -> u8 {
    match p {
        Phase::Instantiated => 0,
        Phase::InitializationMode => 1,
        Phase::StepComplete => 2,
        Phase::StepFailed => 3,
        Phase::StepCanceled => 4,
        Phase::Terminated => 5,
        Phase::Error => 6,
        Phase::Fatal => 7,
    }
}

fn phase_from(code: u8) -> Option<Phase> {
    Some(match code {
        0 => Phase::Instantiated,
        1 => Phase::InitializationMode,
        2 => Phase::StepComplete,
        3 => Phase::StepFailed,
        4 => Phase::StepCanceled,
        5 => Phase::Terminated,
        6 => Phase::Error,
        _ => return None,
    })
}

impl Snapshot {
    /// Serializes for the FMU with this GUID.
    pub fn to_bytes(&self, guid: &str) -> Vec<u8> {
        let mut b =
            Vec::with_capacity(64 + guid.len() + 8 * (self.values.len() + self.state.len()));
        b.extend_from_slice(MAGIC);
        b.extend_from_slice(&VERSION.to_le_bytes());
        b.extend_from_slice(&(guid.len() as u32).to_le_bytes());
        b.extend_from_slice(guid.as_bytes());
        b.push(phase_code(self.phase));
        b.push(u8::from(self.stop_time.is_some()));
        for x in [self.time, self.start_time, self.stop_time.unwrap_or(0.0)] {
            b.extend_from_slice(&x.to_le_bytes());
        }
        for list in [&self.values, &self.state] {
            b.extend_from_slice(&(list.len() as u32).to_le_bytes());
            for x in list.iter() {
                b.extend_from_slice(&x.to_le_bytes());
            }
        }
        let check = Sha256::digest(&b);
        b.extend_from_slice(&check[..CHECK_LEN]);
        b
    }

    /// Parses bytes written by [`Snapshot::to_bytes`] for the same GUID.
    pub fn from_bytes(bytes: &[u8], guid: &str) -> Result<Snapshot, SnapshotError> {
        if bytes.len() < MAGIC.len() + 4 || &bytes[..MAGIC.len()] != MAGIC {
            return Err(SnapshotError::BadMagic);
        }
        if bytes.len() < CHECK_LEN + MAGIC.len() + 4 {
            return Err(SnapshotError::Truncated);
        }
        let (body, check) = bytes.split_at(bytes.len() - CHECK_LEN);
        let mut r = Reader {
            bytes: body,
            pos: MAGIC.len(),
        };
        let version = r.u32()?;
        if version != VERSION {
            return Err(SnapshotError::Version { version });
        }
        if Sha256::digest(body)[..CHECK_LEN] != *check {
            return Err(SnapshotError::Checksum);
        }
        let n = r.u32()? as usize;
        let their_guid = r.take(n)?;
        if their_guid != guid.as_bytes() {
            return Err(SnapshotError::ForeignGuid {
                theirs: String::from_utf8_lossy(their_guid).into_owned(),
                ours: guid.to_owned(),
            });
        }
        let phase = phase_from(r.u8()?).ok_or(SnapshotError::Phase)?;
        let stop_defined = match r.u8()? {
            0 => false,
            1 => true,
            _ => return Err(SnapshotError::Flag),
        };
        let time = r.f64()?;
        let start_time = r.f64()?;
        let stop = r.f64()?;
        let values = r.f64s()?;
        let state = r.f64s()?;
        if r.pos != body.len() {
            return Err(SnapshotError::TrailingBytes);
        }
        Ok(Snapshot {
            phase,
            time,
            start_time,
            stop_time: stop_defined.then_some(stop),
            values,
            state,
        })
    }
}

struct Reader<'a> {
    bytes: &'a [u8],
    pos: usize,
}

impl<'a> Reader<'a> {
    fn take(&mut self, n: usize) -> Result<&'a [u8], SnapshotError> {
        let end = self.pos.checked_add(n).filter(|e| *e <= self.bytes.len());
        let end = end.ok_or(SnapshotError::Truncated)?;
        let out = &self.bytes[self.pos..end];
        self.pos = end;
        Ok(out)
    }
    fn u8(&mut self) -> Result<u8, SnapshotError> {
        Ok(self.take(1)?[0])
    }
    fn u32(&mut self) -> Result<u32, SnapshotError> {
        let mut a = [0u8; 4];
        a.copy_from_slice(self.take(4)?);
        Ok(u32::from_le_bytes(a))
    }
    fn f64(&mut self) -> Result<f64, SnapshotError> {
        let mut a = [0u8; 8];
        a.copy_from_slice(self.take(8)?);
        Ok(f64::from_le_bytes(a))
    }
    fn f64s(&mut self) -> Result<Vec<f64>, SnapshotError> {
        let n = self.u32()? as usize;
        if n > self.bytes.len() / 8 {
            return Err(SnapshotError::Truncated);
        }
        (0..n).map(|_| self.f64()).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> Snapshot {
        Snapshot {
            phase: Phase::StepComplete,
            time: 1.25,
            start_time: 0.0,
            stop_time: Some(10.0),
            values: vec![1.0, -2.5, f64::MIN_POSITIVE],
            state: vec![0.1, 0.2],
        }
    }

    #[test]
    fn round_trip_and_rejections() {
        let s = sample();
        let bytes = s.to_bytes("{g}");
        assert_eq!(Snapshot::from_bytes(&bytes, "{g}"), Ok(s));
        assert!(Snapshot::from_bytes(&bytes, "{other}").is_err());
        for cut in 0..bytes.len() {
            assert!(
                Snapshot::from_bytes(&bytes[..cut], "{g}").is_err(),
                "cut {cut}"
            );
        }
        for i in 0..bytes.len() {
            let mut bad = bytes.clone();
            bad[i] ^= 0x10;
            assert!(Snapshot::from_bytes(&bad, "{g}").is_err(), "flip {i}");
        }
    }
}

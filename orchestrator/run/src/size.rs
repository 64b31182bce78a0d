//! What a run will write, said before it steps, and refused when the disk cannot hold it:
//! `cosim run scenarios/crane_pi.toml --stop-time 1e300` would otherwise write until the disk is
//! full. The estimate is per value of a row: `signals.csv` writes each in Rust's shortest
//! round-trip form, `run.mcap` as its messages (the factors below are measured on the
//! repository's scenarios and say "about"); the free space is what statvfs gives an
//! unprivileged writer on the results folder's file system.

use std::path::{Path, PathBuf};

/// CSV bytes per value: a shortest round-trip f64 of a measured signal is 17 to 22 characters
/// (`-0.012345678901234567`, `1.2345678901234567e-5`), a time or a constant fewer, and a comma.
/// Measured: crane_pi's 10 s run, 11.4 bytes per value (its references and disturbances are
/// round numbers); neuroarm_pid's 20 s run, 17.3.
pub const CSV_BYTES_PER_VALUE: f64 = 18.0;

/// `run.mcap` bytes per value of a row, with the messages around it (per-component channels,
/// the scene's poses): measured 19.7 (crane_pi, 10 s) and 26.1 (neuroarm_pid, 20 s).
pub const MCAP_BYTES_PER_VALUE: f64 = 26.0;

/// What a run will write: its rows, and about how many bytes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SizeEstimate {
    /// Communication steps (f64: an absurd stop time has more than u64 holds).
    pub steps: f64,
    /// Values per row.
    pub columns: usize,
    /// About how many bytes `signals.csv` and `run.mcap` (0 when none is written) take.
    pub csv_bytes: f64,
    pub mcap_bytes: f64,
}

impl SizeEstimate {
    /// For `steps` steps (one row more) of `columns` values, with or without `run.mcap`.
    pub fn new(steps: f64, columns: usize, mcap: bool) -> Self {
        let values = (steps + 1.0) * columns as f64;
        Self {
            steps,
            columns,
            csv_bytes: values * CSV_BYTES_PER_VALUE,
            mcap_bytes: if mcap {
                values * MCAP_BYTES_PER_VALUE
            } else {
                0.0
            },
        }
    }

    pub fn bytes(&self) -> f64 {
        self.csv_bytes + self.mcap_bytes
    }
}

impl std::fmt::Display for SizeEstimate {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} steps, about {} of signals.csv",
            count(self.steps),
            bytes(self.csv_bytes)
        )?;
        if self.mcap_bytes > 0.0 {
            write!(f, " and {} of run.mcap", bytes(self.mcap_bytes))?;
        }
        Ok(())
    }
}

/// Why a run was refused before it started.
#[derive(Debug, thiserror::Error)]
pub enum SizeError {
    #[error(
        "the run would write {estimate} ({columns} values per row), {} in all, into '{}', whose \
         file system has {} free; fix: a shorter --stop-time (or run.stop_time), a larger \
         --step, --no-mcap, --out on a larger disk, or --no-size-check to run anyway",
        bytes(estimate.bytes()),
        dir.display(),
        bytes(*free as f64),
        columns = estimate.columns
    )]
    TooLarge {
        estimate: SizeEstimate,
        dir: PathBuf,
        free: u64,
    },
    #[error("cannot read the free space of '{}' (fix: --no-size-check)", dir.display())]
    FreeSpace {
        dir: PathBuf,
        #[source]
        source: std::io::Error,
    },
}

/// Refuses an estimate larger than the free space of `dir`'s file system.
pub fn check(estimate: SizeEstimate, dir: &Path) -> Result<(), SizeError> {
    let free = free_space(dir).map_err(|source| SizeError::FreeSpace {
        dir: dir.to_path_buf(),
        source,
    })?;
    if estimate.bytes() > free as f64 {
        return Err(SizeError::TooLarge {
            estimate,
            dir: dir.to_path_buf(),
            free,
        });
    }
    Ok(())
}

/// Bytes an unprivileged process may still write on the file system holding `dir`.
pub fn free_space(dir: &Path) -> std::io::Result<u64> {
    use std::os::unix::ffi::OsStrExt as _;
    let path = std::ffi::CString::new(dir.as_os_str().as_bytes())
        .map_err(|e| std::io::Error::new(std::io::ErrorKind::InvalidInput, e))?;
    // SAFETY: statvfs writes only into `stat`, which is large enough; `path` is NUL-terminated.
    let stat = unsafe {
        let mut stat: libc::statvfs = std::mem::zeroed();
        if libc::statvfs(path.as_ptr(), &mut stat) != 0 {
            return Err(std::io::Error::last_os_error());
        }
        stat
    };
    Ok(stat.f_bavail.saturating_mul(stat.f_frsize))
}

/// `1 000`, `1.0e302`: exact while it reads well, scientific beyond.
fn count(n: f64) -> String {
    if n < 1e9 {
        let digits = format!("{n:.0}");
        let mut out = String::new();
        for (i, c) in digits.chars().enumerate() {
            if i > 0 && (digits.len() - i).is_multiple_of(3) {
                out.push(' ');
            }
            out.push(c);
        }
        out
    } else {
        format!("{n:.1e}")
    }
}

/// `230 kB`, `4.1 GB`, `1.2e290 B`, in powers of 1000.
fn bytes(b: f64) -> String {
    const UNITS: [&str; 7] = ["B", "kB", "MB", "GB", "TB", "PB", "EB"];
    let mut v = b;
    for unit in UNITS {
        if v < 1000.0 {
            return if unit == "B" {
                format!("{v:.0} B")
            } else {
                format!("{v:.1} {unit}")
            };
        }
        v /= 1000.0;
    }
    format!("{b:.1e} B")
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    #[test]
    fn counts_and_sizes_read_well() {
        assert_eq!(count(1000.0), "1 000");
        assert_eq!(count(20000.0), "20 000");
        assert_eq!(count(999.0), "999");
        assert_eq!(count(1e302), "1.0e302");
        assert_eq!(bytes(512.0), "512 B");
        assert_eq!(bytes(230_400.0), "230.4 kB");
        assert_eq!(bytes(4.1e9), "4.1 GB");
        assert_eq!(bytes(1.2e290), "1.2e290 B");
    }

    /// A run larger than any disk is refused, naming the numbers; one that fits passes.
    #[test]
    fn what_does_not_fit_is_refused() {
        let dir = tempfile::tempdir().unwrap();
        let free = free_space(dir.path()).unwrap();
        assert!(free > 0);
        let huge = SizeEstimate::new(1e302, 12, true);
        let err = check(huge, dir.path()).unwrap_err().to_string();
        assert!(
            err.contains("1.0e302 steps") && err.contains("--no-size-check"),
            "{err}"
        );
        check(SizeEstimate::new(1000.0, 12, true), dir.path()).unwrap();
    }
}

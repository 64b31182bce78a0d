//! `fmuResourceLocation` parsing and the start-value override file.
//!
//! An FMU packaged with tuned parameters (e.g. by a design tool) carries them twice: as start
//! values in `modelDescription.xml`, for the importer to show, and in
//! `resources/start_values.txt`, for this shared binary to adopt as its defaults at
//! instantiation. Both come from the same override list, and the GUID covers the start values,
//! so the two can never disagree unnoticed: a description whose GUID the binary cannot reproduce
//! from its resources is rejected.

use std::path::{Path, PathBuf};
use std::sync::Arc;

/// The override file's name inside `resources/`.
pub const START_VALUES_FILE: &str = "start_values.txt";

/// Decodes `%XX` escapes; `None` for a malformed escape or a result that is not UTF-8.
fn percent_decode(text: &str) -> Option<String> {
    let bytes = text.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] == b'%' {
            let hex = std::str::from_utf8(bytes.get(i + 1..i + 3)?).ok()?;
            out.push(u8::from_str_radix(hex, 16).ok()?);
            i += 3;
        } else {
            out.push(bytes[i]);
            i += 1;
        }
    }
    String::from_utf8(out).ok()
}

/// Turns a `file:` URI into a directory path.
///
/// Accepted: `file:///abs`, `file:/abs`, `file://localhost/abs`, `file://host/abs` (the host is
/// ignored: FMUs are unpacked locally), percent escapes, with or without a trailing slash (FMPy
/// passes none). Anything else (another scheme, a relative path) is `None`.
pub fn parse_file_uri(uri: &str) -> Option<PathBuf> {
    let rest = uri.strip_prefix("file:")?;
    let path = if let Some(after) = rest.strip_prefix("//") {
        // Authority up to the next '/': empty for file:///abs.
        let slash = after.find('/')?;
        &after[slash..]
    } else {
        rest
    };
    if !path.starts_with('/') {
        return None;
    }
    let decoded = percent_decode(path)?;
    let trimmed = decoded.trim_end_matches('/');
    Some(PathBuf::from(if trimmed.is_empty() {
        "/"
    } else {
        trimmed
    }))
}

/// The `file:///…` URI of an absolute directory, percent-encoding every byte that is not an
/// unreserved URI character or `/` (what [`parse_file_uri`] reads back).
pub fn file_uri(dir: &Path) -> String {
    use std::os::unix::ffi::OsStrExt as _;
    let mut uri = String::from("file://");
    for &b in dir.as_os_str().as_bytes() {
        if b.is_ascii_alphanumeric() || b"-._~/".contains(&b) {
            uri.push(char::from(b));
        } else {
            uri.push_str(&format!("%{b:02X}"));
        }
    }
    uri
}

/// Why the start values of `resources/` cannot be read.
#[derive(Debug, Clone, thiserror::Error)]
#[non_exhaustive]
pub enum StartValuesError {
    /// A line that is not `name = value`.
    #[error("line {line}: expected `name = value`, got `{text}`")]
    Syntax {
        /// 1-based line number.
        line: usize,
        /// The line, without its comment.
        text: String,
    },
    /// A value that is not a number.
    #[error("line {line}: `{text}` is not a number")]
    NotANumber {
        /// 1-based line number.
        line: usize,
        /// The value as written.
        text: String,
    },
    /// A syntax error in the file at `path`.
    #[error("{}: {error}", path.display())]
    InFile {
        /// The file.
        path: PathBuf,
        /// What is wrong with its text.
        error: Box<StartValuesError>,
    },
    /// The file exists but cannot be read.
    #[error("{}: {error}", path.display())]
    Read {
        /// The file.
        path: PathBuf,
        /// The system's error.
        error: Arc<std::io::Error>,
    },
}

/// Parses `name = value` lines (`#` starts a comment). Returns the pairs in file order.
pub fn parse_start_values(text: &str) -> Result<Vec<(String, f64)>, StartValuesError> {
    let mut out = Vec::new();
    for (n, line) in text.lines().enumerate() {
        let line = line.split('#').next().unwrap_or("").trim();
        if line.is_empty() {
            continue;
        }
        let (name, value) = line
            .split_once('=')
            .ok_or_else(|| StartValuesError::Syntax {
                line: n + 1,
                text: line.to_owned(),
            })?;
        let value: f64 = value
            .trim()
            .parse()
            .map_err(|_| StartValuesError::NotANumber {
                line: n + 1,
                text: value.trim().to_owned(),
            })?;
        out.push((name.trim().to_string(), value));
    }
    Ok(out)
}

/// Renders overrides in the format [`parse_start_values`] reads (round-trip exact numbers).
pub fn render_start_values(overrides: &[(String, f64)]) -> String {
    let mut text = String::from("# Parameter start values this FMU was packaged with.\n");
    for (name, value) in overrides {
        text.push_str(&format!("{name} = {value}\n"));
    }
    text
}

/// Reads the override file in the unpacked `resources/` folder; `Ok(empty)` when there is none.
pub fn read_start_values(dir: Option<&Path>) -> Result<Vec<(String, f64)>, StartValuesError> {
    let Some(dir) = dir else {
        return Ok(Vec::new());
    };
    let path = dir.join(START_VALUES_FILE);
    match std::fs::read_to_string(&path) {
        Ok(text) => parse_start_values(&text).map_err(|e| StartValuesError::InFile {
            path,
            error: Box::new(e),
        }),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(Vec::new()),
        Err(e) => Err(StartValuesError::Read {
            path,
            error: Arc::new(e),
        }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn uri_forms() {
        let want = Some(PathBuf::from("/tmp/a b/res"));
        for uri in [
            "file:///tmp/a%20b/res",
            "file:///tmp/a%20b/res/",
            "file:/tmp/a%20b/res",
            "file://localhost/tmp/a%20b/res",
            "file://host/tmp/a%20b/res/",
        ] {
            assert_eq!(parse_file_uri(uri), want, "{uri}");
        }
        assert_eq!(parse_file_uri("file:///"), Some(PathBuf::from("/")));
        let odd = PathBuf::from("/tmp/a b/100%/ü#x");
        assert_eq!(parse_file_uri(&file_uri(&odd)), Some(odd));
        for bad in [
            "http://x/y",
            "file:relative",
            "/tmp/x",
            "file:///a%2",
            "file:///a%zz",
            "file://host",
        ] {
            assert_eq!(parse_file_uri(bad), None, "{bad}");
        }
    }

    #[test]
    fn start_values_round_trip() {
        let v = vec![
            ("Kp".to_string(), 0.1 + 0.2),
            ("N".to_string(), 4.0),
            ("x".to_string(), -1e-300),
        ];
        assert_eq!(parse_start_values(&render_start_values(&v)).ok(), Some(v));
        assert!(parse_start_values("Kp 3").is_err());
        assert!(parse_start_values("Kp = three").is_err());
    }
}

//! Where an error is ([`Loc`]) and why reading failed ([`SspError`]): one line each, naming the
//! file, the element with its line, and the fix.

use std::fmt;
use std::io;
use std::path::{Path, PathBuf};

/// Where an error is: a file, a line (1-based) and the element, spelled with the conventional
/// prefixes (`ssd:Connection`) and its `name` if it has one.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Loc {
    /// The file as the user knows it (inside an archive: `system.ssp/SystemStructure.ssd`).
    pub file: PathBuf,
    /// The line of the element's start tag.
    pub line: u32,
    /// The element, e.g. `ssd:Component name="ctrl"`.
    pub element: String,
}

impl fmt::Display for Loc {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{}:{}: <{}>",
            self.file.display(),
            self.line,
            self.element
        )
    }
}

/// Why an SSP could not be read. Every message is one line naming the file, the element (with
/// its line) and the fix.
#[derive(Debug, thiserror::Error)]
pub enum SspError {
    /// The path given is not something holding an SSP system.
    #[error("{}: {problem}; fix: {fix}", path.display())]
    Path {
        /// The path given.
        path: PathBuf,
        /// What is wrong with it.
        problem: String,
        /// What to do.
        fix: String,
    },
    /// A file could not be read.
    #[error("{}: cannot read: {source}; fix: {fix}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The error.
        #[source]
        source: io::Error,
        /// What to do.
        fix: String,
    },
    /// An `.ssp` that is not a usable zip archive, or holds no `SystemStructure.ssd`.
    #[error("{}: {problem}; fix: {fix}", path.display())]
    Archive {
        /// The archive.
        path: PathBuf,
        /// What is wrong with it.
        problem: String,
        /// What to do.
        fix: String,
    },
    /// Not well-formed XML.
    #[error("{}:{line}:{column}: malformed XML: {message}; fix: {fix}", file.display())]
    Xml {
        /// The file.
        file: PathBuf,
        /// Line of the error (1-based).
        line: u32,
        /// Column of the error (1-based).
        column: u32,
        /// The parser's message.
        message: String,
        /// What to do.
        fix: String,
    },
    /// An SSP 1.0 feature this reader does not run.
    #[error("{at}: not supported: {what}; fix: {fix}")]
    Unsupported {
        /// Where.
        at: Loc,
        /// The feature.
        what: String,
        /// What to write instead.
        fix: String,
    },
    /// An element SSP 1.0 does not define at this place.
    #[error(
        "{at}: not an element of <{parent}> (allowed: {allowed}); fix: remove it or correct its name or namespace"
    )]
    UnknownElement {
        /// The element.
        at: Loc,
        /// Its parent, e.g. `ssd:Component`.
        parent: String,
        /// The elements allowed there.
        allowed: String,
    },
    /// A missing or wrong attribute, a duplicate, an inconsistent declaration.
    #[error("{at}: {problem}; fix: {fix}")]
    Invalid {
        /// Where.
        at: Loc,
        /// What is wrong.
        problem: String,
        /// What to do.
        fix: String,
    },
    /// A name that refers to nothing: a connection to an unknown component or connector, a
    /// system-level parameter naming no component.
    #[error("{at}: {problem}; fix: {fix}")]
    UnknownReference {
        /// Where.
        at: Loc,
        /// What is not found.
        problem: String,
        /// What to do.
        fix: String,
    },
    /// A file the system refers to (an FMU, an `.ssv`) is not there.
    #[error("{at}: {problem}; fix: {fix}")]
    MissingFile {
        /// The referring element.
        at: Loc,
        /// What is missing, and where it was looked for.
        problem: String,
        /// What to do.
        fix: String,
    },
}

impl SspError {
    /// The element the error is about, if it is about one.
    pub fn loc(&self) -> Option<&Loc> {
        match self {
            SspError::Unsupported { at, .. }
            | SspError::UnknownElement { at, .. }
            | SspError::Invalid { at, .. }
            | SspError::UnknownReference { at, .. }
            | SspError::MissingFile { at, .. } => Some(at),
            _ => None,
        }
    }
}

pub(super) fn io_error(path: &Path, source: io::Error) -> SspError {
    SspError::Io {
        path: path.to_path_buf(),
        source,
        fix: "check that the file exists and is readable".into(),
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]

    use super::super::fixtures::*;

    #[test]
    fn messages_are_one_line() {
        let e = parse_str("<a>\n<b>\n</a>").unwrap_err().to_string();
        assert!(!e.contains('\n'), "{e}");
        assert!(e.starts_with("t.ssd:3:"), "{e}");
    }
}

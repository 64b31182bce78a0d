//! Reading SSP 1.0: an `.ssp` archive, a folder holding `SystemStructure.ssd`, or an `.ssd` file,
//! into a [`SystemFile`].
//!
//! What is read:
//! - `ssd:Component`s of type `application/x-fmu-sharedlibrary` (the default), with their
//!   `source` resolved against the folder of the `.ssd` (the archive root for an archive);
//! - their `ssd:Connectors` (`ssc:Real` with its `unit`, `ssc:Integer`, `ssc:Boolean`);
//! - `ssd:Connections`, with an optional `ssc:LinearTransformation`;
//! - `ssd:ParameterBindings`, inline (`ssd:ParameterValues` holding an `ssv:ParameterSet`) or in
//!   an `.ssv` file (`source`, relative to the `.ssd`'s folder), with their `prefix`; bindings on
//!   the `ssd:System` apply to the component their (prefixed) names start with (`ctrl.Kp`);
//! - `ssd:DefaultExperiment` `startTime`/`stopTime`;
//! - the OSP annotations libcosim writes and reads (namespace [`OSP_NS`], annotation type
//!   [`OSP_ANNOTATION_TYPE`]): `osp:Algorithm/osp:FixedStepAlgorithm baseStepSize` in the
//!   default experiment, and `osp:StepSizeHint value` on a component.
//!
//! Everything else SSP 1.0 defines is an error naming the element, its line and what to do
//! instead: nested systems, signal dictionaries, system connectors, parameter mappings,
//! String/Enumeration/Binary types, mapping transformations, other component types, Model
//! Exchange. Nothing is silently dropped, with three deliberate exceptions that carry no
//! simulation semantics:
//! - **annotations of other types** (`ssc:Annotation type="…"` other than
//!   [`OSP_ANNOTATION_TYPE`]), and annotations on elements where OSP defines none of ours: SSP
//!   makes annotations the place for vendor data, which a tool that does not know the vendor
//!   must skip;
//! - **definitions** (`ssc:Units`, `ssc:Enumerations`): they only define names; a connector or
//!   parameter that would need them is checked where it is used;
//! - **graphics** (`ssd:ElementGeometry`, `ssd:ConnectorGeometry`, `ssd:ConnectionGeometry`,
//!   `ssd:SystemGeometry`, `ssd:GraphicalElements`): drawing data of editors.
//!
//! Units are not converted: a connection between `ssc:Real` connectors declaring different units
//! is an error unless it says `suppressUnitConversion="true"`.
//!
//! Every error is one line: `file:line: <element name="…">: problem; fix: what to change`.

use std::collections::HashMap;
use std::fmt;
use std::fs;
use std::io;
use std::path::{Path, PathBuf};

use roxmltree::{Document, Node};

use super::{
    Component, Connection, Connector, ConnectorKind, ConnectorType, Experiment, Linear,
    ParameterValue, SystemFile,
};

/// `ssd:` — SystemStructureDescription.
pub const SSD_NS: &str = "http://ssp-standard.org/SSP1/SystemStructureDescription";
/// `ssc:` — SystemStructureCommon.
pub const SSC_NS: &str = "http://ssp-standard.org/SSP1/SystemStructureCommon";
/// `ssv:` — SystemStructureParameterValues.
pub const SSV_NS: &str = "http://ssp-standard.org/SSP1/SystemStructureParameterValues";
/// `ssm:` — SystemStructureParameterMapping (not supported).
pub const SSM_NS: &str = "http://ssp-standard.org/SSP1/SystemStructureParameterMapping";
/// `ssb:` — SystemStructureSignalDictionary (not supported).
pub const SSB_NS: &str = "http://ssp-standard.org/SSP1/SystemStructureSignalDictionary";
/// `osp:` — the Open Simulation Platform's SSP annotations, as libcosim spells them.
pub const OSP_NS: &str = "http://opensimulationplatform.com/SSP/OSPAnnotations";
/// The `type` of an `ssc:Annotation` holding OSP elements.
pub const OSP_ANNOTATION_TYPE: &str = "com.opensimulationplatform";
/// The MIME type of an FMU component (the default of `ssd:Component type`).
pub const FMU_MIME: &str = "application/x-fmu-sharedlibrary";
/// The MIME type of an SSV parameter set (the default of `ssd:ParameterBinding type`).
pub const PARAMETER_SET_MIME: &str = "application/x-ssp-parameter-set";
/// The system file of an archive or folder.
pub const DEFAULT_SSD: &str = "SystemStructure.ssd";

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

/// An SSP opened for running: the system, with every component source an absolute path to an
/// existing file. For an archive the files live in a temporary folder owned by this value and
/// deleted when it is dropped, so keep it alive while the FMUs are in use.
#[derive(Debug)]
pub struct Opened {
    /// The system.
    pub system: SystemFile,
    /// The folder the `.ssd` is in (the extracted archive's root for an archive), absolute.
    pub root: PathBuf,
    /// The `.ssd` file read, absolute.
    pub ssd: PathBuf,
    /// The archive, if one was opened.
    pub archive: Option<PathBuf>,
    _extracted: Option<tempfile::TempDir>,
}

/// Opens an SSP: `path` is an `.ssp` archive (a zip file, extracted into a temporary folder), a
/// folder holding `SystemStructure.ssd`, or an `.ssd` file.
pub fn open(path: &Path) -> Result<Opened, SspError> {
    let meta = fs::metadata(path).map_err(|e| {
        if e.kind() == io::ErrorKind::NotFound {
            SspError::Path {
                path: path.to_path_buf(),
                problem: "no such file or folder".into(),
                fix: "give an .ssp archive, an .ssd file or a folder holding SystemStructure.ssd"
                    .into(),
            }
        } else {
            io_error(path, e)
        }
    })?;
    if meta.is_dir() {
        let ssd = path.join(DEFAULT_SSD);
        if !ssd.is_file() {
            let others = list_ssd_files(path);
            let fix = if others.is_empty() {
                "put the system in SystemStructure.ssd in this folder".to_string()
            } else {
                format!(
                    "pass the .ssd file itself ({}) or rename it to SystemStructure.ssd",
                    others.join(", ")
                )
            };
            return Err(SspError::Path {
                path: path.to_path_buf(),
                problem: "folder holds no SystemStructure.ssd".into(),
                fix,
            });
        }
        let root = canonical(path)?;
        let text = read_text(&ssd)?;
        let system = parse(&text, &ssd, &root, None, true)?;
        return Ok(Opened {
            system,
            ssd: root.join(DEFAULT_SSD),
            root,
            archive: None,
            _extracted: None,
        });
    }
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    match ext.as_deref() {
        Some("ssd") => {
            let parent = match path.parent() {
                Some(p) if !p.as_os_str().is_empty() => p,
                _ => Path::new("."),
            };
            let root = canonical(parent)?;
            let text = read_text(path)?;
            let system = parse(&text, path, &root, None, true)?;
            let ssd = canonical(path)?;
            Ok(Opened {
                system,
                root,
                ssd,
                archive: None,
                _extracted: None,
            })
        }
        _ if ext.as_deref() == Some("ssp") || is_zip(path) => open_archive(path),
        _ => Err(SspError::Path {
            path: path.to_path_buf(),
            problem: "neither an .ssp archive, an .ssd file nor a folder".into(),
            fix: "give an .ssp archive, an .ssd file or a folder holding SystemStructure.ssd"
                .into(),
        }),
    }
}

/// Parses the text of an `.ssd`. `file` names it in errors (and its folder names `.ssv` files in
/// errors); `root` is the folder the `.ssd` is in, against which component sources and `.ssv`
/// sources are resolved. Reads the `.ssv` files the bindings name, but does not check that the
/// FMUs exist ([`open`] does); a source becomes `root` joined with the relative path.
pub fn parse_ssd(text: &str, file: &Path, root: &Path) -> Result<SystemFile, SspError> {
    parse(text, file, root, None, false)
}

fn open_archive(path: &Path) -> Result<Opened, SspError> {
    let archive_err = |problem: String| SspError::Archive {
        path: path.to_path_buf(),
        problem,
        fix: "an .ssp must be a zip archive with SystemStructure.ssd at its root; re-create it \
              with a zip tool"
            .into(),
    };
    let file = fs::File::open(path).map_err(|e| io_error(path, e))?;
    let mut zip = zip::ZipArchive::new(file)
        .map_err(|e| archive_err(format!("not a readable zip archive ({e})")))?;
    if zip.index_for_name(DEFAULT_SSD).is_none() {
        let others: Vec<String> = zip
            .file_names()
            .filter(|n| n.to_ascii_lowercase().ends_with(".ssd"))
            .map(str::to_string)
            .collect();
        let found = if others.is_empty() {
            String::new()
        } else {
            format!(" (it holds {})", others.join(", "))
        };
        return Err(SspError::Archive {
            path: path.to_path_buf(),
            problem: format!("no SystemStructure.ssd at the archive root{found}"),
            fix: "put the system description at SystemStructure.ssd in the archive root".into(),
        });
    }
    let dir = tempfile::Builder::new()
        .prefix("cosim-ssp-")
        .tempdir()
        .map_err(|e| io_error(&std::env::temp_dir(), e))?;
    zip.extract(dir.path())
        .map_err(|e| archive_err(format!("cannot extract ({e})")))?;
    let root = canonical(dir.path())?;
    let ssd = root.join(DEFAULT_SSD);
    let text = read_text(&ssd)?;
    let shown = path.join(DEFAULT_SSD);
    let system = parse(&text, &shown, &root, Some(path), true)?;
    Ok(Opened {
        system,
        root,
        ssd,
        archive: Some(path.to_path_buf()),
        _extracted: Some(dir),
    })
}

fn is_zip(path: &Path) -> bool {
    use std::io::Read;
    let mut magic = [0u8; 4];
    fs::File::open(path)
        .and_then(|mut f| f.read_exact(&mut magic))
        .is_ok()
        && magic == *b"PK\x03\x04"
}

fn list_ssd_files(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = fs::read_dir(dir)
        .into_iter()
        .flatten()
        .flatten()
        .filter_map(|e| e.file_name().into_string().ok())
        .filter(|n| n.to_ascii_lowercase().ends_with(".ssd"))
        .collect();
    names.sort();
    names
}

fn io_error(path: &Path, source: io::Error) -> SspError {
    SspError::Io {
        path: path.to_path_buf(),
        source,
        fix: "check that the file exists and is readable".into(),
    }
}

fn canonical(path: &Path) -> Result<PathBuf, SspError> {
    fs::canonicalize(path).map_err(|e| io_error(path, e))
}

fn read_text(path: &Path) -> Result<String, SspError> {
    let bytes = fs::read(path).map_err(|e| io_error(path, e))?;
    String::from_utf8(bytes).map_err(|e| SspError::Xml {
        file: path.to_path_buf(),
        line: 1,
        column: 1,
        message: format!("not UTF-8 ({e})"),
        fix: "save the file as UTF-8".into(),
    })
}

fn parse_xml<'i>(text: &'i str, file: &Path) -> Result<Document<'i>, SspError> {
    Document::parse(text).map_err(|e| {
        let pos = e.pos();
        SspError::Xml {
            file: file.to_path_buf(),
            line: pos.row,
            column: pos.col,
            message: e.to_string(),
            fix: "correct the XML there (every tag closed, attributes quoted, prefixes declared)"
                .into(),
        }
    })
}

fn parse(
    text: &str,
    file: &Path,
    root: &Path,
    archive: Option<&Path>,
    check_sources: bool,
) -> Result<SystemFile, SspError> {
    let doc = parse_xml(text, file)?;
    let reader = Reader {
        file,
        root,
        archive,
        check_sources,
    };
    reader.document(&doc)
}

// ---------------------------------------------------------------------------------------------
// Element helpers.

/// The element's name with the conventional prefix of its namespace.
fn qname(n: Node) -> String {
    let local = n.tag_name().name();
    let prefix = match n.tag_name().namespace() {
        Some(SSD_NS) => "ssd:",
        Some(SSC_NS) => "ssc:",
        Some(SSV_NS) => "ssv:",
        Some(SSM_NS) => "ssm:",
        Some(SSB_NS) => "ssb:",
        Some(OSP_NS) => "osp:",
        Some(other) => return format!("{{{other}}}{local}"),
        None => "",
    };
    format!("{prefix}{local}")
}

/// The element as errors name it: `ssd:Component name="ctrl"`.
fn describe(n: Node) -> String {
    match n.attribute("name") {
        Some(name) => format!("{} name={:?}", qname(n), name),
        None => qname(n),
    }
}

fn is(n: Node, ns: &str, name: &str) -> bool {
    n.is_element() && n.tag_name().namespace() == Some(ns) && n.tag_name().name() == name
}

fn in_ns(n: Node, ns: &str) -> bool {
    n.tag_name().namespace() == Some(ns)
}

/// A list of names for a fix, shortened.
fn list(names: &[&str]) -> String {
    const MAX: usize = 12;
    if names.is_empty() {
        return "(none)".into();
    }
    let mut s = names
        .iter()
        .take(MAX)
        .map(|n| format!("{n:?}"))
        .collect::<Vec<_>>()
        .join(", ");
    if names.len() > MAX {
        s.push_str(&format!(", … ({} in all)", names.len()));
    }
    s
}

/// Error constructors bound to one file.
struct Ctx<'f> {
    file: &'f Path,
}

impl Ctx<'_> {
    fn loc(&self, n: Node) -> Loc {
        let pos = n.document().text_pos_at(n.range().start);
        Loc {
            file: self.file.to_path_buf(),
            line: pos.row,
            element: describe(n),
        }
    }

    fn invalid(&self, n: Node, problem: impl Into<String>, fix: impl Into<String>) -> SspError {
        SspError::Invalid {
            at: self.loc(n),
            problem: problem.into(),
            fix: fix.into(),
        }
    }

    fn unsupported(&self, n: Node, what: impl Into<String>, fix: impl Into<String>) -> SspError {
        SspError::Unsupported {
            at: self.loc(n),
            what: what.into(),
            fix: fix.into(),
        }
    }

    fn unknown_ref(&self, n: Node, problem: impl Into<String>, fix: impl Into<String>) -> SspError {
        SspError::UnknownReference {
            at: self.loc(n),
            problem: problem.into(),
            fix: fix.into(),
        }
    }

    fn unknown_element(&self, n: Node, parent: Node, allowed: &[&str]) -> SspError {
        SspError::UnknownElement {
            at: self.loc(n),
            parent: qname(parent),
            allowed: allowed.join(", "),
        }
    }

    /// The element children of `n`; text other than white space is an error.
    fn kids<'a, 'i>(&self, n: Node<'a, 'i>) -> Result<Vec<Node<'a, 'i>>, SspError> {
        let mut out = Vec::new();
        for c in n.children() {
            if c.is_element() {
                out.push(c);
            } else if c.is_text() {
                let t = c.text().unwrap_or("").trim();
                if !t.is_empty() {
                    let shown: String = t.chars().take(30).collect();
                    return Err(self.invalid(
                        n,
                        format!("holds text {shown:?}"),
                        "remove the text; SSP elements carry their data in attributes",
                    ));
                }
            }
        }
        Ok(out)
    }

    /// Stores `c` in `slot`, which must be empty.
    fn once<'a, 'i>(
        &self,
        slot: &mut Option<Node<'a, 'i>>,
        c: Node<'a, 'i>,
        parent: Node,
    ) -> Result<(), SspError> {
        if let Some(first) = slot {
            let line = first.document().text_pos_at(first.range().start).row;
            return Err(self.invalid(
                c,
                format!(
                    "appears twice in <{}> (first on line {line})",
                    qname(parent)
                ),
                "keep one",
            ));
        }
        *slot = Some(c);
        Ok(())
    }

    fn required<'a>(&self, n: Node<'a, '_>, attr: &str) -> Result<&'a str, SspError> {
        match n.attribute(attr) {
            Some(v) if !v.trim().is_empty() => Ok(v),
            Some(_) => Err(self.invalid(
                n,
                format!("{attr} is empty"),
                format!("give {attr} a value"),
            )),
            None => Err(self.invalid(
                n,
                format!("has no {attr} attribute"),
                format!("add {attr}=\"…\""),
            )),
        }
    }

    fn real(&self, n: Node, attr: &str, s: &str) -> Result<f64, SspError> {
        match s.trim().parse::<f64>() {
            Ok(x) if x.is_finite() => Ok(x),
            _ => Err(self.invalid(
                n,
                format!("{attr}={s:?} is not a finite number"),
                format!("write {attr} as a decimal number, e.g. {attr}=\"0.01\""),
            )),
        }
    }

    fn opt_real(&self, n: Node, attr: &str) -> Result<Option<f64>, SspError> {
        n.attribute(attr).map(|s| self.real(n, attr, s)).transpose()
    }

    fn positive(&self, n: Node, attr: &str) -> Result<f64, SspError> {
        let s = self.required(n, attr)?;
        let x = self.real(n, attr, s)?;
        if x <= 0.0 {
            return Err(self.invalid(
                n,
                format!("{attr}={s:?} is not positive"),
                format!("give a step size in seconds greater than 0, e.g. {attr}=\"0.01\""),
            ));
        }
        Ok(x)
    }

    fn boolean(&self, n: Node, attr: &str, s: &str) -> Result<bool, SspError> {
        match s.trim() {
            "true" | "1" => Ok(true),
            "false" | "0" => Ok(false),
            _ => Err(self.invalid(
                n,
                format!("{attr}={s:?} is not a boolean"),
                format!("write {attr}=\"true\" or {attr}=\"false\""),
            )),
        }
    }

    fn integer(&self, n: Node, attr: &str, s: &str) -> Result<i64, SspError> {
        s.trim().parse::<i32>().map(i64::from).map_err(|_| {
            self.invalid(
                n,
                format!("{attr}={s:?} is not a 32-bit integer"),
                format!("write {attr} as a whole number between -2147483648 and 2147483647"),
            )
        })
    }

    /// Checks `version` of an `.ssd` or `.ssv` root: SSP 1.x.
    fn version(&self, n: Node, what: &str) -> Result<(), SspError> {
        let v = self.required(n, "version")?;
        let ok = v
            .strip_prefix("1.")
            .map(|rest| {
                let digits = rest.split('-').next().unwrap_or("");
                !digits.is_empty() && digits.bytes().all(|b| b.is_ascii_digit())
            })
            .unwrap_or(false);
        if !ok {
            return Err(self.unsupported(
                n,
                format!("{what} version {v:?}"),
                "write an SSP 1.0 file (version=\"1.0\")",
            ));
        }
        Ok(())
    }

    /// A relative URI (`source` of a component or binding) as a relative path.
    fn relative_uri(&self, n: Node, attr: &str, uri: &str) -> Result<PathBuf, SspError> {
        let bad = |problem: String| {
            self.unsupported(
                n,
                problem,
                format!(
                    "give {attr} as a path relative to the .ssd with / separators, e.g. \
                     {attr}=\"resources/model.fmu\""
                ),
            )
        };
        if uri.contains('#') {
            return Err(bad(format!("{attr}={uri:?}: a URI with a fragment")));
        }
        let scheme_end = uri.find(':');
        if let Some(i) = scheme_end {
            let scheme = &uri[..i];
            if !scheme.is_empty()
                && scheme
                    .chars()
                    .all(|c| c.is_ascii_alphanumeric() || "+-.".contains(c))
            {
                return Err(bad(format!("{attr}={uri:?}: an absolute URI")));
            }
        }
        if uri.starts_with('/') {
            return Err(bad(format!("{attr}={uri:?}: an absolute path")));
        }
        if uri.contains('\\') {
            return Err(bad(format!("{attr}={uri:?}: backslashes in a URI")));
        }
        let decoded = percent_decode(uri).ok_or_else(|| {
            self.invalid(
                n,
                format!("{attr}={uri:?} has a bad %-escape"),
                "write %XX escapes of UTF-8 bytes, e.g. %20 for a space",
            )
        })?;
        let mut path = PathBuf::new();
        for seg in decoded.split('/') {
            match seg {
                "" | "." => {}
                s => path.push(s),
            }
        }
        if path.as_os_str().is_empty() {
            return Err(self.invalid(
                n,
                format!("{attr}={uri:?} names no file"),
                format!("give {attr} the path of a file"),
            ));
        }
        Ok(path)
    }
}

fn percent_decode(s: &str) -> Option<String> {
    let bytes = s.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] == b'%' {
            let hex = s.get(i + 1..i + 3)?;
            out.push(u8::from_str_radix(hex, 16).ok()?);
            i += 3;
        } else {
            out.push(bytes[i]);
            i += 1;
        }
    }
    String::from_utf8(out).ok()
}

// ---------------------------------------------------------------------------------------------
// The reader.

struct Reader<'a> {
    /// The `.ssd` as errors name it.
    file: &'a Path,
    /// The folder the `.ssd` is in.
    root: &'a Path,
    /// The archive the root was extracted from.
    archive: Option<&'a Path>,
    /// Whether component sources must exist (and are made canonical).
    check_sources: bool,
}

/// A parameter value with where it was set.
struct Param {
    name: String,
    value: ParameterValue,
    at: Loc,
}

impl Reader<'_> {
    fn ctx(&self) -> Ctx<'_> {
        Ctx { file: self.file }
    }

    fn document(&self, doc: &Document) -> Result<SystemFile, SspError> {
        let ctx = self.ctx();
        let top = doc.root_element();
        if !is(top, SSD_NS, "SystemStructureDescription") {
            return Err(ctx.invalid(
                top,
                "is not an SSP system structure description",
                format!(
                    "the root element must be <ssd:SystemStructureDescription \
                     xmlns:ssd=\"{SSD_NS}\" version=\"1.0\" name=\"…\">"
                ),
            ));
        }
        ctx.version(top, "SSD")?;
        let name = ctx.required(top, "name")?.to_string();
        let allowed = [
            "ssd:System",
            "ssd:Enumerations",
            "ssd:Units",
            "ssd:DefaultExperiment",
            "ssd:Annotations",
        ];
        let (mut system, mut experiment, mut enums, mut units, mut notes) =
            (None, None, None, None, None);
        for c in ctx.kids(top)? {
            let slot = match (in_ns(c, SSD_NS), c.tag_name().name()) {
                (true, "System") => &mut system,
                (true, "DefaultExperiment") => &mut experiment,
                (true, "Enumerations") => &mut enums,
                (true, "Units") => &mut units,
                (true, "Annotations") => &mut notes,
                _ => return Err(ctx.unknown_element(c, top, &allowed)),
            };
            ctx.once(slot, c, top)?;
        }
        let experiment = match experiment {
            Some(e) => self.experiment(e)?,
            None => Experiment {
                start: 0.0,
                stop: None,
                base_step: None,
            },
        };
        let Some(system) = system else {
            return Err(ctx.invalid(
                top,
                "holds no ssd:System",
                "add <ssd:System name=\"…\"> with the components in <ssd:Elements>",
            ));
        };
        let (sys_name, components, connections) = self.system(system, &experiment)?;
        Ok(SystemFile {
            name,
            system: sys_name,
            components,
            connections,
            experiment,
        })
    }

    fn experiment(&self, n: Node) -> Result<Experiment, SspError> {
        let ctx = self.ctx();
        let start = ctx.opt_real(n, "startTime")?.unwrap_or(0.0);
        let stop = ctx.opt_real(n, "stopTime")?;
        if let Some(stop) = stop
            && stop <= start
        {
            return Err(ctx.invalid(
                n,
                format!("stopTime {stop} is not after startTime {start}"),
                "give a stopTime greater than startTime",
            ));
        }
        let mut base: Option<(f64, Node)> = None;
        for c in ctx.kids(n)? {
            if !is(c, SSD_NS, "Annotations") {
                return Err(ctx.unknown_element(c, n, &["ssd:Annotations"]));
            }
            for body in self.osp_annotations(c)? {
                // libcosim writes <osp:Algorithm><osp:FixedStepAlgorithm …/></osp:Algorithm>;
                // a bare <osp:FixedStepAlgorithm> is read too.
                let algorithms = if is(body, OSP_NS, "Algorithm") {
                    ctx.kids(body)?
                } else {
                    vec![body]
                };
                for a in algorithms {
                    if is(a, OSP_NS, "FixedStepAlgorithm") {
                        if let Some((_, first)) = base {
                            let line = first.document().text_pos_at(first.range().start).row;
                            return Err(ctx.invalid(
                                a,
                                format!("a second base step (the first is on line {line})"),
                                "keep one osp:FixedStepAlgorithm",
                            ));
                        }
                        // numWorkerThreads is a threading hint of libcosim's: no effect here.
                        base = Some((ctx.positive(a, "baseStepSize")?, a));
                    } else if in_ns(a, OSP_NS) {
                        return Err(ctx.unsupported(
                            a,
                            format!("the OSP algorithm {}", qname(a)),
                            "use <osp:FixedStepAlgorithm baseStepSize=\"…\"/>",
                        ));
                    } else {
                        return Err(ctx.unknown_element(
                            a,
                            a.parent().unwrap_or(a),
                            &["osp:Algorithm", "osp:FixedStepAlgorithm"],
                        ));
                    }
                }
            }
        }
        Ok(Experiment {
            start,
            stop,
            base_step: base.map(|(x, _)| x),
        })
    }

    /// The contents of the OSP annotations (`ssc:Annotation type="com.opensimulationplatform"`)
    /// in an `ssd:Annotations`; annotations of other types are vendor data and skipped.
    fn osp_annotations<'a, 'i>(&self, n: Node<'a, 'i>) -> Result<Vec<Node<'a, 'i>>, SspError> {
        let ctx = self.ctx();
        let mut out = Vec::new();
        for a in ctx.kids(n)? {
            if !is(a, SSC_NS, "Annotation") {
                return Err(ctx.unknown_element(a, n, &["ssc:Annotation"]));
            }
            let ty = ctx.required(a, "type")?;
            if ty.trim() != OSP_ANNOTATION_TYPE {
                continue;
            }
            out.extend(ctx.kids(a)?);
        }
        Ok(out)
    }

    fn system(
        &self,
        n: Node,
        experiment: &Experiment,
    ) -> Result<(String, Vec<Component>, Vec<Connection>), SspError> {
        let ctx = self.ctx();
        let name = ctx.required(n, "name")?.to_string();
        let allowed = [
            "ssd:Elements",
            "ssd:Connections",
            "ssd:ParameterBindings",
            "ssd:ElementGeometry",
            "ssd:SystemGeometry",
            "ssd:GraphicalElements",
            "ssd:Annotations",
        ];
        let (mut elements, mut connections, mut bindings) = (None, None, None);
        for c in ctx.kids(n)? {
            if !in_ns(c, SSD_NS) {
                return Err(ctx.unknown_element(c, n, &allowed));
            }
            match c.tag_name().name() {
                "Elements" => ctx.once(&mut elements, c, n)?,
                "Connections" => ctx.once(&mut connections, c, n)?,
                "ParameterBindings" => ctx.once(&mut bindings, c, n)?,
                "Connectors" => {
                    return Err(ctx.unsupported(
                        c,
                        "connectors of the system itself (an outer interface)",
                        "remove the system's <ssd:Connectors> and connect the components' \
                         connectors to each other",
                    ));
                }
                "SignalDictionaries" => {
                    return Err(ctx.unsupported(
                        c,
                        "signal dictionaries (ssb)",
                        "remove <ssd:SignalDictionaries> and connect the components' connectors \
                         directly",
                    ));
                }
                "ElementGeometry" | "SystemGeometry" | "GraphicalElements" | "Annotations" => {}
                _ => return Err(ctx.unknown_element(c, n, &allowed)),
            }
        }

        let mut components: Vec<Component> = Vec::new();
        let mut lines: Vec<u32> = Vec::new();
        if let Some(elements) = elements {
            for c in ctx.kids(elements)? {
                if is(c, SSD_NS, "Component") {
                    let comp = self.component(c, experiment)?;
                    if let Some(i) = components.iter().position(|o| o.name == comp.name) {
                        return Err(ctx.invalid(
                            c,
                            format!(
                                "a second component named {:?} (the first is on line {})",
                                comp.name, lines[i]
                            ),
                            "give every component a unique name",
                        ));
                    }
                    lines.push(ctx.loc(c).line);
                    components.push(comp);
                } else if is(c, SSD_NS, "System") {
                    return Err(ctx.unsupported(
                        c,
                        "a nested ssd:System",
                        "flatten the system: put its components into the outer <ssd:Elements> \
                         and its connections into the outer <ssd:Connections>",
                    ));
                } else if is(c, SSD_NS, "SignalDictionaryReference") {
                    return Err(ctx.unsupported(
                        c,
                        "a signal dictionary reference",
                        "replace the dictionary's signals by direct connections between the \
                         components' connectors",
                    ));
                } else {
                    return Err(ctx.unknown_element(c, elements, &["ssd:Component"]));
                }
            }
        }

        // System-level bindings come first: a component's own bindings take priority (SSP 1.0,
        // 5.3.5), and later entries in `Component::parameters` win.
        if let Some(b) = bindings {
            let mut system_params: Vec<Vec<(String, ParameterValue)>> =
                vec![Vec::new(); components.len()];
            for p in self.bindings(b)? {
                let target = components
                    .iter()
                    .enumerate()
                    .filter(|(_, c)| {
                        p.name.len() > c.name.len() + 1
                            && p.name.starts_with(&c.name)
                            && p.name.as_bytes()[c.name.len()] == b'.'
                    })
                    .max_by_key(|(_, c)| c.name.len());
                let Some((i, c)) = target else {
                    let names: Vec<&str> = components.iter().map(|c| c.name.as_str()).collect();
                    return Err(SspError::UnknownReference {
                        at: p.at,
                        problem: format!("system-level parameter {:?} names no component", p.name),
                        fix: format!(
                            "name it <component>.<variable> (or give the binding \
                             prefix=\"<component>.\") with a component among {}, or move the \
                             binding into the component",
                            list(&names)
                        ),
                    });
                };
                let var = p.name[c.name.len() + 1..].to_string();
                system_params[i].push((var, p.value));
            }
            for (c, mut params) in components.iter_mut().zip(system_params) {
                params.append(&mut c.parameters);
                c.parameters = params;
            }
        }

        let mut conns = Vec::new();
        if let Some(connections) = connections {
            let mut fed: HashMap<(String, String), u32> = HashMap::new();
            for c in ctx.kids(connections)? {
                if !is(c, SSD_NS, "Connection") {
                    return Err(ctx.unknown_element(c, connections, &["ssd:Connection"]));
                }
                let conn = self.connection(c, &components)?;
                let line = ctx.loc(c).line;
                if let Some(first) = fed.insert(conn.end.clone(), line) {
                    return Err(ctx.invalid(
                        c,
                        format!(
                            "input {}.{} is fed twice (also by the connection on line {first})",
                            conn.end.0, conn.end.1
                        ),
                        "remove one of the connections; an input takes one source",
                    ));
                }
                conns.push(conn);
            }
        }
        Ok((name, components, conns))
    }

    fn component(&self, n: Node, experiment: &Experiment) -> Result<Component, SspError> {
        let ctx = self.ctx();
        let name = ctx.required(n, "name")?.to_string();
        if let Some(ty) = n.attribute("type")
            && ty.trim() != FMU_MIME
        {
            let what = match ty.trim() {
                "application/x-ssp-definition" | "application/x-ssp-package" => {
                    format!("a component of type {ty:?} (a nested system)")
                }
                _ => format!("a component of type {ty:?}"),
            };
            return Err(ctx.unsupported(
                n,
                what,
                format!(
                    "components must be FMUs: export the part as an FMI 2.0 co-simulation \
                     FMU and write type=\"{FMU_MIME}\" (or leave type out)"
                ),
            ));
        }
        match n.attribute("implementation").map(str::trim) {
            None | Some("any") | Some("CoSimulation") => {}
            Some("ModelExchange") => {
                return Err(ctx.unsupported(
                    n,
                    "implementation=\"ModelExchange\"",
                    "use an FMU with a co-simulation implementation and write \
                     implementation=\"CoSimulation\" (or leave it out)",
                ));
            }
            Some(other) => {
                return Err(ctx.invalid(
                    n,
                    format!("implementation={other:?} is not an FMU implementation"),
                    "write implementation=\"CoSimulation\" (or leave it out)",
                ));
            }
        }
        let uri = ctx.required(n, "source")?;
        let source = self.fmu_source(n, uri)?;

        let allowed = [
            "ssd:Connectors",
            "ssd:ElementGeometry",
            "ssd:ParameterBindings",
            "ssd:Annotations",
        ];
        let (mut connectors_node, mut bindings, mut notes) = (None, None, None);
        for c in ctx.kids(n)? {
            match (in_ns(c, SSD_NS), c.tag_name().name()) {
                (true, "Connectors") => ctx.once(&mut connectors_node, c, n)?,
                (true, "ParameterBindings") => ctx.once(&mut bindings, c, n)?,
                (true, "Annotations") => ctx.once(&mut notes, c, n)?,
                (true, "ElementGeometry") => {}
                _ => return Err(ctx.unknown_element(c, n, &allowed)),
            }
        }

        let mut connectors: Vec<Connector> = Vec::new();
        if let Some(cs) = connectors_node {
            let mut lines: Vec<u32> = Vec::new();
            for c in ctx.kids(cs)? {
                if !is(c, SSD_NS, "Connector") {
                    return Err(ctx.unknown_element(c, cs, &["ssd:Connector"]));
                }
                let conn = self.connector(c)?;
                if let Some(i) = connectors.iter().position(|o| o.name == conn.name) {
                    return Err(ctx.invalid(
                        c,
                        format!(
                            "a second connector {:?} in component {name:?} (the first is on \
                             line {})",
                            conn.name, lines[i]
                        ),
                        "declare each connector once",
                    ));
                }
                lines.push(ctx.loc(c).line);
                connectors.push(conn);
            }
        }

        let parameters = match bindings {
            Some(b) => self
                .bindings(b)?
                .into_iter()
                .map(|p| (p.name, p.value))
                .collect(),
            None => Vec::new(),
        };

        let mut hint: Option<f64> = None;
        if let Some(notes) = notes {
            for body in self.osp_annotations(notes)? {
                if is(body, OSP_NS, "StepSizeHint") {
                    if hint.is_some() {
                        return Err(ctx.invalid(
                            body,
                            format!("a second step size hint for component {name:?}"),
                            "keep one osp:StepSizeHint",
                        ));
                    }
                    let h = ctx.positive(body, "value")?;
                    if let Some(base) = experiment.base_step {
                        let ratio = h / base;
                        let whole = ratio.round();
                        if whole < 1.0 || (ratio - whole).abs() > 1e-9 * ratio.max(1.0) {
                            return Err(ctx.invalid(
                                body,
                                format!(
                                    "step size hint {h} s of component {name:?} is not a whole \
                                     multiple of the base step {base} s"
                                ),
                                format!(
                                    "give a multiple of {base}, e.g. value=\"{}\"",
                                    (base * whole.max(1.0) * 1e12).round() / 1e12
                                ),
                            ));
                        }
                    }
                    hint = Some(h);
                } else if in_ns(body, OSP_NS) {
                    return Err(ctx.unsupported(
                        body,
                        format!("the OSP component annotation {}", qname(body)),
                        "use <osp:StepSizeHint value=\"…\"/> or remove it",
                    ));
                } else {
                    return Err(ctx.unknown_element(
                        body,
                        body.parent().unwrap_or(body),
                        &["osp:StepSizeHint"],
                    ));
                }
            }
        }

        Ok(Component {
            name,
            source,
            connectors,
            parameters,
            step_size_hint: hint,
        })
    }

    /// Resolves a component's `source`; with `check_sources`, the file must exist.
    fn fmu_source(&self, n: Node, uri: &str) -> Result<PathBuf, SspError> {
        let ctx = self.ctx();
        let rel = ctx.relative_uri(n, "source", uri)?;
        let path = self.root.join(&rel);
        if !self.check_sources {
            return Ok(path);
        }
        let missing = |problem: String, fix: String| SspError::MissingFile {
            at: ctx.loc(n),
            problem,
            fix,
        };
        match self.archive {
            Some(archive) => {
                let inside = fs::canonicalize(&path)
                    .ok()
                    .filter(|p| p.starts_with(self.root) && p.is_file());
                inside.ok_or_else(|| {
                    missing(
                        format!("FMU {uri:?} is not in the archive {}", archive.display()),
                        format!(
                            "add the FMU to the archive as {} or correct source",
                            rel.display()
                        ),
                    )
                })
            }
            None => match fs::canonicalize(&path) {
                Ok(p) if p.is_file() => Ok(p),
                Ok(p) => Err(missing(
                    format!("source {uri:?} is not a file ({})", p.display()),
                    "point source at the .fmu file (a zip archive), not a folder".into(),
                )),
                Err(_) => Err(missing(
                    format!("FMU {uri:?} not found (no file {})", path.display()),
                    "put the FMU there or correct source (it is relative to the .ssd's folder)"
                        .into(),
                )),
            },
        }
    }

    fn connector(&self, n: Node) -> Result<Connector, SspError> {
        let ctx = self.ctx();
        let name = ctx.required(n, "name")?.to_string();
        let kind_s = ctx.required(n, "kind")?;
        let kind =
            match kind_s.trim() {
                "input" => ConnectorKind::Input,
                "output" => ConnectorKind::Output,
                "parameter" => ConnectorKind::Parameter,
                "calculatedParameter" => ConnectorKind::CalculatedParameter,
                "inout" => {
                    return Err(ctx.unsupported(
                        n,
                        "kind=\"inout\" (a signal dictionary connector)",
                        "give an FMU connector its variable's causality: kind=\"input\" or \
                     kind=\"output\"",
                    ));
                }
                other => return Err(ctx.invalid(
                    n,
                    format!("kind={other:?} is not a connector kind"),
                    "write kind=\"input\", \"output\", \"parameter\" or \"calculatedParameter\"",
                )),
            };
        let allowed = [
            "ssc:Real",
            "ssc:Integer",
            "ssc:Boolean",
            "ssd:ConnectorGeometry",
            "ssd:Annotations",
        ];
        let mut ty: Option<(ConnectorType, Node)> = None;
        for c in ctx.kids(n)? {
            let t = if in_ns(c, SSC_NS) {
                match c.tag_name().name() {
                    "Real" => ConnectorType::Real {
                        unit: c.attribute("unit").map(str::to_string),
                    },
                    "Integer" => ConnectorType::Integer,
                    "Boolean" => ConnectorType::Boolean,
                    t @ ("String" | "Enumeration" | "Binary") => {
                        return Err(ctx.unsupported(
                            c,
                            format!("connector {name:?} of type ssc:{t}"),
                            "connect only Real, Integer and Boolean variables; remove this \
                             connector and its connections",
                        ));
                    }
                    _ => return Err(ctx.unknown_element(c, n, &allowed)),
                }
            } else if is(c, SSD_NS, "ConnectorGeometry") || is(c, SSD_NS, "Annotations") {
                continue;
            } else {
                return Err(ctx.unknown_element(c, n, &allowed));
            };
            if let Some((_, first)) = ty {
                let line = first.document().text_pos_at(first.range().start).row;
                return Err(ctx.invalid(
                    c,
                    format!("a second type for connector {name:?} (the first is on line {line})"),
                    "give the connector one type",
                ));
            }
            ty = Some((t, c));
        }
        let Some((ty, _)) = ty else {
            return Err(ctx.invalid(
                n,
                "declares no type",
                "add the FMU variable's type inside the connector: <ssc:Real/> (with unit=\"…\" \
                 if it has one), <ssc:Integer/> or <ssc:Boolean/>",
            ));
        };
        Ok(Connector { name, kind, ty })
    }

    fn connection(&self, n: Node, components: &[Component]) -> Result<Connection, SspError> {
        let ctx = self.ctx();
        let (Some(se), Some(ee)) = (n.attribute("startElement"), n.attribute("endElement")) else {
            return Err(ctx.unsupported(
                n,
                "a connection to the system's own connectors (no startElement or endElement)",
                "connect two components: give both startElement and endElement",
            ));
        };
        let sc = ctx.required(n, "startConnector")?;
        let ec = ctx.required(n, "endConnector")?;
        let names: Vec<&str> = components.iter().map(|c| c.name.as_str()).collect();
        let find = |attr: &str, elem: &str, cattr: &str, conn: &str| {
            let comp = components.iter().find(|c| c.name == elem).ok_or_else(|| {
                ctx.unknown_ref(
                    n,
                    format!("{attr}={elem:?} names no component"),
                    format!("use one of the components {}", list(&names)),
                )
            })?;
            let connector = comp
                .connectors
                .iter()
                .find(|c| c.name == conn)
                .ok_or_else(|| {
                    let cs: Vec<&str> = comp.connectors.iter().map(|c| c.name.as_str()).collect();
                    ctx.unknown_ref(
                    n,
                    format!("{cattr}={conn:?}: component {elem:?} has no such connector"),
                    format!(
                        "declare {conn:?} in the <ssd:Connectors> of {elem:?}, or use one of {}",
                        list(&cs)
                    ),
                )
                })?;
            Ok::<_, SspError>(connector)
        };
        let start = find("startElement", se, "startConnector", sc)?;
        let end = find("endElement", ee, "endConnector", ec)?;

        let suppress = match n.attribute("suppressUnitConversion") {
            Some(s) => ctx.boolean(n, "suppressUnitConversion", s)?,
            None => false,
        };
        let allowed = [
            "ssc:LinearTransformation",
            "ssd:ConnectionGeometry",
            "ssd:Annotations",
        ];
        let mut linear: Option<Node> = None;
        for c in ctx.kids(n)? {
            if is(c, SSC_NS, "LinearTransformation") {
                ctx.once(&mut linear, c, n)?;
            } else if in_ns(c, SSC_NS)
                && matches!(
                    c.tag_name().name(),
                    "BooleanMappingTransformation"
                        | "IntegerMappingTransformation"
                        | "EnumerationMappingTransformation"
                )
            {
                return Err(ctx.unsupported(
                    c,
                    format!("the transformation {}", qname(c)),
                    "only ssc:LinearTransformation is run; map the values inside an FMU or \
                     remove the transformation",
                ));
            } else if is(c, SSD_NS, "ConnectionGeometry") || is(c, SSD_NS, "Annotations") {
            } else {
                return Err(ctx.unknown_element(c, n, &allowed));
            }
        }

        // SSP's start and end do not say which way data flows; the kinds do.
        use ConnectorKind::*;
        let (from, to, swapped) = match (start.kind, end.kind) {
            (Output, Input) => (start, end, false),
            (Input, Output) => (end, start, true),
            (CalculatedParameter, Parameter) | (Parameter, CalculatedParameter) => {
                return Err(ctx.unsupported(
                    n,
                    "a parameter connection (calculatedParameter to parameter)",
                    "connect an output to an input, or set the parameter with a parameter binding",
                ));
            }
            (a, b) => {
                return Err(ctx.invalid(
                    n,
                    format!(
                        "connects {se}.{sc} ({}) to {ee}.{ec} ({}); a connection joins an output \
                         and an input",
                        a.xml(),
                        b.xml()
                    ),
                    "connect an output connector to an input connector",
                ));
            }
        };
        let (from_el, to_el) = if swapped {
            ((ee, ec), (se, sc))
        } else {
            ((se, sc), (ee, ec))
        };
        match (&from.ty, &to.ty) {
            (ConnectorType::Real { unit: u1 }, ConnectorType::Real { unit: u2 }) => {
                if let (Some(u1), Some(u2)) = (u1, u2)
                    && u1 != u2
                    && !suppress
                {
                    return Err(ctx.invalid(
                        n,
                        format!(
                            "{}.{} is in {u1:?} but {}.{} is in {u2:?}, and units are not \
                             converted",
                            from_el.0, from_el.1, to_el.0, to_el.1
                        ),
                        "make the units equal, or convert with an ssc:LinearTransformation \
                         and write suppressUnitConversion=\"true\"",
                    ));
                }
            }
            (a, b) if std::mem::discriminant(a) == std::mem::discriminant(b) => {}
            (a, b) => {
                return Err(ctx.invalid(
                    n,
                    format!(
                        "connects {}.{} ({}) to {}.{} ({})",
                        from_el.0,
                        from_el.1,
                        type_name(a),
                        to_el.0,
                        to_el.1,
                        type_name(b)
                    ),
                    "connect connectors of the same type",
                ));
            }
        }
        let transform = match linear {
            Some(l) => {
                if !matches!(from.ty, ConnectorType::Real { .. }) {
                    return Err(ctx.invalid(
                        l,
                        format!(
                            "a linear transformation on a {} connection",
                            type_name(&from.ty)
                        ),
                        "use ssc:LinearTransformation only between ssc:Real connectors",
                    ));
                }
                Some(Linear {
                    factor: ctx.opt_real(l, "factor")?.unwrap_or(1.0),
                    offset: ctx.opt_real(l, "offset")?.unwrap_or(0.0),
                })
            }
            None => None,
        };
        Ok(Connection {
            start: (from_el.0.to_string(), from_el.1.to_string()),
            end: (to_el.0.to_string(), to_el.1.to_string()),
            transform,
        })
    }

    /// The parameters of an `ssd:ParameterBindings`, prefixed, in order.
    fn bindings(&self, n: Node) -> Result<Vec<Param>, SspError> {
        let ctx = self.ctx();
        let mut out = Vec::new();
        for b in ctx.kids(n)? {
            if !is(b, SSD_NS, "ParameterBinding") {
                return Err(ctx.unknown_element(b, n, &["ssd:ParameterBinding"]));
            }
            if let Some(ty) = b.attribute("type")
                && ty.trim() != PARAMETER_SET_MIME
            {
                return Err(ctx.unsupported(
                    b,
                    format!("a parameter binding of type {ty:?}"),
                    format!(
                        "give the values as an SSV parameter set (type=\"{PARAMETER_SET_MIME}\" \
                         or no type)"
                    ),
                ));
            }
            match b.attribute("sourceBase").map(str::trim) {
                None | Some("SSD") => {}
                Some("component") => {
                    return Err(ctx.unsupported(
                        b,
                        "sourceBase=\"component\" (a parameter file inside the FMU)",
                        "put the .ssv file beside the .ssd and remove sourceBase",
                    ));
                }
                Some(other) => {
                    return Err(ctx.invalid(
                        b,
                        format!("sourceBase={other:?} is neither \"SSD\" nor \"component\""),
                        "remove sourceBase",
                    ));
                }
            }
            let prefix = b.attribute("prefix").unwrap_or("");
            let allowed = ["ssd:ParameterValues", "ssd:Annotations"];
            let mut values = None;
            for c in ctx.kids(b)? {
                if is(c, SSD_NS, "ParameterValues") {
                    ctx.once(&mut values, c, b)?;
                } else if is(c, SSD_NS, "ParameterMapping") {
                    return Err(ctx.unsupported(
                        c,
                        "a parameter mapping (ssd:ParameterMapping)",
                        "name the parameters in the parameter set by the FMU's variable names \
                         and remove the mapping",
                    ));
                } else if is(c, SSD_NS, "Annotations") {
                } else {
                    return Err(ctx.unknown_element(c, b, &allowed));
                }
            }
            match (b.attribute("source"), values) {
                (Some(_), Some(v)) => {
                    return Err(ctx.invalid(
                        v,
                        "inline values in a binding that also has a source",
                        "remove either the source attribute or the <ssd:ParameterValues>",
                    ));
                }
                (Some(uri), None) => out.extend(self.ssv_file(b, uri, prefix)?),
                (None, Some(v)) => {
                    let mut set = None;
                    for c in ctx.kids(v)? {
                        if is(c, SSV_NS, "ParameterSet") {
                            ctx.once(&mut set, c, v)?;
                        } else if in_ns(c, SSM_NS) {
                            return Err(ctx.unsupported(
                                c,
                                "a parameter mapping (ssm)",
                                "give the values as an <ssv:ParameterSet>",
                            ));
                        } else {
                            return Err(ctx.unknown_element(c, v, &["ssv:ParameterSet"]));
                        }
                    }
                    let Some(set) = set else {
                        return Err(ctx.invalid(
                            v,
                            "holds no ssv:ParameterSet",
                            format!(
                                "put <ssv:ParameterSet xmlns:ssv=\"{SSV_NS}\" version=\"1.0\" \
                                 name=\"…\"> inside, or remove the binding"
                            ),
                        ));
                    };
                    out.extend(parameter_set(&ctx, set, prefix)?);
                }
                (None, None) => {
                    return Err(ctx.invalid(
                        b,
                        "has neither a source nor inline ssd:ParameterValues",
                        "add source=\"parameters.ssv\" or an inline <ssd:ParameterValues>",
                    ));
                }
            }
        }
        Ok(out)
    }

    /// The parameters of an `.ssv` file named by a binding.
    fn ssv_file(&self, binding: Node, uri: &str, prefix: &str) -> Result<Vec<Param>, SspError> {
        let ctx = self.ctx();
        let rel = ctx.relative_uri(binding, "source", uri)?;
        let path = self.root.join(&rel);
        let shown = match self.file.parent() {
            Some(p) => p.join(&rel),
            None => rel.clone(),
        };
        let text = match fs::read(&path) {
            Ok(bytes) => String::from_utf8(bytes).map_err(|e| SspError::Xml {
                file: shown.clone(),
                line: 1,
                column: 1,
                message: format!("not UTF-8 ({e})"),
                fix: "save the file as UTF-8".into(),
            })?,
            Err(e) if e.kind() == io::ErrorKind::NotFound => {
                let place = match self.archive {
                    Some(a) => format!("is not in the archive {}", a.display()),
                    None => format!("not found (no file {})", path.display()),
                };
                return Err(SspError::MissingFile {
                    at: ctx.loc(binding),
                    problem: format!("parameter file {uri:?} {place}"),
                    fix: "add the .ssv file or correct source (it is relative to the .ssd's \
                          folder)"
                        .into(),
                });
            }
            Err(e) => return Err(io_error(&shown, e)),
        };
        let doc = parse_xml(&text, &shown)?;
        let sctx = Ctx { file: &shown };
        let top = doc.root_element();
        if !is(top, SSV_NS, "ParameterSet") {
            return Err(sctx.invalid(
                top,
                "is not an SSV parameter set",
                format!(
                    "the root element must be <ssv:ParameterSet xmlns:ssv=\"{SSV_NS}\" \
                     version=\"1.0\" name=\"…\">"
                ),
            ));
        }
        parameter_set(&sctx, top, prefix)
    }
}

/// The parameters of an `ssv:ParameterSet`, each name prefixed with `prefix`.
fn parameter_set(ctx: &Ctx, n: Node, prefix: &str) -> Result<Vec<Param>, SspError> {
    ctx.version(n, "SSV")?;
    ctx.required(n, "name")?;
    let allowed = [
        "ssv:Parameters",
        "ssv:Enumerations",
        "ssv:Units",
        "ssv:Annotations",
    ];
    let (mut params, mut enums, mut units, mut notes) = (None, None, None, None);
    for c in ctx.kids(n)? {
        let slot = match (in_ns(c, SSV_NS), c.tag_name().name()) {
            (true, "Parameters") => &mut params,
            (true, "Enumerations") => &mut enums,
            (true, "Units") => &mut units,
            (true, "Annotations") => &mut notes,
            _ => return Err(ctx.unknown_element(c, n, &allowed)),
        };
        ctx.once(slot, c, n)?;
    }
    let Some(params) = params else {
        return Err(ctx.invalid(
            n,
            "holds no ssv:Parameters",
            "add <ssv:Parameters> with the <ssv:Parameter name=\"…\"> entries",
        ));
    };
    let mut out = Vec::new();
    for p in ctx.kids(params)? {
        if !is(p, SSV_NS, "Parameter") {
            return Err(ctx.unknown_element(p, params, &["ssv:Parameter"]));
        }
        let name = ctx.required(p, "name")?;
        let allowed = ["ssv:Real", "ssv:Integer", "ssv:Boolean", "ssv:Annotations"];
        let mut value: Option<(ParameterValue, Node)> = None;
        for c in ctx.kids(p)? {
            let v = if in_ns(c, SSV_NS) {
                match c.tag_name().name() {
                    // The unit of a Real value is taken to be the FMU variable's: not converted.
                    "Real" => {
                        ParameterValue::Real(ctx.real(c, "value", ctx.required(c, "value")?)?)
                    }
                    "Integer" => ParameterValue::Integer(ctx.integer(
                        c,
                        "value",
                        ctx.required(c, "value")?,
                    )?),
                    "Boolean" => {
                        ParameterValue::Bool(ctx.boolean(c, "value", ctx.required(c, "value")?)?)
                    }
                    "Annotations" => continue,
                    t @ ("String" | "Enumeration" | "Binary") => {
                        return Err(ctx.unsupported(
                            c,
                            format!("parameter {name:?} of type ssv:{t}"),
                            "give Real, Integer or Boolean parameter values only; remove this \
                             parameter",
                        ));
                    }
                    _ => return Err(ctx.unknown_element(c, p, &allowed)),
                }
            } else {
                return Err(ctx.unknown_element(c, p, &allowed));
            };
            if let Some((_, first)) = value {
                let line = first.document().text_pos_at(first.range().start).row;
                return Err(ctx.invalid(
                    c,
                    format!("a second value for parameter {name:?} (the first is on line {line})"),
                    "give the parameter one value",
                ));
            }
            value = Some((v, c));
        }
        let Some((value, _)) = value else {
            return Err(ctx.invalid(
                p,
                "has no value",
                "add <ssv:Real value=\"…\"/>, <ssv:Integer value=\"…\"/> or \
                 <ssv:Boolean value=\"…\"/> inside the parameter",
            ));
        };
        out.push(Param {
            name: format!("{prefix}{name}"),
            value,
            at: ctx.loc(p),
        });
    }
    Ok(out)
}

fn type_name(t: &ConnectorType) -> &'static str {
    match t {
        ConnectorType::Real { .. } => "Real",
        ConnectorType::Integer => "Integer",
        ConnectorType::Boolean => "Boolean",
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]

    use super::*;

    const HEAD: &str = r#"<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription version="1.0" name="t"
    xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription"
    xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon"
    xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues"
    xmlns:osp="http://opensimulationplatform.com/SSP/OSPAnnotations">
"#;

    fn ssd(body: &str) -> String {
        format!("{HEAD}{body}\n</ssd:SystemStructureDescription>\n")
    }

    fn two(connections: &str) -> String {
        ssd(&format!(
            r#"<ssd:System name="s"><ssd:Elements>
<ssd:Component name="a" source="a.fmu"><ssd:Connectors>
  <ssd:Connector name="y" kind="output"><ssc:Real unit="m"/></ssd:Connector>
  <ssd:Connector name="n" kind="output"><ssc:Integer/></ssd:Connector>
</ssd:Connectors></ssd:Component>
<ssd:Component name="b" source="b.fmu"><ssd:Connectors>
  <ssd:Connector name="u" kind="input"><ssc:Real unit="mm"/></ssd:Connector>
  <ssd:Connector name="v" kind="input"><ssc:Real unit="m"/></ssd:Connector>
</ssd:Connectors></ssd:Component>
</ssd:Elements><ssd:Connections>{connections}</ssd:Connections></ssd:System>"#
        ))
    }

    fn parse_str(text: &str) -> Result<SystemFile, SspError> {
        parse_ssd(text, Path::new("t.ssd"), Path::new("/r"))
    }

    #[test]
    fn minimal_system_and_defaults() {
        let s = parse_str(&ssd(
            r#"<ssd:System name="s"><ssd:Elements><ssd:Component name="a" source="sub/a%20b.fmu"/></ssd:Elements></ssd:System>"#,
        ))
        .unwrap();
        assert_eq!(s.name, "t");
        assert_eq!(s.system, "s");
        assert_eq!(s.components[0].source, Path::new("/r/sub/a b.fmu"));
        assert_eq!(
            s.experiment,
            Experiment {
                start: 0.0,
                stop: None,
                base_step: None
            }
        );
    }

    #[test]
    fn connection_direction_follows_the_kinds() {
        let s = parse_str(&two(
            r#"<ssd:Connection startElement="b" startConnector="v" endElement="a" endConnector="y"/>"#,
        ))
        .unwrap();
        assert_eq!(s.connections[0].start, ("a".into(), "y".into()));
        assert_eq!(s.connections[0].end, ("b".into(), "v".into()));
    }

    #[test]
    fn units_are_not_converted() {
        let bad = two(
            r#"<ssd:Connection startElement="a" startConnector="y" endElement="b" endConnector="u"/>"#,
        );
        let e = parse_str(&bad).unwrap_err().to_string();
        assert!(
            e.contains("\"m\"") && e.contains("\"mm\"") && e.contains("suppressUnitConversion"),
            "{e}"
        );
        let ok = two(
            r#"<ssd:Connection startElement="a" startConnector="y" endElement="b" endConnector="u" suppressUnitConversion="true"><ssc:LinearTransformation factor="1000"/></ssd:Connection>"#,
        );
        let s = parse_str(&ok).unwrap();
        assert_eq!(
            s.connections[0].transform,
            Some(Linear {
                factor: 1000.0,
                offset: 0.0
            })
        );
    }

    #[test]
    fn type_mismatch_and_fed_twice() {
        let e = parse_str(&two(
            r#"<ssd:Connection startElement="a" startConnector="n" endElement="b" endConnector="v"/>"#,
        ))
        .unwrap_err();
        assert!(e.to_string().contains("(Integer)"), "{e}");
        let e = parse_str(&two(
            r#"<ssd:Connection startElement="a" startConnector="y" endElement="b" endConnector="v"/>
<ssd:Connection startElement="a" startConnector="y" endElement="b" endConnector="v"/>"#,
        ))
        .unwrap_err();
        assert!(e.to_string().contains("fed twice"), "{e}");
    }

    #[test]
    fn output_to_output_is_invalid() {
        let e = parse_str(&two(
            r#"<ssd:Connection startElement="a" startConnector="y" endElement="a" endConnector="n"/>"#,
        ))
        .unwrap_err();
        assert!(matches!(e, SspError::Invalid { .. }), "{e}");
    }

    #[test]
    fn system_level_bindings_target_components() {
        let s = parse_str(&ssd(r#"<ssd:System name="s">
<ssd:ParameterBindings><ssd:ParameterBinding prefix="a."><ssd:ParameterValues>
  <ssv:ParameterSet version="1.0" name="p"><ssv:Parameters>
    <ssv:Parameter name="k"><ssv:Real value="2"/></ssv:Parameter>
  </ssv:Parameters></ssv:ParameterSet>
</ssd:ParameterValues></ssd:ParameterBinding></ssd:ParameterBindings>
<ssd:Elements><ssd:Component name="a" source="a.fmu">
<ssd:ParameterBindings><ssd:ParameterBinding><ssd:ParameterValues>
  <ssv:ParameterSet version="1.0" name="q"><ssv:Parameters>
    <ssv:Parameter name="k"><ssv:Real value="3"/></ssv:Parameter>
  </ssv:Parameters></ssv:ParameterSet>
</ssd:ParameterValues></ssd:ParameterBinding></ssd:ParameterBindings>
</ssd:Component></ssd:Elements></ssd:System>"#))
        .unwrap();
        assert_eq!(
            s.components[0].parameters,
            vec![
                ("k".to_string(), ParameterValue::Real(2.0)),
                ("k".to_string(), ParameterValue::Real(3.0))
            ]
        );
        let e = parse_str(&ssd(r#"<ssd:System name="s">
<ssd:ParameterBindings><ssd:ParameterBinding><ssd:ParameterValues>
  <ssv:ParameterSet version="1.0" name="p"><ssv:Parameters>
    <ssv:Parameter name="zz.k"><ssv:Real value="2"/></ssv:Parameter>
  </ssv:Parameters></ssv:ParameterSet>
</ssd:ParameterValues></ssd:ParameterBinding></ssd:ParameterBindings>
<ssd:Elements><ssd:Component name="a" source="a.fmu"/></ssd:Elements></ssd:System>"#))
        .unwrap_err();
        assert!(matches!(e, SspError::UnknownReference { .. }), "{e}");
        assert_eq!(e.loc().unwrap().line, 10);
    }

    #[test]
    fn uris_must_be_relative() {
        for src in ["file:///x.fmu", "/x.fmu", "a.fmu#x", "a\\b.fmu"] {
            let e = parse_str(&ssd(&format!(
                r#"<ssd:System name="s"><ssd:Elements><ssd:Component name="a" source="{src}"/></ssd:Elements></ssd:System>"#
            )))
            .unwrap_err();
            assert!(matches!(e, SspError::Unsupported { .. }), "{src}: {e}");
        }
    }

    #[test]
    fn other_annotation_types_are_skipped() {
        let s = parse_str(&ssd(
            r#"<ssd:System name="s"><ssd:Elements><ssd:Component name="a" source="a.fmu">
<ssd:Annotations><ssc:Annotation type="org.example"><x:Y xmlns:x="urn:x"/></ssc:Annotation></ssd:Annotations>
</ssd:Component></ssd:Elements></ssd:System>
<ssd:DefaultExperiment startTime="1" stopTime="2"><ssd:Annotations>
<ssc:Annotation type="com.opensimulationplatform"><osp:FixedStepAlgorithm baseStepSize="0.5"/></ssc:Annotation>
</ssd:Annotations></ssd:DefaultExperiment>"#,
        ))
        .unwrap();
        assert_eq!(s.components[0].step_size_hint, None);
        assert_eq!(
            s.experiment,
            Experiment {
                start: 1.0,
                stop: Some(2.0),
                base_step: Some(0.5)
            }
        );
    }

    #[test]
    fn messages_are_one_line() {
        let e = parse_str("<a>\n<b>\n</a>").unwrap_err().to_string();
        assert!(!e.contains('\n'), "{e}");
        assert!(e.starts_with("t.ssd:3:"), "{e}");
    }
}

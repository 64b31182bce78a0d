//! Reading XML files and the helpers every element reader uses: names with their conventional
//! prefixes, namespaces, and [`Ctx`], the error constructors and attribute parsers bound to one
//! file.

use std::fs;
use std::path::{Path, PathBuf};

use roxmltree::{Document, Node};

use super::error::{Loc, SspError, io_error};
use super::{OSP_NS, SSB_NS, SSC_NS, SSD_NS, SSM_NS, SSV_NS};

pub(super) fn canonical(path: &Path) -> Result<PathBuf, SspError> {
    fs::canonicalize(path).map_err(|e| io_error(path, e))
}

pub(super) fn read_text(path: &Path) -> Result<String, SspError> {
    let bytes = fs::read(path).map_err(|e| io_error(path, e))?;
    String::from_utf8(bytes).map_err(|e| SspError::Xml {
        file: path.to_path_buf(),
        line: 1,
        column: 1,
        message: format!("not UTF-8 ({e})"),
        fix: "save the file as UTF-8".into(),
    })
}

pub(super) fn parse_xml<'i>(text: &'i str, file: &Path) -> Result<Document<'i>, SspError> {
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

/// The element's name with the conventional prefix of its namespace.
pub(super) fn qname(n: Node) -> String {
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
pub(super) fn describe(n: Node) -> String {
    match n.attribute("name") {
        Some(name) => format!("{} name={:?}", qname(n), name),
        None => qname(n),
    }
}

pub(super) fn is(n: Node, ns: &str, name: &str) -> bool {
    n.is_element() && n.tag_name().namespace() == Some(ns) && n.tag_name().name() == name
}

pub(super) fn in_ns(n: Node, ns: &str) -> bool {
    n.tag_name().namespace() == Some(ns)
}

/// A list of names for a fix, shortened.
pub(super) fn list(names: &[&str]) -> String {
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
pub(super) struct Ctx<'f> {
    pub(super) file: &'f Path,
}

impl Ctx<'_> {
    pub(super) fn loc(&self, n: Node) -> Loc {
        let pos = n.document().text_pos_at(n.range().start);
        Loc {
            file: self.file.to_path_buf(),
            line: pos.row,
            element: describe(n),
        }
    }

    pub(super) fn invalid(
        &self,
        n: Node,
        problem: impl Into<String>,
        fix: impl Into<String>,
    ) -> SspError {
        SspError::Invalid {
            at: self.loc(n),
            problem: problem.into(),
            fix: fix.into(),
        }
    }

    pub(super) fn unsupported(
        &self,
        n: Node,
        what: impl Into<String>,
        fix: impl Into<String>,
    ) -> SspError {
        SspError::Unsupported {
            at: self.loc(n),
            what: what.into(),
            fix: fix.into(),
        }
    }

    pub(super) fn unknown_ref(
        &self,
        n: Node,
        problem: impl Into<String>,
        fix: impl Into<String>,
    ) -> SspError {
        SspError::UnknownReference {
            at: self.loc(n),
            problem: problem.into(),
            fix: fix.into(),
        }
    }

    pub(super) fn unknown_element(&self, n: Node, parent: Node, allowed: &[&str]) -> SspError {
        SspError::UnknownElement {
            at: self.loc(n),
            parent: qname(parent),
            allowed: allowed.join(", "),
        }
    }

    /// The element children of `n`; text other than white space is an error.
    pub(super) fn kids<'a, 'i>(&self, n: Node<'a, 'i>) -> Result<Vec<Node<'a, 'i>>, SspError> {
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
    pub(super) fn once<'a, 'i>(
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

    pub(super) fn required<'a>(&self, n: Node<'a, '_>, attr: &str) -> Result<&'a str, SspError> {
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

    pub(super) fn real(&self, n: Node, attr: &str, s: &str) -> Result<f64, SspError> {
        match s.trim().parse::<f64>() {
            Ok(x) if x.is_finite() => Ok(x),
            _ => Err(self.invalid(
                n,
                format!("{attr}={s:?} is not a finite number"),
                format!("write {attr} as a decimal number, e.g. {attr}=\"0.01\""),
            )),
        }
    }

    pub(super) fn opt_real(&self, n: Node, attr: &str) -> Result<Option<f64>, SspError> {
        n.attribute(attr).map(|s| self.real(n, attr, s)).transpose()
    }

    pub(super) fn positive(&self, n: Node, attr: &str) -> Result<f64, SspError> {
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

    pub(super) fn boolean(&self, n: Node, attr: &str, s: &str) -> Result<bool, SspError> {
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

    pub(super) fn integer(&self, n: Node, attr: &str, s: &str) -> Result<i64, SspError> {
        s.trim().parse::<i32>().map(i64::from).map_err(|_| {
            self.invalid(
                n,
                format!("{attr}={s:?} is not a 32-bit integer"),
                format!("write {attr} as a whole number between -2147483648 and 2147483647"),
            )
        })
    }

    /// Checks `version` of an `.ssd` or `.ssv` root: SSP 1.x.
    pub(super) fn version(&self, n: Node, what: &str) -> Result<(), SspError> {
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
    pub(super) fn relative_uri(&self, n: Node, attr: &str, uri: &str) -> Result<PathBuf, SspError> {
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

pub(super) fn percent_decode(s: &str) -> Option<String> {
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

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]

    use super::super::fixtures::*;
    use super::super::*;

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
}

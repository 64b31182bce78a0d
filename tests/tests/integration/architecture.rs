//! The workspace's architecture rules, one test per rule. Each failure names the offender and
//! the fix. The rules (mirrored in ARCHITECTURE.md):
//!
//! - no crate depends on a crate that builds a cdylib (an FMU binary);
//! - workspace dependencies point down one layer table ([`LAYERS`]);
//! - no library crate uses anyhow or returns `Result<_, String>`;
//! - no cycles between the top-level modules of a crate;
//! - the core stays light: no zenoh, tokio, plotters or mcap below `cosim-core`, and zenoh and
//!   tokio only in the crates whose job they are;
//! - no crate holds more than a quarter of the workspace's source lines.
//!
//! The crate graph comes from `cargo metadata --offline`; the rest from reading `src/`.

#![allow(clippy::expect_used)]
use std::collections::{BTreeMap, BTreeSet, HashMap, HashSet};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::Command;

/// The layers, lowest first: a workspace crate may depend (normal, build or dev) only on crates
/// earlier in this table. Crates that do not exist (yet) are allowed.
const LAYERS: &[&str] = &[
    "workspace-hack",
    "fmi2-abi",
    "fmi3-abi",
    "fmi2-export",
    "control-math",
    "mujoco-plant",
    "controller-fmu",
    "plant-fmu",
    "fmu-build",
    "fmi-import",
    "cosim-core",
    "cosim-scenario",
    "cosim-ssp",
    "cosim-outputs",
    "cosim-live",
    "cosim-host",
    "cosim-run",
    "cosim-study",
    "cosim-papers",
    "cosim",
    "cosim-py",
    "cosim-examples",
    "integration-tests",
];

/// The application: the one library-and-binary crate allowed to use anyhow.
const APP: &str = "cosim";

/// The crates whose job is networking and async I/O, the only ones that may depend on zenoh or
/// tokio directly.
const NETWORK_CRATES: &[&str] = &["cosim-live", "cosim-host"];

/// Dependencies that must stay out of the core's dependency closure.
const HEAVY: &[&str] = &["zenoh", "tokio", "plotters", "mcap"];

/// The largest share of the workspace's `src` lines one crate may hold, in percent.
const MAX_SHARE_PERCENT: usize = 25;

/// The host's target triple, from `rustc -vV`.
fn host_triple() -> String {
    let rustc = std::env::var("RUSTC").unwrap_or_else(|_| "rustc".into());
    let out = Command::new(rustc)
        .arg("-vV")
        .output()
        .expect("rustc -vV runs");
    String::from_utf8_lossy(&out.stdout)
        .lines()
        .find_map(|l| l.strip_prefix("host: "))
        .expect("rustc -vV names the host")
        .trim()
        .to_owned()
}

fn metadata(no_deps: bool) -> serde_json::Value {
    let mut args: Vec<String> = ["metadata", "--format-version", "1", "--offline"]
        .map(String::from)
        .into();
    if no_deps {
        args.push("--no-deps".into());
    } else {
        // Offline, the resolved graph is only complete for a platform whose dependencies are
        // all downloaded: this machine's.
        args.push("--filter-platform".into());
        args.push(host_triple());
    }
    serde_json::from_slice(&cargo_stdout(&args)).expect("metadata is JSON")
}

/// What `cargo <args>`, run in the tests' package, prints; it must succeed.
pub(crate) fn cargo_stdout(args: &[impl AsRef<std::ffi::OsStr> + std::fmt::Debug]) -> Vec<u8> {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let out = Command::new(cargo)
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("cargo runs");
    assert!(
        out.status.success(),
        "cargo {args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    out.stdout
}

/// One workspace member, as far as these rules look at it.
#[derive(Debug)]
pub(crate) struct Member {
    pub(crate) name: String,
    /// The folder of its Cargo.toml.
    pub(crate) dir: PathBuf,
    /// (dependency name, kind: "normal", "build" or "dev").
    deps: Vec<(String, String)>,
    /// Every crate type of its targets other than tests, benches and examples.
    crate_types: BTreeSet<String>,
}

impl Member {
    /// Whether it names `name` among its normal (not build or dev) dependencies.
    pub(crate) fn has_normal_dependency(&self, name: &str) -> bool {
        self.deps
            .iter()
            .any(|(n, kind)| n == name && kind == "normal")
    }

    fn is_library(&self) -> bool {
        ["lib", "rlib", "cdylib", "dylib", "staticlib", "proc-macro"]
            .iter()
            .any(|t| self.crate_types.contains(*t))
    }
}

fn members(meta: &serde_json::Value) -> Vec<Member> {
    let ids: HashSet<&str> = meta["workspace_members"]
        .as_array()
        .expect("workspace_members")
        .iter()
        .filter_map(|m| m.as_str())
        .collect();
    meta["packages"]
        .as_array()
        .expect("packages")
        .iter()
        .filter(|p| p["id"].as_str().is_some_and(|id| ids.contains(id)))
        .map(|p| {
            let manifest = PathBuf::from(p["manifest_path"].as_str().expect("manifest_path"));
            let crate_types = p["targets"]
                .as_array()
                .into_iter()
                .flatten()
                .filter(|t| {
                    !t["kind"].as_array().into_iter().flatten().any(|k| {
                        ["test", "bench", "example", "custom-build"]
                            .contains(&k.as_str().unwrap_or(""))
                    })
                })
                .flat_map(|t| t["crate_types"].as_array().cloned().unwrap_or_default())
                .filter_map(|c| c.as_str().map(str::to_owned))
                .collect();
            Member {
                name: p["name"].as_str().expect("name").to_owned(),
                dir: manifest.parent().expect("manifest folder").to_path_buf(),
                deps: p["dependencies"]
                    .as_array()
                    .into_iter()
                    .flatten()
                    .map(|d| {
                        (
                            d["name"].as_str().unwrap_or("").to_owned(),
                            d["kind"].as_str().unwrap_or("normal").to_owned(),
                        )
                    })
                    .collect(),
                crate_types,
            }
        })
        .collect()
}

pub(crate) fn workspace() -> Vec<Member> {
    members(&metadata(true))
}

/// Every `.rs` file under `dir`, sorted.
pub(crate) fn rust_files(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        let Ok(entries) = std::fs::read_dir(&d) else {
            continue;
        };
        for e in entries.flatten() {
            let p = e.path();
            if p.is_dir() {
                stack.push(p);
            } else if p.extension().is_some_and(|x| x == "rs") {
                out.push(p);
            }
        }
    }
    out.sort();
    out
}

pub(crate) fn relative(path: &Path) -> String {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("repository root");
    path.strip_prefix(root)
        .unwrap_or(path)
        .display()
        .to_string()
}

/// The source with comments (`//`, `///`, `//!`, nested `/* */`) and the contents of string and
/// char literals blanked out; line breaks are kept, so byte offsets keep their line numbers.
fn code_only(src: &str) -> String {
    let b = src.as_bytes();
    let mut out = Vec::with_capacity(b.len());
    let blank = |out: &mut Vec<u8>, c: u8| out.push(if c == b'\n' { b'\n' } else { b' ' });
    let mut i = 0;
    while i < b.len() {
        let c = b[i];
        let next = b.get(i + 1).copied().unwrap_or(0);
        if c == b'/' && next == b'/' {
            while i < b.len() && b[i] != b'\n' {
                out.push(b' ');
                i += 1;
            }
        } else if c == b'/' && next == b'*' {
            let mut depth = 0;
            while i < b.len() {
                if b[i] == b'/' && b.get(i + 1) == Some(&b'*') {
                    depth += 1;
                    out.extend_from_slice(b"  ");
                    i += 2;
                } else if b[i] == b'*' && b.get(i + 1) == Some(&b'/') {
                    depth -= 1;
                    out.extend_from_slice(b"  ");
                    i += 2;
                    if depth == 0 {
                        break;
                    }
                } else {
                    blank(&mut out, b[i]);
                    i += 1;
                }
            }
        } else if (c == b'r' || (c == b'b' && next == b'r'))
            && !b
                .get(i.wrapping_sub(1))
                .is_some_and(|p| p.is_ascii_alphanumeric() || *p == b'_')
            && {
                let s = if c == b'b' { i + 2 } else { i + 1 };
                let hashes = b[s..].iter().take_while(|x| **x == b'#').count();
                b.get(s + hashes) == Some(&b'"')
            }
        {
            // A raw string: r"…", r#"…"#, br"…".
            let s = if c == b'b' { i + 2 } else { i + 1 };
            let hashes = b[s..].iter().take_while(|x| **x == b'#').count();
            out.extend_from_slice(&b[i..s + hashes + 1]);
            i = s + hashes + 1;
            let mut closing = vec![b'"'];
            closing.extend(std::iter::repeat_n(b'#', hashes));
            while i < b.len() && !b[i..].starts_with(&closing) {
                blank(&mut out, b[i]);
                i += 1;
            }
            out.extend_from_slice(&b[i..(i + closing.len()).min(b.len())]);
            i += closing.len();
        } else if c == b'"' {
            out.push(b'"');
            i += 1;
            while i < b.len() && b[i] != b'"' {
                if b[i] == b'\\' && i + 1 < b.len() {
                    blank(&mut out, b[i]);
                    i += 1;
                }
                blank(&mut out, b[i]);
                i += 1;
            }
            out.push(b'"');
            i += 1;
        } else if c == b'\'' {
            // A char literal ('x', '\n', '\u{…}') or a lifetime ('a): a lifetime has no closing
            // quote right after its first character.
            if next == b'\\' {
                out.push(b'\'');
                i += 2;
                out.push(b' ');
                while i < b.len() && b[i] != b'\'' {
                    out.push(b' ');
                    i += 1;
                }
                out.push(b'\'');
                i += 1;
            } else {
                let ch_len = src[i + 1..].chars().next().map_or(1, char::len_utf8);
                if b.get(i + 1 + ch_len) == Some(&b'\'') {
                    out.push(b'\'');
                    out.extend(std::iter::repeat_n(b' ', ch_len));
                    out.push(b'\'');
                    i += ch_len + 2;
                } else {
                    out.push(c);
                    i += 1;
                }
            }
        } else {
            out.push(c);
            i += 1;
        }
    }
    String::from_utf8_lossy(&out).into_owned()
}

fn line_of(text: &str, offset: usize) -> usize {
    text[..offset].bytes().filter(|c| *c == b'\n').count() + 1
}

#[test]
fn no_crate_depends_on_a_cdylib_crate() {
    let ws = workspace();
    let cdylibs: HashSet<&str> = ws
        .iter()
        .filter(|m| m.crate_types.contains("cdylib"))
        .map(|m| m.name.as_str())
        .collect();
    // The two FMU families and the Python package's extension module; if this changes, the
    // architecture changed: update the docs too.
    assert_eq!(
        cdylibs,
        HashSet::from(["controller-fmu", "plant-fmu", "cosim-py"])
    );
    let offenders: Vec<String> = ws
        .iter()
        .flat_map(|m| {
            m.deps
                .iter()
                .filter(|(d, _)| cdylibs.contains(d.as_str()))
                .map(|(d, kind)| format!("`{}` depends ({kind}) on the cdylib crate `{d}`", m.name))
        })
        .collect();
    assert!(
        offenders.is_empty(),
        "{}\nfix: reach an FMU family through its packager or the fmi2-export layer instead",
        offenders.join("\n")
    );
}

#[test]
fn dependencies_point_down_the_layer_table() {
    let ws = workspace();
    let names: HashSet<&str> = ws.iter().map(|m| m.name.as_str()).collect();
    let layer = |name: &str| LAYERS.iter().position(|l| *l == name);
    let mut problems = Vec::new();
    for m in &ws {
        let Some(own) = layer(&m.name) else {
            problems.push(format!(
                "`{}` ({}) is not in the layer table: add it to LAYERS in \
                 tests/tests/integration/architecture.rs (and to ARCHITECTURE.md) above every \
                 crate it depends on",
                m.name,
                relative(&m.dir)
            ));
            continue;
        };
        for (dep, kind) in &m.deps {
            if !names.contains(dep.as_str()) {
                continue;
            }
            match layer(dep) {
                Some(l) if l < own => {}
                Some(_) => problems.push(format!(
                    "`{}` depends ({kind}) on `{dep}`, which is not below it in the layer table: \
                     move the code `{}` needs from `{dep}` down into a lower crate, or depend the \
                     other way round",
                    m.name, m.name
                )),
                None => {} // reported as a member of its own
            }
        }
    }
    assert!(
        problems.is_empty(),
        "the layer table, lowest first: {}\n{}",
        LAYERS.join(", "),
        problems.join("\n")
    );
}

/// The file:line of every `Result<…, String>` in `text` (comments and literals already blank),
/// also when the type is broken over lines.
fn string_results(text: &str) -> Vec<usize> {
    let b = text.as_bytes();
    let mut found = Vec::new();
    let mut from = 0;
    while let Some(pos) = text[from..].find("Result") {
        let start = from + pos;
        from = start + "Result".len();
        if start > 0 && (b[start - 1].is_ascii_alphanumeric() || b[start - 1] == b'_') {
            continue; // e.g. `FmuResult`
        }
        let mut i = from;
        while i < b.len() && b[i].is_ascii_whitespace() {
            i += 1;
        }
        if b.get(i) != Some(&b'<') {
            continue;
        }
        // The generic arguments, to the matching `>`; a `->` inside (a fn type) is no bracket.
        let mut depth = 0usize;
        let mut args: Vec<String> = vec![String::new()];
        let mut j = i;
        while j < b.len() {
            let c = b[j];
            match c {
                b'<' | b'(' | b'[' => {
                    depth += 1;
                    if depth > 1 {
                        args.last_mut().expect("one argument").push(c as char);
                    }
                }
                b'>' if j > 0 && b[j - 1] == b'-' => {
                    args.last_mut().expect("one argument").push('>');
                }
                b'>' | b')' | b']' => {
                    depth -= 1;
                    if depth == 0 {
                        break;
                    }
                    args.last_mut().expect("one argument").push(c as char);
                }
                b',' if depth == 1 => args.push(String::new()),
                b';' | b'{' | b'}' => break, // not a type after all (e.g. a comparison)
                _ => args.last_mut().expect("one argument").push(c as char),
            }
            j += 1;
        }
        let is_string = |a: &str| {
            let a: String = a.split_whitespace().collect();
            matches!(
                a.as_str(),
                "String"
                    | "std::string::String"
                    | "alloc::string::String"
                    | "::std::string::String"
            )
        };
        if args.len() > 1 && args.last().is_some_and(|a| a.trim().is_empty()) {
            args.pop(); // a trailing comma
        }
        if b.get(j) == Some(&b'>') && args.len() == 2 && is_string(&args[1]) {
            found.push(line_of(text, start));
        }
    }
    found
}

#[test]
fn no_library_crate_uses_anyhow_or_string_errors() {
    let mut problems = Vec::new();
    for m in workspace() {
        if m.name == APP {
            continue;
        }
        let binary_only = !m.is_library();
        if !binary_only {
            for (dep, kind) in &m.deps {
                if dep == "anyhow" && kind != "dev" {
                    problems.push(format!(
                        "`{}` is a library crate and depends ({kind}) on anyhow: give it a typed \
                         error (a thiserror enum) and leave anyhow to the `{APP}` application",
                        m.name
                    ));
                }
            }
        }
        if binary_only {
            continue;
        }
        for file in rust_files(&m.dir.join("src")) {
            let Ok(src) = std::fs::read_to_string(&file) else {
                continue;
            };
            for line in string_results(&code_only(&src)) {
                problems.push(format!(
                    "{}:{line}: `Result<_, String>` in the library crate `{}`: return a typed \
                     error (a thiserror enum naming what failed) instead",
                    relative(&file),
                    m.name
                ));
            }
        }
    }
    assert!(problems.is_empty(), "{}", problems.join("\n"));
}

/// The top-level module of a file under `src/`: `src/x.rs` and `src/x/**` are `x`; the crate
/// roots (`lib.rs`, `main.rs`) and the binaries under `src/bin/` (crates of their own) are none.
fn top_module(src: &Path, file: &Path) -> Option<String> {
    let rel = file.strip_prefix(src).ok()?;
    let mut parts = rel.components();
    let first = parts.next()?.as_os_str().to_str()?;
    let is_file = parts.next().is_none();
    if first == "bin" && !is_file {
        return None;
    }
    if is_file {
        let stem = first.strip_suffix(".rs")?;
        (stem != "lib" && stem != "main").then(|| stem.to_owned())
    } else {
        Some(first.to_owned())
    }
}

fn ident_at(b: &[u8], mut i: usize) -> (String, usize) {
    while i < b.len() && b[i].is_ascii_whitespace() {
        i += 1;
    }
    let s = i;
    while i < b.len() && (b[i].is_ascii_alphanumeric() || b[i] == b'_') {
        i += 1;
    }
    (String::from_utf8_lossy(&b[s..i]).into_owned(), i)
}

/// The first path segment after each `crate::` in `text`, with its line: from `use crate::y…`,
/// from each entry of `use crate::{y…, z…}`, and from inline paths `crate::y::…`.
fn crate_paths(text: &str) -> Vec<(String, usize)> {
    let b = text.as_bytes();
    let mut out = Vec::new();
    let mut from = 0;
    while let Some(pos) = text[from..].find("crate") {
        let start = from + pos;
        from = start + "crate".len();
        if start > 0 && (b[start - 1].is_ascii_alphanumeric() || b[start - 1] == b'_') {
            continue;
        }
        let mut i = from;
        while i < b.len() && b[i].is_ascii_whitespace() {
            i += 1;
        }
        if !text[i..].starts_with("::") {
            continue;
        }
        i += 2;
        let in_use = text[..start].trim_end().ends_with("use");
        let line = line_of(text, start);
        while i < b.len() && b[i].is_ascii_whitespace() {
            i += 1;
        }
        if b.get(i) == Some(&b'{') {
            // `use crate::{a, b::c, d::{…}}`: the first segment of each top-level entry.
            let mut depth = 0;
            let mut entry_start = true;
            while i < b.len() {
                match b[i] {
                    b'{' => {
                        depth += 1;
                        if depth == 1 {
                            entry_start = true;
                        }
                    }
                    b'}' => {
                        depth -= 1;
                        if depth == 0 {
                            break;
                        }
                    }
                    b',' if depth == 1 => entry_start = true,
                    c if depth == 1 && entry_start && !c.is_ascii_whitespace() => {
                        let (name, end) = ident_at(b, i);
                        if !name.is_empty() {
                            out.push((name, line_of(text, i)));
                        }
                        entry_start = false;
                        i = end.max(i + 1);
                        continue;
                    }
                    _ => {}
                }
                i += 1;
            }
            continue;
        }
        let (name, end) = ident_at(b, i);
        if name.is_empty() {
            continue;
        }
        // `use crate::y;` may name a module; inline, only a path through `y` (`crate::y::…`)
        // does (`crate::f()` is an item of the root).
        if in_use || text[end..].trim_start().starts_with("::") {
            out.push((name, line));
        }
    }
    out
}

/// The cycles of a directed graph: for each strongly connected component of more than one
/// node, one closed path through some of its nodes, and the component's other nodes.
type Cycle = (Vec<String>, Vec<String>);

fn cycles(edges: &BTreeMap<String, BTreeSet<String>>) -> Vec<Cycle> {
    // Reachability by DFS is enough at this size (tens of modules).
    let reach = |from: &str| {
        let mut seen = BTreeSet::new();
        let mut stack = vec![from.to_owned()];
        while let Some(n) = stack.pop() {
            for m in edges.get(&n).into_iter().flatten() {
                if seen.insert(m.clone()) {
                    stack.push(m.clone());
                }
            }
        }
        seen
    };
    let nodes: BTreeSet<&String> = edges.keys().collect();
    let reaches: HashMap<&String, BTreeSet<String>> =
        nodes.iter().map(|n| (*n, reach(n))).collect();
    let mut done = BTreeSet::new();
    let mut out = Vec::new();
    for n in &nodes {
        if done.contains(*n) || !reaches[n].contains(*n) {
            continue;
        }
        let component: BTreeSet<String> = reaches[n]
            .iter()
            .filter(|m| reaches.get(m).is_some_and(|r| r.contains(*n)))
            .cloned()
            .collect();
        done.extend(component.iter().cloned());
        // A shortest closed path from n back to n, by BFS inside the component.
        let mut prev: HashMap<String, String> = HashMap::new();
        let mut queue = std::collections::VecDeque::from([(*n).clone()]);
        'bfs: while let Some(v) = queue.pop_front() {
            for w in edges.get(&v).into_iter().flatten() {
                if !component.contains(w) {
                    continue;
                }
                if w == *n {
                    prev.insert(format!("{n}\0end"), v.clone());
                    break 'bfs;
                }
                if !prev.contains_key(w) {
                    prev.insert(w.clone(), v.clone());
                    queue.push_back(w.clone());
                }
            }
        }
        let mut chain = Vec::new();
        let mut at = prev[&format!("{n}\0end")].clone();
        while at != **n {
            chain.push(at.clone());
            at = prev[&at].clone();
        }
        chain.reverse();
        let mut path = vec![(*n).clone()];
        path.extend(chain);
        path.push((*n).clone());
        let rest: Vec<String> = component
            .into_iter()
            .filter(|m| !path.contains(m))
            .collect();
        out.push((path, rest));
    }
    out
}

#[test]
fn no_module_cycles_inside_a_crate() {
    let mut report = String::new();
    for m in workspace() {
        let src = m.dir.join("src");
        let files = rust_files(&src);
        let modules: BTreeSet<String> = files.iter().filter_map(|f| top_module(&src, f)).collect();
        let mut edges: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
        // Where each edge is first seen, for the report.
        let mut seen_at: HashMap<(String, String), String> = HashMap::new();
        for file in &files {
            let Some(from) = top_module(&src, file) else {
                continue;
            };
            let Ok(text) = std::fs::read_to_string(file) else {
                continue;
            };
            for (to, line) in crate_paths(&code_only(&text)) {
                if to == from || !modules.contains(&to) {
                    continue;
                }
                edges.entry(from.clone()).or_default().insert(to.clone());
                seen_at
                    .entry((from.clone(), to))
                    .or_insert_with(|| format!("{}:{line}", relative(file)));
            }
        }
        for (cycle, rest) in cycles(&edges) {
            let steps: Vec<String> = cycle
                .windows(2)
                .filter_map(|w| {
                    seen_at
                        .get(&(w[0].clone(), w[1].clone()))
                        .map(|at| format!("    {} → {} ({at})", w[0], w[1]))
                })
                .collect();
            let also = if rest.is_empty() {
                String::new()
            } else {
                format!(" (its tangle also takes in {})", rest.join(", "))
            };
            let _ = writeln!(
                report,
                "`{}`: modules in a cycle: {}{also}\n{}",
                m.name,
                cycle.join(" → "),
                steps.join("\n")
            );
        }
    }
    assert!(
        report.is_empty(),
        "{report}fix: move what the modules share into a module below both (or into the crate \
         root), or pass it in, so the dependencies between modules point one way"
    );
}

#[test]
fn the_core_stays_light() {
    let meta = metadata(false);
    let ws = members(&meta);
    let mut problems = Vec::new();
    // The normal-dependency closure of cosim-core, from the resolved graph.
    let name_of: HashMap<&str, &str> = meta["packages"]
        .as_array()
        .expect("packages")
        .iter()
        .filter_map(|p| Some((p["id"].as_str()?, p["name"].as_str()?)))
        .collect();
    let nodes: HashMap<&str, Vec<&str>> = meta["resolve"]["nodes"]
        .as_array()
        .expect("a resolved graph (cargo metadata without --no-deps)")
        .iter()
        .filter_map(|n| {
            let deps = n["deps"]
                .as_array()
                .into_iter()
                .flatten()
                .filter(|d| {
                    d["dep_kinds"]
                        .as_array()
                        .into_iter()
                        .flatten()
                        .any(|k| k["kind"].is_null())
                })
                .filter_map(|d| d["pkg"].as_str())
                .collect();
            Some((n["id"].as_str()?, deps))
        })
        .collect();
    let core = name_of
        .iter()
        .find(|(id, name)| **name == "cosim-core" && nodes.contains_key(**id))
        .map(|(id, _)| *id)
        .expect("cosim-core is in the workspace");
    // Breadth first, keeping how each crate was reached, for the report. Not through
    // workspace-hack: it only pins features, and pulls in tokio and the like only for a build
    // whose crates enable its `orchestrator` feature (`cosim`), never for the core's own.
    let hack = name_of
        .iter()
        .find(|(_, name)| **name == "workspace-hack")
        .map(|(id, _)| *id);
    let mut via: HashMap<&str, &str> = HashMap::new();
    let mut queue = std::collections::VecDeque::from([core]);
    while let Some(id) = queue.pop_front() {
        for dep in nodes.get(id).into_iter().flatten() {
            if *dep != core && Some(*dep) != hack && !via.contains_key(dep) {
                via.insert(dep, id);
                queue.push_back(dep);
            }
        }
    }
    let mut reached: Vec<&str> = via.keys().copied().collect();
    reached.sort_by_key(|id| name_of.get(id).copied().unwrap_or(""));
    for id in reached {
        let name = name_of.get(id).copied().unwrap_or(id);
        if HEAVY.contains(&name) {
            let mut chain = vec![name];
            let mut at = id;
            while let Some(p) = via.get(at) {
                chain.push(name_of.get(p).copied().unwrap_or(p));
                at = p;
            }
            chain.reverse();
            problems.push(format!(
                "`cosim-core` depends on `{name}` ({}): keep the core free of {}; move the code \
                 that needs `{name}` up into the crate whose job it is (cosim-outputs, cosim-live)",
                chain.join(" → "),
                HEAVY.join(", ")
            ));
        }
    }
    for m in &ws {
        if NETWORK_CRATES.contains(&m.name.as_str()) || m.name == "workspace-hack" {
            continue;
        }
        for (dep, kind) in &m.deps {
            if (dep == "zenoh" || dep == "tokio") && kind == "normal" {
                problems.push(format!(
                    "`{}` depends directly on `{dep}`: only {} may; move the code that needs \
                     `{dep}` there and call it through that crate",
                    m.name,
                    NETWORK_CRATES.join(" and ")
                ));
            }
        }
    }
    assert!(problems.is_empty(), "{}", problems.join("\n"));
}

#[test]
fn no_crate_holds_more_than_a_quarter_of_the_source_lines() {
    let lines: Vec<(String, usize)> = workspace()
        .iter()
        .map(|m| {
            let n = rust_files(&m.dir.join("src"))
                .iter()
                .filter_map(|f| std::fs::read_to_string(f).ok())
                .map(|s| s.lines().count())
                .sum();
            (m.name.clone(), n)
        })
        .collect();
    let total: usize = lines.iter().map(|(_, n)| n).sum();
    let offenders: Vec<String> = lines
        .iter()
        .filter(|(_, n)| n * 100 > total * MAX_SHARE_PERCENT)
        .map(|(name, n)| {
            format!(
                "`{name}` holds {n} of the workspace's {total} src lines ({:.1} %, more than \
                 {MAX_SHARE_PERCENT} %): split it along its roles into crates of their own",
                *n as f64 * 100.0 / total as f64
            )
        })
        .collect();
    assert!(offenders.is_empty(), "{}", offenders.join("\n"));
}

#[test]
fn the_source_scanners_read_rust_as_written() {
    let src = "fn a() -> Result<(), String> {}\n\
               // fn b() -> Result<(), String>\n\
               /// Result<u8, String>\n\
               fn c(\n) -> Result<\n    Vec<u8>,\n    String,\n> {}\n\
               fn d() -> io::Result<u8> { let s = \"Result<u8, String>\"; }\n\
               fn e() -> Result<Box<dyn Fn() -> u8>, MyError> {}\n\
               fn f<'a>(x: &'a str) -> std::result::Result<&'a str, std::string::String> {}\n\
               fn g() -> FmuResult<String> { let c = '\"'; }\n";
    assert_eq!(string_results(&code_only(src)), vec![1, 5, 11]);
    let uses = "use crate::a::X;\nuse crate::{b, c::{D, E}, self};\n\
                fn f() { crate::d::g(); crate::h(); let s = \"crate::z::y\"; }\n\
                // use crate::q;\npub(crate) fn k() {}\nuse crate::Root;\n";
    let names: Vec<String> = crate_paths(&code_only(uses))
        .into_iter()
        .map(|(n, _)| n)
        .collect();
    assert_eq!(names, ["a", "b", "c", "self", "d", "Root"]);
}

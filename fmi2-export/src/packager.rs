//! The packager command every FMU family ships (`package-controllers`, `package-plants`): one
//! argument syntax and one flow, so `cargo fmu` can drive any family the same way.
//!
//! ```text
//! <packager> [MODEL_IDENTIFIER ...] [--fmi 2|3] [--out DIR] [--lib PATH] [--set NAME=VALUE ...] [family options]
//! <packager> [MODEL_IDENTIFIER ...] --markdown PATH
//! <packager> --list
//! ```
//!
//! A family implements [`Packager`] and calls [`main`] from its binary.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use crate::model::{FmiVersion, Info, ModelInfo};
use crate::package::PackageError;
use crate::reference::{self, Document};

/// What a family's packager knows.
pub trait Packager {
    /// The executable's name, for messages.
    const NAME: &'static str;
    /// What the family's FMUs are, for `--help` ("controllers", "plants").
    const WHAT: &'static str;
    /// Family-specific options that take a path (e.g. `--models`), with their help line.
    const PATH_OPTIONS: &'static [(&'static str, &'static str)] = &[];
    /// The family's committed variable reference.
    const DOCUMENT: Document<'static>;

    /// Every model identifier, in packaging order.
    fn ids() -> Vec<&'static str>;

    /// The description of `id` (`options` holds the family's path options that were given).
    fn describe(id: &str, options: &Options) -> Result<Info, PackageError>;

    /// The family's release shared library (when `--lib` is not given).
    fn locate_cdylib() -> Result<PathBuf, PackageError>;

    /// Writes `<out>/<id>.fmu` of FMI version `fmi` with `overrides` and the shared library
    /// `lib`; returns its path.
    fn package(
        id: &str,
        overrides: &[(String, f64)],
        lib: &Path,
        options: &Options,
        out: &Path,
        fmi: FmiVersion,
    ) -> Result<PathBuf, PackageError>;
}

/// The family-specific path options given on the command line.
#[derive(Debug, Default, Clone)]
pub struct Options(Vec<(String, PathBuf)>);

impl Options {
    /// The value of option `name` (e.g. `"--models"`), if given.
    pub fn get(&self, name: &str) -> Option<&Path> {
        self.0
            .iter()
            .rev()
            .find(|(n, _)| n == name)
            .map(|(_, p)| p.as_path())
    }
}

/// What the command line asks for.
#[derive(Debug, Default)]
struct Request {
    ids: Vec<String>,
    out: Option<PathBuf>,
    lib: Option<PathBuf>,
    markdown: Option<PathBuf>,
    overrides: Vec<(String, f64)>,
    options: Options,
    fmi: Option<FmiVersion>,
    list: bool,
    help: bool,
}

/// `NAME=NUMBER`.
fn parse_set(value: &str) -> Result<(String, f64), PackageError> {
    value
        .split_once('=')
        .and_then(|(k, v)| Some((k.trim().to_string(), v.trim().parse::<f64>().ok()?)))
        .filter(|(k, _)| !k.is_empty())
        .ok_or_else(|| {
            PackageError(format!(
                "--set {value}: expected NAME=NUMBER, e.g. --set Kp=2.5"
            ))
        })
}

/// `2` or `3`.
fn parse_fmi(value: &str) -> Result<FmiVersion, PackageError> {
    match value {
        "2" => Ok(FmiVersion::Fmi2),
        "3" => Ok(FmiVersion::Fmi3),
        _ => Err(PackageError(format!(
            "--fmi {value}: expected 2 (FMI 2.0) or 3 (FMI 3.0)"
        ))),
    }
}

fn usage<P: Packager>() -> String {
    let name = P::NAME;
    let mut u = format!(
        "usage: {name} [MODEL_IDENTIFIER ...] [--fmi 2|3] [--out DIR] [--lib PATH] [--set NAME=VALUE ...]\n\
         \x20      {name} [MODEL_IDENTIFIER ...] --markdown PATH\n\
         \x20      {name} --list\n\
         \x20 Writes DIR/<MODEL_IDENTIFIER>.fmu (default DIR: <target dir>/fmu, or <target dir>/fmu/fmi3\n\
         \x20 with --fmi 3: FMI 3.0 archives of the same library) for the named {what}\n\
         \x20 (default: all). --lib overrides the shared library (default: the release build next\n\
         \x20 to this executable). --set gives a parameter another start value (repeatable; the\n\
         \x20 FMU then carries it in its description and in resources/start_values.txt).\n\
         \x20 --markdown writes the variable reference to PATH instead of packaging; --list prints\n\
         \x20 the model identifiers.",
        what = P::WHAT
    );
    for (option, help) in P::PATH_OPTIONS {
        u.push_str(&format!("\n  {option} DIR: {help}"));
    }
    u
}

fn parse<P: Packager>(args: impl IntoIterator<Item = String>) -> Result<Request, PackageError> {
    let mut r = Request::default();
    let mut args = args.into_iter();
    while let Some(arg) = args.next() {
        let mut value = || {
            args.next()
                .ok_or_else(|| PackageError(format!("{arg} needs a value\n{}", usage::<P>())))
        };
        match arg.as_str() {
            "-h" | "--help" => r.help = true,
            "--list" => r.list = true,
            "--set" => r.overrides.push(parse_set(&value()?)?),
            "--out" => r.out = Some(value()?.into()),
            "--lib" => r.lib = Some(value()?.into()),
            "--markdown" => r.markdown = Some(value()?.into()),
            "--fmi" => r.fmi = Some(parse_fmi(&value()?)?),
            s if P::PATH_OPTIONS.iter().any(|(o, _)| *o == s) => {
                let v = value()?;
                r.options.0.push((arg, v.into()));
            }
            s if s.starts_with('-') => {
                return Err(PackageError(format!(
                    "unknown option {s}\n{}",
                    usage::<P>()
                )));
            }
            s => r.ids.push(s.to_owned()),
        }
    }
    Ok(r)
}

/// `<target>/release/<packager>` → `<target>/fmu` (FMI 2) or `<target>/fmu/fmi3`.
fn default_out_dir(fmi: FmiVersion) -> Result<PathBuf, PackageError> {
    std::env::current_exe()
        .ok()
        .and_then(|exe| Some(exe.parent()?.parent()?.join("fmu")))
        .map(|fmu| match fmi {
            FmiVersion::Fmi2 => fmu,
            FmiVersion::Fmi3 => fmu.join("fmi3"),
        })
        .ok_or_else(|| PackageError("cannot locate the target directory; pass --out DIR".into()))
}

fn run<P: Packager>(args: impl IntoIterator<Item = String>) -> Result<(), PackageError> {
    let r = parse::<P>(args)?;
    let known = P::ids();
    if r.help {
        println!("{}\n{}: {}", usage::<P>(), P::WHAT, known.join(", "));
        return Ok(());
    }
    if r.list {
        for id in &known {
            println!("{id}");
        }
        return Ok(());
    }
    if let Some(unknown) = r.ids.iter().find(|id| !known.contains(&id.as_str())) {
        return Err(PackageError(format!(
            "no FMU `{unknown}` among the {} (available: {})",
            P::WHAT,
            known.join(", ")
        )));
    }
    let ids: Vec<&str> = if r.ids.is_empty() {
        known
    } else {
        r.ids.iter().map(String::as_str).collect()
    };
    if let Some(path) = r.markdown {
        let infos = ids
            .iter()
            .map(|id| P::describe(id, &r.options))
            .collect::<Result<Vec<_>, _>>()?;
        let refs: Vec<&ModelInfo> = infos.iter().map(|i| &**i).collect();
        std::fs::write(&path, reference::markdown(P::DOCUMENT, &refs))
            .map_err(|e| PackageError(format!("{}: {e}", path.display())))?;
        println!("{}", path.display());
        return Ok(());
    }
    let lib = match r.lib {
        Some(p) => p,
        None => P::locate_cdylib()?,
    };
    let fmi = r.fmi.unwrap_or(FmiVersion::Fmi2);
    let out = match r.out {
        Some(p) => p,
        None => default_out_dir(fmi)?,
    };
    for id in ids {
        let path = P::package(id, &r.overrides, &lib, &r.options, &out, fmi)?;
        println!("{}", path.display());
    }
    Ok(())
}

/// The packager's `main`: runs the command line, prints an error as `<name>: <message>`.
pub fn main<P: Packager>() -> ExitCode {
    match run::<P>(std::env::args().skip(1)) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("{}: {e}", P::NAME);
            ExitCode::FAILURE
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn set_values_parse_exactly_or_name_the_fix() {
        assert_eq!(parse_set("Kp=0.1").ok(), Some(("Kp".to_owned(), 0.1)));
        assert_eq!(
            parse_set(" mass_scale.payload = 1.2 ").ok(),
            Some(("mass_scale.payload".to_owned(), 1.2))
        );
        for bad in ["Kp", "Kp=", "=3", "Kp=three"] {
            let e = parse_set(bad).unwrap_err().0;
            assert!(e.contains("NAME=NUMBER"), "{bad}: {e}");
        }
    }
}

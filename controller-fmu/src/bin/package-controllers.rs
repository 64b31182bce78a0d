//! `package-controllers [MODEL_IDENTIFIER ...] [--out DIR] [--lib PATH] [--set NAME=VALUE ...]`:
//! writes `<id>.fmu` for every registered controller (or the ones named) into `target/fmu/` (or
//! DIR), with tuned parameter start values when `--set` is given (how `cosim design --fmu`
//! ships a designed controller). `cargo fmu` runs it together with the plants' packager.
//! `--markdown PATH` writes the Markdown variable reference instead (see
//! [`controller_fmu::reference`]); it needs no shared library, so it is also the way to refresh
//! `controller-fmu/VARIABLES.md` after changing a variable.
//!
//! The shared library is the release cdylib that cargo built alongside this binary, so the
//! archives always carry a binary from the same sources as their modelDescription.

use std::path::PathBuf;
use std::process::ExitCode;

use controller_fmu::package::{self, PackageError};
use controller_fmu::{reference, registry};

const USAGE: &str = "usage: package-controllers [MODEL_IDENTIFIER ...] [--out DIR] [--lib PATH] [--set NAME=VALUE ...]\n\
       package-controllers [MODEL_IDENTIFIER ...] --markdown PATH\n\
  Writes DIR/<MODEL_IDENTIFIER>.fmu (default DIR: <target dir>/fmu) for the named controllers\n\
  (default: all). --lib overrides the shared library (default: libcontroller_fmu.so next to\n\
  this executable). --set gives a parameter another start value (repeatable; the FMU then\n\
  carries it in its description and in resources/start_values.txt). --markdown writes their\n\
  variable reference to PATH instead of packaging.";

fn run() -> Result<(), PackageError> {
    let mut ids = Vec::new();
    let mut out: Option<PathBuf> = None;
    let mut lib: Option<PathBuf> = None;
    let mut markdown: Option<PathBuf> = None;
    let mut overrides: Vec<(String, f64)> = Vec::new();
    let mut args = std::env::args().skip(1);
    while let Some(arg) = args.next() {
        match arg.as_str() {
            "--set" => {
                let value = args
                    .next()
                    .ok_or_else(|| PackageError(format!("--set needs NAME=VALUE\n{USAGE}")))?;
                let parsed = value
                    .split_once('=')
                    .and_then(|(k, v)| Some((k.trim().to_string(), v.trim().parse::<f64>().ok()?)));
                let Some(pair) = parsed else {
                    return Err(PackageError(format!(
                        "--set {value}: expected NAME=NUMBER, e.g. --set Kp=2.5"
                    )));
                };
                overrides.push(pair);
            }
            "--out" | "--lib" | "--markdown" => {
                let value = args
                    .next()
                    .ok_or_else(|| PackageError(format!("{arg} needs a value\n{USAGE}")))?;
                let slot = match arg.as_str() {
                    "--out" => &mut out,
                    "--lib" => &mut lib,
                    _ => &mut markdown,
                };
                *slot = Some(value.into());
            }
            "--list" => {
                for c in registry::CONTROLLERS {
                    println!("{}", c.model_identifier);
                }
                return Ok(());
            }
            "-h" | "--help" => {
                println!("{USAGE}");
                let known: Vec<&str> = registry::CONTROLLERS
                    .iter()
                    .map(|c| c.model_identifier.as_ref())
                    .collect();
                println!("controllers: {}", known.join(", "));
                return Ok(());
            }
            s if s.starts_with('-') => {
                return Err(PackageError(format!("unknown option {s}\n{USAGE}")));
            }
            s => ids.push(s.to_string()),
        }
    }
    if ids.is_empty() {
        ids = registry::CONTROLLERS
            .iter()
            .map(|c| c.model_identifier.to_string())
            .collect();
    }
    if let Some(path) = markdown {
        let infos = ids
            .iter()
            .map(|id| {
                registry::find(id)
                    .ok_or_else(|| PackageError(format!("no controller `{id}`\n{USAGE}")))
            })
            .collect::<Result<Vec<_>, _>>()?;
        std::fs::write(&path, reference::markdown(registry::DOCUMENT, &infos))
            .map_err(|e| PackageError(format!("{}: {e}", path.display())))?;
        println!("{}", path.display());
        return Ok(());
    }
    let lib = match lib {
        Some(p) => p,
        None => package::locate_cdylib()?,
    };
    let out = match out {
        Some(p) => p,
        // <target>/release/package-controllers -> <target>/fmu
        None => std::env::current_exe()
            .ok()
            .and_then(|exe| Some(exe.parent()?.parent()?.join("fmu")))
            .ok_or_else(|| {
                PackageError("cannot locate the target directory; pass --out DIR".into())
            })?,
    };
    for id in &ids {
        let path = package::package_controller(id, &overrides, Some(&lib), &out)?;
        println!("{}", path.display());
    }
    Ok(())
}

fn main() -> ExitCode {
    match run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("package-controllers: {e}");
            ExitCode::FAILURE
        }
    }
}

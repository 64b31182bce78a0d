//! `cargo fmu [MODEL_IDENTIFIER ...] [--out DIR] [--lib PATH]`: writes `<id>.fmu` for every
//! registered controller (or the ones named) into `target/fmu/` (or DIR).
//!
//! The shared library is the release cdylib that cargo built alongside this binary, so the
//! archives always carry a binary from the same sources as their modelDescription.

use std::path::PathBuf;
use std::process::ExitCode;

use controller_fmu::package::{self, PackageError};
use controller_fmu::registry;

const USAGE: &str = "usage: cargo fmu [MODEL_IDENTIFIER ...] [--out DIR] [--lib PATH]\n\
  Writes DIR/<MODEL_IDENTIFIER>.fmu (default DIR: <target dir>/fmu) for the named controllers\n\
  (default: all). --lib overrides the shared library (default: libcontroller_fmu.so next to\n\
  this executable).";

fn run() -> Result<(), PackageError> {
    let mut ids = Vec::new();
    let mut out: Option<PathBuf> = None;
    let mut lib: Option<PathBuf> = None;
    let mut args = std::env::args().skip(1);
    while let Some(arg) = args.next() {
        match arg.as_str() {
            "--out" | "--lib" => {
                let value = args
                    .next()
                    .ok_or_else(|| PackageError(format!("{arg} needs a value\n{USAGE}")))?;
                if arg == "--out" {
                    out = Some(value.into());
                } else {
                    lib = Some(value.into());
                }
            }
            "-h" | "--help" => {
                println!("{USAGE}");
                let known: Vec<&str> = registry::CONTROLLERS
                    .iter()
                    .map(|c| c.model_identifier)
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
    let lib = match lib {
        Some(p) => p,
        None => package::locate_cdylib()?,
    };
    let out = match out {
        Some(p) => p,
        // <target>/release/package-fmus -> <target>/fmu
        None => std::env::current_exe()
            .ok()
            .and_then(|exe| Some(exe.parent()?.parent()?.join("fmu")))
            .ok_or_else(|| {
                PackageError("cannot locate the target directory; pass --out DIR".into())
            })?,
    };
    if ids.is_empty() {
        ids = registry::CONTROLLERS
            .iter()
            .map(|c| c.model_identifier.to_string())
            .collect();
    }
    for id in &ids {
        let path = package::package_controller(id, &[], Some(&lib), &out)?;
        println!("{}", path.display());
    }
    Ok(())
}

fn main() -> ExitCode {
    match run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("package-fmus: {e}");
            ExitCode::FAILURE
        }
    }
}

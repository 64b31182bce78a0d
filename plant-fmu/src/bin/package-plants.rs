//! `package-plants [MODEL_IDENTIFIER ...] [--out DIR] [--models DIR] [--lib PATH] [--set NAME=VALUE ...]`:
//! writes `<id>.fmu` for every registered plant (or the ones named) into `target/fmu/` (or
//! DIR). `--markdown PATH` writes their variable reference instead. `cargo fmu` runs it
//! together with the controllers' packager.

use std::path::PathBuf;
use std::process::ExitCode;

use fmi2_export::reference;
use plant_fmu::package::{self, PackageError};
use plant_fmu::registry;

const USAGE: &str = "usage: package-plants [MODEL_IDENTIFIER ...] [--out DIR] [--models DIR] [--lib PATH] [--set NAME=VALUE ...]\n\
       package-plants [MODEL_IDENTIFIER ...] [--models DIR] --markdown PATH\n\
  Writes DIR/<MODEL_IDENTIFIER>.fmu (default DIR: <target dir>/fmu) for the named plants\n\
  (default: all), from the model files in --models (default: models/ of the workspace).\n\
  --lib overrides the plant library (default: libplant_fmu.so next to this executable).\n\
  --set gives a parameter another start value (repeatable). --markdown writes the variable\n\
  reference to PATH instead of packaging.";

fn run() -> Result<(), PackageError> {
    let mut ids = Vec::new();
    let mut out: Option<PathBuf> = None;
    let mut lib: Option<PathBuf> = None;
    let mut markdown: Option<PathBuf> = None;
    let mut models = PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../models"));
    let mut overrides: Vec<(String, f64)> = Vec::new();
    let mut args = std::env::args().skip(1);
    while let Some(arg) = args.next() {
        match arg.as_str() {
            "--out" | "--lib" | "--markdown" | "--models" | "--set" => {
                let value = args
                    .next()
                    .ok_or_else(|| PackageError(format!("{arg} needs a value\n{USAGE}")))?;
                match arg.as_str() {
                    "--out" => out = Some(value.into()),
                    "--lib" => lib = Some(value.into()),
                    "--markdown" => markdown = Some(value.into()),
                    "--models" => models = value.into(),
                    _ => {
                        let pair = value.split_once('=').and_then(|(k, v)| {
                            Some((k.trim().to_string(), v.trim().parse::<f64>().ok()?))
                        });
                        overrides.push(pair.ok_or_else(|| {
                            PackageError(format!(
                                "--set {value}: expected NAME=NUMBER, e.g. --set mass_scale.payload=1.2"
                            ))
                        })?);
                    }
                }
            }
            "-h" | "--help" => {
                println!("{USAGE}");
                let known: Vec<&str> = registry::PLANTS
                    .iter()
                    .map(|p| p.model_identifier)
                    .collect();
                println!("plants: {}", known.join(", "));
                return Ok(());
            }
            "--list" => {
                for p in registry::PLANTS {
                    println!("{}", p.model_identifier);
                }
                return Ok(());
            }
            s if s.starts_with('-') => {
                return Err(PackageError(format!("unknown option {s}\n{USAGE}")));
            }
            s => ids.push(s.to_string()),
        }
    }
    if ids.is_empty() {
        ids = registry::PLANTS
            .iter()
            .map(|p| p.model_identifier.to_string())
            .collect();
    }
    let specs = ids
        .iter()
        .map(|id| {
            registry::find(id).ok_or_else(|| {
                let known: Vec<&str> = registry::PLANTS
                    .iter()
                    .map(|p| p.model_identifier)
                    .collect();
                PackageError(format!("no plant `{id}` (available: {})", known.join(", ")))
            })
        })
        .collect::<Result<Vec<_>, _>>()?;
    if let Some(path) = markdown {
        let infos = specs
            .iter()
            .map(|s| registry::describe(s, &models).map_err(PackageError))
            .collect::<Result<Vec<_>, _>>()?;
        let refs: Vec<_> = infos.iter().collect();
        std::fs::write(&path, reference::markdown(registry::DOCUMENT, &refs))
            .map_err(|e| PackageError(format!("{}: {e}", path.display())))?;
        println!("{}", path.display());
        return Ok(());
    }
    let lib = match lib {
        Some(p) => p,
        None => package::locate_cdylib()?,
    };
    let mujoco = package::locate_mujoco()?;
    let out = match out {
        Some(p) => p,
        // <target>/release/package-plants -> <target>/fmu
        None => std::env::current_exe()
            .ok()
            .and_then(|exe| Some(exe.parent()?.parent()?.join("fmu")))
            .ok_or_else(|| {
                PackageError("cannot locate the target directory; pass --out DIR".into())
            })?,
    };
    for spec in specs {
        let path = package::package_plant(spec, &overrides, &models, &lib, &mujoco, &out)?;
        println!("{}", path.display());
    }
    Ok(())
}

fn main() -> ExitCode {
    match run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("package-plants: {e}");
            ExitCode::FAILURE
        }
    }
}

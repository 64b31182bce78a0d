//! `cargo fmu`: every FMU of the workspace into `target/fmu/`, with one command.
//!
//! Each FMU family is a cdylib with its own packager executable (`package-controllers` in
//! `controller-fmu`, `package-plants` in `plant-fmu`), because a packager links its family's
//! library and two families' libraries cannot share one binary (both export the `fmi2*`
//! symbols). This driver depends on neither: it builds both families in release mode with a
//! nested `cargo build`, asks each packager which FMUs it makes (`--list`), and hands every
//! request to the packager that owns it.
//!
//! ```text
//! cargo fmu                        # every controller and plant FMU into target/fmu/
//! cargo fmu pi crane3d             # only these
//! cargo fmu --out dist/            # elsewhere
//! cargo fmu pi --set Kp=3          # a tuned controller (parameter start values)
//! cargo fmu --docs                 # regenerate controller-fmu/ and plant-fmu/VARIABLES.md
//! cargo fmu --fmi 3                # FMI 3.0 archives into target/fmu/fmi3/
//! cargo fmu --fmi all              # both: target/fmu/ and target/fmu/fmi3/
//! ```
//!
//! The FMI 3 archives carry the same shared library as the FMI 2 ones (it exports both symbol
//! sets), so `--fmi all` costs one more zip per FMU, not another build.

use std::ffi::OsString;
use std::path::{Path, PathBuf};
use std::process::{Command, ExitCode, ExitStatus};

/// (cargo package, packager executable, committed variable reference) of each family.
const FAMILIES: [(&str, &str, &str); 2] = [
    (
        "controller-fmu",
        "package-controllers",
        "controller-fmu/VARIABLES.md",
    ),
    ("plant-fmu", "package-plants", "plant-fmu/VARIABLES.md"),
];

const USAGE: &str = "usage: cargo fmu [MODEL_IDENTIFIER ...] [--fmi 2|3|all] [--out DIR] [--set NAME=VALUE ...]\n\
       cargo fmu --docs\n\
  Builds the controller and plant FMU libraries (release) and writes\n\
  DIR/<MODEL_IDENTIFIER>.fmu (default DIR: target/fmu) for the named FMUs (default: all).\n\
  --fmi 3 writes FMI 3.0 archives instead, into DIR/fmi3 (default: target/fmu/fmi3);\n\
  --fmi all writes both (default: 2).\n\
  --set gives a parameter of the named FMUs another start value (repeatable).\n\
  --docs regenerates controller-fmu/VARIABLES.md and plant-fmu/VARIABLES.md instead.";

/// Why `cargo fmu` stopped.
#[derive(Debug, thiserror::Error)]
enum BuildError {
    /// A command could not be started.
    #[error("{what}: cannot start {program:?}: {source}")]
    Start {
        what: String,
        program: OsString,
        source: std::io::Error,
    },
    /// A command ran and failed.
    #[error("{what} failed ({status})")]
    Failed { what: String, status: ExitStatus },
    /// An option without its value.
    #[error("{option} needs a value\n{}", USAGE)]
    MissingValue { option: String },
    /// An option this command does not have.
    #[error("unknown option {option}\n{}", USAGE)]
    UnknownOption { option: String },
    /// The executable's folder, where the packagers are, is unknown.
    #[error("cannot locate the target directory")]
    NoTargetDir,
    /// A model identifier no packager makes.
    #[error("no FMU `{name}` (available: {})", available.join(", "))]
    UnknownFmu {
        name: String,
        available: Vec<String>,
    },
    /// An `--fmi` value that is no FMI version.
    #[error("--fmi {value}: expected 2, 3 or all\n{}", USAGE)]
    BadFmi { value: String },
    /// `--set` without the FMUs it is for.
    #[error("--set needs the FMUs it applies to: name them, e.g. `cargo fmu pi --set Kp=3`")]
    SetWithoutFmus,
}

/// The workspace root (this crate's parent folder, fixed at build time: `cargo fmu` is a
/// development command of this repository).
fn workspace() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .map_or_else(|| PathBuf::from("."), Path::to_path_buf)
}

/// Runs `cmd`, failing with `what` and the exit status when it does not succeed.
fn run(cmd: &mut Command, what: &str) -> Result<String, BuildError> {
    let out = cmd.output().map_err(|source| BuildError::Start {
        what: what.to_owned(),
        program: cmd.get_program().to_owned(),
        source,
    })?;
    eprint!("{}", String::from_utf8_lossy(&out.stderr));
    if !out.status.success() {
        return Err(BuildError::Failed {
            what: what.to_owned(),
            status: out.status,
        });
    }
    Ok(String::from_utf8_lossy(&out.stdout).into_owned())
}

fn main_inner() -> Result<(), BuildError> {
    let mut ids: Vec<String> = Vec::new();
    let mut forwarded: Vec<String> = Vec::new();
    let mut docs = false;
    let mut versions: Vec<&str> = vec!["2"];
    let mut out: Option<PathBuf> = None;
    let mut args = std::env::args().skip(1);
    while let Some(arg) = args.next() {
        match arg.as_str() {
            "-h" | "--help" => {
                println!("{USAGE}");
                return Ok(());
            }
            "--docs" => docs = true,
            "--fmi" => {
                let Some(value) = args.next() else {
                    return Err(BuildError::MissingValue { option: arg });
                };
                versions = match value.as_str() {
                    "2" => vec!["2"],
                    "3" => vec!["3"],
                    "all" => vec!["2", "3"],
                    _ => return Err(BuildError::BadFmi { value }),
                };
            }
            "--out" => {
                let Some(value) = args.next() else {
                    return Err(BuildError::MissingValue { option: arg });
                };
                out = Some(value.into());
            }
            "--set" => {
                let Some(value) = args.next() else {
                    return Err(BuildError::MissingValue { option: arg });
                };
                forwarded.extend([arg, value]);
            }
            s if s.starts_with('-') => {
                return Err(BuildError::UnknownOption {
                    option: s.to_owned(),
                });
            }
            s => ids.push(s.to_owned()),
        }
    }

    let root = workspace();
    let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
    let mut build = Command::new(&cargo);
    build
        .current_dir(&root)
        .args(["build", "--release", "--quiet"]);
    for (package, _, _) in FAMILIES {
        build.args(["-p", package]);
    }
    run(&mut build, "cargo build --release of the FMU libraries")?;

    // The packagers sit beside this executable (<target>/release/).
    let bin_dir = std::env::current_exe()
        .ok()
        .and_then(|exe| exe.parent().map(Path::to_path_buf))
        .ok_or(BuildError::NoTargetDir)?;
    let packager = |name: &str| {
        let mut cmd = Command::new(bin_dir.join(name));
        cmd.current_dir(&root);
        cmd
    };

    if docs {
        for (_, exe, doc) in FAMILIES {
            print!("{}", run(packager(exe).args(["--markdown", doc]), exe)?);
        }
        return Ok(());
    }

    // Which family makes which FMU.
    let mut owned: Vec<Vec<String>> = Vec::new();
    for (_, exe, _) in FAMILIES {
        let list = run(packager(exe).arg("--list"), exe)?;
        owned.push(list.lines().map(str::to_owned).collect());
    }
    if let Some(unknown) = ids
        .iter()
        .find(|id| !owned.iter().flatten().any(|o| o == *id))
    {
        return Err(BuildError::UnknownFmu {
            name: unknown.clone(),
            available: owned.iter().flatten().cloned().collect(),
        });
    }
    let overrides = forwarded.iter().any(|a| a == "--set");
    if overrides && ids.is_empty() {
        return Err(BuildError::SetWithoutFmus);
    }
    for version in versions {
        // FMI 3 archives go to <DIR>/fmi3 (the packager's default is <target>/fmu/fmi3).
        let out_args: Vec<OsString> = match (&out, version) {
            (Some(dir), "3") => vec!["--out".into(), dir.join("fmi3").into()],
            (Some(dir), _) => vec!["--out".into(), dir.into()],
            (None, _) => Vec::new(),
        };
        for ((_, exe, _), mine) in FAMILIES.iter().zip(&owned) {
            let wanted: Vec<&String> = ids.iter().filter(|id| mine.contains(id)).collect();
            if !ids.is_empty() && wanted.is_empty() {
                continue;
            }
            let mut cmd = packager(exe);
            cmd.args(wanted)
                .args(["--fmi", version])
                .args(&out_args)
                .args(&forwarded);
            print!("{}", run(&mut cmd, exe)?);
        }
    }
    Ok(())
}

fn main() -> ExitCode {
    match main_inner() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("cargo fmu: {e}");
            ExitCode::FAILURE
        }
    }
}

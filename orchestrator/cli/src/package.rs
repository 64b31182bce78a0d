//! `cosim design --fmu`: packaging a designed controller as an FMU by running the packager
//! executable `package-controllers` (of `controller-fmu`) as a subprocess.
//!
//! This is a process boundary on purpose. `controller-fmu` is a cdylib: the FMU binary, which
//! exports the FMI 2.0 C API (`fmi2Instantiate`, `fmi2DoStep`, ...). A library crate must not
//! link it: its exported `fmi2*` symbols would end up in `cosim`, which loads controller FMUs
//! itself and must resolve those names in each FMU's shared library, never in its own image. So
//! `cosim` depends on no cdylib crate, and hands the controller to the packager as a command
//! line instead: `package-controllers <id> --set NAME=VALUE ... --out DIR`.

use anyhow::{Context, bail};
use std::ffi::OsStr;
use std::path::{Path, PathBuf};
use std::process::Command;

/// File name of the packager executable (`controller-fmu/src/bin/package-controllers.rs`).
pub const PACKAGER: &str = "package-controllers";

/// Where the packager is looked for, in order: next to the running executable, in
/// `<exe dir>/../release/` (a debug `cosim` next to a release packager) and in
/// `$CARGO_TARGET_DIR/release/`.
pub fn candidates(exe: Option<&Path>, cargo_target_dir: Option<&OsStr>) -> Vec<PathBuf> {
    let file = format!("{PACKAGER}{}", std::env::consts::EXE_SUFFIX);
    let mut dirs: Vec<PathBuf> = Vec::new();
    if let Some(dir) = exe.and_then(Path::parent) {
        dirs.push(dir.to_path_buf());
        if let Some(up) = dir.parent() {
            dirs.push(up.join("release"));
        }
    }
    if let Some(t) = cargo_target_dir {
        dirs.push(Path::new(t).join("release"));
    }
    let mut out: Vec<PathBuf> = Vec::new();
    for path in dirs.into_iter().map(|d| d.join(&file)) {
        if !out.contains(&path) {
            out.push(path);
        }
    }
    out
}

/// The first of `candidates` that exists, or an error naming every place looked at and the fix.
pub fn locate(candidates: &[PathBuf]) -> anyhow::Result<PathBuf> {
    if let Some(found) = candidates.iter().find(|p| p.is_file()) {
        return Ok(found.clone());
    }
    let looked: Vec<String> = candidates.iter().map(|p| p.display().to_string()).collect();
    bail!(
        "the FMU packager `{PACKAGER}` was not found (looked at {}); build it with `cargo fmu` \
         or `cargo build --release -p controller-fmu`",
        if looked.is_empty() {
            "nowhere: the running executable's path is unknown and CARGO_TARGET_DIR is unset"
                .to_string()
        } else {
            looked.join(", ")
        }
    )
}

/// The packager for this `cosim` (see [`candidates`]).
pub fn locate_packager() -> anyhow::Result<PathBuf> {
    let exe = std::env::current_exe().ok();
    let target = std::env::var_os("CARGO_TARGET_DIR");
    locate(&candidates(exe.as_deref(), target.as_deref()))
}

/// The packager's arguments: `<id> --set NAME=VALUE ... --out DIR`, values in Rust's shortest
/// round-trip form (`{}`), so the FMU carries exactly the designed numbers.
pub fn arguments(id: &str, parameters: &[(&str, f64)], out_dir: &Path) -> Vec<std::ffi::OsString> {
    let mut args: Vec<std::ffi::OsString> = vec![id.into()];
    for (name, value) in parameters {
        args.push("--set".into());
        args.push(format!("{name}={value}").into());
    }
    args.push("--out".into());
    args.push(out_dir.into());
    args
}

/// Runs `packager` to write `<out_dir>/<id>.fmu` with `parameters` as start values; returns the
/// path it printed. A failure carries the packager's own message (its stderr, on one line).
pub fn run_packager(
    packager: &Path,
    id: &str,
    parameters: &[(&str, f64)],
    out_dir: &Path,
) -> anyhow::Result<PathBuf> {
    let out = Command::new(packager)
        .args(arguments(id, parameters, out_dir))
        .output()
        .with_context(|| format!("running {}", packager.display()))?;
    let stderr = String::from_utf8_lossy(&out.stderr);
    if !out.status.success() {
        let message: Vec<&str> = stderr
            .lines()
            .map(str::trim)
            .filter(|l| !l.is_empty())
            .collect();
        let message = message.join(" ");
        let message = message
            .strip_prefix(&format!("{PACKAGER}: "))
            .unwrap_or(&message);
        if message.is_empty() {
            bail!("{} failed ({})", packager.display(), out.status);
        }
        bail!("{message}");
    }
    // Whatever the packager reports besides its result (nothing, normally) reaches the user.
    eprint!("{stderr}");
    let stdout = String::from_utf8_lossy(&out.stdout);
    match stdout.lines().map(str::trim).rfind(|l| !l.is_empty()) {
        Some(path) => Ok(PathBuf::from(path)),
        None => bail!("{} succeeded but printed no .fmu path", packager.display()),
    }
}

/// Packages controller `id` with `parameters` as start values into `out_dir` with the packager
/// found by [`locate_packager`]. Returns the `.fmu` written.
pub fn package_controller(
    id: &str,
    parameters: &[(&str, f64)],
    out_dir: &Path,
) -> anyhow::Result<PathBuf> {
    let packager = locate_packager()?;
    run_packager(&packager, id, parameters, out_dir)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn looks_next_to_cosim_then_in_release_then_in_cargo_target_dir() {
        let exe = Path::new("/t/debug/cosim");
        let c = candidates(Some(exe), Some(OsStr::new("/elsewhere")));
        let want: Vec<PathBuf> = ["/t/debug", "/t/release", "/elsewhere/release"]
            .iter()
            .map(|d| Path::new(d).join(PACKAGER))
            .collect();
        assert_eq!(c, want);
        // A release cosim: its own directory is <exe dir>/../release, looked at once.
        let c = candidates(Some(Path::new("/t/release/cosim")), None);
        assert_eq!(c, vec![Path::new("/t/release").join(PACKAGER)]);
    }

    #[test]
    fn missing_packager_names_the_places_and_the_fix() {
        let dir = tempfile::tempdir().unwrap();
        let c = candidates(Some(&dir.path().join("debug/cosim")), None);
        let e = format!("{:#}", locate(&c).unwrap_err());
        for s in [
            PACKAGER,
            &c[0].display().to_string(),
            &c[1].display().to_string(),
            "cargo fmu",
            "cargo build --release -p controller-fmu",
        ] {
            assert!(e.contains(s), "{s:?} missing from: {e}");
        }
        assert!(!e.contains('\n'), "{e}");
    }

    #[test]
    fn values_are_passed_in_shortest_round_trip_form() {
        let args = arguments(
            "fopi",
            &[("Kp", 4.984_812_345_678_9), ("Ki", 1e-7), ("alpha", 0.7)],
            Path::new("out dir"),
        );
        let args: Vec<&str> = args.iter().map(|a| a.to_str().unwrap()).collect();
        assert_eq!(
            args,
            [
                "fopi",
                "--set",
                "Kp=4.9848123456789",
                "--set",
                "Ki=0.0000001",
                "--set",
                "alpha=0.7",
                "--out",
                "out dir"
            ]
        );
        for a in &args {
            if let Some((_, v)) = a.split_once('=') {
                assert_eq!(format!("{}", v.parse::<f64>().unwrap()), *v);
            }
        }
    }

    #[cfg(unix)]
    fn fake_packager(dir: &Path, script: &str) -> PathBuf {
        use std::os::unix::fs::PermissionsExt;
        let path = dir.join(PACKAGER);
        std::fs::write(&path, format!("#!/bin/sh\n{script}\n")).unwrap();
        std::fs::set_permissions(&path, std::fs::Permissions::from_mode(0o755)).unwrap();
        path
    }

    #[cfg(unix)]
    #[test]
    fn the_printed_path_is_the_result() {
        let dir = tempfile::tempdir().unwrap();
        let p = fake_packager(dir.path(), r#"echo "$5/$1.fmu""#);
        let fmu = run_packager(&p, "pi", &[("Kp", 2.5)], Path::new("/x")).unwrap();
        assert_eq!(fmu, Path::new("/x/pi.fmu"));
    }

    #[cfg(unix)]
    #[test]
    fn the_packagers_message_is_forwarded_on_one_line() {
        let dir = tempfile::tempdir().unwrap();
        let p = fake_packager(
            dir.path(),
            &format!("echo '{PACKAGER}: `pi` has no variable `Kq`' >&2\nexit 1"),
        );
        let e = run_packager(&p, "pi", &[("Kq", 1.0)], dir.path()).unwrap_err();
        assert_eq!(format!("{e:#}"), "`pi` has no variable `Kq`");
        let other = tempfile::tempdir().unwrap();
        let p = fake_packager(other.path(), "exit 3");
        let e = format!(
            "{:#}",
            run_packager(&p, "pi", &[], other.path()).unwrap_err()
        );
        assert!(e.contains("failed") && e.contains('3'), "{e}");
    }
}

//! Where the system file is: an `.ssp` archive (extracted into a temporary folder), a folder
//! holding `SystemStructure.ssd`, or an `.ssd` file.

use std::fs;
use std::io;
use std::path::{Path, PathBuf};

use super::DEFAULT_SSD;
use super::error::{SspError, io_error};
use super::ssd::parse;
use super::xml::{canonical, read_text};
use crate::SystemFile;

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

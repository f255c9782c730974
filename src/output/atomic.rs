//! The one way this program writes a file that readers may open: either the whole file is
//! there under its name, or nothing new is. The content goes to a temporary file in the
//! same folder (so that the rename stays on one filesystem), is flushed to disk, and is
//! renamed over the final name; on any error the temporary file is removed.

use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

/// A file that could not be written, with the system's reason.
#[derive(Debug, thiserror::Error)]
#[error("{path}: {source}")]
pub struct WriteError {
    /// The file (the final name, or the temporary one where the error arose there).
    pub path: PathBuf,
    /// The system's reason.
    pub source: std::io::Error,
}

fn folder_of(path: &Path) -> PathBuf {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    }
}

/// A temporary file beside `path`, named after it and ending in its extension (encoders
/// that choose the format from the extension see the right one).
fn temporary_beside(path: &Path) -> Result<tempfile::NamedTempFile, WriteError> {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let suffix = path
        .extension()
        .map(|e| format!(".{}", e.to_string_lossy()))
        .unwrap_or_default();
    let prefix = format!(".{name}.");
    let mut builder = tempfile::Builder::new();
    builder.prefix(&prefix).suffix(&suffix);
    // A temporary file is made for its owner alone; the file it becomes is made as any
    // other tool makes one, readable as the umask allows (colleagues on a cluster).
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        builder.permissions(std::fs::Permissions::from_mode(0o666));
    }
    builder
        .tempfile_in(folder_of(path))
        .map_err(|source| WriteError {
            path: path.to_owned(),
            source,
        })
}

/// Length of the random part of a temporary file's name (tempfile's default).
const RANDOM_LENGTH: usize = 6;

/// Whether `name` is that of a temporary file of [`write_atomic`]: `.NAME.XXXXXX.EXT` for
/// the file `NAME` (whose extension is `EXT`), or `.NAME.XXXXXX` for one without.
pub fn is_temporary(name: &str) -> bool {
    let Some(rest) = name.strip_prefix('.') else {
        return false;
    };
    let random_then = |body: &str| -> Option<bool> {
        let (target, random) = body.rsplit_once('.')?;
        Some(
            !target.is_empty()
                && random.len() == RANDOM_LENGTH
                && random.chars().all(|c| c.is_ascii_alphanumeric()),
        )
    };
    // With an extension: the part before it ends in the same extension.
    if let Some((body, ext)) = rest.rsplit_once('.') {
        if let Some((target, _)) = body.rsplit_once('.') {
            if target.ends_with(&format!(".{ext}")) && random_then(body) == Some(true) {
                return true;
            }
        }
    }
    random_then(rest) == Some(true)
}

/// Removes the temporary files that a killed writer left in `dir` (never a finished file):
/// call it only while no other process writes there (holding the run folder's lock).
/// Returns how many were removed.
pub fn remove_temporaries(dir: &Path) -> usize {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return 0;
    };
    entries
        .flatten()
        .filter(|e| e.file_type().is_ok_and(|t| t.is_file()))
        .filter(|e| is_temporary(&e.file_name().to_string_lossy()))
        .filter(|e| std::fs::remove_file(e.path()).is_ok())
        .count()
}

/// Flushes the temporary file to disk and renames it to `path`.
fn persist(tmp: tempfile::NamedTempFile, path: &Path) -> Result<(), WriteError> {
    tmp.as_file().sync_all().map_err(|source| WriteError {
        path: tmp.path().to_owned(),
        source,
    })?;
    tmp.persist(path).map_err(|e| WriteError {
        path: path.to_owned(),
        source: e.error,
    })?;
    Ok(())
}

/// Writes `path` atomically from `write`, which receives a buffered writer.
pub fn write_atomic(
    path: &Path,
    write: impl FnOnce(&mut BufWriter<&std::fs::File>) -> std::io::Result<()>,
) -> Result<(), WriteError> {
    let tmp = temporary_beside(path)?;
    {
        let mut w = BufWriter::new(tmp.as_file());
        write(&mut w)
            .and_then(|()| w.flush())
            .map_err(|source| WriteError {
                path: tmp.path().to_owned(),
                source,
            })?;
    }
    persist(tmp, path)
}

/// Writes `path` atomically through an encoder that opens files by name (an image
/// encoder): `write` receives the temporary file's path and writes it whole. Errors of
/// `write` are passed on as they are; the temporary file is removed.
pub fn write_atomic_by_name<E: From<WriteError>>(
    path: &Path,
    write: impl FnOnce(&Path) -> Result<(), E>,
) -> Result<(), E> {
    let tmp = temporary_beside(path)?;
    write(tmp.path())?;
    persist(tmp, path).map_err(E::from)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn leftovers(dir: &Path) -> Vec<String> {
        std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect()
    }

    #[test]
    fn a_written_file_is_whole_and_a_failed_one_leaves_nothing() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("a.csv");
        write_atomic(&path, |w| w.write_all(b"x,y\n1,2\n")).unwrap();
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "x,y\n1,2\n");
        // A failing writer: the old content stays, no temporary file is left.
        let err = write_atomic(&path, |w| {
            w.write_all(b"half")?;
            Err(std::io::Error::other("disk full"))
        })
        .unwrap_err();
        assert!(err.to_string().contains("disk full"), "{err}");
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "x,y\n1,2\n");
        assert_eq!(leftovers(dir.path()), vec!["a.csv".to_string()]);
    }

    #[test]
    fn only_the_writers_temporaries_are_taken_for_leftovers() {
        for name in [
            ".radii.npy.Ab12Cd.npy",
            ".run.ron.x9y8z7.ron",
            ".index.html.AAAAAA.html",
            ".checkpoint.bin.q1w2e3.bin",
        ] {
            assert!(is_temporary(name), "{name}");
        }
        for name in [
            "radii.npy",
            ".lock",
            ".hidden",
            ".radii.npy",
            ".radii.npy.Ab12C.npy",
            ".radii.npy.Ab12Cd.png",
            ".a.b",
        ] {
            assert!(!is_temporary(name), "{name}");
        }
        // What the writer really names its temporary files.
        let dir = tempfile::tempdir().unwrap();
        let tmp = temporary_beside(&dir.path().join("positions.npy")).unwrap();
        let name = tmp
            .path()
            .file_name()
            .unwrap()
            .to_string_lossy()
            .into_owned();
        assert!(is_temporary(&name), "{name}");
        let kept = tmp.into_temp_path().keep().unwrap();
        std::fs::write(dir.path().join("positions.npy"), b"whole").unwrap();
        assert_eq!(remove_temporaries(dir.path()), 1);
        assert!(!kept.exists());
        assert_eq!(leftovers(dir.path()), vec!["positions.npy".to_string()]);
    }

    #[cfg(unix)]
    #[test]
    fn a_written_file_is_as_readable_as_the_umask_allows() {
        use std::os::unix::fs::PermissionsExt;
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("a.csv");
        write_atomic(&path, |w| w.write_all(b"x\n")).unwrap();
        let mode = std::fs::metadata(&path).unwrap().permissions().mode() & 0o777;
        // The test harness runs under the ordinary umask 022 (or 002): group and others
        // read; the temporary file's own 0600 would fail this.
        assert_eq!(mode & 0o044, 0o044, "mode {mode:o}");
    }

    #[test]
    fn an_encoder_writes_by_name_with_the_right_extension() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("f.png");
        write_atomic_by_name(&path, |tmp: &Path| -> Result<(), WriteError> {
            assert_eq!(tmp.extension().unwrap(), "png");
            std::fs::write(tmp, b"png bytes").map_err(|source| WriteError {
                path: tmp.to_owned(),
                source,
            })
        })
        .unwrap();
        assert_eq!(std::fs::read(&path).unwrap(), b"png bytes");
        let failed = write_atomic_by_name(&dir.path().join("g.png"), |tmp: &Path| {
            std::fs::write(tmp, b"half").unwrap();
            Err(WriteError {
                path: tmp.to_owned(),
                source: std::io::Error::other("encoder failed"),
            })
        });
        assert!(failed.is_err());
        assert_eq!(leftovers(dir.path()), vec!["f.png".to_string()]);
    }
}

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
    tempfile::Builder::new()
        .prefix(&format!(".{name}."))
        .suffix(&suffix)
        .tempfile_in(folder_of(path))
        .map_err(|source| WriteError {
            path: path.to_owned(),
            source,
        })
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

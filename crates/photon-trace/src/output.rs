//! Writing outputs atomically (a temporary file in the same directory, renamed into place on
//! success, so a reader never sees half a file) and recognising a closed pipe.

use std::fs::File;
use std::io::{self, BufWriter};
use std::path::Path;

/// Writes `path` through `write`, atomically. On error nothing is left at `path` (an existing
/// file stays as it was) and the temporary file is removed.
pub fn write_atomically<T, E>(
    path: &Path,
    write: impl FnOnce(BufWriter<File>) -> Result<(T, BufWriter<File>), E>,
) -> Result<T, E>
where
    E: From<io::Error>,
{
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let tmp = tempfile::Builder::new()
        .prefix(&format!(".{name}."))
        .suffix(".tmp")
        .tempfile_in(dir)?;
    let (file, tmp_path) = tmp.into_parts();
    let (value, buffered) = write(BufWriter::new(file))?;
    let file = buffered.into_inner().map_err(|e| e.into_error())?;
    file.sync_all()?;
    tmp_path.persist(path).map_err(|e| e.error)?;
    Ok(value)
}

/// Whether an error chain holds an `io::Error` of kind BrokenPipe (the reader went away).
pub fn is_broken_pipe(err: &(dyn std::error::Error + 'static)) -> bool {
    let mut e: Option<&(dyn std::error::Error + 'static)> = Some(err);
    while let Some(cur) = e {
        let io = match cur.downcast_ref::<photon_map::MapError>() {
            // The map library keeps its io::Error as a field, not as the error's source.
            Some(photon_map::MapError::Io { error, .. }) => Some(error),
            _ => cur.downcast_ref::<io::Error>(),
        };
        if io.is_some_and(|io| io.kind() == io::ErrorKind::BrokenPipe) {
            return true;
        }
        e = cur.source();
    }
    false
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Write;

    #[test]
    fn success_renames_and_failure_leaves_nothing() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("out.pm");
        write_atomically(&path, |mut w| -> io::Result<((), _)> {
            w.write_all(b"hello")?;
            Ok(((), w))
        })
        .unwrap();
        assert_eq!(std::fs::read(&path).unwrap(), b"hello");
        let failed = write_atomically(&path, |mut w| -> io::Result<((), _)> {
            w.write_all(b"partial")?;
            Err(io::Error::other("boom"))
        });
        assert!(failed.is_err());
        assert_eq!(std::fs::read(&path).unwrap(), b"hello");
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
    }

    #[test]
    fn broken_pipe_is_found_through_wrappers() {
        #[derive(Debug)]
        struct Wrap(io::Error);
        impl std::fmt::Display for Wrap {
            fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                write!(f, "wrapped")
            }
        }
        impl std::error::Error for Wrap {
            fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
                Some(&self.0)
            }
        }
        let e = Wrap(io::Error::from(io::ErrorKind::BrokenPipe));
        assert!(is_broken_pipe(&e));
        let e = Wrap(io::Error::from(io::ErrorKind::NotFound));
        assert!(!is_broken_pipe(&e));
        let e = photon_map::MapError::Io {
            what: "writing photon stream".into(),
            error: io::Error::from(io::ErrorKind::BrokenPipe),
        };
        assert!(is_broken_pipe(&e));
    }
}

//! Output files that appear whole or not at all.
//!
//! A regular file (or a name that does not exist yet) is written to a temporary file in the
//! same directory, created exclusively (O_EXCL) under an unpredictable name with mode 0666
//! masked by the umask like any Unix tool's output, flushed and fsynced, then renamed over the
//! destination; on any error, on drop before [`Output::commit`], and on SIGINT, SIGTERM or
//! SIGHUP the temporary file is removed and the destination is left as it was. A symbolic link
//! is followed: the file it points to is replaced, the link stays. Character devices and FIFOs
//! (`/dev/null`, a named pipe, `/dev/stdout` on a pipe) are written straight into, never
//! replaced, and so are the descriptors behind `/dev/stdout`, `/dev/fd/N` and `/proc/self/fd/N`
//! (opened for appending, as a shell's `>` or `>>` left them). Every write error is reported,
//! a full disk included. The destination's directory must exist.

use std::fs::{self, File, OpenOptions};
use std::hash::{BuildHasher, Hasher};
use std::io::{self, BufWriter, Write};
use std::os::unix::fs::{FileTypeExt, OpenOptionsExt};
use std::path::{Path, PathBuf};

use crate::signals;

/// An output file being written (see the module's documentation).
pub struct Output {
    name: PathBuf,
    writer: Option<BufWriter<File>>,
    /// For a replaced file: the temporary file and the destination it is renamed to.
    replace: Option<(PathBuf, PathBuf)>,
}

fn error(path: &Path, kind: io::ErrorKind, message: impl std::fmt::Display) -> io::Error {
    io::Error::new(kind, format!("{}: {message}", path.display()))
}

fn context(path: &Path, what: &str) -> impl FnOnce(io::Error) -> io::Error {
    move |e| io::Error::new(e.kind(), format!("{}: {what}: {e}", path.display()))
}

/// Paths whose targets are descriptors the tool inherited, to be written as they are.
fn is_descriptor_path(path: &Path) -> bool {
    ["/dev/", "/proc/"]
        .iter()
        .any(|p| path.to_string_lossy().starts_with(p))
}

impl Output {
    /// Opens `path` for writing as the module describes.
    pub fn create(path: &Path) -> io::Result<Output> {
        if path.as_os_str().is_empty() {
            return Err(io::Error::new(
                io::ErrorKind::InvalidInput,
                "an output file name is empty",
            ));
        }
        let direct = |file: io::Result<File>| -> io::Result<Output> {
            let file = file.map_err(context(path, "cannot open for writing"))?;
            Ok(Output {
                name: path.to_path_buf(),
                writer: Some(BufWriter::with_capacity(1 << 20, file)),
                replace: None,
            })
        };
        let dest = match fs::symlink_metadata(path) {
            Ok(link) => {
                let is_link = link.file_type().is_symlink();
                let meta = if is_link {
                    fs::metadata(path).map_err(context(path, "a symbolic link to nothing"))?
                } else {
                    link
                };
                let kind = meta.file_type();
                if kind.is_dir() {
                    return Err(error(path, io::ErrorKind::IsADirectory, "is a directory"));
                }
                if kind.is_char_device() || kind.is_fifo() {
                    return direct(OpenOptions::new().write(true).open(path));
                }
                if !kind.is_file() {
                    return Err(error(
                        path,
                        io::ErrorKind::InvalidInput,
                        "not a regular file, character device or FIFO",
                    ));
                }
                if is_link && is_descriptor_path(path) {
                    return direct(OpenOptions::new().append(true).open(path));
                }
                if is_link {
                    fs::canonicalize(path).map_err(context(path, "resolving the link"))?
                } else {
                    path.to_path_buf()
                }
            }
            Err(e) if e.kind() == io::ErrorKind::NotFound => path.to_path_buf(),
            Err(e) => return Err(context(path, "cannot write")(e)),
        };
        let dir = match dest.parent() {
            Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
            _ => PathBuf::from("."),
        };
        if !dir.is_dir() {
            return Err(error(
                path,
                io::ErrorKind::NotFound,
                format_args!("the directory {} does not exist", dir.display()),
            ));
        }
        let stem = dest
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        let random = std::collections::hash_map::RandomState::new();
        for attempt in 0u32.. {
            let mut h = random.build_hasher();
            h.write_u32(attempt);
            h.write_u32(std::process::id());
            let temp = dir.join(format!(".{stem}.{:016x}.tmp", h.finish()));
            // Registered before it exists, so no signal can come between its creation and its
            // registration and leave it behind.
            signals::remove_on_signal(&temp);
            match OpenOptions::new()
                .write(true)
                .create_new(true)
                .mode(0o666)
                .open(&temp)
            {
                Ok(file) => {
                    return Ok(Output {
                        name: path.to_path_buf(),
                        writer: Some(BufWriter::with_capacity(1 << 20, file)),
                        replace: Some((temp, dest)),
                    });
                }
                Err(e) => {
                    signals::forget(&temp);
                    if e.kind() == io::ErrorKind::AlreadyExists && attempt < 100 {
                        continue;
                    }
                    return Err(context(path, "cannot create a temporary file beside it")(e));
                }
            }
        }
        unreachable!("the loop returns")
    }

    /// The name the output was created with.
    pub fn path(&self) -> &Path {
        &self.name
    }

    /// Finishes the file: flushed and, when it replaces a file, fsynced and renamed into place.
    pub fn commit(mut self) -> io::Result<()> {
        let name = self.name.clone();
        let writer = self.writer.take().expect("an output is committed once");
        let file = writer
            .into_inner()
            .map_err(|e| context(&name, "writing")(e.into_error()))?;
        if let Some((temp, dest)) = self.replace.take() {
            let done = file
                .sync_all()
                .map_err(context(&name, "writing"))
                .and_then(|()| {
                    fs::rename(&temp, &dest).map_err(context(&name, "renaming into place"))
                });
            if done.is_err() {
                let _ = fs::remove_file(&temp);
            }
            signals::forget(&temp);
            done?;
            // The rename itself made durable (best effort: not every file system allows it).
            if let Some(dir) = dest.parent().filter(|d| !d.as_os_str().is_empty())
                && let Ok(d) = File::open(dir)
            {
                let _ = d.sync_all();
            }
        }
        Ok(())
    }
}

/// Every write error names the file (`out.pm: writing: No space left on device`).
impl Write for Output {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        let w = self.writer.as_mut().expect("not committed");
        w.write(buf).map_err(context(&self.name, "writing"))
    }
    fn write_all(&mut self, buf: &[u8]) -> io::Result<()> {
        let w = self.writer.as_mut().expect("not committed");
        w.write_all(buf).map_err(context(&self.name, "writing"))
    }
    fn flush(&mut self) -> io::Result<()> {
        let w = self.writer.as_mut().expect("not committed");
        w.flush().map_err(context(&self.name, "writing"))
    }
}

impl Drop for Output {
    fn drop(&mut self) {
        if let Some((temp, _)) = self.replace.take() {
            drop(self.writer.take());
            let _ = fs::remove_file(&temp);
            signals::forget(&temp);
        }
    }
}

/// Writes `path` through `write` as an [`Output`]: all of it, or nothing.
pub fn write_atomically<T, E: From<io::Error>>(
    path: &Path,
    write: impl FnOnce(&mut Output) -> Result<T, E>,
) -> Result<T, E> {
    let mut out = Output::create(path)?;
    let value = write(&mut out)?;
    out.commit()?;
    Ok(value)
}

/// An error when two of the named outputs are the same file (`-o x.exr --png x.exr`): the
/// second would silently replace the first. `outputs` pairs each path with the option that
/// names it. Special files (`/dev/null`) may repeat.
pub fn check_distinct(outputs: &[(&str, &Path)]) -> io::Result<()> {
    let key = |p: &Path| -> PathBuf {
        if fs::metadata(p).is_ok_and(|m| !m.is_file()) {
            return PathBuf::new();
        }
        let dir = match p.parent() {
            Some(d) if !d.as_os_str().is_empty() => d,
            _ => Path::new("."),
        };
        let dir = fs::canonicalize(dir).unwrap_or_else(|_| dir.to_path_buf());
        match fs::canonicalize(p) {
            Ok(full) => full,
            Err(_) => dir.join(p.file_name().unwrap_or_default()),
        }
    };
    for (i, (a, pa)) in outputs.iter().enumerate() {
        let ka = key(pa);
        if ka.as_os_str().is_empty() {
            continue;
        }
        for (b, pb) in &outputs[..i] {
            if key(pb) == ka {
                return Err(io::Error::new(
                    io::ErrorKind::InvalidInput,
                    format!(
                        "{b} and {a} name the same file {}: one would overwrite the other",
                        pa.display()
                    ),
                ));
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::os::unix::fs::PermissionsExt;
    use std::process::Command;

    fn entries(dir: &Path) -> Vec<String> {
        let mut v: Vec<String> = fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    }

    #[test]
    fn success_renames_and_failure_or_drop_leaves_the_old_file() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("out.pm");
        write_atomically(&path, |w| w.write_all(b"hello")).unwrap();
        assert_eq!(fs::read(&path).unwrap(), b"hello");
        let failed = write_atomically(&path, |w| -> io::Result<()> {
            w.write_all(b"partial")?;
            Err(io::Error::other("boom"))
        });
        assert!(failed.is_err());
        {
            let mut out = Output::create(&path).unwrap();
            out.write_all(b"dropped").unwrap();
        }
        assert_eq!(fs::read(&path).unwrap(), b"hello");
        assert_eq!(entries(dir.path()), ["out.pm"]);
    }

    #[test]
    fn a_symbolic_link_stays_and_its_target_is_replaced() {
        let dir = tempfile::tempdir().unwrap();
        let target = dir.path().join("real.pm");
        fs::write(&target, b"old").unwrap();
        let link = dir.path().join("link.pm");
        std::os::unix::fs::symlink(&target, &link).unwrap();
        write_atomically(&link, |w| w.write_all(b"new")).unwrap();
        assert!(
            fs::symlink_metadata(&link)
                .unwrap()
                .file_type()
                .is_symlink()
        );
        assert_eq!(fs::read(&target).unwrap(), b"new");
        assert_eq!(entries(dir.path()), ["link.pm", "real.pm"]);
    }

    #[test]
    fn a_fifo_is_written_into_not_replaced() {
        let dir = tempfile::tempdir().unwrap();
        let fifo = dir.path().join("pipe");
        assert!(
            Command::new("mkfifo")
                .arg(&fifo)
                .status()
                .unwrap()
                .success()
        );
        let reader = {
            let fifo = fifo.clone();
            std::thread::spawn(move || fs::read(&fifo).unwrap())
        };
        write_atomically(&fifo, |w| w.write_all(b"through the pipe")).unwrap();
        assert_eq!(reader.join().unwrap(), b"through the pipe");
        assert!(fs::metadata(&fifo).unwrap().file_type().is_fifo());
        assert_eq!(entries(dir.path()), ["pipe"]);
    }

    #[test]
    fn a_full_device_reports_the_error_and_stays_a_device() {
        // A node of /dev/full's kind (char 1:7) made for the test, so a mistake cannot damage
        // the system's; making one needs root, which CI has.
        let dir = tempfile::tempdir().unwrap();
        let full = dir.path().join("full");
        let made = Command::new("mknod")
            .arg(&full)
            .args(["c", "1", "7"])
            .status()
            .is_ok_and(|s| s.success());
        if !made {
            assert!(
                std::env::var_os("CI").is_none(),
                "mknod failed under CI (root expected)"
            );
            eprintln!("skipped: mknod needs root");
            return;
        }
        let e = write_atomically(&full, |w| w.write_all(&vec![7u8; 3 << 20])).unwrap_err();
        assert!(
            e.to_string()
                .contains("full: writing: No space left on device"),
            "{e}"
        );
        assert!(fs::metadata(&full).unwrap().file_type().is_char_device());
        assert_eq!(entries(dir.path()), ["full"]);
    }

    #[test]
    fn missing_directories_and_directories_are_refused() {
        let dir = tempfile::tempdir().unwrap();
        let e = Output::create(&dir.path().join("no/such/out.pm"))
            .err()
            .unwrap();
        assert!(e.to_string().contains("does not exist"), "{e}");
        let e = Output::create(dir.path()).err().unwrap();
        assert!(e.to_string().contains("is a directory"), "{e}");
        assert!(Output::create(Path::new("")).is_err());
    }

    #[test]
    fn temporary_names_are_unpredictable_and_never_reused() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("x.pm");
        let a = Output::create(&path).unwrap();
        let b = Output::create(&path).unwrap();
        let names = entries(dir.path());
        assert_eq!(names.len(), 2);
        assert_ne!(names[0], names[1]);
        assert!(
            names
                .iter()
                .all(|n| n.starts_with(".x.pm.") && n.ends_with(".tmp"))
        );
        drop((a, b));
        assert!(entries(dir.path()).is_empty());
    }

    #[test]
    fn the_mode_is_the_umasks() {
        // The process umask (whatever it is) decides, as for a file made by `touch`.
        let dir = tempfile::tempdir().unwrap();
        let ours = dir.path().join("ours");
        write_atomically(&ours, |w| w.write_all(b"x")).unwrap();
        let theirs = dir.path().join("theirs");
        fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .mode(0o666)
            .open(&theirs)
            .unwrap();
        let mode = |p: &Path| fs::metadata(p).unwrap().permissions().mode() & 0o777;
        assert_eq!(mode(&ours), mode(&theirs));
    }

    #[test]
    fn colliding_outputs_are_refused() {
        let dir = tempfile::tempdir().unwrap();
        let a = dir.path().join("out.exr");
        let same = dir.path().join(".").join("out.exr");
        let other = dir.path().join("out.png");
        assert!(check_distinct(&[("-o", &a), ("--png", &other)]).is_ok());
        let e = check_distinct(&[("-o", &a), ("--png", &same)]).unwrap_err();
        assert!(e.to_string().contains("-o and --png"), "{e}");
        let null = Path::new("/dev/null");
        assert!(check_distinct(&[("-o", null), ("--png", null)]).is_ok());
    }
}

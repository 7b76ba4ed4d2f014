//! Reading a scene's files within limits, so a hostile path or file fails at once with one
//! line instead of reading until memory runs out: the scene file must be a regular file or a
//! pipe (`photon-trace /dev/stdin < scene.glb`, a FIFO, `<(...)`), never a device, socket or
//! directory, and at most [`MAX_FILE_BYTES`]; a GLB is read exactly to the length its header
//! gives. Its external buffers and images must be regular files within the same limit.

use std::fs;
use std::io::Read;
use std::os::unix::fs::FileTypeExt;
use std::path::{Path, PathBuf};

use crate::SceneError;

/// The largest scene file (`.gltf` or `.glb`), external buffer or image file read: far above
/// any scene this renderer can hold (a triangle costs about 600 bytes while the scene is
/// built), and a bound on what a wrong path can make it read.
pub const MAX_FILE_BYTES: u64 = 1 << 30;

/// The bytes of a scene file, read once (a pipe cannot be read twice), with its path (external
/// buffers and images are found beside it).
pub struct SceneSource {
    pub path: PathBuf,
    pub bytes: Vec<u8>,
}

const GLB_MAGIC: &[u8; 4] = b"glTF";

/// What a file is, for messages about files that are not regular.
fn kind_of(t: fs::FileType) -> &'static str {
    if t.is_dir() {
        "a directory"
    } else if t.is_char_device() {
        "a character device"
    } else if t.is_block_device() {
        "a block device"
    } else if t.is_socket() {
        "a socket"
    } else if t.is_fifo() {
        "a pipe"
    } else {
        "not a regular file"
    }
}

fn mib(bytes: u64) -> String {
    format!("{} MiB", bytes >> 20)
}

/// Reads from `r` until `buf` is full or the input ends; the bytes read.
fn fill(r: &mut impl Read, buf: &mut [u8]) -> std::io::Result<usize> {
    let mut n = 0;
    while n < buf.len() {
        match r.read(&mut buf[n..]) {
            Ok(0) => break,
            Ok(k) => n += k,
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
            Err(e) => return Err(e),
        }
    }
    Ok(n)
}

impl SceneSource {
    /// Reads the scene file at `path` (see the module's documentation).
    pub fn read(path: &Path) -> Result<SceneSource, SceneError> {
        let err = |m: String| SceneError::new(path, m);
        let meta = fs::metadata(path).map_err(|e| err(format!("cannot read: {e}")))?;
        let kind = meta.file_type();
        let pipe = kind.is_fifo();
        if !(kind.is_file() || pipe) {
            return Err(err(format!(
                "is {}, not a scene file (a regular file or a pipe)",
                kind_of(kind)
            )));
        }
        if kind.is_file() && meta.len() > MAX_FILE_BYTES {
            return Err(err(format!(
                "is {} bytes, more than the limit of {} for a scene file",
                meta.len(),
                mib(MAX_FILE_BYTES)
            )));
        }
        let mut file = fs::File::open(path).map_err(|e| err(format!("cannot read: {e}")))?;
        let read_err = |e: std::io::Error| err(format!("cannot read: {e}"));
        // The first 12 bytes say which format: a GLB header (magic, version, length) or JSON.
        let mut head = [0u8; 12];
        let n = fill(&mut file, &mut head).map_err(read_err)?;
        let mut bytes = head[..n].to_vec();
        if n >= 4 && &head[..4] == GLB_MAGIC {
            if n < 12 {
                return Err(err(format!(
                    "truncated: a GLB header of {n} bytes (12 needed)"
                )));
            }
            let length = u32::from_le_bytes([head[8], head[9], head[10], head[11]]) as u64;
            if length > MAX_FILE_BYTES {
                return Err(err(format!(
                    "its GLB header says {length} bytes, more than the limit of {} for a scene file",
                    mib(MAX_FILE_BYTES)
                )));
            }
            if length < 12 {
                return Err(err(format!(
                    "its GLB header says {length} bytes, less than the header itself"
                )));
            }
            (&mut file)
                .take(length - 12)
                .read_to_end(&mut bytes)
                .map_err(read_err)?;
            if (bytes.len() as u64) < length {
                return Err(err(format!(
                    "truncated: its GLB header says {length} bytes, the file has {}",
                    bytes.len()
                )));
            }
            let mut more = [0u8; 1];
            if fill(&mut file, &mut more).map_err(read_err)? > 0 {
                let total = if pipe {
                    "more".to_string()
                } else {
                    meta.len().to_string()
                };
                return Err(err(format!(
                    "its GLB header says {length} bytes, fewer than its chunks: the file has \
                     {total} (a corrupt or hand-edited GLB)"
                )));
            }
        } else {
            // JSON: after an optional byte-order mark and white space, an object.
            let text = head[..n]
                .strip_prefix(b"\xef\xbb\xbf")
                .unwrap_or(&head[..n]);
            if let Some(&c) = text.iter().find(|c| !c.is_ascii_whitespace())
                && c != b'{'
            {
                return Err(err(
                    "not a glTF file (neither a GLB header nor a JSON object)".into(),
                ));
            }
            (&mut file)
                .take(MAX_FILE_BYTES + 1 - n as u64)
                .read_to_end(&mut bytes)
                .map_err(read_err)?;
            if bytes.len() as u64 > MAX_FILE_BYTES {
                return Err(err(format!(
                    "more than the limit of {} for a scene file",
                    mib(MAX_FILE_BYTES)
                )));
            }
        }
        Ok(SceneSource {
            path: path.to_path_buf(),
            bytes,
        })
    }
}

/// Checks a buffer's or image's `uri` before the glTF reader opens it: a `data:` URI is read
/// from the JSON; a file (relative to `base`, percent-encoded, or `file:`) must be a regular
/// file within [`MAX_FILE_BYTES`]. `what` names it in the message.
pub(crate) fn check_external(base: &Path, uri: &str, what: &str) -> Result<(), String> {
    if uri.starts_with("data:") {
        return Ok(());
    }
    let path = if let Some(p) = uri.strip_prefix("file://").or(uri.strip_prefix("file:")) {
        PathBuf::from(p)
    } else if uri.contains(':') {
        return Err(format!("{what}: unsupported URI scheme in {uri:?}"));
    } else {
        base.join(String::from_utf8(percent_decode(uri)).map_err(|_| {
            format!("{what}: {uri:?} is not a valid percent-encoded UTF-8 file name")
        })?)
    };
    let meta =
        fs::metadata(&path).map_err(|e| format!("{what}: cannot read {}: {e}", path.display()))?;
    if !meta.is_file() {
        return Err(format!(
            "{what}: {} is {}, not a regular file",
            path.display(),
            kind_of(meta.file_type())
        ));
    }
    if meta.len() > MAX_FILE_BYTES {
        return Err(format!(
            "{what}: {} is {} bytes, more than the limit of {}",
            path.display(),
            meta.len(),
            mib(MAX_FILE_BYTES)
        ));
    }
    Ok(())
}

/// RFC 3986 percent-decoding (glTF URIs name files with spaces as `%20`), as the glTF reader
/// does it; a `%` not followed by two hex digits is kept as it is.
pub(crate) fn percent_decode(s: &str) -> Vec<u8> {
    let b = s.as_bytes();
    let mut out = Vec::with_capacity(b.len());
    let mut i = 0;
    while i < b.len() {
        if b[i] == b'%'
            && i + 2 < b.len()
            && let Some(v) = std::str::from_utf8(&b[i + 1..i + 3])
                .ok()
                .and_then(|h| u8::from_str_radix(h, 16).ok())
        {
            out.push(v);
            i += 3;
            continue;
        }
        out.push(b[i]);
        i += 1;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Write;

    #[test]
    fn devices_directories_and_oversized_files_are_refused_without_reading() {
        let e = SceneSource::read(Path::new("/dev/zero")).err().unwrap();
        assert!(e.to_string().contains("is a character device"), "{e}");
        let dir = tempfile::tempdir().unwrap();
        let e = SceneSource::read(dir.path()).err().unwrap();
        assert!(e.to_string().contains("is a directory"), "{e}");
        // Sparse: no disk space used.
        let big = dir.path().join("big.gltf");
        fs::File::create(&big)
            .unwrap()
            .set_len(MAX_FILE_BYTES + 1)
            .unwrap();
        let e = SceneSource::read(&big).err().unwrap();
        assert!(
            e.to_string().contains("more than the limit of 1024 MiB"),
            "{e}"
        );
    }

    #[test]
    fn the_first_bytes_decide_and_a_glb_is_read_to_its_length() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("s.glb");
        let glb = |length: u32, total: usize| {
            let mut b = b"glTF".to_vec();
            b.extend(2u32.to_le_bytes());
            b.extend(length.to_le_bytes());
            b.resize(total, 0);
            b
        };
        fs::write(&p, glb(40, 40)).unwrap();
        assert_eq!(SceneSource::read(&p).unwrap().bytes.len(), 40);
        fs::write(&p, glb(20, 40)).unwrap();
        let e = SceneSource::read(&p).err().unwrap();
        assert!(e.to_string().contains("fewer than its chunks"), "{e}");
        fs::write(&p, glb(60, 40)).unwrap();
        let e = SceneSource::read(&p).err().unwrap();
        assert!(e.to_string().contains("truncated"), "{e}");
        fs::write(&p, glb(u32::MAX, 40)).unwrap();
        let e = SceneSource::read(&p).err().unwrap();
        assert!(e.to_string().contains("more than the limit"), "{e}");
        fs::File::create(&p)
            .unwrap()
            .write_all(&[0u8; 100])
            .unwrap();
        let e = SceneSource::read(&p).err().unwrap();
        assert!(e.to_string().contains("not a glTF file"), "{e}");
        fs::write(&p, b"\xef\xbb\xbf \n{\"asset\":{}}").unwrap();
        assert!(SceneSource::read(&p).is_ok());
    }

    #[test]
    fn external_files_must_be_regular_and_names_valid() {
        let dir = tempfile::tempdir().unwrap();
        fs::write(dir.path().join("a b.bin"), [0u8; 4]).unwrap();
        assert!(check_external(dir.path(), "a%20b.bin", "buffer 0").is_ok());
        assert!(
            check_external(dir.path(), "data:application/octet-stream;base64,AAAA", "b").is_ok()
        );
        let e = check_external(dir.path(), "%ff.bin", "buffer 0").unwrap_err();
        assert!(e.contains("not a valid percent-encoded"), "{e}");
        let e = check_external(dir.path(), "file:///dev/zero", "buffer 1").unwrap_err();
        assert!(e.contains("a character device"), "{e}");
        let e = check_external(dir.path(), "http://x/y.bin", "buffer 2").unwrap_err();
        assert!(e.contains("unsupported URI scheme"), "{e}");
        let e = check_external(dir.path(), "missing.bin", "buffer 3").unwrap_err();
        assert!(
            e.contains("cannot read") && e.contains("missing.bin"),
            "{e}"
        );
    }
}

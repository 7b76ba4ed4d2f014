//! Outputs are written under a temporary name beside their destination and renamed into
//! place, so a reader never sees half a file.

use std::io::Write;
use std::path::{Path, PathBuf};

use crate::CompareError;

/// Writes `path` atomically from `bytes`.
pub fn write_atomically(path: &Path, bytes: &[u8]) -> Result<(), CompareError> {
    let fail = |e: std::io::Error| CompareError::Write {
        path: path.to_path_buf(),
        message: e.to_string(),
    };
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let mut tmp = tempfile::Builder::new()
        .prefix(".caustic-compare-")
        .suffix(".tmp")
        .tempfile_in(&dir)
        .map_err(fail)?;
    tmp.write_all(bytes).map_err(fail)?;
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        tmp.as_file()
            .set_permissions(std::fs::Permissions::from_mode(0o644))
            .map_err(fail)?;
    }
    tmp.persist(path).map_err(|e| fail(e.error))?;
    Ok(())
}

//! Outputs are written through the tools' one atomic writer (`tool_support::Output`: a
//! temporary name beside the destination renamed into place, the umask's mode, special files
//! written into), so a reader never sees half a file.

use std::io::Write;
use std::path::Path;

use crate::CompareError;

/// Writes `path` atomically from `bytes`.
pub fn write_atomically(path: &Path, bytes: &[u8]) -> Result<(), CompareError> {
    tool_support::write_atomically(path, |w| w.write_all(bytes)).map_err(|e| CompareError::Write {
        path: path.to_path_buf(),
        message: e.to_string(),
    })
}

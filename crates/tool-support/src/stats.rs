//! The statistics JSON every tool writes with `--stats FILE`.

use std::io::{self, Write};
use std::path::Path;

use crate::output::write_atomically;

/// Writes `value` as pretty JSON and a newline to `path`, atomically.
pub fn write_json(path: &Path, value: &impl serde::Serialize) -> io::Result<()> {
    write_atomically(path, |w| {
        serde_json::to_writer_pretty(&mut *w, value).map_err(io::Error::other)?;
        w.write_all(b"\n")
    })
}

#[cfg(test)]
mod tests {
    #[test]
    fn json_with_a_newline() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("s.json");
        super::write_json(&p, &serde_json::json!({"seconds": 1.5})).unwrap();
        let text = std::fs::read_to_string(&p).unwrap();
        assert!(text.ends_with("}\n"));
        let v: serde_json::Value = serde_json::from_str(&text).unwrap();
        assert_eq!(v["seconds"], 1.5);
    }
}

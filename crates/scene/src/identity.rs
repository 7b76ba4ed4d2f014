//! The scene's identity: a hash of the scene file's bytes (and, for `.gltf`, of the external
//! buffers and images it names), stored in every photon file so a map used with another
//! scene (or an edited one) is caught.

use std::io::{self, Read};
use std::path::Path;

use crate::source::percent_decode;

/// FNV-1a, 64 bit: tiny, stable across Rust versions and platforms (unlike `DefaultHasher`).
struct Fnv(u64);

impl Fnv {
    fn new() -> Fnv {
        Fnv(0xcbf2_9ce4_8422_2325)
    }
    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 ^= b as u64;
            self.0 = self.0.wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
}

fn hash_file(h: &mut Fnv, path: &Path) -> io::Result<()> {
    let mut f = std::fs::File::open(path)
        .map_err(|e| io::Error::new(e.kind(), format!("{}: {e}", path.display())))?;
    let len = f.metadata()?.len();
    h.write(&len.to_le_bytes());
    let mut buf = vec![0u8; 1 << 16];
    loop {
        let k = f.read(&mut buf)?;
        if k == 0 {
            return Ok(());
        }
        h.write(&buf[..k]);
    }
}

/// The identity of a scene file's contents (FNV-1a 64 over the length and bytes of the file,
/// then of each external `buffers[].uri` and `images[].uri` of a `.gltf`, in order;
/// `data:` URIs are part of the JSON already). The path itself does not count, so a moved
/// scene keeps its identity.
pub fn scene_hash(path: &Path) -> io::Result<u64> {
    let bytes = std::fs::read(path)
        .map_err(|e| io::Error::new(e.kind(), format!("{}: {e}", path.display())))?;
    scene_hash_of(path, &bytes)
}

/// [`scene_hash`] of a scene file already read (`bytes`, its contents; a pipe cannot be read
/// twice); `path` gives the format (by its extension) and where external files lie.
pub fn scene_hash_of(path: &Path, bytes: &[u8]) -> io::Result<u64> {
    let mut h = Fnv::new();
    h.write(&(bytes.len() as u64).to_le_bytes());
    h.write(bytes);
    let is_gltf = path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("gltf"));
    if is_gltf {
        // Only the URIs are kept: the rest of the JSON (a million nodes, say) is skipped
        // without being built.
        #[derive(serde::Deserialize)]
        struct Uris {
            #[serde(default)]
            buffers: Vec<Item>,
            #[serde(default)]
            images: Vec<Item>,
        }
        #[derive(serde::Deserialize)]
        struct Item {
            uri: Option<String>,
        }
        let json: Uris = serde_json::from_slice(bytes).map_err(|e| {
            io::Error::new(
                io::ErrorKind::InvalidData,
                format!("{}: not glTF JSON: {e}", path.display()),
            )
        })?;
        let dir = path.parent().unwrap_or(Path::new("."));
        for item in json.buffers.iter().chain(&json.images) {
            let Some(uri) = &item.uri else {
                continue;
            };
            if uri.starts_with("data:") {
                continue;
            }
            let decoded = String::from_utf8_lossy(&percent_decode(uri)).into_owned();
            hash_file(&mut h, &dir.join(decoded))?;
        }
    }
    Ok(h.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gltf_hash_covers_its_buffers() {
        let dir = tempfile::tempdir().unwrap();
        let gltf = dir.path().join("s.gltf");
        std::fs::write(
            &gltf,
            r#"{"buffers":[{"uri":"my%20data.bin","byteLength":3}]}"#,
        )
        .unwrap();
        std::fs::write(dir.path().join("my data.bin"), [1u8, 2, 3]).unwrap();
        let a = scene_hash(&gltf).unwrap();
        assert_eq!(a, scene_hash(&gltf).unwrap());
        std::fs::write(dir.path().join("my data.bin"), [1u8, 2, 4]).unwrap();
        let b = scene_hash(&gltf).unwrap();
        assert_ne!(a, b);
        let bytes = std::fs::read(&gltf).unwrap();
        assert_eq!(scene_hash_of(&gltf, &bytes).unwrap(), b);
        std::fs::remove_file(dir.path().join("my data.bin")).unwrap();
        assert!(scene_hash(&gltf).is_err());
    }

    #[test]
    fn a_known_file_keeps_its_identity() {
        // The value maps written before the hash read the bytes once (FNV-1a of the length
        // and the bytes): maps already traced still match their scenes.
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("a.glb");
        std::fs::write(&p, b"glTF").unwrap();
        let mut h = Fnv::new();
        h.write(&4u64.to_le_bytes());
        h.write(b"glTF");
        assert_eq!(scene_hash(&p).unwrap(), h.0);
    }

    #[test]
    fn plain_file_hash_depends_on_bytes_only() {
        let dir = tempfile::tempdir().unwrap();
        let (p, q) = (dir.path().join("a.glb"), dir.path().join("b.glb"));
        std::fs::write(&p, b"abc").unwrap();
        std::fs::write(&q, b"abc").unwrap();
        assert_eq!(scene_hash(&p).unwrap(), scene_hash(&q).unwrap());
        std::fs::write(&q, b"abd").unwrap();
        assert_ne!(scene_hash(&p).unwrap(), scene_hash(&q).unwrap());
        assert_eq!(percent_decode("a%2"), b"a%2");
        assert_eq!(percent_decode("a%41b"), b"aAb");
        assert_eq!(percent_decode("%\u{e9}x"), "%\u{e9}x".as_bytes());
    }
}

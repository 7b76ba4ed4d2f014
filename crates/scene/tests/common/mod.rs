//! Builds small glTF files in the shape Blender's exporter writes, for the loader tests.
#![allow(dead_code)]

use std::path::{Path, PathBuf};

use serde_json::{Value, json};

/// Little-endian bytes of f32s.
pub fn f32_bytes(xs: &[f32]) -> Vec<u8> {
    xs.iter().flat_map(|x| x.to_le_bytes()).collect()
}

/// A glTF document and its buffer, assembled view by view.
pub struct Doc {
    pub json: Value,
    pub bin: Vec<u8>,
}

impl Doc {
    pub fn new() -> Doc {
        Doc {
            json: json!({
                "asset": {"version": "2.0", "generator": "Khronos glTF Blender I/O v4.2.83"},
                "scene": 0,
                "scenes": [{"name": "Scene", "nodes": []}],
                "nodes": [], "meshes": [], "materials": [], "accessors": [], "bufferViews": [],
            }),
            bin: Vec::new(),
        }
    }

    /// Adds an accessor over `bytes` and returns its index.
    pub fn accessor(&mut self, bytes: &[u8], component: u32, kind: &str, count: usize) -> usize {
        while !self.bin.len().is_multiple_of(4) {
            self.bin.push(0);
        }
        let views = self.json["bufferViews"].as_array_mut().unwrap();
        views.push(json!({"buffer": 0, "byteOffset": self.bin.len(), "byteLength": bytes.len()}));
        let view = views.len() - 1;
        self.bin.extend_from_slice(bytes);
        let acc = self.json["accessors"].as_array_mut().unwrap();
        acc.push(
            json!({"bufferView": view, "componentType": component, "count": count, "type": kind}),
        );
        acc.len() - 1
    }

    /// A float VEC3 accessor with its min and max, as the specification asks for positions.
    pub fn vec3s(&mut self, xs: &[[f32; 3]]) -> usize {
        let flat: Vec<f32> = xs.iter().flatten().copied().collect();
        let a = self.accessor(&f32_bytes(&flat), 5126, "VEC3", xs.len());
        let lo = (0..3)
            .map(|k| xs.iter().map(|x| x[k]).fold(f32::INFINITY, f32::min))
            .collect::<Vec<_>>();
        let hi = (0..3)
            .map(|k| xs.iter().map(|x| x[k]).fold(f32::NEG_INFINITY, f32::max))
            .collect::<Vec<_>>();
        self.json["accessors"][a]["min"] = json!(lo);
        self.json["accessors"][a]["max"] = json!(hi);
        a
    }

    pub fn indices_u16(&mut self, xs: &[u16]) -> usize {
        let b: Vec<u8> = xs.iter().flat_map(|x| x.to_le_bytes()).collect();
        self.accessor(&b, 5123, "SCALAR", xs.len())
    }

    pub fn push(&mut self, key: &str, v: Value) -> usize {
        if self.json.get(key).is_none() {
            self.json[key] = json!([]);
        }
        let a = self.json[key].as_array_mut().unwrap();
        a.push(v);
        a.len() - 1
    }

    /// Adds a node to the scene's roots.
    pub fn root(&mut self, node: Value) -> usize {
        let i = self.push("nodes", node);
        self.json["scenes"][0]["nodes"]
            .as_array_mut()
            .unwrap()
            .push(json!(i));
        i
    }

    /// Writes `<dir>/<name>.gltf` + `<name>.bin`.
    pub fn write_gltf(&self, dir: &Path, name: &str) -> PathBuf {
        let mut j = self.json.clone();
        j["buffers"] = json!([{"uri": format!("{name}.bin"), "byteLength": self.bin.len()}]);
        std::fs::write(dir.join(format!("{name}.bin")), &self.bin).unwrap();
        let p = dir.join(format!("{name}.gltf"));
        std::fs::write(&p, serde_json::to_string_pretty(&j).unwrap()).unwrap();
        p
    }

    /// Writes `<dir>/<name>.glb`: the JSON chunk then the BIN chunk.
    pub fn write_glb(&self, dir: &Path, name: &str) -> PathBuf {
        let mut j = self.json.clone();
        let mut bin = self.bin.clone();
        while !bin.len().is_multiple_of(4) {
            bin.push(0);
        }
        j["buffers"] = json!([{"byteLength": self.bin.len()}]);
        let mut text = serde_json::to_vec(&j).unwrap();
        while !text.len().is_multiple_of(4) {
            text.push(b' ');
        }
        let total = 12 + 8 + text.len() + 8 + bin.len();
        let mut out = Vec::new();
        out.extend_from_slice(b"glTF");
        out.extend_from_slice(&2u32.to_le_bytes());
        out.extend_from_slice(&(total as u32).to_le_bytes());
        out.extend_from_slice(&(text.len() as u32).to_le_bytes());
        out.extend_from_slice(&0x4E4F534Au32.to_le_bytes());
        out.extend_from_slice(&text);
        out.extend_from_slice(&(bin.len() as u32).to_le_bytes());
        out.extend_from_slice(&0x004E4942u32.to_le_bytes());
        out.extend_from_slice(&bin);
        let p = dir.join(format!("{name}.glb"));
        std::fs::write(&p, out).unwrap();
        p
    }
}

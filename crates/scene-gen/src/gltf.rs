//! Writes a [`SceneSpec`] as `<name>.gltf` + `<name>.bin`, atomically (temporary names in the
//! same directory, then renames).

use std::io::Write;
use std::path::{Path, PathBuf};

use glam::{Mat3, Quat, Vec3};
use serde_json::{Map, Value, json};

use crate::json::{num, nums};
use crate::{CameraSpec, MaterialSpec, SceneSpec};

/// Candela per W/sr (docs/scenes.md: radiant intensity = intensity x colour / 683).
pub const LUMENS_PER_WATT: f32 = 683.0;

const ARRAY_BUFFER: u32 = 34962;
const ELEMENT_ARRAY_BUFFER: u32 = 34963;
const FLOAT: u32 = 5126;
const UNSIGNED_SHORT: u32 = 5123;
const UNSIGNED_INT: u32 = 5125;

/// What [`write`] produced.
pub struct Written {
    pub gltf: PathBuf,
    pub bin: PathBuf,
    pub triangles: usize,
}

/// The camera's rotation (world from camera) looking from `eye` at `target`, +Y up: the camera
/// looks along its -Z.
pub fn look_at_rotation(eye: Vec3, target: Vec3) -> Quat {
    let z = (eye - target).normalize();
    let x = Vec3::Y.cross(z).normalize();
    let y = z.cross(x);
    Quat::from_mat3(&Mat3::from_cols(x, y, z)).normalize()
}

fn material_json(m: &MaterialSpec, double_sided: bool) -> Value {
    let grey = |c: f32| nums(&[c, c, c, 1.0]);
    let mut v = match m {
        MaterialSpec::Lambert { name, color } => json!({
            "name": name,
            "pbrMetallicRoughness": {"baseColorFactor": grey(*color), "metallicFactor": 0},
        }),
        MaterialSpec::Schlick { name, color, sigma } => {
            let mut pbr = Map::new();
            if *color != 1.0 {
                pbr.insert("baseColorFactor".into(), grey(*color));
            }
            pbr.insert("metallicFactor".into(), json!(0));
            json!({
                "name": name,
                "pbrMetallicRoughness": pbr,
                "extras": {"schlick_sigma": num(*sigma)},
            })
        }
        // metallicFactor 1 is the default and so omitted, as Blender does.
        MaterialSpec::Mirror { name, reflectance } => {
            let mut pbr = Map::new();
            if *reflectance != 1.0 {
                pbr.insert("baseColorFactor".into(), grey(*reflectance));
            }
            pbr.insert("roughnessFactor".into(), json!(0));
            json!({"name": name, "pbrMetallicRoughness": pbr})
        }
        MaterialSpec::Black { name } => json!({
            "name": name,
            "pbrMetallicRoughness": {"baseColorFactor": grey(0.0), "metallicFactor": 0},
        }),
        MaterialSpec::Glass {
            name,
            ior,
            priority,
            volume,
        } => {
            let mut v = json!({
                "name": name,
                "pbrMetallicRoughness": {"metallicFactor": 0, "roughnessFactor": 0},
                "extensions": {
                    "KHR_materials_transmission": {"transmissionFactor": 1},
                    "KHR_materials_ior": {"ior": num(*ior)},
                },
            });
            if *priority != 0 {
                v["extras"] = json!({ "priority": priority });
            }
            if let Some(vol) = volume {
                v["extensions"]["KHR_materials_volume"] = json!({
                    "attenuationColor": nums(&vol.attenuation_color.to_array()),
                    "attenuationDistance": num(vol.attenuation_distance),
                    "thicknessFactor": num(vol.thickness),
                });
            }
            v
        }
    };
    if double_sided {
        v["doubleSided"] = json!(true);
    }
    v
}

/// The glTF document and its binary buffer.
pub fn document(spec: &SceneSpec) -> (Value, Vec<u8>) {
    let mut bin: Vec<u8> = Vec::new();
    let mut views = Vec::new();
    let mut accessors = Vec::new();
    let mut meshes = Vec::new();
    let mut nodes = Vec::new();
    let mut materials = Vec::new();
    let mut view = |bin: &mut Vec<u8>, bytes: &[u8], target: u32| {
        while !bin.len().is_multiple_of(4) {
            bin.push(0);
        }
        views.push(json!({
            "buffer": 0, "byteOffset": bin.len(), "byteLength": bytes.len(), "target": target,
        }));
        bin.extend_from_slice(bytes);
        views.len() - 1
    };
    for (k, o) in spec.objects.iter().enumerate() {
        let m = &o.mesh;
        let f32s = |vs: &[Vec3]| {
            vs.iter()
                .flat_map(|v| v.to_array())
                .flat_map(f32::to_le_bytes)
                .collect::<Vec<u8>>()
        };
        let pos_view = view(&mut bin, &f32s(&m.positions), ARRAY_BUFFER);
        let nrm_view = view(&mut bin, &f32s(&m.normals), ARRAY_BUFFER);
        let col_view =
            (!m.colors.is_empty()).then(|| view(&mut bin, &f32s(&m.colors), ARRAY_BUFFER));
        let small = m.positions.len() <= u16::MAX as usize;
        let idx_bytes: Vec<u8> = if small {
            m.indices
                .iter()
                .flat_map(|&i| (i as u16).to_le_bytes())
                .collect()
        } else {
            m.indices.iter().flat_map(|&i| i.to_le_bytes()).collect()
        };
        let idx_view = view(&mut bin, &idx_bytes, ELEMENT_ARRAY_BUFFER);
        let lo = m.positions.iter().fold(Vec3::INFINITY, |a, &p| a.min(p));
        let hi = m
            .positions
            .iter()
            .fold(Vec3::NEG_INFINITY, |a, &p| a.max(p));
        let a = accessors.len();
        accessors.push(json!({
            "bufferView": pos_view, "componentType": FLOAT, "count": m.positions.len(),
            "type": "VEC3", "min": nums(&lo.to_array()), "max": nums(&hi.to_array()),
        }));
        accessors.push(json!({
            "bufferView": nrm_view, "componentType": FLOAT, "count": m.normals.len(), "type": "VEC3",
        }));
        accessors.push(json!({
            "bufferView": idx_view,
            "componentType": if small { UNSIGNED_SHORT } else { UNSIGNED_INT },
            "count": m.indices.len(), "type": "SCALAR",
        }));
        let mut attributes = json!({"POSITION": a, "NORMAL": a + 1});
        if let Some(col_view) = col_view {
            attributes["COLOR_0"] = json!(accessors.len());
            accessors.push(json!({
                "bufferView": col_view, "componentType": FLOAT, "count": m.colors.len(),
                "type": "VEC3",
            }));
        }
        materials.push(material_json(&o.material, o.double_sided));
        meshes.push(json!({
            "name": o.name,
            "primitives": [{
                "attributes": attributes,
                "indices": a + 2, "material": k, "mode": 4,
            }],
        }));
        nodes.push(json!({"name": o.name, "mesh": k}));
    }
    for (k, c) in spec.cameras.iter().enumerate() {
        let rotation = look_at_rotation(c.eye, c.look_at);
        nodes.push(json!({
            "name": c.name, "camera": k,
            "translation": nums(&c.eye.to_array()), "rotation": nums(&rotation.to_array()),
        }));
    }
    nodes.push(json!({
        "name": "Light",
        "translation": nums(&spec.light_position.to_array()),
        "extensions": {"KHR_lights_punctual": {"light": 0}},
    }));
    let mut used = vec!["KHR_lights_punctual"];
    if spec
        .objects
        .iter()
        .any(|o| matches!(o.material, MaterialSpec::Glass { .. }))
    {
        used.extend(["KHR_materials_ior", "KHR_materials_transmission"]);
    }
    if spec.objects.iter().any(|o| {
        matches!(
            o.material,
            MaterialSpec::Glass {
                volume: Some(_),
                ..
            }
        )
    }) {
        used.push("KHR_materials_volume");
    }
    let doc = json!({
        "asset": {"version": "2.0", "generator": "caustics scene-gen"},
        "extensionsUsed": used,
        "extensionsRequired": ["KHR_lights_punctual"],
        "extensions": {"KHR_lights_punctual": {"lights": [{
            "name": "Light", "type": "point", "color": [1, 1, 1],
            "intensity": num(spec.light_w_per_sr * LUMENS_PER_WATT),
        }]}},
        "scene": 0,
        "scenes": [{"name": spec.name, "nodes": (0..nodes.len()).collect::<Vec<_>>()}],
        "nodes": nodes,
        "cameras": spec.cameras.iter().map(camera_json).collect::<Vec<_>>(),
        "materials": materials,
        "meshes": meshes,
        "accessors": accessors,
        "bufferViews": views,
        "buffers": [{"uri": format!("{}.bin", spec.name), "byteLength": bin.len()}],
    });
    (doc, bin)
}

fn camera_json(c: &CameraSpec) -> Value {
    json!({
        "name": c.name, "type": "perspective",
        "perspective": {
            "yfov": num(c.yfov_degrees.to_radians()),
            "aspectRatio": num(c.width as f32 / c.height as f32),
            "znear": num(0.01),
        },
        "extras": {"width": c.width, "height": c.height},
    })
}

fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("scene");
    let tmp = path.with_file_name(format!(".{name}.tmp{}", std::process::id()));
    let mut f = std::fs::File::create(&tmp)?;
    f.write_all(bytes)?;
    f.sync_all()?;
    drop(f);
    std::fs::rename(&tmp, path)
}

/// Writes `<dir>/<name>.bin` then `<dir>/<name>.gltf`.
pub fn write(spec: &SceneSpec, dir: &Path) -> std::io::Result<Written> {
    let (doc, bin) = document(spec);
    let bin_path = dir.join(format!("{}.bin", spec.name));
    let gltf_path = dir.join(format!("{}.gltf", spec.name));
    write_atomic(&bin_path, &bin)?;
    write_atomic(&gltf_path, crate::json::to_string(&doc).as_bytes())?;
    Ok(Written {
        gltf: gltf_path,
        bin: bin_path,
        triangles: spec.objects.iter().map(|o| o.mesh.triangle_count()).sum(),
    })
}

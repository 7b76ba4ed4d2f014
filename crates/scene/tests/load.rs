//! The loader on a small file shaped like Blender's exporter's output, its .glb twin, and bad
//! input.

mod common;

use std::f32::consts::FRAC_PI_2;

use common::Doc;
use glam::{Mat3, Quat, Vec3};
use scene::{LightKind, Material, Ray, Scene};
use serde_json::json;

/// Rotation as glTF writes it: [x, y, z, w].
fn q(r: Quat) -> serde_json::Value {
    json!(r.to_array())
}

/// The Blender-shaped scene: a floor, a mirror, a glossy panel, a glass slab with volume,
/// a slanted triangle under a non-uniform scale with COLOR_0, a spot and a point light and a
/// camera inside a parent node.
fn blender_like() -> Doc {
    let mut d = Doc::new();
    d.json["extensionsRequired"] = json!(["KHR_lights_punctual"]);
    d.json["extensionsUsed"] = json!([
        "KHR_lights_punctual",
        "KHR_materials_transmission",
        "KHR_materials_ior",
        "KHR_materials_volume",
        "KHR_materials_specular"
    ]);
    // Materials as Blender writes them: doubleSided, default factors omitted.
    d.push(
        "materials",
        json!({"name": "Floor", "doubleSided": true,
        "pbrMetallicRoughness": {"baseColorFactor": [0.8, 0.8, 0.8, 1.0], "metallicFactor": 0.0}}),
    );
    d.push(
        "materials",
        json!({"name": "Mirror", "doubleSided": true,
        "pbrMetallicRoughness": {"roughnessFactor": 0.0}}),
    );
    d.push(
        "materials",
        json!({"name": "Glossy", "doubleSided": true,
        "extensions": {"KHR_materials_specular": {"specularFactor": 0.5}},
        "pbrMetallicRoughness": {"metallicFactor": 0.0, "roughnessFactor": 0.5}}),
    );
    d.push(
        "materials",
        json!({"name": "Glass", "doubleSided": true,
        "extras": {"priority": 2},
        "pbrMetallicRoughness": {"metallicFactor": 0.0, "roughnessFactor": 0.0},
        "extensions": {
            "KHR_materials_transmission": {"transmissionFactor": 1.0},
            "KHR_materials_ior": {"ior": 1.45},
            "KHR_materials_volume": {"thicknessFactor": 0.1, "attenuationDistance": 2.0,
                                     "attenuationColor": [0.5, 1.0, 1.0]}}}),
    );
    d.push(
        "materials",
        json!({"name": "Cognac", "doubleSided": true,
        "extras": {"priority": 1},
        "pbrMetallicRoughness": {"metallicFactor": 0.0, "roughnessFactor": 0.0},
        "extensions": {"KHR_materials_transmission": {"transmissionFactor": 1.0}}}),
    );

    // Floor: indexed quad y = 0, x, z in [-4, 4].
    let p = d.vec3s(&[
        [-4.0, 0.0, -4.0],
        [-4.0, 0.0, 4.0],
        [4.0, 0.0, 4.0],
        [4.0, 0.0, -4.0],
    ]);
    let n = d.vec3s(&[[0.0, 1.0, 0.0]; 4]);
    let i = d.indices_u16(&[0, 1, 2, 0, 2, 3]);
    let m = d.push(
        "meshes",
        json!({"name": "Plane", "primitives": [
        {"attributes": {"POSITION": p, "NORMAL": n}, "indices": i, "material": 0}]}),
    );
    d.root(json!({"name": "Plane", "mesh": m}));

    // Mirror: a non-indexed unit quad in its local xy plane (normal +z), moved by TRS to
    // x = -3 facing +x: rotation +90 degrees about y takes +z to +x.
    let quad = [
        [-0.5, 0.0, 0.0],
        [0.5, 0.0, 0.0],
        [0.5, 1.0, 0.0],
        [-0.5, 0.0, 0.0],
        [0.5, 1.0, 0.0],
        [-0.5, 1.0, 0.0],
    ];
    let p = d.vec3s(&quad);
    let n = d.vec3s(&[[0.0, 0.0, 1.0]; 6]);
    let m = d.push(
        "meshes",
        json!({"name": "MirrorMesh", "primitives": [
        {"attributes": {"POSITION": p, "NORMAL": n}, "material": 1}]}),
    );
    d.root(
        json!({"name": "Mirror", "mesh": m, "translation": [-3.0, 0.0, 0.0],
        "rotation": q(Quat::from_rotation_y(FRAC_PI_2)), "scale": [2.0, 2.0, 1.0]}),
    );

    // Glossy: the same quad, no normals (face normals), at z = -3.
    let p = d.vec3s(&quad);
    let m = d.push(
        "meshes",
        json!({"name": "GlossyMesh", "primitives": [
        {"attributes": {"POSITION": p}, "material": 2}]}),
    );
    d.root(json!({"name": "Glossy", "mesh": m, "translation": [0.0, 0.0, -3.0]}));

    // Slanted triangle with normals (1,1,1)/sqrt(3) and COLOR_0, under scale (2, 1, 1) in a
    // parent translated by (0, 1, 0); and a zero-area triangle that must be dropped.
    let s = 1.0 / 3f32.sqrt();
    let p = d.vec3s(&[
        [1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.0, 0.0, 1.0],
        [0.0, 0.0, 0.0],
        [1.0, 1.0, 1.0],
        [2.0, 2.0, 2.0],
    ]);
    let n = d.vec3s(&[[s, s, s]; 6]);
    let c = d.vec3s(&[
        [1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.0, 0.0, 1.0],
        [1.0, 1.0, 1.0],
        [1.0, 1.0, 1.0],
        [1.0, 1.0, 1.0],
    ]);
    let m = d.push(
        "meshes",
        json!({"name": "Slant", "primitives": [
        {"attributes": {"POSITION": p, "NORMAL": n, "COLOR_0": c}, "material": 3}]}),
    );
    let child = d.push(
        "nodes",
        json!({"name": "SlantChild", "mesh": m, "scale": [2.0, 1.0, 1.0]}),
    );
    d.root(json!({"name": "SlantParent", "translation": [0.0, 1.0, 0.0], "children": [child]}));

    // Lights (Blender: a spot pointing down, a point light), in candela.
    d.json["extensions"] = json!({"KHR_lights_punctual": {"lights": [
        {"name": "Spot", "type": "spot", "color": [1.0, 0.5, 0.25], "intensity": 1366.0,
         "spot": {"innerConeAngle": 0.3, "outerConeAngle": 0.6}},
        {"name": "Point", "type": "point", "color": [1.0, 1.0, 1.0], "intensity": 3415.0}]}});
    d.root(json!({"name": "Spot", "translation": [0.0, 5.0, 0.0],
        "rotation": q(Quat::from_rotation_x(-FRAC_PI_2)),
        "extensions": {"KHR_lights_punctual": {"light": 0}}}));
    d.root(json!({"name": "Point", "translation": [1.0, 2.0, 3.0],
        "extensions": {"KHR_lights_punctual": {"light": 1}}}));

    // Camera (no extras: 640 wide at the aspect ratio) under a rotated parent.
    d.push(
        "cameras",
        json!({"name": "CameraData", "type": "perspective",
        "perspective": {"yfov": 0.6, "aspectRatio": 1.5, "znear": 0.1, "zfar": 100.0}}),
    );
    let cam = d.push(
        "nodes",
        json!({"name": "Camera", "camera": 0, "translation": [0.0, 0.0, 10.0]}),
    );
    d.root(
        json!({"name": "Rig", "rotation": q(Quat::from_rotation_y(FRAC_PI_2)), "children": [cam]}),
    );
    d
}

fn check_blender_like(s: &Scene) {
    // Materials in file order plus the default one.
    assert_eq!(
        s.materials[0],
        Material::Lambert {
            albedo: Vec3::splat(0.8)
        }
    );
    assert_eq!(
        s.materials[1],
        Material::Mirror {
            reflectance: Vec3::ONE
        }
    );
    assert_eq!(
        s.materials[2],
        Material::Schlick {
            color: Vec3::ONE,
            sigma: 0.0625
        }
    );
    let Material::Dielectric {
        ior,
        absorption,
        priority,
    } = s.materials[3]
    else {
        panic!()
    };
    assert_eq!((ior, priority), (1.45, 2));
    assert!((absorption - Vec3::new(2f32.ln() / 2.0, 0.0, 0.0)).length() < 1e-6);
    assert_eq!(
        s.materials[4],
        Material::Dielectric {
            ior: 1.5,
            absorption: Vec3::ZERO,
            priority: 1
        }
    );
    // Floor 2 + mirror 2 + glossy 2 + slant 1 (one degenerate dropped).
    assert_eq!(s.triangle_count(), 7);
    assert_eq!(s.degenerate_triangles(), 1);
    // Warnings: the ignored extension once (listed twice in the file), the dropped triangle.
    let w = s.warnings();
    assert_eq!(
        w.iter()
            .filter(|w| w.contains("KHR_materials_specular"))
            .count(),
        1,
        "{w:?}"
    );
    assert!(w.iter().any(|w| w.contains("degenerate")));

    // The mirror: TRS put it at x = -3 facing +x, scaled to 2 x 2.
    let h = s
        .intersect(&Ray::new(Vec3::new(0.0, 1.5, 0.5), -Vec3::X))
        .unwrap();
    assert_eq!(h.material, 1);
    assert!((h.t - 3.0).abs() < 1e-5);
    assert!((h.geometric_normal - Vec3::X).length() < 1e-5);
    assert!((h.shading_normal - Vec3::X).length() < 1e-5);
    // Its extent: z in [-1, 1] (scale 2 of [-0.5, 0.5] turned onto z), y in [0, 2].
    assert!(
        s.intersect(&Ray::new(Vec3::new(0.0, 1.9, 0.95), -Vec3::X))
            .is_some_and(|h| h.material == 1)
    );
    assert!(
        s.intersect(&Ray::new(Vec3::new(0.0, 1.9, 1.05), -Vec3::X))
            .is_none_or(|h| h.material != 1)
    );

    // Glossy panel without normals: face normal +z.
    let h = s
        .intersect(&Ray::new(Vec3::new(0.1, 0.5, 0.0), -Vec3::Z))
        .unwrap();
    assert_eq!(h.material, 2);
    assert!((h.shading_normal - Vec3::Z).length() < 1e-6);

    // Slanted triangle: world vertices (2,1,0), (0,2,0), (0,1,1); shading normal by the inverse
    // transpose equals the face normal of the transformed triangle.
    let (a, b, c) = (
        Vec3::new(2.0, 1.0, 0.0),
        Vec3::new(0.0, 2.0, 0.0),
        Vec3::new(0.0, 1.0, 1.0),
    );
    let face = (b - a).cross(c - a).normalize();
    let target = (a + b + c) / 3.0;
    let origin = target + face * 2.0;
    let h = s.intersect(&Ray::new(origin, -face)).unwrap();
    assert_eq!(h.material, 3);
    assert!((h.position - target).length() < 1e-5);
    assert!(
        (h.shading_normal - face).length() < 1e-5,
        "{} vs {face}",
        h.shading_normal
    );
    assert!((h.geometric_normal - face).length() < 1e-5);
    // Barycentrics and the vertex colour at the centroid.
    assert!((h.barycentrics - glam::Vec2::splat(1.0 / 3.0)).length() < 1e-5);
    assert!((h.color - Vec3::splat(1.0 / 3.0)).length() < 1e-5);
    // Unit check of the normal mapping: (1,1,1) under scale (2,1,1) -> (1/2, 1, 1).
    let expect = (Mat3::from_diagonal(Vec3::new(2.0, 1.0, 1.0))
        .inverse()
        .transpose()
        * Vec3::ONE)
        .normalize();
    assert!((expect - face).length() < 1e-5);

    // Lights: the spot points down (node -Z rotated by -90 degrees about x).
    assert_eq!(s.lights.len(), 2);
    let spot = &s.lights[0];
    assert_eq!(spot.name, "Spot");
    assert!((spot.position - Vec3::new(0.0, 5.0, 0.0)).length() < 1e-6);
    assert!((spot.intensity - Vec3::new(2.0, 1.0, 0.5)).length() < 1e-5);
    let LightKind::Spot {
        direction,
        cos_inner,
        cos_outer,
    } = spot.kind
    else {
        panic!()
    };
    assert!((direction + Vec3::Y).length() < 1e-6);
    assert!((cos_inner - 0.3f32.cos()).abs() < 1e-6 && (cos_outer - 0.6f32.cos()).abs() < 1e-6);
    assert_eq!(spot.radiant_intensity(-Vec3::Y), spot.intensity);
    assert_eq!(spot.radiant_intensity(Vec3::X), Vec3::ZERO);
    let point = &s.lights[1];
    assert_eq!(point.kind, LightKind::Point);
    assert!((point.intensity - Vec3::splat(5.0)).length() < 1e-5);

    // Camera: parent rotation +90 degrees about y takes its (0, 0, 10) to (10, 0, 0), looking
    // along -x; 640 x 427 from the aspect ratio 1.5.
    let cam = s.camera("Camera").unwrap();
    assert!((cam.position - Vec3::new(10.0, 0.0, 0.0)).length() < 1e-5);
    assert!((cam.forward() + Vec3::X).length() < 1e-5);
    assert_eq!((cam.width, cam.height), (640, 427));
    assert_eq!(s.camera("0").unwrap().name, "Camera");
    // Specular objects: mirror, glass-slant and nothing else.
    assert_eq!(s.specular_objects().len(), 2);
}

#[test]
fn blender_shaped_gltf_and_glb_load_and_mean_what_they_meant() {
    let dir = tempfile::tempdir().unwrap();
    let d = blender_like();
    let s = Scene::load(&d.write_gltf(dir.path(), "blender")).unwrap();
    check_blender_like(&s);
    let s = Scene::load(&d.write_glb(dir.path(), "blender")).unwrap();
    check_blender_like(&s);
}

/// The error text for a broken variant of the Blender-shaped file.
fn error_of(edit: impl FnOnce(&mut Doc), name: &str) -> String {
    let dir = tempfile::tempdir().unwrap();
    let mut d = blender_like();
    edit(&mut d);
    let p = d.write_gltf(dir.path(), name);
    let e = Scene::load(&p).err().expect("must fail").to_string();
    assert!(!e.contains('\n'), "one line: {e}");
    assert!(e.contains(&format!("{name}.gltf")), "names the file: {e}");
    e
}

#[test]
fn bad_input_gives_one_clear_line() {
    let e = error_of(
        |d| {
            d.json["extensionsRequired"] =
                json!(["KHR_lights_punctual", "KHR_draco_mesh_compression"])
        },
        "draco",
    );
    assert!(
        e.contains("KHR_draco_mesh_compression") && e.contains("not supported"),
        "{e}"
    );
    // KHR_materials_volume required is fine (gltf itself does not list it as supported).
    let dir = tempfile::tempdir().unwrap();
    let mut d = blender_like();
    d.json["extensionsRequired"] = json!(["KHR_lights_punctual", "KHR_materials_volume"]);
    // Missing POSITION bounds are tolerated.
    d.json["accessors"][0]
        .as_object_mut()
        .unwrap()
        .remove("min");
    assert!(Scene::load(&d.write_gltf(dir.path(), "vol")).is_ok());

    let e = error_of(|d| d.bin.truncate(40), "short");
    assert!(e.contains("short"), "{e}");
    let e = error_of(
        |d| {
            d.bin[0..4].copy_from_slice(&f32::NAN.to_le_bytes());
        },
        "nan",
    );
    assert!(e.contains("NaN"), "{e}");
    let e = error_of(
        |d| {
            d.bin[0..4].copy_from_slice(&f32::INFINITY.to_le_bytes());
        },
        "inf",
    );
    assert!(e.contains("infinite"), "{e}");
    let e = error_of(|d| d.json["scenes"][0]["nodes"] = json!([]), "empty");
    assert!(e.contains("no triangles"), "{e}");
    let e = error_of(|d| d.json["accessors"][0]["count"] = json!(1000), "overrun");
    assert!(e.contains("past the end"), "{e}");
    let e = error_of(
        |d| d.json["meshes"][0]["primitives"][0]["material"] = json!(99),
        "badindex",
    );
    assert!(e.contains("invalid glTF"), "{e}");
    let e = error_of(
        |d| d.json["materials"][0]["extras"] = json!({"schlick_sigma": 2.0}),
        "sigma",
    );
    assert!(e.contains("schlick_sigma") && e.contains("Floor"), "{e}");

    // Types the readers do not handle, an empty accessor, a too-small stride.
    let e = error_of(
        |d| d.json["accessors"][0]["componentType"] = json!(5123),
        "quantised",
    );
    assert!(e.contains("POSITION") && e.contains("not supported"), "{e}");
    let e = error_of(
        |d| d.json["accessors"][2]["type"] = json!("VEC2"),
        "indextype",
    );
    assert!(e.contains("indices"), "{e}");
    let e = error_of(|d| d.json["accessors"][0]["count"] = json!(0), "zero");
    assert!(e.contains("no elements"), "{e}");
    let e = error_of(
        |d| d.json["bufferViews"][0]["byteStride"] = json!(4),
        "stride",
    );
    assert!(e.contains("byteStride"), "{e}");

    // Missing .bin.
    let dir = tempfile::tempdir().unwrap();
    let p = blender_like().write_gltf(dir.path(), "nobin");
    std::fs::remove_file(dir.path().join("nobin.bin")).unwrap();
    let e = Scene::load(&p).err().unwrap().to_string();
    assert!(
        e.contains("nobin.gltf") && e.contains("buffer") && !e.contains('\n'),
        "{e}"
    );
    // Not glTF at all, and a missing file.
    std::fs::write(dir.path().join("junk.gltf"), "{ not json").unwrap();
    assert!(Scene::load(&dir.path().join("junk.gltf")).is_err());
    assert!(
        Scene::load(&dir.path().join("absent.gltf"))
            .err()
            .unwrap()
            .to_string()
            .contains("absent.gltf")
    );
}

#[test]
fn textures_warn_once_each() {
    let dir = tempfile::tempdir().unwrap();
    let mut d = blender_like();
    d.json["images"] = json!([{"uri": "wood.png"}]);
    d.json["textures"] = json!([{"source": 0}]);
    for m in [0, 2] {
        d.json["materials"][m]["normalTexture"] = json!({"index": 0});
    }
    let s = Scene::load(&d.write_gltf(dir.path(), "tex")).unwrap();
    let n = s
        .warnings()
        .iter()
        .filter(|w| w.contains("normal textures"))
        .count();
    assert_eq!(n, 1, "{:?}", s.warnings());
}

/// Corrupted variants of the Blender-shaped file load or fail with an error, never panic.
#[test]
fn corrupted_files_never_panic() {
    let dir = tempfile::tempdir().unwrap();
    let base = blender_like();
    let mut state = 12345u64;
    let mut next = |n: usize| {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((state >> 33) as usize) % n.max(1)
    };
    let bad_values = [
        json!(-1),
        json!(0),
        json!(1),
        json!(7),
        json!(1e30),
        json!("x"),
        json!(null),
        json!(5125),
        json!(65535),
        json!("MAT4"),
        json!("VEC2"),
        json!("SCALAR"),
        json!("spot"),
        json!("directional"),
        json!([1, 2]),
        json!({}),
    ];
    for case in 0..1000 {
        let mut d = Doc {
            json: base.json.clone(),
            bin: base.bin.clone(),
        };
        // Replace a random number somewhere in the document.
        let mut paths = Vec::new();
        fn collect(v: &serde_json::Value, path: Vec<String>, out: &mut Vec<Vec<String>>) {
            match v {
                serde_json::Value::Object(m) => m.iter().for_each(|(k, x)| {
                    let mut p = path.clone();
                    p.push(k.clone());
                    collect(x, p, out)
                }),
                serde_json::Value::Array(a) => a.iter().enumerate().for_each(|(i, x)| {
                    let mut p = path.clone();
                    p.push(i.to_string());
                    collect(x, p, out)
                }),
                serde_json::Value::Number(_) | serde_json::Value::String(_) => out.push(path),
                _ => {}
            }
        }
        collect(&d.json, vec![], &mut paths);
        for _ in 0..1 + next(3) {
            let p = &paths[next(paths.len())];
            let mut v = &mut d.json;
            for k in p {
                v = match v {
                    serde_json::Value::Array(a) => &mut a[k.parse::<usize>().unwrap()],
                    other => &mut other[k.as_str()],
                };
            }
            *v = bad_values[next(bad_values.len())].clone();
        }
        if next(4) == 0 {
            let n = d.bin.len();
            d.bin.truncate(next(n));
        }
        let p = d.write_gltf(dir.path(), &format!("case{case}"));
        let r = std::panic::catch_unwind(|| Scene::load(&p).map(|s| s.triangle_count()));
        assert!(
            r.is_ok(),
            "case {case} panicked: {}",
            std::fs::read_to_string(&p).unwrap()
        );
        if let Ok(Err(e)) = r {
            assert!(!e.to_string().contains('\n'));
        }
    }
}

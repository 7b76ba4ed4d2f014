//! A small textured scene committed in `tests/data/` for trying the whole pipeline on a
//! base-colour texture: the `mirror` scene's floor (x, z in [-2, 2], Lambertian) carrying an
//! 8x8 checker of sRGB greys 204 and 51 repeated twice (REPEAT, NEAREST), the mirror at x = -1,
//! the 1 W/sr light at (-0.5, 0.5, 0) and the camera of docs/scenes.md.
//!
//! The test rebuilds the files and checks that the committed ones are identical; run it with
//! `SCENE_WRITE_TEST_DATA=1` to rewrite them.

mod common;

use std::io::Cursor;
use std::path::{Path, PathBuf};

use common::{Doc, f32_bytes};
use glam::{Mat3, Quat, Vec3};
use scene::{Material, Ray, Scene};
use serde_json::json;

const LIGHT: u8 = 204;
const DARK: u8 = 51;

fn checker_png() -> Vec<u8> {
    let img = image::RgbImage::from_fn(8, 8, |x, y| {
        image::Rgb([if (x + y) % 2 == 0 { LIGHT } else { DARK }; 3])
    });
    let mut out = Cursor::new(Vec::new());
    img.write_to(&mut out, image::ImageFormat::Png).unwrap();
    out.into_inner()
}

fn quad(d: &mut Doc, p: [[f32; 3]; 4], n: [f32; 3], uv: Option<[[f32; 2]; 4]>, mat: usize) {
    let pos = d.vec3s(&p);
    let nor = d.accessor(&f32_bytes(&n.repeat(4)), 5126, "VEC3", 4);
    let idx = d.indices_u16(&[0, 1, 2, 0, 2, 3]);
    let mut attributes = json!({"POSITION": pos, "NORMAL": nor});
    if let Some(uv) = uv {
        let flat: Vec<f32> = uv.iter().flatten().copied().collect();
        attributes["TEXCOORD_0"] = json!(d.accessor(&f32_bytes(&flat), 5126, "VEC2", 4));
    }
    let mesh = d.push(
        "meshes",
        json!({"primitives": [{"attributes": attributes, "indices": idx, "material": mat}]}),
    );
    d.root(json!({"mesh": mesh}));
}

fn build() -> Doc {
    let mut d = Doc::new();
    d.json["extensionsUsed"] = json!(["KHR_lights_punctual"]);
    d.json["extensionsRequired"] = json!(["KHR_lights_punctual"]);
    d.push(
        "materials",
        json!({"name": "CheckerFloor", "doubleSided": true,
               "pbrMetallicRoughness": {"metallicFactor": 0.0,
                                        "baseColorTexture": {"index": 0}}}),
    );
    d.push(
        "materials",
        json!({"name": "Mirror", "pbrMetallicRoughness": {"roughnessFactor": 0.0}}),
    );
    d.json["samplers"] = json!([{"magFilter": 9728, "minFilter": 9728}]);
    d.json["textures"] = json!([{"source": 0, "sampler": 0}]);
    d.json["images"] = json!([{"uri": "checker.png", "name": "Checker"}]);
    // Floor: uv = (x + 2, z + 2) / 2, so the 8x8 checker repeats twice and a square is 1/4 m.
    let floor = [
        [-2.0, 0.0, 2.0],
        [2.0, 0.0, 2.0],
        [2.0, 0.0, -2.0],
        [-2.0, 0.0, -2.0],
    ];
    let uv = floor.map(|p| [(p[0] + 2.0) / 2.0, (p[2] + 2.0) / 2.0]);
    quad(&mut d, floor, [0.0, 1.0, 0.0], Some(uv), 0);
    let mirror = [
        [-1.0, 0.0, 1.0],
        [-1.0, 0.0, -1.0],
        [-1.0, 1.0, -1.0],
        [-1.0, 1.0, 1.0],
    ];
    quad(&mut d, mirror, [1.0, 0.0, 0.0], None, 1);
    d.json["extensions"] = json!({"KHR_lights_punctual": {"lights": [
        {"name": "Light", "type": "point", "color": [1.0, 1.0, 1.0], "intensity": 683.0}]}});
    d.root(json!({"name": "Light", "translation": [-0.5, 0.5, 0.0],
                  "extensions": {"KHR_lights_punctual": {"light": 0}}}));
    let eye = Vec3::new(1.8, 1.6, 1.6);
    // The camera looks along its -Z with +Y up.
    let f = (Vec3::new(-0.3, 0.0, 0.0) - eye).normalize();
    let x = f.cross(Vec3::Y).normalize();
    let r = Quat::from_mat3(&Mat3::from_cols(x, x.cross(f), -f)).normalize();
    d.json["cameras"] = json!([{"name": "Camera", "type": "perspective",
        "perspective": {"yfov": 45f32.to_radians(), "aspectRatio": 512.0 / 384.0,
                        "znear": 0.01},
        "extras": {"width": 512, "height": 384}}]);
    d.root(
        json!({"name": "Camera", "camera": 0, "translation": eye.to_array(),
                  "rotation": r.to_array()}),
    );
    d
}

fn data_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data")
}

const FILES: [&str; 3] = ["checker-mirror.gltf", "checker-mirror.bin", "checker.png"];

fn write(dir: &Path) {
    build().write_gltf(dir, "checker-mirror");
    std::fs::write(dir.join("checker.png"), checker_png()).unwrap();
}

#[test]
fn committed_textured_scene_is_reproduced_and_loads() {
    let committed = data_dir();
    if std::env::var_os("SCENE_WRITE_TEST_DATA").is_some() {
        std::fs::create_dir_all(&committed).unwrap();
        write(&committed);
    }
    let fresh = tempfile::tempdir().unwrap();
    write(fresh.path());
    for f in FILES {
        let a = std::fs::read(fresh.path().join(f)).unwrap();
        let b = std::fs::read(committed.join(f))
            .unwrap_or_else(|e| panic!("{f}: {e} (SCENE_WRITE_TEST_DATA=1 writes it)"));
        assert!(a == b, "{f} differs from what the test builds");
    }

    let s = Scene::load(&committed.join("checker-mirror.gltf")).unwrap();
    assert!(s.warnings().is_empty(), "{:?}", s.warnings());
    assert_eq!(s.materials[0], Material::Lambert { albedo: Vec3::ONE });
    assert!(matches!(s.materials[1], Material::Mirror { .. }));
    assert_eq!(s.lights.len(), 1);
    assert_eq!((s.cameras[0].width, s.cameras[0].height), (512, 384));
    // sRGB 204 and 51, decoded independently.
    let (light, dark) = (0.603_827_3, 0.033_104_8);
    let down = |x: f32, z: f32| {
        s.intersect(&Ray::new(Vec3::new(x, 2.0, z), -Vec3::Y))
            .unwrap()
    };
    for (x, z) in [(0.1f32, 0.1f32), (0.35, 0.35), (-1.9, 1.9), (1.6, -0.15)] {
        // Squares of 1/4 m from x, z = -2; the one at the corner (-2, -2) is light.
        let k = ((x + 2.0) / 0.25).floor() as i32 + ((z + 2.0) / 0.25).floor() as i32;
        let want = if k % 2 == 0 { light } else { dark };
        let c = down(x, z).color;
        assert!(
            (c - Vec3::splat(want)).abs().max_element() < 1e-6,
            "({x}, {z}): {c}"
        );
    }
    // The camera's central ray lands on the floor, which is textured there too.
    let h = s.intersect(&s.cameras[0].ray(256.0, 192.0)).unwrap();
    assert_eq!(h.material, 0);
    let near = |v: f32| (h.color - Vec3::splat(v)).abs().max_element() < 1e-6;
    assert!(near(light) || near(dark), "{}", h.color);
}

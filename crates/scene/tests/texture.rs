//! Base-colour textures on a hand-made quad: the texel colours at known texture coordinates
//! (decoded from sRGB), the wrap modes, bilinear filtering, the three ways of storing an image
//! (a file beside the .gltf, a .glb buffer view, a data: URI), and bad images.

mod common;

use std::io::Cursor;
use std::path::Path;

use common::{Doc, f32_bytes};
use glam::Vec3;
use scene::{Material, Ray, Scene};
use serde_json::json;

/// The checker's 2x2 sRGB texels, rows from the top (v = 0).
const TEXELS: [[u8; 3]; 4] = [[255, 0, 0], [0, 128, 0], [0, 0, 64], [200, 100, 50]];

/// Their linear values, from the sRGB formula evaluated independently (in f64).
fn linear(i: usize) -> Vec3 {
    [
        Vec3::new(1.0, 0.0, 0.0),
        Vec3::new(0.0, 0.215_860_5, 0.0),
        Vec3::new(0.0, 0.0, 0.051_269_5),
        Vec3::new(0.577_580_4, 0.127_437_7, 0.031_896_0),
    ][i]
}

fn png(texels: &[[u8; 3]], w: u32, h: u32) -> Vec<u8> {
    let img = image::RgbImage::from_raw(w, h, texels.concat()).unwrap();
    let mut out = Cursor::new(Vec::new());
    img.write_to(&mut out, image::ImageFormat::Png).unwrap();
    out.into_inner()
}

fn base64(bytes: &[u8]) -> String {
    const A: &[u8] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut s = String::new();
    for c in bytes.chunks(3) {
        let n = (c[0] as u32) << 16
            | (*c.get(1).unwrap_or(&0) as u32) << 8
            | *c.get(2).unwrap_or(&0) as u32;
        for k in 0..4 {
            if k <= c.len() {
                s.push(A[(n >> (18 - 6 * k) & 63) as usize] as char);
            } else {
                s.push('=');
            }
        }
    }
    s
}

/// A quad on y = 0 over x, z in [-1, 2] whose TEXCOORD_0 equals (x, z), so a ray straight
/// down at (u, v) hits texture coordinate (u, v). One material, textured by texture 0.
fn quad(uv_kind: &str) -> Doc {
    let mut d = Doc::new();
    let p = [
        [-1.0, 0.0, -1.0],
        [2.0, 0.0, -1.0],
        [2.0, 0.0, 2.0],
        [-1.0, 0.0, 2.0],
    ];
    let pos = d.vec3s(&p);
    let uv: Vec<f32> = p.iter().flat_map(|q| [q[0], q[2]]).collect();
    let tex = match uv_kind {
        "f32" => d.accessor(&f32_bytes(&uv), 5126, "VEC2", 4),
        // Unsigned short normalised: only [0, 1] is representable, so corners map 0 -> 0,
        // 2 -> 1 (the quad then spans the texture once, scaled by 1/3 and shifted).
        "u16" | "u16-unnormalised" => {
            let b: Vec<u8> = uv
                .iter()
                .flat_map(|&c| (((c + 1.0) / 3.0 * 65535.0).round() as u16).to_le_bytes())
                .collect();
            let a = d.accessor(&b, 5123, "VEC2", 4);
            d.json["accessors"][a]["normalized"] = json!(uv_kind == "u16");
            a
        }
        _ => unreachable!(),
    };
    let idx = d.indices_u16(&[0, 2, 1, 0, 3, 2]);
    d.push(
        "meshes",
        json!({"primitives": [{"attributes": {"POSITION": pos, "TEXCOORD_0": tex},
                               "indices": idx, "material": 0}]}),
    );
    d.root(json!({"mesh": 0}));
    d.push(
        "materials",
        json!({"name": "Checker", "doubleSided": true,
               "pbrMetallicRoughness": {"baseColorFactor": [0.5, 1.0, 1.0, 1.0],
                                        "metallicFactor": 0.0,
                                        "baseColorTexture": {"index": 0}}}),
    );
    d.json["textures"] = json!([{"source": 0, "sampler": 0}]);
    d.json["samplers"] = json!([{}]);
    d
}

/// `d` with the checker as a file beside the .gltf.
fn with_file(mut d: Doc, dir: &Path) -> Doc {
    std::fs::write(dir.join("checker.png"), png(&TEXELS, 2, 2)).unwrap();
    d.json["images"] = json!([{"uri": "checker.png"}]);
    d
}

fn sampler(d: &mut Doc, s: serde_json::Value) {
    d.json["samplers"] = json!([s]);
}

/// The hit colour straight down at (u, v).
fn at(s: &Scene, u: f32, v: f32) -> Vec3 {
    let h = s
        .intersect(&Ray::new(Vec3::new(u, 1.0, v), -Vec3::Y))
        .expect("the quad is hit");
    h.color
}

fn close(a: Vec3, b: Vec3, tol: f32) -> bool {
    (a - b).abs().max_element() <= tol
}

#[track_caller]
fn assert_close(a: Vec3, b: Vec3, tol: f32) {
    assert!(close(a, b, tol), "{a} != {b}");
}

const NEAREST: u32 = 9728;
const LINEAR: u32 = 9729;
const CLAMP: u32 = 33071;
const MIRROR: u32 = 33648;
const REPEAT: u32 = 10497;

#[test]
fn texels_are_returned_linear_at_their_coordinates() {
    let dir = tempfile::tempdir().unwrap();
    let mut d = with_file(quad("f32"), dir.path());
    sampler(&mut d, json!({"magFilter": NEAREST}));
    let s = Scene::load(&d.write_gltf(dir.path(), "nearest")).unwrap();
    assert!(
        s.warnings().iter().all(|w| !w.contains("texture")),
        "{:?}",
        s.warnings()
    );
    // The factor stays in the material; the texture goes into the hit's colour.
    assert_eq!(
        s.materials[0],
        Material::Lambert {
            albedo: Vec3::new(0.5, 1.0, 1.0)
        }
    );
    for (u, v, i) in [(0.1, 0.1, 0), (0.9, 0.1, 1), (0.1, 0.9, 2), (0.9, 0.9, 3)] {
        assert_close(at(&s, u, v), linear(i), 1e-6);
        // Nearest: constant over the texel, right up to its edges.
        assert_close(at(&s, u * 0.5 + 0.001, v * 0.5 + 0.001), linear(0), 1e-6);
    }
    // Default wrapping is REPEAT.
    assert_close(at(&s, 1.3, 0.2), linear(0), 1e-6);
    assert_close(at(&s, -0.2, 1.7), linear(3), 1e-6);
}

#[test]
fn wrap_modes_per_axis() {
    let dir = tempfile::tempdir().unwrap();
    let cases = [
        // (wrapS, wrapT, u, v, texel)
        (REPEAT, REPEAT, 1.25, 0.25, 0),
        (REPEAT, REPEAT, -0.25, 0.25, 1),
        (CLAMP, CLAMP, 1.75, 0.25, 1),
        (CLAMP, CLAMP, -0.75, 1.9, 2),
        (MIRROR, MIRROR, 1.25, 0.25, 1),
        (MIRROR, MIRROR, 1.75, 0.25, 0),
        (MIRROR, MIRROR, -0.25, -0.25, 0),
        (MIRROR, MIRROR, -0.75, -0.75, 3),
        (CLAMP, MIRROR, 1.9, 1.25, 3),
        (MIRROR, CLAMP, 1.25, -0.9, 1),
    ];
    for (k, &(ws, wt, u, v, i)) in cases.iter().enumerate() {
        let mut d = with_file(quad("f32"), dir.path());
        sampler(
            &mut d,
            json!({"magFilter": NEAREST, "wrapS": ws, "wrapT": wt}),
        );
        let s = Scene::load(&d.write_gltf(dir.path(), &format!("wrap{k}"))).unwrap();
        assert!(
            close(at(&s, u, v), linear(i), 1e-6),
            "case {k}: {:?}",
            cases[k]
        );
    }
}

#[test]
fn bilinear_is_exact_at_centres_and_the_mean_on_boundaries() {
    let dir = tempfile::tempdir().unwrap();
    let mut d = with_file(quad("f32"), dir.path());
    sampler(
        &mut d,
        json!({"magFilter": LINEAR, "wrapS": REPEAT, "wrapT": CLAMP}),
    );
    let s = Scene::load(&d.write_gltf(dir.path(), "bilinear")).unwrap();
    let tol = 1e-5;
    assert_close(at(&s, 0.25, 0.25), linear(0), tol);
    assert_close(at(&s, 0.75, 0.75), linear(3), tol);
    // Between two texel centres: their mean in linear space (not of the sRGB codes).
    assert_close(at(&s, 0.5, 0.25), (linear(0) + linear(1)) / 2.0, tol);
    assert_close(at(&s, 0.25, 0.5), (linear(0) + linear(2)) / 2.0, tol);
    assert_close(
        at(&s, 0.5, 0.5),
        (0..4).map(linear).sum::<Vec3>() / 4.0,
        tol,
    );
    // At u = 0 REPEAT blends with the wrapped-around column; at v = 0 CLAMP does not.
    assert_close(at(&s, 0.0, 0.25), (linear(0) + linear(1)) / 2.0, tol);
    assert_close(at(&s, 0.25, 0.0), linear(0), tol);
    // A quarter of the way from texel 0's centre to texel 1's.
    assert_close(
        at(&s, 0.375, 0.25),
        linear(0) * 0.75 + linear(1) * 0.25,
        tol,
    );
    // No sampler at all: bilinear and REPEAT, the glTF defaults.
    let mut d = with_file(quad("f32"), dir.path());
    d.json["textures"] = json!([{"source": 0}]);
    let s = Scene::load(&d.write_gltf(dir.path(), "nosampler")).unwrap();
    assert_close(at(&s, 0.0, 0.25), (linear(0) + linear(1)) / 2.0, tol);
    assert_close(at(&s, 0.25, 0.0), (linear(0) + linear(2)) / 2.0, tol);
}

#[test]
fn embedded_images_glb_view_and_data_uri() {
    let dir = tempfile::tempdir().unwrap();
    let bytes = png(&TEXELS, 2, 2);
    // .glb: the image in a buffer view, and COLOR_0 which the texture multiplies.
    let mut d = quad("f32");
    sampler(&mut d, json!({"magFilter": NEAREST}));
    let col = d.accessor(&f32_bytes(&[0.5, 0.25, 1.0].repeat(4)), 5126, "VEC3", 4);
    d.json["meshes"][0]["primitives"][0]["attributes"]["COLOR_0"] = json!(col);
    while !d.bin.len().is_multiple_of(4) {
        d.bin.push(0);
    }
    d.push(
        "bufferViews",
        json!({"buffer": 0, "byteOffset": d.bin.len(), "byteLength": bytes.len()}),
    );
    let view = d.json["bufferViews"].as_array().unwrap().len() - 1;
    d.bin.extend_from_slice(&bytes);
    d.json["images"] = json!([{"bufferView": view, "mimeType": "image/png"}]);
    let s = Scene::load(&d.write_glb(dir.path(), "embedded")).unwrap();
    let c = Vec3::new(0.5, 0.25, 1.0);
    for (u, v, i) in [(0.1, 0.1, 0), (0.9, 0.1, 1), (0.1, 0.9, 2), (0.9, 0.9, 3)] {
        assert_close(at(&s, u, v), c * linear(i), 1e-6);
    }
    // data: URI in a .gltf, no file beside it.
    let mut d = quad("f32");
    sampler(&mut d, json!({"magFilter": NEAREST}));
    let uri = format!("data:image/png;base64,{}", base64(&bytes));
    d.json["images"] = json!([{"uri": uri}]);
    let s = Scene::load(&d.write_gltf(dir.path(), "datauri")).unwrap();
    for (u, v, i) in [(0.1, 0.1, 0), (0.9, 0.1, 1), (0.1, 0.9, 2), (0.9, 0.9, 3)] {
        assert_close(at(&s, u, v), linear(i), 1e-6);
    }
}

#[test]
fn jpeg_images_decode() {
    let dir = tempfile::tempdir().unwrap();
    let img = image::RgbImage::from_pixel(8, 8, image::Rgb([200, 100, 50]));
    img.save(dir.path().join("flat.jpg")).unwrap();
    let mut d = quad("f32");
    d.json["images"] = json!([{"uri": "flat.jpg"}]);
    let s = Scene::load(&d.write_gltf(dir.path(), "jpeg")).unwrap();
    // Lossy, and chroma subsampled: within a few codes of the colour (d linear / d code is
    // below 0.013 here).
    assert_close(at(&s, 0.4, 0.6), linear(3), 0.04);
}

#[test]
fn normalised_integer_coordinates() {
    let dir = tempfile::tempdir().unwrap();
    let mut d = with_file(quad("u16"), dir.path());
    sampler(&mut d, json!({"magFilter": NEAREST}));
    let s = Scene::load(&d.write_gltf(dir.path(), "u16")).unwrap();
    // Position x maps to u = (x + 1) / 3.
    for (x, z, i) in [
        (-0.5, -0.5, 0),
        (1.5, -0.5, 1),
        (-0.5, 1.5, 2),
        (1.5, 1.5, 3),
    ] {
        assert_close(at(&s, x, z), linear(i), 1e-6);
    }
    let mut d = with_file(quad("u16-unnormalised"), dir.path());
    sampler(&mut d, json!({"magFilter": NEAREST}));
    let e = Scene::load(&d.write_gltf(dir.path(), "u16raw"))
        .err()
        .unwrap()
        .to_string();
    assert!(
        e.contains("TEXCOORD_0") && e.contains("unnormalised"),
        "{e}"
    );
    assert!(!e.contains('\n'), "{e}");
}

#[test]
fn missing_or_broken_images_are_one_clear_error() {
    let dir = tempfile::tempdir().unwrap();
    let mut d = quad("f32");
    d.json["images"] = json!([{"uri": "missing.png", "name": "Wood"}]);
    let e = Scene::load(&d.write_gltf(dir.path(), "missing"))
        .err()
        .unwrap()
        .to_string();
    assert!(
        e.contains("missing.gltf") && e.contains("missing.png"),
        "{e}"
    );
    assert!(
        e.contains("Checker") && e.contains("Wood") && e.contains("cannot read"),
        "{e}"
    );
    assert!(!e.contains('\n'), "{e}");

    std::fs::write(dir.path().join("broken.png"), b"not a png at all").unwrap();
    d.json["images"] = json!([{"uri": "broken.png"}]);
    let e = Scene::load(&d.write_gltf(dir.path(), "broken"))
        .err()
        .unwrap()
        .to_string();
    assert!(
        e.contains("broken.png") && e.contains("cannot decode"),
        "{e}"
    );

    std::fs::write(dir.path().join("image.gif"), b"GIF89a").unwrap();
    d.json["images"] = json!([{"uri": "image.gif"}]);
    let e = Scene::load(&d.write_gltf(dir.path(), "gif"))
        .err()
        .unwrap()
        .to_string();
    assert!(
        e.contains("image.gif") && e.contains("not a PNG or JPEG"),
        "{e}"
    );

    // Embedded without a mimeType, and a view past its buffer.
    d.json["images"] = json!([{"bufferView": 0}]);
    let e = Scene::load(&d.write_glb(dir.path(), "nomime"))
        .err()
        .unwrap()
        .to_string();
    assert!(e.contains("image 0") && e.contains("mimeType"), "{e}");
}

#[test]
fn ignored_textures_and_untextured_primitives_warn() {
    let dir = tempfile::tempdir().unwrap();
    // A texture on a mirror is not used; its image is never read.
    let mut d = quad("f32");
    d.json["images"] = json!([{"uri": "never-read.png"}]);
    d.json["materials"][0]["pbrMetallicRoughness"] =
        json!({"roughnessFactor": 0.0, "baseColorTexture": {"index": 0}});
    let s = Scene::load(&d.write_gltf(dir.path(), "mirror")).unwrap();
    assert!(
        s.warnings()
            .iter()
            .any(|w| w.contains("base colour texture ignored")),
        "{:?}",
        s.warnings()
    );
    assert_eq!(at(&s, 0.1, 0.1), Vec3::ONE);

    // The texture reads TEXCOORD_1, which the primitive lacks: white, with a warning.
    let mut d = with_file(quad("f32"), dir.path());
    d.json["materials"][0]["pbrMetallicRoughness"]["baseColorTexture"]["texCoord"] = json!(1);
    d.json["materials"][0]["pbrMetallicRoughness"]["baseColorTexture"]["extensions"] =
        json!({"KHR_texture_transform": {"scale": [2.0, 2.0]}});
    let s = Scene::load(&d.write_gltf(dir.path(), "set1")).unwrap();
    assert_eq!(at(&s, 0.1, 0.1), Vec3::ONE);
    let w = s.warnings();
    assert!(w.iter().any(|w| w.contains("TEXCOORD_1")), "{w:?}");
    assert!(
        w.iter().any(|w| w.contains("KHR_texture_transform")),
        "{w:?}"
    );
    assert!(s.base_color_texture(0).is_some_and(|t| t.tex_coord == 1));
}

/// Corrupted textured files (a random number or name replaced, image bytes damaged) load or
/// fail with a one-line error, never panic.
#[test]
fn corrupted_textured_files_never_panic() {
    let dir = tempfile::tempdir().unwrap();
    let bytes = png(&TEXELS, 2, 2);
    let mut base = quad("f32");
    let view = base.push(
        "bufferViews",
        json!({"buffer": 0, "byteOffset": base.bin.len(), "byteLength": bytes.len()}),
    );
    base.bin.extend_from_slice(&bytes);
    base.json["images"] = json!([{"bufferView": view, "mimeType": "image/png"}]);
    sampler(&mut base, json!({"magFilter": NEAREST, "wrapS": MIRROR}));
    let bad = [
        json!(-1),
        json!(0),
        json!(1),
        json!(3),
        json!(1e30),
        json!("x"),
        json!(null),
        json!(5121),
        json!(9728),
        json!(33071),
        json!("VEC2"),
        json!("image/jpeg"),
        json!("data:image/png;base64,AAA"),
    ];
    let mut state = 987654321u64;
    let mut next = |n: usize| {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((state >> 33) as usize) % n.max(1)
    };
    fn leaves(v: &serde_json::Value, path: Vec<String>, out: &mut Vec<Vec<String>>) {
        match v {
            serde_json::Value::Object(m) => m.iter().for_each(|(k, x)| {
                let mut p = path.clone();
                p.push(k.clone());
                leaves(x, p, out)
            }),
            serde_json::Value::Array(a) => a.iter().enumerate().for_each(|(i, x)| {
                let mut p = path.clone();
                p.push(i.to_string());
                leaves(x, p, out)
            }),
            _ => out.push(path),
        }
    }
    let mut paths = Vec::new();
    leaves(&base.json, vec![], &mut paths);
    for case in 0..300 {
        let mut d = Doc {
            json: base.json.clone(),
            bin: base.bin.clone(),
        };
        let p = &paths[next(paths.len())];
        let mut v = &mut d.json;
        for k in p {
            v = match v {
                serde_json::Value::Array(a) => &mut a[k.parse::<usize>().unwrap()],
                other => &mut other[k.as_str()],
            };
        }
        *v = bad[next(bad.len())].clone();
        if next(3) == 0 {
            // Damage the image's bytes.
            let at = d.bin.len() - bytes.len() + next(bytes.len());
            d.bin[at] ^= 1 << next(8);
        }
        let p = d.write_glb(dir.path(), &format!("case{case}"));
        let r = std::panic::catch_unwind(|| {
            Scene::load(&p).map(|s| {
                s.intersect(&Ray::new(Vec3::new(0.3, 1.0, 0.6), -Vec3::Y))
                    .map_or(Vec3::ONE, |h| h.color)
            })
        });
        assert!(r.is_ok(), "case {case} panicked: {}", d.json);
        match r.unwrap() {
            Ok(c) => assert!(c.is_finite() && c.min_element() >= 0.0, "case {case}: {c}"),
            Err(e) => assert!(!e.to_string().contains('\n'), "{e}"),
        }
    }
}

/// The constructor for generated scenes: textures by material, coordinates by triangle.
#[test]
fn from_textured_triangles_checks_its_input() {
    use glam::Vec2;
    use scene::TriangleDesc;
    use scene::texture::{Filter, Image, Sampler, Texture, Wrap};
    use std::sync::Arc;
    // Material 0's triangle at the origin, material 1's two metres along x.
    let tri = |material: u32| {
        let o = Vec3::X * 2.0 * material as f32;
        TriangleDesc {
            positions: [o, o + Vec3::X, o + Vec3::Z],
            normals: None,
            colors: None,
            material,
            object: 0,
        }
    };
    let img = Image::from_srgb8(2, 2, TEXELS.to_vec()).unwrap();
    let tex = Texture {
        image: Arc::new(img),
        tex_coord: 0,
        sampler: Sampler {
            wrap_s: Wrap::Repeat,
            wrap_t: Wrap::Repeat,
            filter: Filter::Nearest,
        },
    };
    let lambert = Material::Lambert { albedo: Vec3::ONE };
    let uv = Some([Vec2::ZERO, Vec2::new(0.0, 2.0), Vec2::new(2.0, 0.0)]);
    let make = |uvs: Vec<Option<[Vec2; 3]>>, tris| {
        Scene::from_textured_triangles(
            Path::new("generated"),
            tris,
            uvs,
            vec![lambert, lambert],
            vec![Some(tex.clone()), None],
            vec![],
            vec![],
        )
    };
    // Material 0 textured, material 1 not (its coordinates are ignored).
    let s = make(vec![uv, uv], vec![tri(0), tri(1)]).unwrap();
    let down = |x, z| Ray::new(Vec3::new(x, 1.0, z), -Vec3::Y);
    // At (x, z) the barycentrics are (u, v) = (x, z), so uv = (2 z, 2 x), repeating.
    for (x, z, i) in [(0.1, 0.2, 0), (0.6, 0.3, 1), (0.3, 0.6, 2), (0.1, 0.8, 1)] {
        let c = s.intersect(&down(x, z)).unwrap().color;
        assert!(close(c, linear(i), 1e-6), "at ({x}, {z}): {c}");
    }
    assert_eq!(s.intersect(&down(2.1, 0.2)).unwrap().color, Vec3::ONE);
    let e = make(vec![uv], vec![tri(0), tri(1)])
        .err()
        .unwrap()
        .to_string();
    assert!(e.contains("1 texture coordinates for 2 triangles"), "{e}");
    let nan = Some([Vec2::NAN; 3]);
    let e = make(vec![nan, uv], vec![tri(0), tri(1)])
        .err()
        .unwrap()
        .to_string();
    assert!(
        e.contains("triangle 0") && e.contains("texture coordinate"),
        "{e}"
    );
}

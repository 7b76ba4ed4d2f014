//! Ray casting: against brute force, scale independence (1e-3, 1, 1e3), no self-intersection
//! from spawned rays, shadow rays, and the canonical scenes.

use std::path::Path;

use glam::Vec3;
use scene::{Hit, Material, Ray, Scene, TriangleDesc, dielectric, reflect};

use test_kit::Rng;

/// A glass UV sphere (material 1) over a Lambertian floor (material 0), everything scaled by
/// `scale` and moved by `shift`.
fn test_scene(scale: f32, shift: Vec3) -> Scene {
    let mut tris = Vec::new();
    let t = |p: Vec3| p * scale + shift;
    let (stacks, slices) = (24u32, 48u32);
    let c = Vec3::new(0.0, 0.55, 0.0);
    let at = |i: u32, j: u32| {
        let th = std::f32::consts::PI * i as f32 / stacks as f32;
        let ph = std::f32::consts::TAU * j as f32 / slices as f32;
        // The poles exactly (sin pi is not 0 in f32): their degenerate halves are dropped
        // instead of left as slivers facing anywhere, which would make the ball not convex.
        let s = if i == 0 || i == stacks { 0.0 } else { th.sin() };
        Vec3::new(s * ph.cos(), th.cos(), s * ph.sin())
    };
    for i in 0..stacks {
        for j in 0..slices {
            let (a, b, cc, d) = (at(i, j), at(i, j + 1), at(i + 1, j), at(i + 1, j + 1));
            for tri in [[a, d, b], [a, cc, d]] {
                tris.push(TriangleDesc {
                    positions: tri.map(|n| t(c + 0.5 * n)),
                    normals: Some(tri),
                    colors: None,
                    material: 1,
                    object: 1,
                });
            }
        }
    }
    let f = [
        Vec3::new(-3.0, 0.0, -3.0),
        Vec3::new(-3.0, 0.0, 3.0),
        Vec3::new(3.0, 0.0, 3.0),
        Vec3::new(3.0, 0.0, -3.0),
    ];
    for tri in [[f[0], f[1], f[2]], [f[0], f[2], f[3]]] {
        tris.push(TriangleDesc {
            positions: tri.map(t),
            normals: None,
            colors: None,
            material: 0,
            object: 0,
        });
    }
    let materials = vec![
        Material::Lambert {
            albedo: Vec3::splat(0.8),
        },
        Material::Dielectric {
            ior: 1.5,
            absorption: Vec3::ZERO,
            priority: 0,
        },
    ];
    Scene::from_triangles(Path::new("test"), tris, materials, vec![], vec![]).unwrap()
}

/// Up to four specular bounces from a random ray aimed at the sphere; the list of
/// (material, t, position, triangle, min barycentric) along the path.
fn path(s: &Scene, scale: f32, shift: Vec3, rng: &mut Rng) -> Vec<(u32, f32, Vec3, u32, f32)> {
    let o =
        Vec3::new(0.0, 0.55, 0.0) + 2.5 * rng.dir().abs().with_y(rng.next_f32() + 0.1).normalize();
    let target = Vec3::new(0.0, 0.55, 0.0) + 0.6 * (rng.dir() * rng.next_f32());
    let mut ray = Ray::new(o * scale + shift, (target - o).normalize());
    let mut out = Vec::new();
    let mut inside = false;
    let choose_reflect = rng.next_f32() < 0.3;
    for _ in 0..4 {
        let Some(h) = s.intersect(&ray) else { break };
        let b = h.barycentrics;
        out.push((
            h.material,
            h.t / scale,
            (h.position - shift) / scale,
            h.primitive,
            b.x.min(b.y).min(1.0 - b.x - b.y),
        ));
        if h.material != 1 {
            break;
        }
        let n = h.shading_normal;
        let (ei, et) = if inside { (1.5, 1.0) } else { (1.0, 1.5) };
        let d = match dielectric::refract(ray.direction, n, ei / et) {
            Some(t) if !choose_reflect => {
                inside = !inside;
                t
            }
            _ => reflect(ray.direction, n),
        };
        ray = h.spawn_ray(d);
    }
    out
}

#[test]
fn the_same_scene_scaled_by_1e_3_and_1e3_gives_the_same_hits() {
    let scales = [1.0f32, 1e-3, 1e3];
    let scenes: Vec<Scene> = scales.iter().map(|&k| test_scene(k, Vec3::ZERO)).collect();
    let mut compared = 0;
    for seed in 0..2000u64 {
        let paths: Vec<_> = scenes
            .iter()
            .zip(scales)
            .map(|(s, k)| path(s, k, Vec3::ZERO, &mut Rng(seed)))
            .collect();
        let reference = &paths[0];
        for p in &paths[1..] {
            // Paths diverge only if a hit lands within rounding of an edge; stop comparing there.
            for (a, b) in reference.iter().zip(p.iter()) {
                assert_eq!(a.0, b.0, "seed {seed}: material");
                assert!(
                    (a.1 - b.1).abs() <= 1e-4 * a.1.max(1e-3),
                    "seed {seed}: t {} vs {}",
                    a.1,
                    b.1
                );
                assert!((a.2 - b.2).length() <= 1e-4, "seed {seed}: position");
                if a.4 < 1e-3 || b.4 < 1e-3 {
                    break;
                }
                assert_eq!(
                    a.3, b.3,
                    "seed {seed}: triangle {a:?} {b:?} {reference:?} {p:?}"
                );
                compared += 1;
            }
            assert!(
                p.len() == reference.len() || p.iter().chain(reference).any(|h| h.4 < 1e-3),
                "seed {seed}: path lengths {reference:?} {p:?}"
            );
        }
    }
    assert!(compared > 4000, "{compared}");
}

/// Rays spawned from a convex glass sphere: reflected rays leave it for good, refracted ones
/// cross it to another triangle at a distance of the chord, at any scale and far from the origin.
/// Checked on rays from the offset origin alone (`Ray::new(h.spawn(d), d)`, which every query
/// tests against all triangles); `spawn_ray`, which leaves the hit triangle out of the queries,
/// must find the very same hits.
#[test]
fn spawned_rays_never_hit_their_own_surface() {
    let offset_only = |h: &Hit, d: Vec3| Ray::new(h.spawn(d), d);
    let mut spawned = 0;
    for (scale, shift) in [
        (1.0, Vec3::ZERO),
        (1e-3, Vec3::ZERO),
        (1e3, Vec3::ZERO),
        (1.0, Vec3::new(1000.0, -500.0, 250.0)),
    ] {
        let s = test_scene(scale, shift);
        // The ball is convex: spawn_ray's rays out of it skip it, the offset-only ones do not.
        assert_eq!(s.convex_objects(), 1, "scale {scale}");
        let c = Vec3::new(0.0, 0.55, 0.0) * scale + shift;
        let r = 0.5 * scale;
        let mut rng = Rng(7);
        for i in 0..20000 {
            // Aim at the sphere from outside, including near-grazing hits.
            let o = c + rng.dir() * 3.0 * r;
            let aim = c + rng.dir() * r * (0.9 + 0.1 * rng.next_f32());
            let ray = Ray::new(o, (aim - o).normalize());
            let Some(h) = s.intersect(&ray) else { continue };
            if h.material != 1 || !h.is_front(ray.direction) {
                continue;
            }
            // Reflection about the geometric normal, and a tangent-ish direction just above it.
            let ng = h.geometric_normal;
            let grazing =
                (ng.cross(rng.dir()).normalize() + ng * 1e-3 * rng.next_f32()).normalize();
            for d in [reflect(ray.direction, ng), grazing] {
                if d.dot(ng) <= 0.0 {
                    continue;
                }
                let again = s.intersect(&offset_only(&h, d));
                if let Some(again) = again {
                    assert!(
                        again.material != 1,
                        "case {i} scale {scale}: reflected ray hit the sphere again at t = {}",
                        again.t
                    );
                }
                assert_eq!(
                    s.intersect(&h.spawn_ray(d)),
                    again,
                    "case {i} scale {scale}"
                );
                assert_eq!(s.occluded(&h.spawn_ray(d)), s.occluded(&offset_only(&h, d)));
                spawned += 1;
            }
            // Into the sphere: the next hit is the far side, not the entry triangle.
            let d = (-ng + 0.3 * rng.dir()).normalize();
            if d.dot(ng) < 0.0 {
                let inner = s
                    .intersect(&offset_only(&h, d))
                    .expect("inside a closed sphere");
                assert_eq!(s.intersect(&h.spawn_ray(d)), Some(inner), "case {i}");
                spawned += 1;
                assert_eq!(inner.material, 1);
                assert!(
                    inner.primitive != h.primitive,
                    "case {i}: self-hit at t = {}",
                    inner.t
                );
                assert!(inner.t > 1e-3 * r, "case {i}: t = {} for r = {r}", inner.t);
            }
        }
    }
    assert!(spawned > 40_000, "{spawned} spawned rays");
}

/// Brute-force closest hit over all triangles (Moeller-Trumbore in f64).
fn brute(tris: &[[Vec3; 3]], ray: &Ray) -> Option<f64> {
    let mut best: Option<f64> = None;
    let (o, d) = (ray.origin.as_dvec3(), ray.direction.as_dvec3());
    for t in tris {
        let (v0, v1, v2) = (t[0].as_dvec3(), t[1].as_dvec3(), t[2].as_dvec3());
        let (e1, e2) = (v1 - v0, v2 - v0);
        let p = d.cross(e2);
        let det = e1.dot(p);
        if det.abs() < 1e-15 {
            continue;
        }
        let s = o - v0;
        let u = s.dot(p) / det;
        let q = s.cross(e1);
        let v = d.dot(q) / det;
        let tt = e2.dot(q) / det;
        if u >= 0.0 && v >= 0.0 && u + v <= 1.0 && tt > 0.0 && best.is_none_or(|b| tt < b) {
            best = Some(tt);
        }
    }
    best
}

#[test]
fn closest_and_any_hit_agree_with_brute_force() {
    let mut rng = Rng(3);
    let mut tris = Vec::new();
    for _ in 0..300 {
        let c = Vec3::new(rng.next_f32(), rng.next_f32(), rng.next_f32()) * 4.0 - 2.0;
        tris.push([
            c + 0.6 * rng.dir(),
            c + 0.6 * rng.dir(),
            c + 0.6 * rng.dir(),
        ]);
    }
    // Vertex colours red, green, blue: the interpolated colour is the barycentric weights.
    let rgb = [Vec3::X, Vec3::Y, Vec3::Z];
    let descs = tris
        .iter()
        .map(|&positions| TriangleDesc {
            positions,
            normals: None,
            colors: Some(rgb),
            material: 0,
            object: 0,
        })
        .collect();
    let s = Scene::from_triangles(
        Path::new("soup"),
        descs,
        vec![Material::Black],
        vec![],
        vec![],
    )
    .unwrap();
    let mut hits = 0;
    for _ in 0..3000 {
        let ray = Ray::new(rng.dir() * 3.0, rng.dir());
        let got = s.intersect(&ray).map(|h| h.t as f64);
        let want = brute(&tris, &ray);
        match (got, want) {
            (Some(g), Some(w)) => {
                hits += 1;
                assert!((g - w).abs() < 1e-4 * w.max(1.0), "{g} vs {w}");
                let h = s.intersect(&ray).unwrap();
                assert!((h.position - ray.at(h.t)).length() < 1e-5, "position");
                let tri = tris[h.primitive as usize];
                let (b1, b2) = (h.barycentrics.x, h.barycentrics.y);
                let b0 = 1.0 - b1 - b2;
                assert!((tri[0] * b0 + tri[1] * b1 + tri[2] * b2 - h.position).length() < 1e-5);
                assert!(
                    (h.color - Vec3::new(b0, b1, b2)).length() < 1e-5,
                    "{} {b0} {b1} {b2}",
                    h.color
                );
                let face = (tri[1] - tri[0]).cross(tri[2] - tri[0]).normalize();
                assert!(
                    (h.geometric_normal - face).length() < 1e-5,
                    "counter-clockwise normal"
                );
                assert_eq!(h.shading_normal, h.geometric_normal);
                // The photons' hit record is the same but for the colour.
                let mut plain = s.intersect_uncoloured(&ray).unwrap();
                assert_eq!(plain.color, Vec3::ONE);
                plain.color = h.color;
                assert_eq!(plain, h);
            }
            (None, None) => {}
            // Only edge-grazing rays may disagree; they are rare enough to count.
            (g, w) => panic!("closest hit {g:?} vs brute force {w:?}"),
        }
        // The any-hit query agrees, for the whole ray and for a segment shorter than the hit.
        assert_eq!(s.occluded(&ray), want.is_some());
        if let Some(w) = want {
            assert!(!s.occluded(&Ray::segment(ray.origin, ray.direction, (w * 0.999) as f32)));
        }
    }
    assert!(hits > 500, "{hits}");
}

#[test]
fn axis_aligned_rays_with_negative_zero_components_hit() {
    let s = test_scene(1.0, Vec3::ZERO);
    // -Vec3::Y is (-0, -1, -0).
    let h = s
        .intersect(&Ray::new(Vec3::new(2.0, 1.0, 2.0), -Vec3::Y))
        .expect("the floor");
    assert_eq!(h.material, 0);
    assert!((h.t - 1.0).abs() < 1e-6);
    assert!(s.occluded(&Ray::new(Vec3::new(2.0, 1.0, 2.0), -Vec3::Y)));
}

#[test]
fn shadow_segments_stop_at_their_target() {
    let s = test_scene(1.0, Vec3::ZERO);
    let light = Vec3::new(-2.0, 1.85, -0.75);
    // A floor point in the open sees the light; one behind the sphere does not.
    let open = s
        .intersect(&Ray::new(Vec3::new(2.0, 1.0, 2.0), -Vec3::Y))
        .unwrap();
    assert!(!s.occluded(&open.spawn_to(light)));
    let behind = light + (Vec3::new(0.0, 0.55, 0.0) - light) * 2.0;
    let below = s
        .intersect(&Ray::new(behind.with_y(0.5), -Vec3::Y))
        .unwrap();
    assert!(s.occluded(&below.spawn_to(light)));
}

fn canonical(name: &str) -> Scene {
    let p = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../scenes")
        .join(format!("{name}.gltf"));
    Scene::load(&p).unwrap()
}

#[test]
fn mirror_scene_reflects_the_floor_point_to_the_image_source() {
    let s = canonical("mirror");
    assert_eq!(s.materials.len(), 3);
    let light = s.lights[0].position;
    let image = Vec3::new(-1.5, 0.5, 0.0);
    // From a floor point, towards the image source: the mirror, then the light.
    let p = Vec3::new(0.3, 0.0, 0.2);
    let floor = s.intersect(&Ray::new(p + Vec3::Y, -Vec3::Y)).unwrap();
    assert!(s.material(&floor).receives_caustics());
    let o = floor.spawn(image - floor.position);
    let d = (image - o).normalize();
    let m = s.intersect(&Ray::new(o, d)).unwrap();
    assert_eq!(
        *s.material(&m),
        Material::Mirror {
            reflectance: Vec3::ONE
        }
    );
    assert!((m.position.x + 1.0).abs() < 1e-6);
    let r = reflect(d, m.geometric_normal);
    assert!((r - (light - m.position).normalize()).length() < 1e-5);
    assert!(!s.occluded(&m.spawn_to(light)));
}

#[test]
fn ring_and_sphere_scenes_have_their_shapes() {
    let s = canonical("ring");
    // From the centre, every horizontal ray at y = 0.2 meets the inner wall at r = 1, the
    // shading normal pointing back to the axis.
    for k in 0..64 {
        let a = k as f32 * 0.0981;
        let d = Vec3::new(a.cos(), 0.0, a.sin());
        let h = s.intersect(&Ray::new(Vec3::new(0.0, 0.2, 0.0), d)).unwrap();
        assert!(matches!(s.material(&h), Material::Mirror { .. }));
        assert!((h.t - 1.0).abs() < 1e-4, "{}", h.t);
        assert!(h.shading_normal.dot(-d) > 0.99999);
    }
    assert!(s.has_specular());
    let sp = s.specular_objects()[0];
    assert!((sp.radius - (1.0f32 + 0.2f32 * 0.2).sqrt()).abs() < 1e-4);
    let s = canonical("sphere");
    let h = s
        .intersect(&Ray::new(Vec3::new(0.0, 3.0, 0.0), -Vec3::Y))
        .unwrap();
    assert!((h.position.y - 1.05).abs() < 1e-5);
    assert!(matches!(s.material(&h), Material::Dielectric { .. }));
    let sp = s.specular_objects()[0];
    assert!(
        (sp.center - Vec3::new(0.0, 0.55, 0.0)).length() < 1e-5 && (sp.radius - 0.5).abs() < 1e-5
    );
}

/// obvhs culls BVH nodes the ray leaves before t = 1e-4 (a fixed epsilon); the scene layer
/// must still find a floor 8.6e-5 away in a scene a thousandth the size.
#[test]
fn nearby_hits_are_found_at_millimetre_scale() {
    for k in [1.0f32, 1e-3, 1e-6, 1e6] {
        let f = [
            Vec3::new(-3.0, 0.0, -3.0),
            Vec3::new(-3.0, 0.0, 3.0),
            Vec3::new(3.0, 0.0, 3.0),
            Vec3::new(3.0, 0.0, -3.0),
        ];
        let tris: Vec<TriangleDesc> = [[f[0], f[1], f[2]], [f[0], f[2], f[3]]]
            .iter()
            .map(|tri| TriangleDesc {
                positions: tri.map(|p| p * k),
                normals: None,
                colors: None,
                material: 0,
                object: 0,
            })
            .collect();
        let s = Scene::from_triangles(
            Path::new("floor"),
            tris,
            vec![Material::Black],
            vec![],
            vec![],
        )
        .unwrap();
        let d = Vec3::new(-0.5436409, -0.77108777, -0.33147892).normalize();
        let ray = Ray::new(Vec3::new(-0.11214584, 0.06666508, -0.06036166) * k, d);
        let h = s
            .intersect(&ray)
            .unwrap_or_else(|| panic!("scale {k}: missed"));
        assert!((h.t / k - 0.08645589).abs() < 1e-5, "scale {k}: {}", h.t);
        assert!(s.occluded(&ray));
    }
}

/// The canonical sphere scene under a parent node scaled by 1e-3 and by 1e3: the loader applies
/// the transform and every camera ray meets the same triangle at the scaled distance.
#[test]
fn canonical_sphere_scaled_by_a_node_transform_gives_the_same_hits() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes");
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("sphere.gltf")).unwrap()).unwrap();
    let tmp = tempfile::tempdir().unwrap();
    std::fs::copy(dir.join("sphere.bin"), tmp.path().join("sphere.bin")).unwrap();
    let reference = canonical("sphere");
    for k in [1e-3f32, 1e3] {
        let mut j = json.clone();
        let roots = j["scenes"][0]["nodes"].clone();
        let parent = j["nodes"].as_array().unwrap().len();
        j["nodes"]
            .as_array_mut()
            .unwrap()
            .push(serde_json::json!({"name": "Scale", "scale": [k, k, k], "children": roots}));
        j["scenes"][0]["nodes"] = serde_json::json!([parent]);
        let p = tmp.path().join(format!("scaled{k}.gltf"));
        std::fs::write(&p, serde_json::to_string(&j).unwrap()).unwrap();
        let s = Scene::load(&p).unwrap();
        let cam = &s.cameras[0];
        let cam0 = &reference.cameras[0];
        assert!((cam.position - cam0.position * k).length() <= 1e-5 * k);
        let mut same = 0;
        for py in (0..cam.height).step_by(7) {
            for px in (0..cam.width).step_by(7) {
                let (x, y) = (px as f32 + 0.5, py as f32 + 0.5);
                let (a, b) = (
                    reference.intersect(&cam0.ray(x, y)),
                    s.intersect(&cam.ray(x, y)),
                );
                match (a, b) {
                    (Some(a), Some(b)) => {
                        assert!(
                            (a.t - b.t / k).abs() <= 1e-4 * a.t,
                            "{} vs {}",
                            a.t,
                            b.t / k
                        );
                        assert!((a.shading_normal - b.shading_normal).length() < 1e-4);
                        let inner = a
                            .barycentrics
                            .min_element()
                            .min(1.0 - a.barycentrics.element_sum());
                        if inner > 1e-3 {
                            assert_eq!(a.primitive, b.primitive);
                            same += 1;
                        }
                    }
                    (None, None) => {}
                    (a, b) => panic!("pixel {px},{py}: {a:?} vs {b:?}"),
                }
            }
        }
        assert!(same > 3000, "{same}");
    }
}

/// Rays with NaN or infinite components miss (they pass every slab test of the SIMD node test,
/// so the traversal must not take an empty lane for a node: that once overflowed its stack).
#[test]
fn non_finite_rays_miss_without_harm() {
    let s = test_scene(1.0, Vec3::ZERO);
    let bad = [f32::NAN, f32::INFINITY, f32::NEG_INFINITY];
    let mut rays = Vec::new();
    for &x in &bad {
        rays.push(Ray::new(Vec3::new(0.0, 2.0, 0.0), Vec3::new(x, -1.0, 0.0)));
        rays.push(Ray::new(Vec3::new(0.0, 2.0, 0.0), Vec3::splat(x)));
        rays.push(Ray::new(Vec3::new(x, 2.0, 0.0), Vec3::NEG_Y));
        let mut r = Ray::new(Vec3::new(0.0, 2.0, 0.0), Vec3::NEG_Y);
        r.t_max = x;
        rays.push(r);
    }
    for r in &rays {
        let hit = s.intersect(r);
        assert!(
            hit.is_none_or(|h| h.t.is_finite() && h.position.is_finite()),
            "{r:?}"
        );
        let _ = s.occluded(r);
    }
}

//! The cognac scene means what its issue says: fractal sand of >= 100k triangles with varying
//! colour, a closed snifter of glass holding a closed volume of amber cognac that meets it by
//! priority, and a caustic that is amber-red and lies on the sand beside the glass.

use std::collections::HashMap;
use std::path::Path;

use glam::{DVec3, Vec3};
use photon_trace::{Aiming, Emitter, Sequence, Shard, trace_batch};
use scene::{Material, Scene};
use scene_gen::canonical::{COGNAC_VOLUME, cognac};
use scene_gen::snifter::SNIFTER;
use scene_gen::{Mesh, sand};

fn committed() -> Scene {
    Scene::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/cognac.gltf")).unwrap()
}

/// Every edge, by its end positions, is used once in each direction: a closed, consistently
/// wound surface (so a solid whose normals say which side is inside).
fn assert_closed(m: &Mesh, what: &str) {
    let key = |i: u32| m.positions[i as usize].to_array().map(f32::to_bits);
    let mut edges: HashMap<_, i32> = HashMap::new();
    for t in m.indices.chunks(3) {
        for k in 0..3 {
            let (a, b) = (key(t[k]), key(t[(k + 1) % 3]));
            *edges.entry((a, b)).or_default() += 1;
            *edges.entry((b, a)).or_default() -= 1;
        }
    }
    assert!(edges.values().all(|&c| c == 0), "{what}: not closed");
}

/// Signed volume of a closed mesh (positive when its normals point out).
fn volume(m: &Mesh) -> f64 {
    m.indices
        .chunks(3)
        .map(|t| {
            let v = |k: usize| m.positions[t[k] as usize].as_dvec3();
            v(0).dot(v(1).cross(v(2))) / 6.0
        })
        .sum()
}

#[test]
fn glass_and_cognac_are_closed_solids_and_the_cognac_fills_a_third_of_the_bowl() {
    let spec = cognac("cognac", 8);
    let glass = &spec.objects[1].mesh;
    let liquid = &spec.objects[2].mesh;
    assert_closed(glass, "glass");
    assert_closed(liquid, "cognac");
    let (vg, vl) = (volume(glass), volume(liquid));
    // A 3 mm wall, a stem and a foot: about 80 ml (200 g) of glass, as a real snifter.
    assert!(vg > 40e-6 && vg < 120e-6, "glass {vg} m^3");
    // The cognac's volume counts the half of the wall it overlaps; the bowl inside the rim,
    // a sphere of radius 4.2 cm cut at the rim, holds about 300 ml.
    let s = SNIFTER;
    let ri = s.bowl_radius - s.wall;
    let rim = (s.rim_radius / s.bowl_radius).acos().sin();
    let h = ri * (1.0 + rim);
    let bowl = std::f64::consts::PI * h * h * (3.0 * ri - h) / 3.0;
    assert!(vl > 0.3 * bowl && vl < 0.42 * bowl, "{vl} of {bowl}");
    // Smooth: the glass has no two normals at one point (no crease).
    let mut at: HashMap<[u32; 3], Vec3> = HashMap::new();
    for (p, n) in glass.positions.iter().zip(&glass.normals) {
        if p.x == 0.0 && p.z == 0.0 {
            continue; // the axis points of the fans
        }
        let k = p.to_array().map(f32::to_bits);
        if let Some(m) = at.insert(k, *n) {
            assert!((m - *n).length() < 1e-6, "a crease at {p}");
        }
    }
}

#[test]
fn the_committed_scene_has_its_materials_sand_and_views() {
    let s = committed();
    assert!(s.warnings().is_empty(), "{:?}", s.warnings());
    let cognac_sigma = {
        let c = COGNAC_VOLUME.attenuation_color;
        -Vec3::new(c.x.ln(), c.y.ln(), c.z.ln()) / COGNAC_VOLUME.attenuation_distance
    };
    let mut kinds = (0, 0, 0);
    for m in &s.materials {
        match *m {
            Material::Schlick { sigma, .. } => {
                assert_eq!(sigma, 0.4);
                kinds.0 += 1;
            }
            Material::Dielectric {
                ior: 1.5,
                absorption,
                priority: 2,
            } => {
                assert_eq!(absorption, Vec3::ZERO);
                kinds.1 += 1;
            }
            Material::Dielectric {
                ior: 1.36,
                absorption,
                priority: 1,
            } => {
                assert!((absorption - cognac_sigma).length() < 1e-3 * cognac_sigma.length());
                // Amber: blue absorbed most, red least.
                assert!(absorption.x < absorption.y && absorption.y < absorption.z);
                kinds.2 += 1;
            }
            ref other => {
                // glTF's default material, added by the loader, is Lambertian; nothing else.
                assert!(matches!(other, Material::Lambert { .. }), "{other:?}");
            }
        }
    }
    assert_eq!(kinds, (1, 1, 1));
    assert_eq!(s.specular_objects().len(), 2);
    let sand_triangles = s.triangle_count()
        - s.specular_objects()
            .iter()
            .map(|o| o.triangles as usize)
            .sum::<usize>();
    assert!(sand_triangles >= 100_000, "{sand_triangles}");
    assert_eq!(sand_triangles, 2 * 256 * 256);
    assert_eq!(s.degenerate_triangles(), 0);
    // 4 x 4 m of sand; dunes of centimetres.
    let (lo, hi) = s.bounds();
    assert_eq!((lo.x, lo.z, hi.x, hi.z), (-2.0, -2.0, 2.0, 2.0));
    assert!(hi.y - lo.y > 0.02 && hi.y - lo.y < 0.3);
    // The sand's colour varies and is sand-coloured (read back through the loader).
    let mut colours = Vec::new();
    for k in 0..200 {
        let x = -1.9 + 3.8 * (k as f32 * 0.618_034).fract();
        let z = -1.9 + 3.8 * (k as f32 * 0.414_213_5).fract();
        let ray = scene::Ray::new(Vec3::new(x, 1.0, z), Vec3::NEG_Y);
        let hit = s.intersect(&ray).unwrap();
        assert!(matches!(s.material(&hit), Material::Schlick { .. }));
        colours.push(hit.color);
    }
    for c in &colours {
        assert!(c.x > c.y && c.y > c.z && c.z > 0.0, "{c}");
    }
    let (dark, light) = colours
        .iter()
        .fold((f32::MAX, 0f32), |(a, b), c| (a.min(c.x), b.max(c.x)));
    assert!(light > 1.3 * dark, "{dark} .. {light}");
    // At least two views: the first sees the whole glass, the second the sand beside it.
    assert!(s.cameras.len() >= 2);
    let wide = &s.cameras[0];
    let (gmin, gmax) = s
        .specular_objects()
        .iter()
        .fold((Vec3::INFINITY, Vec3::NEG_INFINITY), |(a, b), o| {
            (a.min(o.min), b.max(o.max))
        });
    for k in 0..8 {
        let corner = Vec3::select(
            glam::BVec3::new(k & 1 != 0, k & 2 != 0, k & 4 != 0),
            gmax,
            gmin,
        );
        let d = (wide.rotation.inverse() * (corner - wide.position)).normalize();
        let tan = (0.5 * wide.yfov).tan();
        let aspect = wide.width as f32 / wide.height as f32;
        assert!(d.z < 0.0 && (d.y / -d.z).abs() < tan && (d.x / -d.z).abs() < tan * aspect);
    }
    let close = &s.cameras[1];
    let close = s
        .intersect(&close.ray(0.5 * close.width as f32, 0.5 * close.height as f32))
        .unwrap();
    assert!(matches!(s.material(&close), Material::Schlick { .. }));
    assert!(close.position.x.hypot(close.position.z) > SNIFTER.foot_radius as f32);
    // The glass stands level on the flat patch, its foot 1 mm into the sand.
    const { assert!(sand::FLAT_RADIUS > SNIFTER.foot_radius + 0.002) };
    let glass = s
        .specular_objects()
        .iter()
        .max_by(|a, b| a.radius.total_cmp(&b.radius))
        .unwrap();
    assert!((glass.min.y as f64 - (sand::level() - 0.001)).abs() < 1e-6);
}

/// Photons traced through the committed scene: where the caustic is brightest (the most flux
/// per square centimetre of sand), the light is amber-red, red well above green above blue,
/// and it lies on the sand beside the glass.
#[test]
fn the_caustic_is_amber_red_and_beside_the_glass() {
    let s = committed();
    let n = 200_000;
    let emitter = Emitter::new(&s, n, Aiming::Projected, Sequence::R2);
    let (photons, counts) = trace_batch(&s, &emitter, 7, Shard::WHOLE, 0..n);
    assert!(counts.stored > n / 4, "{counts:?}");
    let cell = 0.01f32;
    let mut flux: HashMap<(i32, i32), DVec3> = HashMap::new();
    let mut total = DVec3::ZERO;
    for p in &photons {
        assert!(p.power.is_finite() && p.power.min_element() >= 0.0);
        let k = (
            (p.position.x / cell).floor() as i32,
            (p.position.z / cell).floor() as i32,
        );
        *flux.entry(k).or_default() += p.power.as_dvec3();
        total += p.power.as_dvec3();
    }
    let mut cells: Vec<_> = flux.into_iter().collect();
    cells.sort_by(|a, b| (b.1.x + b.1.y + b.1.z).total_cmp(&(a.1.x + a.1.y + a.1.z)));
    let top: DVec3 = cells[..4].iter().map(|c| c.1).sum();
    let (g, b) = (top.y / top.x, top.z / top.x);
    eprintln!(
        "brightest 4 cm^2: rgb 1 : {g:.3} : {b:.3}; cells {:?}",
        &cells[..4]
    );
    assert!(g < 0.75 && b < 0.75 * g, "1 : {g} : {b}");
    // The brightest cell lies beside the foot, on the side away from the light.
    let ((i, j), _) = cells[0];
    let centre = Vec3::new((i as f32 + 0.5) * cell, 0.0, (j as f32 + 0.5) * cell);
    assert!(centre.length() > SNIFTER.foot_radius as f32, "{centre}");
    let away = -Vec3::new(s.lights[0].position.x, 0.0, s.lights[0].position.z);
    assert!(centre.dot(away) > 0.0);
    // Not all the light is amber: through the empty part of the bowl it stays nearly white.
    assert!(total.y / total.x > g);
}

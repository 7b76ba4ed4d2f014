//! Awkward geometry: a glass sphere touching the floor, coincident faces, degenerate triangles.

use glam::Vec3;
use photon_map::PhotonMap;
use scene::{Material, Ray, TriangleDesc};

use crate::harness::*;

const CATCH: u32 = 2;

/// A Lambertian plane 1 m under the floor, as large as the floor and of its own material:
/// photons here move away from the scene's centre (from the light, the image source, or the
/// sphere), so one stored on it came through the floor, not past its edge.
fn catch_plane(half: f32) -> [TriangleDesc; 2] {
    floor_at(-1.0, half, CATCH, 9)
}

fn lambert(a: f32) -> Material {
    Material::Lambert {
        albedo: Vec3::splat(a),
    }
}

/// Bound: a glass sphere (ior 1.5, 64 x 128 facets, smooth normals) resting on the floor, its
/// pole vertex on the floor plane: no photon goes through the floor at the contact (none on
/// a catch plane below it), every stored photon lies on the floor plane and outside the
/// sphere, the focus under the sphere holds photons, no energy created, every pixel finite.
#[test]
fn a_glass_sphere_touching_the_floor_lets_nothing_through_the_contact() {
    let mut sphere = scene_gen::shapes::uv_sphere(glam::DVec3::new(0.0, 0.5, 0.0), 0.5, 64, 128);
    let mut tris = floor_at(0.0, 3.0, 0, 0).to_vec();
    tris.extend(catch_plane(3.0));
    let m = &mut sphere;
    for t in m.indices.chunks(3) {
        let i = [t[0] as usize, t[1] as usize, t[2] as usize];
        tris.push(TriangleDesc {
            positions: i.map(|i| m.positions[i]),
            normals: Some(i.map(|i| m.normals[i])),
            colors: None,
            material: 1,
            object: 1,
        });
    }
    let camera = look_at(
        Vec3::new(0.0, 0.3, 2.0),
        Vec3::new(0.0, 0.1, 0.0),
        30.0,
        64,
        48,
    );
    let scene = scene_of(
        tris,
        vec![
            lambert(0.8),
            Material::Dielectric {
                ior: 1.5,
                absorption: Vec3::ZERO,
                priority: 0,
            },
            lambert(1.0),
        ],
        // Straight above: the light through the sphere converges on the contact.
        vec![point_light(Vec3::new(0.0, 3.0, 0.0), 10.0)],
        vec![camera],
    );
    let traced = trace(&scene, 200_000, 4);
    assert_energy_not_created(&scene, &traced, 1.0);
    let mut near_contact = 0;
    for p in &traced.photons {
        let x = p.position();
        assert!(
            x.y.abs() < 1e-6,
            "photon off the floor (through it?) at {x}"
        );
        let r = (x - Vec3::new(0.0, 0.5, 0.0)).length();
        assert!(r > 0.5 - 1e-3, "photon inside the sphere at {x}");
        if Vec3::new(x.x, 0.0, x.z).length() < 0.05 {
            near_contact += 1;
        }
    }
    eprintln!(
        "sphere on the floor: {}; {near_contact} photons within 5 cm of the contact",
        traced.stats.summary()
    );
    assert!(near_contact > 100);
    let (layers, _) = render(&scene, Some(&traced.map), settings(50, 0.05), 1);
    assert!(mean(&layers.caustic).x > 0.0);
}

/// Bound: a floor doubled by a coincident copy of another material (white and black, the
/// same triangles and the copy split differently), and a mirror quad coincident with part of
/// it: every hit is on one of them, nothing passes through (no photon on the catch plane
/// below, no eye ray reaching it), every stored photon on the floor plane, no energy created,
/// every pixel finite.
#[test]
fn coincident_faces_are_hit_one_or_the_other_never_passed_through() {
    let mut tris = floor_at(0.0, 2.0, 0, 0).to_vec();
    tris.extend(catch_plane(2.0));
    // The coincident copy, black, triangulated along the other diagonal.
    let (a, b, c, d) = (
        Vec3::new(-2.0, 0.0, -2.0),
        Vec3::new(-2.0, 0.0, 2.0),
        Vec3::new(2.0, 0.0, 2.0),
        Vec3::new(2.0, 0.0, -2.0),
    );
    tris.extend(quad([b, c, d, a], 1, 1));
    // A mirror standing on the floor, and a mirror quad lying in the floor's plane.
    tris.extend(quad(
        [
            Vec3::new(-1.0, 0.0, -1.0),
            Vec3::new(-1.0, 0.0, 1.0),
            Vec3::new(-1.0, 1.0, 1.0),
            Vec3::new(-1.0, 1.0, -1.0),
        ],
        3,
        2,
    ));
    tris.extend(quad(
        [
            Vec3::new(0.2, 0.0, -0.5),
            Vec3::new(0.2, 0.0, 0.5),
            Vec3::new(1.2, 0.0, 0.5),
            Vec3::new(1.2, 0.0, -0.5),
        ],
        3,
        3,
    ));
    let camera = look_at(
        Vec3::new(1.8, 1.6, 1.6),
        Vec3::new(-0.3, 0.0, 0.0),
        45.0,
        64,
        48,
    );
    let scene = scene_of(
        tris,
        vec![
            lambert(0.5),
            Material::Black,
            lambert(1.0),
            Material::Mirror {
                reflectance: Vec3::ONE,
            },
        ],
        vec![point_light(Vec3::new(-0.5, 0.5, 0.0), 1.0)],
        vec![camera],
    );
    let traced = trace(&scene, 100_000, 6);
    assert!(traced.stats.photons_stored > 1000);
    assert_energy_not_created(&scene, &traced, 1.0);
    for p in &traced.photons {
        let x = p.position();
        assert!(
            x.y.abs() < 1e-6,
            "photon off the floor (through it?) at {x}"
        );
    }
    let (layers, _) = render(&scene, Some(&traced.map), settings(50, 0.1), 1);
    assert!(mean(&layers.beauty).x > 0.0);
    // Eye rays straight down everywhere on the floor: they stop on it.
    for i in 0..200 {
        for j in 0..200 {
            let p = Vec3::new(-1.99 + 0.02 * i as f32, 1.5, -1.99 + 0.02 * j as f32);
            let hit = scene.intersect(&Ray::new(p, Vec3::NEG_Y)).unwrap();
            assert!(
                hit.position.y.abs() < 1e-6 && hit.material != CATCH,
                "{hit:?}"
            );
        }
    }
}

/// Bound: zero-area triangles (repeated vertices, collinear vertices, a vertex at 1e-30 from
/// an edge) and near-needles are dropped and counted (the needles above the area threshold
/// kept), non-finite vertices refused with an error, and the scene with them renders the same
/// image bit for bit as without the dropped ones; photons and pixels finite.
#[test]
fn degenerate_triangles_are_dropped_counted_and_change_nothing() {
    let mirror = [
        Vec3::new(-1.0, 0.0, -1.0),
        Vec3::new(-1.0, 0.0, 1.0),
        Vec3::new(-1.0, 1.0, 1.0),
        Vec3::new(-1.0, 1.0, -1.0),
    ];
    let mut clean = floor_at(0.0, 2.0, 0, 0).to_vec();
    clean.extend(quad(mirror, 1, 1));
    let t = |p: [Vec3; 3], material: u32| TriangleDesc {
        positions: p,
        normals: None,
        colors: None,
        material,
        object: material,
    };
    let (m0, m1, m2) = (mirror[0], mirror[1], mirror[2]);
    let degenerate = [
        t([m0, m0, m0], 1),
        t([m0, m1, m1], 1),
        t([m0, (m0 + m1) * 0.5, m1], 1),
        t([m0, m2, (m0 + m2) * 0.5 + Vec3::new(1e-30, 0.0, 0.0)], 1),
        t([Vec3::ZERO, Vec3::X, Vec3::new(0.5, 0.0, 0.0)], 0),
        t(
            [
                Vec3::new(0.3, 0.0, 0.3),
                Vec3::new(0.3, 0.0, 0.3),
                Vec3::new(0.4, 0.0, 0.2),
            ],
            0,
        ),
    ];
    // Interleaved with the good ones.
    let mut dirty = Vec::new();
    for (k, tri) in clean.iter().enumerate() {
        dirty.push(*tri);
        if let Some(d) = degenerate.get(k) {
            dirty.push(*d);
        }
    }
    dirty.extend(
        degenerate[clean.len().min(degenerate.len())..]
            .iter()
            .copied(),
    );
    let camera = look_at(
        Vec3::new(1.8, 1.6, 1.6),
        Vec3::new(-0.3, 0.0, 0.0),
        45.0,
        48,
        36,
    );
    let materials = vec![
        lambert(0.5),
        Material::Mirror {
            reflectance: Vec3::ONE,
        },
    ];
    let light = point_light(Vec3::new(-0.5, 0.5, 0.0), 1.0);
    let a = scene_of(
        clean,
        materials.clone(),
        vec![light.clone()],
        vec![camera.clone()],
    );
    let b = scene_of(
        dirty.clone(),
        materials.clone(),
        vec![light.clone()],
        vec![camera.clone()],
    );
    assert_eq!(a.degenerate_triangles(), 0);
    assert_eq!(b.degenerate_triangles(), degenerate.len());
    assert_eq!(b.triangle_count(), a.triangle_count());
    let (ta, tb) = (trace(&a, 50_000, 2), trace(&b, 50_000, 2));
    assert_energy_not_created(&b, &tb, 1.0);
    assert_eq!(
        ta.photons, tb.photons,
        "the dropped triangles changed the photons"
    );
    let map = PhotonMap::balanced_in_memory(ta.photons.clone(), 50_000);
    let (la, _) = render(&a, Some(&map), settings(50, 0.1), 1);
    let (lb, _) = render(&b, Some(&map), settings(50, 0.1), 1);
    assert_eq!(la, lb, "the dropped triangles changed the image");
    // A needle just above the area threshold is kept and rendered finite.
    let mut needle = dirty;
    needle.push(t(
        [
            Vec3::new(0.5, 0.0, 0.5),
            Vec3::new(1.5, 0.0, 0.5),
            Vec3::new(1.0, 0.0, 0.5 + 1e-6),
        ],
        0,
    ));
    let c = scene_of(
        needle,
        materials.clone(),
        vec![light.clone()],
        vec![camera.clone()],
    );
    assert_eq!(c.triangle_count(), a.triangle_count() + 1);
    render(&c, Some(&map), settings(50, 0.1), 1);
    // Non-finite vertices: an error, not a panic.
    let bad = vec![t([Vec3::ZERO, Vec3::X, Vec3::new(f32::NAN, 0.0, 1.0)], 0)];
    let err = scene::Scene::from_triangles(
        std::path::Path::new("nan"),
        bad,
        materials,
        vec![light],
        vec![camera],
    );
    assert!(err.is_err());
}

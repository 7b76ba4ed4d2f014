//! The light buffer finds the first hits the BVH finds (see `scene::light_buffer`).

use glam::Vec3;
use scene::{Hit, LightBuffer, Material, Ray, Scene};
use test_kit::Rng;
use test_kit::scenes::{floor, glass_sphere_on_floor, point_light, quad, scene};

const LIGHT: Vec3 = Vec3::new(0.3, 4.0, -0.2);

/// A glass sphere of 4k triangles over a floor, and a light above.
fn sphere_scene() -> Scene {
    glass_sphere_on_floor(32, 64, point_light(LIGHT, 1.0))
}

/// The first hit as the tracer finds it (`Scene::intersect_from`): through the buffer where
/// it covers the ray, which must be what the buffer's and the BVH's own queries give.
fn through(s: &Scene, b: &LightBuffer, ray: &Ray) -> Option<Hit> {
    let hit = s.intersect_from(Some(b), ray);
    let apart = s
        .intersect_through(b, ray)
        .unwrap_or_else(|| s.intersect_uncoloured(ray));
    assert!(same(hit, apart), "{ray:?}");
    // The projection map's probes: the material of the same hit.
    assert_eq!(
        s.material_seen_from(Some(b), ray).map(|m| m as *const _),
        s.material_seen(ray).map(|m| m as *const _)
    );
    // And whether it is specular, which a cell without specular triangles answers alone.
    assert_eq!(
        s.sees_specular_from(Some(b), ray),
        s.material_seen(ray).is_some_and(Material::is_specular),
        "{ray:?}"
    );
    hit
}

fn same(a: Option<Hit>, b: Option<Hit>) -> bool {
    match (a, b) {
        (None, None) => true,
        (Some(a), Some(b)) => {
            a.t.to_bits() == b.t.to_bits()
                && a.primitive == b.primitive
                && a.barycentrics == b.barycentrics
                && a.position == b.position
        }
        _ => false,
    }
}

/// Asserts that the ray from `light` along `d` finds through the buffer the BVH's hit.
fn finds_the_bvh_hit(s: &Scene, b: &LightBuffer, light: Vec3, d: Vec3) {
    let ray = Ray::new(light, d);
    assert!(
        same(through(s, b, &ray), s.intersect_uncoloured(&ray)),
        "direction {d}"
    );
}

/// Every triangle's vertices and two of its edges' midpoints: where rounding decides which
/// triangle a ray meets.
fn vertices_and_edges(s: &Scene) -> Vec<Vec3> {
    s.triangle_positions()
        .flat_map(|p| [p[0], p[1], p[2], 0.5 * (p[0] + p[1]), 0.5 * (p[1] + p[2])])
        .collect()
}

/// The cone from the light around the sphere (bounding radius 0.9): (axis, cosine).
fn cone() -> (Vec3, f64) {
    let to = Vec3::new(0.0, 1.0, 0.0) - LIGHT;
    (
        to.normalize(),
        (1.0 - (0.9 / to.length() as f64).powi(2)).sqrt(),
    )
}

/// The grid facing the sphere's cone.
fn buffer(s: &Scene) -> LightBuffer {
    let (axis, cos) = cone();
    s.light_buffer(LIGHT, axis, cos).expect("a buffer")
}

#[test]
fn first_hits_are_the_bvh_hits() {
    let s = sphere_scene();
    let (axis, cos) = cone();
    let b = buffer(&s);
    assert!(b.entries() > s.triangle_count());
    let mut rng = Rng(7);
    let (mut inside, mut covered, mut specular) = (0, 0, 0);
    for _ in 0..40_000 {
        // Directions around the cone's axis, some beyond the grid (left to the BVH).
        let d = (axis + 0.35 * rng.dir()).normalize();
        let ray = Ray::new(LIGHT, d);
        inside += (d.dot(axis) as f64 >= cos) as u32;
        covered += s.intersect_through(&b, &ray).is_some() as u32;
        specular += s.sees_specular_from(Some(&b), &ray) as u32;
        assert!(
            same(through(&s, &b, &ray), s.intersect_uncoloured(&ray)),
            "direction {d}"
        );
        // The raw query (the benchmarks' replay) covers the same rays, with the same hits.
        let raw = s.intersect_raw_through(&b, &ray);
        assert_eq!(raw.is_some(), s.intersect_through(&b, &ray).is_some());
        if let Some(hit) = raw {
            assert_eq!(hit, s.intersect_raw(&ray), "direction {d}");
        }
    }
    assert!(inside > 10_000, "{inside} of 40000 in the cone");
    // Both answers, many of the noes from the floor's cells alone.
    assert!(
        (10_000..covered).contains(&specular),
        "{specular} see the sphere"
    );
    assert!(covered >= inside, "{covered} covered, {inside} in the cone");
    assert!(
        covered < 40_000,
        "{covered}: directions beyond the grid go to the BVH"
    );
}

/// Rays through the vertices and edge midpoints, where rounding decides which triangle is
/// hit: the widened cells must list every candidate the BVH sees.
#[test]
fn rays_through_vertices_and_edges_find_the_same_triangle() {
    let s = sphere_scene();
    let b = buffer(&s);
    let points = vertices_and_edges(&s);
    for &q in &points {
        finds_the_bvh_hit(&s, &b, LIGHT, (q - LIGHT).normalize());
    }
    assert!(points.len() > 10_000);
}

#[test]
fn other_origins_and_bounded_rays_go_as_through_the_bvh() {
    let s = sphere_scene();
    let b = buffer(&s);
    let mut rng = Rng(9);
    for _ in 0..2000 {
        let d = (Vec3::new(0.0, 1.0, 0.0) - LIGHT + 0.5 * rng.dir()).normalize();
        let elsewhere = Ray::new(LIGHT + Vec3::new(0.01, 0.0, 0.0), d);
        assert!(same(
            through(&s, &b, &elsewhere),
            s.intersect_uncoloured(&elsewhere)
        ));
        let mut short = Ray::new(LIGHT, d);
        short.t_max = 3.0 + rng.next_f32();
        assert!(same(
            through(&s, &b, &short),
            s.intersect_uncoloured(&short)
        ));
    }
}

/// A zero axis, a NaN cosine or one outside [-1, 1]: no buffer. A cone wider than one grid can
/// face gets the cube's faces it reaches: not the opposite one.
#[test]
fn degenerate_cones_get_no_buffer_and_wide_ones_a_cube() {
    let s = sphere_scene();
    for (axis, cos) in [
        (Vec3::ZERO, 0.9),
        (Vec3::NEG_Y, f64::NAN),
        (Vec3::NEG_Y, 1.5),
        (Vec3::NEG_Y, -1.5),
    ] {
        assert!(s.light_buffer(LIGHT, axis, cos).is_none(), "{axis} {cos}");
    }
    let b = s.light_buffer(LIGHT, Vec3::NEG_Y, 0.6).expect("a buffer");
    assert!(
        s.intersect_through(&b, &Ray::new(LIGHT, Vec3::NEG_Y))
            .is_some()
    );
    assert!(s.intersect_through(&b, &Ray::new(LIGHT, Vec3::Y)).is_none());
    // 66 degrees: the face around the axis and the four beside it.
    let cube = s.light_buffer(LIGHT, Vec3::NEG_Y, 0.4).expect("a cube");
    for d in [Vec3::NEG_Y, Vec3::X, Vec3::NEG_Z, Vec3::new(1.0, 0.2, 0.0)] {
        let ray = Ray::new(LIGHT, d.normalize());
        assert!(s.intersect_through(&cube, &ray).is_some(), "{d}");
    }
    assert!(
        s.intersect_through(&cube, &Ray::new(LIGHT, Vec3::Y))
            .is_none()
    );
    // The whole sphere: all six faces.
    let all = s.light_buffer(LIGHT, Vec3::NEG_Y, -1.0).expect("a cube");
    assert!(
        s.intersect_through(&all, &Ray::new(LIGHT, Vec3::Y))
            .is_some()
    );
}

/// A light beside the glass sphere (0.1 from its surface) sees it in most of a hemisphere:
/// a cube of all six faces, whose first hits are the BVH's for random directions over the
/// whole sphere, for directions on and within rounding of the faces' edges and corners (the
/// cone's axis is z, so the cube's frame is x, y, z), and through every vertex and edge
/// midpoint.
#[test]
fn a_cube_finds_the_bvh_hits_in_every_direction() {
    let light = Vec3::new(0.0, 1.0, 0.9);
    let s = glass_sphere_on_floor(32, 64, point_light(light, 1.0));
    let b = s.light_buffer(light, Vec3::Z, -1.0).expect("a cube");
    let check = |d: Vec3| {
        assert!(
            s.intersect_through(&b, &Ray::new(light, d)).is_some(),
            "covered: {d}"
        );
        finds_the_bvh_hit(&s, &b, light, d);
    };
    let mut rng = Rng(11);
    for _ in 0..40_000 {
        check(rng.dir());
    }
    let mut edges = 0;
    for x in [-1.0f32, 0.0, 1.0] {
        for y in [-1.0f32, 0.0, 1.0] {
            for z in [-1.0f32, 0.0, 1.0] {
                let d = Vec3::new(x, y, z);
                if d == Vec3::ZERO {
                    continue;
                }
                for nudge in [0.0, 1e-7, -1e-7, 1e-5, -1e-5] {
                    let n = Vec3::new(nudge, -nudge, 0.5 * nudge);
                    check((d + n).normalize());
                    edges += 1;
                }
            }
        }
    }
    assert_eq!(edges, 26 * 5);
    let points = vertices_and_edges(&s);
    for &q in &points {
        check((q - light).normalize());
    }
    assert!(points.len() > 10_000);
}

/// Non-finite directions have a cell or none, never a panic, and miss as the BVH does.
#[test]
fn non_finite_directions_are_ordinary_inputs() {
    let s = sphere_scene();
    let b = buffer(&s);
    for d in [
        Vec3::NAN,
        Vec3::new(f32::INFINITY, 0.0, 0.0),
        Vec3::ZERO,
        Vec3::new(0.0, -f32::MIN_POSITIVE, 0.0),
    ] {
        let ray = Ray::new(LIGHT, d);
        assert!(same(through(&s, &b, &ray), s.intersect_uncoloured(&ray)));
    }
}

/// `ring`'s geometry: a light just inside a wall of long thin strips, which it sees at every
/// angle from head-on to grazing, over a floor. Each cell bounds a wide triangle's hits by its
/// plane along the cell's directions: it must never bound them above the hit.
#[test]
fn a_wall_of_strips_around_the_light_gives_the_bvh_hits() {
    let light = Vec3::new(-0.9, 0.5, 0.0);
    let segments = 256;
    let mut tris = Vec::new();
    for i in 0..segments {
        let a = |k: u32| std::f32::consts::TAU * k as f32 / segments as f32;
        let p = |k: u32, y: f32| Vec3::new(a(k).cos(), y, a(k).sin());
        let n = -Vec3::new(
            a(i).cos() + a(i + 1).cos(),
            0.0,
            a(i).sin() + a(i + 1).sin(),
        );
        tris.extend(quad(
            [p(i, 0.0), p(i + 1, 0.0), p(i + 1, 0.4), p(i, 0.4)],
            n.normalize(),
            1,
            1,
        ));
    }
    tris.extend(floor(2.0, 0.0, 0));
    let s = scene(
        tris,
        vec![
            Material::Lambert { albedo: Vec3::ONE },
            Material::Mirror {
                reflectance: Vec3::splat(0.9),
            },
        ],
        vec![point_light(light, 1.0)],
        vec![],
    );
    let b = s.light_buffer(light, -Vec3::Y, -1.0).expect("a cube");
    let mut rng = Rng(13);
    for _ in 0..40_000 {
        finds_the_bvh_hit(&s, &b, light, rng.dir());
    }
    let points = vertices_and_edges(&s);
    for &q in &points {
        for nudge in [0.0, 1e-6, -1e-6] {
            finds_the_bvh_hit(&s, &b, light, (q - light + Vec3::splat(nudge)).normalize());
        }
    }
    assert!(3 * points.len() > 7_000);
}

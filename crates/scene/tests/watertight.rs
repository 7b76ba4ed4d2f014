//! Watertightness: a ray through a shared edge or a shared vertex of a mesh hits one (or more)
//! of the triangles sharing it, never none. Checked on a floor quad split along its diagonal,
//! on the canonical floors and sphere, and on random tessellated grids (proptest), against an
//! f64 reference.

use std::collections::HashMap;
use std::path::Path;

use glam::{DVec3, Quat, Vec3};
use proptest::prelude::*;
use scene::{Material, Ray, Scene, TriangleDesc};

use test_kit::Rng;

fn scene_of(tris: &[[Vec3; 3]]) -> Scene {
    let descs = tris
        .iter()
        .map(|&positions| TriangleDesc {
            positions,
            normals: None,
            colors: None,
            material: 0,
            object: 0,
        })
        .collect();
    Scene::from_triangles(
        Path::new("mesh"),
        descs,
        vec![Material::Black],
        vec![],
        vec![],
    )
    .unwrap()
}

fn canonical(name: &str) -> Scene {
    let p = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../scenes")
        .join(format!("{name}.gltf"));
    Scene::load(&p).unwrap()
}

/// The colleague's reproduction: a quad at y = 0.5 split along its diagonal, hit straight down
/// on the diagonal.
#[test]
fn a_ray_down_the_diagonal_of_a_split_quad_hits_it() {
    let q = [
        Vec3::new(-1.0, 0.5, -1.0),
        Vec3::new(-1.0, 0.5, 1.0),
        Vec3::new(1.0, 0.5, 1.0),
        Vec3::new(1.0, 0.5, -1.0),
    ];
    // Both ways of splitting and both windings.
    for tris in [
        [[q[0], q[1], q[2]], [q[0], q[2], q[3]]],
        [[q[0], q[2], q[1]], [q[0], q[3], q[2]]],
        [[q[1], q[2], q[3]], [q[1], q[3], q[0]]],
    ] {
        let s = scene_of(&tris);
        let diagonal = tris[0][0] - tris[0][2];
        for k in [0.0f32, 0.25, -0.375, 0.7, 1e-3] {
            // A point on the diagonal (exactly representable), from above and from below.
            let p = Vec3::new(k * diagonal.x.signum(), 0.5, k * diagonal.z.signum());
            for (o, d) in [(p + Vec3::Y, -Vec3::Y), (p - Vec3::Y, Vec3::Y)] {
                let ray = Ray::new(o, d);
                let h = s
                    .intersect(&ray)
                    .unwrap_or_else(|| panic!("{tris:?}: missed at {p}"));
                assert_eq!(h.t, 1.0);
                assert!(
                    (h.position - p).abs().max_element() <= h.error,
                    "{}",
                    h.position
                );
                assert!(s.occluded(&ray), "{tris:?}: shadow ray leaks at {p}");
            }
        }
    }
}

/// The canonical floors are quads centred at the origin: the rays through their diagonals,
/// from below (nothing else is in the way).
#[test]
fn canonical_floors_have_no_leak_along_the_diagonal() {
    for (name, half) in [("mirror", 2.0f32), ("ring", 2.0), ("sphere", 3.0)] {
        let s = canonical(name);
        for k in [0.0f32, 0.5, -0.5, 0.123, -1.9] {
            for p in [Vec3::new(k, 0.0, k), Vec3::new(k, 0.0, -k)] {
                if p.abs().max_element() >= half {
                    continue;
                }
                let ray = Ray::new(p - Vec3::Y, Vec3::Y);
                let h = s
                    .intersect(&ray)
                    .unwrap_or_else(|| panic!("{name}: missed the floor at {p}"));
                assert!((h.t - 1.0).abs() < 1e-6, "{name}: {}", h.t);
                assert!(s.occluded(&Ray::segment(ray.origin, ray.direction, 1.5)));
            }
        }
    }
}

/// f64 closest hit over all triangles, inclusive of the edges (a tiny tolerance for the
/// roundoff of the f64 arithmetic itself).
fn reference(tris: &[[Vec3; 3]], ray: &Ray) -> Option<f64> {
    let (o, d) = (ray.origin.as_dvec3(), ray.direction.as_dvec3());
    let mut best: Option<f64> = None;
    for t in tris {
        let [a, b, c] = t.map(|v| v.as_dvec3());
        let n = (b - a).cross(c - a);
        let den = n.dot(d);
        if den == 0.0 {
            continue;
        }
        let tt = n.dot(a - o) / den;
        if tt <= 0.0 {
            continue;
        }
        let p = o + d * tt;
        let inside =
            |x: DVec3, y: DVec3| (y - x).cross(p - x).dot(n) >= -1e-12 * n.length_squared();
        if inside(a, b) && inside(b, c) && inside(c, a) && best.is_none_or(|bb| tt < bb) {
            best = Some(tt);
        }
    }
    best
}

/// Shared edges and interior vertices of a mesh (vertices identified by their exact bits).
struct Topology {
    /// (vertex a, vertex b, the triangles sharing the edge).
    edges: Vec<Edge>,
    /// (vertex, the triangles around it): vertices all of whose edges are shared.
    vertices: Vec<(Vec3, Vec<usize>)>,
}

/// A vertex's exact bits.
type Key = [u32; 3];
/// Its two vertices and the triangles sharing it.
type Edge = (Vec3, Vec3, Vec<usize>);

fn topology(tris: &[[Vec3; 3]]) -> Topology {
    let key = |v: Vec3| v.to_array().map(f32::to_bits);
    let mut edges: HashMap<(Key, Key), Edge> = HashMap::new();
    let mut around: HashMap<[u32; 3], (Vec3, Vec<usize>)> = HashMap::new();
    for (i, t) in tris.iter().enumerate() {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            let (a, b) = if key(a) < key(b) { (a, b) } else { (b, a) };
            edges
                .entry((key(a), key(b)))
                .or_insert((a, b, vec![]))
                .2
                .push(i);
            around.entry(key(t[k])).or_insert((t[k], vec![])).1.push(i);
        }
    }
    let open: std::collections::HashSet<[u32; 3]> = edges
        .values()
        .filter(|e| e.2.len() != 2)
        .flat_map(|e| [key(e.0), key(e.1)])
        .collect();
    let mut edges: Vec<_> = edges.into_values().filter(|e| e.2.len() == 2).collect();
    let mut vertices: Vec<_> = around
        .into_values()
        .filter(|v| !open.contains(&key(v.0)) && v.1.len() >= 3)
        .collect();
    // Deterministic order, whatever the hash map's.
    edges.sort_by_key(|x| (key(x.0), key(x.1)));
    vertices.sort_by_key(|v| key(v.0));
    Topology { edges, vertices }
}

fn normal(t: &[Vec3; 3]) -> Vec3 {
    (t[1] - t[0]).cross(t[2] - t[0]).normalize()
}

/// A direction that crosses all `faces` transversally (the same side of each, not grazing),
/// so that the faces, seen along it, cover a neighbourhood of their shared edge or vertex.
fn transverse(rng: &mut Rng, tris: &[[Vec3; 3]], faces: &[usize]) -> Option<Vec3> {
    let mean = faces.iter().map(|&f| normal(&tris[f])).sum::<Vec3>();
    let mean = mean.try_normalize()?;
    for _ in 0..20 {
        let d =
            (mean * if rng.next_f32() < 0.5 { 1.0 } else { -1.0 } + 0.8 * rng.dir()).normalize();
        let cos: Vec<f32> = faces.iter().map(|&f| normal(&tris[f]).dot(d)).collect();
        if cos.iter().all(|&c| c > 0.2) || cos.iter().all(|&c| c < -0.2) {
            return Some(d);
        }
    }
    None
}

/// Rays through shared edges and interior vertices of `tris` (as `s` holds them), each
/// crossing the faces there transversally, from a distance `far`: every one hits, at the
/// reference's distance. Returns how many rays were cast.
fn check_mesh(s: &Scene, tris: &[[Vec3; 3]], far: f32, rng: &mut Rng, rays: usize) -> usize {
    let topo = topology(tris);
    assert!(!topo.edges.is_empty(), "no shared edge");
    let mut cast = 0;
    for i in 0..rays {
        let on_vertex = !topo.vertices.is_empty() && i % 3 == 0;
        let (p, faces) = if on_vertex {
            let (v, f) = &topo.vertices[rng.below(topo.vertices.len())];
            (*v, f.clone())
        } else {
            let (a, b, f) = &topo.edges[rng.below(topo.edges.len())];
            // Exact endpoints and the midpoint as well as arbitrary points on the edge.
            let x = match i % 7 {
                0 => 0.5,
                _ => rng.next_f32(),
            };
            (*a + (*b - *a) * x, f.clone())
        };
        let Some(d) = transverse(rng, tris, &faces) else {
            continue;
        };
        let ray = Ray::new(p - d * far, d);
        let Some(want) = reference(tris, &ray) else {
            // The origin's rounding moved the ray off a boundary; not this test's concern.
            continue;
        };
        cast += 1;
        let got = s.intersect(&ray).unwrap_or_else(|| {
            panic!(
                "ray {i} through {} {p} (faces {faces:?}): missed, reference t = {want}; {ray:?}",
                if on_vertex { "vertex" } else { "edge" }
            )
        });
        let tol = 1e-5 * (far as f64 + ray.origin.abs().max_element() as f64);
        assert!(
            (got.t as f64 - want).abs() <= tol,
            "ray {i}: t = {} vs reference {want}",
            got.t
        );
        assert!(s.occluded(&ray), "ray {i}: shadow ray leaks through {p}");
    }
    cast
}

/// The canonical floors and the glass sphere of `sphere` (a closed UV sphere: every edge and
/// every vertex, the poles' fans included, is shared).
#[test]
fn rays_through_shared_edges_and_vertices_of_the_canonical_meshes_hit() {
    let mut rng = Rng(11);
    for name in ["mirror", "ring", "sphere"] {
        let s = canonical(name);
        let all: Vec<[Vec3; 3]> = s.triangle_positions().collect();
        let cast = check_mesh(&s, &all, 5.0, &mut rng, 3000);
        assert!(cast > 2000, "{name}: only {cast} rays");
    }
}

/// An n x n grid of cells, each split into two triangles along a random diagonal, under a
/// random rotation, scale and shift: its shared edges and vertices at arbitrary
/// (non-representable) coordinates.
fn grid(n: usize, rot: Quat, scale: f32, shift: Vec3, rng: &mut Rng) -> Vec<[Vec3; 3]> {
    let p = |i: usize, j: usize| {
        let local = Vec3::new(i as f32 / n as f32 - 0.5, 0.0, j as f32 / n as f32 - 0.5);
        rot * local * scale + shift
    };
    let mut tris = Vec::new();
    for i in 0..n {
        for j in 0..n {
            let (a, b, c, d) = (p(i, j), p(i + 1, j), p(i + 1, j + 1), p(i, j + 1));
            if rng.next_f32() < 0.5 {
                tris.push([a, c, b]);
                tris.push([a, d, c]);
            } else {
                tris.push([a, d, b]);
                tris.push([b, d, c]);
            }
        }
    }
    tris
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn rays_through_shared_edges_and_vertices_of_a_grid_hit(
        seed in any::<u64>(),
        axis in (-1.0f32..1.0, -1.0f32..1.0, -1.0f32..1.0),
        angle in 0.0f32..6.3,
        log_scale in -3.0f32..3.0,
        shift in (-1.0f32..1.0, -1.0f32..1.0, -1.0f32..1.0),
        n in 2usize..7,
    ) {
        let axis = Vec3::new(axis.0, axis.1, axis.2).try_normalize().unwrap_or(Vec3::Y);
        let scale = 10f32.powf(log_scale);
        let shift = Vec3::new(shift.0, shift.1, shift.2) * scale;
        let mut rng = Rng(seed);
        let tris = grid(n, Quat::from_axis_angle(axis, angle), scale, shift, &mut rng);
        let s = scene_of(&tris);
        // The scene holds the same coordinates (its internal scale is a power of two).
        let mut held: Vec<[Vec3; 3]> = s.triangle_positions().collect();
        let mut given = tris.clone();
        let order = |t: &[Vec3; 3]| t.map(|v| v.to_array().map(f32::to_bits));
        held.sort_by_key(order);
        given.sort_by_key(order);
        prop_assert_eq!(held, given);
        let cast = check_mesh(&s, &tris, 2.0 * scale, &mut rng, 300);
        prop_assert!(cast > 200, "only {} rays", cast);
    }
}

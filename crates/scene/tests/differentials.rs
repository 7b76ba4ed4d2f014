//! Ray differentials through mirrors and glass, against the geometry they stand for: the
//! unfolded path of a flat mirror, Snell's law through a slab, finite differences of traced
//! rays, and finiteness at grazing angles and through total internal reflection.

use glam::Vec3;
use scene::specular::{self, Scattering};
use scene::{
    Camera, Footprint, Hit, Material, MediumStack, Ray, RayDifferential, Scene, TriangleDesc,
};

/// A quad whose object is its material.
fn quad(c: [Vec3; 4], n: Vec3, material: u32) -> [TriangleDesc; 2] {
    test_kit::scenes::quad(c, n, material, material)
}

fn floor(y: f32, half: f32, material: u32) -> [TriangleDesc; 2] {
    test_kit::scenes::floor(half, y, material)
}

/// A 640 x 480 camera at `eye` looking at `target` (y up).
fn look_at(eye: Vec3, target: Vec3, yfov_deg: f32) -> Camera {
    test_kit::scenes::look_at("c", eye, target, yfov_deg, 640, 480)
}

fn scene(tris: Vec<TriangleDesc>, materials: Vec<Material>) -> Scene {
    test_kit::scenes::scene(tris, materials, vec![], vec![])
}

/// Follows the eye ray through (px, py) with its differential, taking at each specular
/// surface the branch `pick` chooses (true: refraction when there is one), to the first
/// receiver. Returns the receiver hit, its differential and the path length.
fn follow(
    s: &Scene,
    cam: &Camera,
    px: f32,
    py: f32,
    refract: bool,
) -> Option<(Hit, RayDifferential, f32)> {
    let (mut ray, mut diff) = cam.ray_differential(px, py);
    let mut media = MediumStack::new();
    let mut length = 0.0;
    for _ in 0..16 {
        let hit = s.intersect(&ray)?;
        length += hit.t;
        let at = diff.at_hit(ray.direction, hit.t, hit.geometric_normal)?;
        let material = s.material(&hit);
        let Some(sc) = specular::scatter(material, &hit, ray.direction, &media) else {
            return Some((hit, at, length));
        };
        let dn = s.shading_normal_derivatives(&hit, at.dp);
        let (branch, next_media) = match &sc {
            Scattering::Pass { .. } => panic!("no nested media here"),
            Scattering::Mirror(b) => (*b, media),
            Scattering::Dielectric(b) => match (&b.refracted, refract) {
                (Some(t), true) => (*t, b.media(t, &media)),
                _ => (b.reflected, media),
            },
        };
        diff = branch.differential(ray.direction, &at, &hit, dn)?;
        media = next_media;
        ray = Ray::new(hit.spawn(branch.direction), branch.direction);
    }
    None
}

/// The hit point's derivatives by central differences of traced rays (same branches).
fn finite_difference(s: &Scene, cam: &Camera, px: f32, py: f32, refract: bool) -> [Vec3; 2] {
    let h = 0.25;
    let at = |x: f32, y: f32| follow(s, cam, x, y, refract).unwrap().0.position;
    [
        (at(px + h, py) - at(px - h, py)) / (2.0 * h),
        (at(px, py + h) - at(px, py - h)) / (2.0 * h),
    ]
}

fn close(a: Vec3, b: Vec3, rel: f32) -> bool {
    (a - b).length() <= rel * a.length().max(b.length())
}

#[test]
fn a_flat_mirror_keeps_the_footprint_of_the_unfolded_path() {
    // A vertical mirror at x = -1 and the floor y = 0: seen in the mirror, the floor point's
    // footprint is the one a camera at the mirrored eye would see directly, at the path's
    // whole length: solid angle times length squared over the cosine at the floor.
    let mut tris = floor(0.0, 4.0, 0).to_vec();
    tris.extend(quad(
        [
            Vec3::new(-1.0, 0.0, -2.0),
            Vec3::new(-1.0, 3.0, -2.0),
            Vec3::new(-1.0, 3.0, 2.0),
            Vec3::new(-1.0, 0.0, 2.0),
        ],
        Vec3::X,
        1,
    ));
    let s = scene(
        tris,
        vec![
            Material::Lambert { albedo: Vec3::ONE },
            Material::Mirror {
                reflectance: Vec3::ONE,
            },
        ],
    );
    let cam = look_at(Vec3::new(1.5, 1.2, 0.3), Vec3::new(-1.0, 0.6, 0.0), 40.0);
    let mut checked = 0;
    for (px, py) in [
        (320.5, 240.5),
        (200.5, 300.5),
        (450.5, 350.5),
        (330.5, 420.5),
    ] {
        let first = s.intersect(&cam.ray(px, py)).unwrap();
        let Some((hit, diff, length)) = follow(&s, &cam, px, py, false) else {
            continue;
        };
        if first.material != 1 || hit.material != 0 {
            continue;
        }
        let (_, d0) = cam.ray_differential(px, py);
        let solid_angle = d0.dd[0].cross(d0.dd[1]).length();
        // The angle at the floor of the ray arriving from the mirror point.
        let arriving = (hit.position - first.position).normalize();
        let cos = arriving.y.abs();
        let expect = solid_angle * length * length / cos;
        let f = Footprint::new(hit.position, &diff).unwrap();
        assert!(
            (f.area / expect - 1.0).abs() < 2e-3,
            "pixel ({px}, {py}): {} vs {expect}",
            f.area
        );
        let fd = finite_difference(&s, &cam, px, py, false);
        assert!(close(fd[0], diff.dp[0], 1e-2) && close(fd[1], diff.dp[1], 1e-2));
        checked += 1;
    }
    assert!(checked >= 2, "too few pixels saw the floor in the mirror");
}

#[test]
fn a_refracting_slab_scales_the_footprint_as_snell_says() {
    // Looking straight down through a glass slab (index n, thickness T) at the floor: in the
    // paraxial limit the rays spread over a + T/n + b instead of a + T + b.
    let (n, a, thickness, b) = (1.5f32, 1.0f32, 0.4f32, 0.3f32);
    let top = b + thickness;
    let mut tris = floor(0.0, 4.0, 0).to_vec();
    // The slab: a closed box with outward normals.
    let (lo, hi) = (Vec3::new(-2.0, b, -2.0), Vec3::new(2.0, top, 2.0));
    let c =
        |x: usize, y: usize, z: usize| Vec3::new([lo.x, hi.x][x], [lo.y, hi.y][y], [lo.z, hi.z][z]);
    for (q, nrm) in [
        ([c(0, 0, 0), c(0, 0, 1), c(0, 1, 1), c(0, 1, 0)], -Vec3::X),
        ([c(1, 0, 0), c(1, 1, 0), c(1, 1, 1), c(1, 0, 1)], Vec3::X),
        ([c(0, 0, 0), c(1, 0, 0), c(1, 0, 1), c(0, 0, 1)], -Vec3::Y),
        ([c(0, 1, 0), c(0, 1, 1), c(1, 1, 1), c(1, 1, 0)], Vec3::Y),
        ([c(0, 0, 0), c(0, 1, 0), c(1, 1, 0), c(1, 0, 0)], -Vec3::Z),
        ([c(0, 0, 1), c(1, 0, 1), c(1, 1, 1), c(0, 1, 1)], Vec3::Z),
    ] {
        tris.extend(quad(q, nrm, 1));
    }
    let s = scene(
        tris,
        vec![
            Material::Lambert { albedo: Vec3::ONE },
            Material::Dielectric {
                ior: n,
                absorption: Vec3::ZERO,
                priority: 0,
            },
        ],
    );
    let eye = Vec3::new(0.05, top + a, 0.03);
    let cam = look_at(eye, eye - Vec3::Y + Vec3::new(1e-4, 0.0, 0.0), 30.0);
    let (px, py) = (320.5, 240.5);
    let (hit, diff, _) = follow(&s, &cam, px, py, true).unwrap();
    assert_eq!(hit.material, 0);
    let (_, d0) = cam.ray_differential(px, py);
    let solid_angle = d0.dd[0].cross(d0.dd[1]).length();
    let spread = a + thickness / n + b;
    let f = Footprint::new(hit.position, &diff).unwrap();
    let expect = solid_angle * spread * spread;
    assert!(
        (f.area / expect - 1.0).abs() < 1e-3,
        "{} vs {expect}",
        f.area
    );
    let unrefracted = solid_angle * (a + thickness + b).powi(2);
    assert!(f.area < 0.9 * unrefracted);
    // Obliquely, against finite differences of traced rays.
    let cam = look_at(eye, Vec3::new(1.0, 0.0, 0.4), 50.0);
    for (px, py) in [(320.5, 240.5), (100.5, 400.5), (500.5, 100.5)] {
        let (hit, diff, _) = follow(&s, &cam, px, py, true).unwrap();
        assert_eq!(hit.material, 0);
        let fd = finite_difference(&s, &cam, px, py, true);
        assert!(
            close(fd[0], diff.dp[0], 1e-2) && close(fd[1], diff.dp[1], 1e-2),
            "({px}, {py}): {fd:?} vs {:?}",
            diff.dp
        );
    }
}

fn smooth_sphere(
    centre: Vec3,
    r: f32,
    rings: u32,
    segments: u32,
    material: u32,
) -> Vec<TriangleDesc> {
    test_kit::scenes::smooth_sphere(centre, r, rings, segments, material, material)
}

#[test]
fn a_smooth_glass_sphere_focuses_differentials_as_it_focuses_rays() {
    // Through a finely tessellated glass ball the interpolated normals' derivatives are what
    // bends the differential: the footprint on the floor follows finite differences of the
    // traced rays, and differs from what flat facets would give.
    let mut tris = floor(0.0, 6.0, 0).to_vec();
    tris.extend(smooth_sphere(Vec3::new(0.0, 0.6, 0.0), 0.5, 96, 192, 1));
    let s = scene(
        tris,
        vec![
            Material::Lambert { albedo: Vec3::ONE },
            Material::Dielectric {
                ior: 1.5,
                absorption: Vec3::ZERO,
                priority: 0,
            },
        ],
    );
    let cam = look_at(Vec3::new(0.2, 2.5, 0.15), Vec3::new(0.0, 0.0, 0.0), 30.0);
    let mut checked = 0;
    for (px, py) in [
        (320.5, 240.5),
        (300.5, 220.5),
        (340.5, 260.5),
        (330.5, 230.5),
    ] {
        let Some((hit, diff, _)) = follow(&s, &cam, px, py, true) else {
            continue;
        };
        if hit.material != 0 {
            continue;
        }
        let fd = finite_difference(&s, &cam, px, py, true);
        assert!(
            close(fd[0], diff.dp[0], 0.05) && close(fd[1], diff.dp[1], 0.05),
            "({px}, {py}): {fd:?} vs {:?}",
            diff.dp
        );
        checked += 1;
    }
    assert!(checked >= 2);
}

#[test]
fn differentials_stay_finite_at_grazing_angles_and_through_total_internal_reflection() {
    // A glass slab seen almost edge-on, and rays inside it reflected totally at its faces:
    // every differential is finite or refused (None), never Inf or NaN.
    let mut tris = floor(0.0, 50.0, 0).to_vec();
    tris.extend(smooth_sphere(Vec3::new(0.0, 0.6, 0.0), 0.5, 24, 48, 1));
    let s = scene(
        tris,
        vec![
            Material::Lambert { albedo: Vec3::ONE },
            Material::Dielectric {
                ior: 2.4,
                absorption: Vec3::ZERO,
                priority: 0,
            },
        ],
    );
    let cam = look_at(Vec3::new(0.0, 0.601, 6.0), Vec3::new(0.0, 0.6, 0.0), 60.0);
    let mut footprints = 0;
    for py in (0..480).step_by(7) {
        for px in (0..640).step_by(11) {
            for refract in [true, false] {
                if let Some((hit, diff, _)) =
                    follow(&s, &cam, px as f32 + 0.5, py as f32 + 0.5, refract)
                {
                    assert!(diff.is_finite());
                    if let Some(f) = Footprint::new(hit.position, &diff) {
                        assert!(f.area.is_finite() && f.area > 0.0 && f.circumradius.is_finite());
                        footprints += 1;
                    }
                }
            }
        }
    }
    assert!(footprints > 1000, "{footprints}");
}

//! Photons through overlapping dielectric solids of equal priority (the most recently entered
//! one is the medium where they overlap): leaving the first solid inside the second is no
//! boundary at all, so the light reaching the floor is that of three interfaces in closed form.

use glam::Vec3;
use photon_trace::rng::PhotonRng;
use photon_trace::{Fate, trace_photon};
use scene::{Light, LightKind, Material, Scene, TriangleDesc};

/// A closed axis-aligned box with outward normals.
fn cuboid(lo: Vec3, hi: Vec3, material: u32, object: u32) -> Vec<TriangleDesc> {
    let c =
        |x: usize, y: usize, z: usize| Vec3::new([lo.x, hi.x][x], [lo.y, hi.y][y], [lo.z, hi.z][z]);
    let quads = [
        [c(0, 0, 0), c(0, 0, 1), c(0, 1, 1), c(0, 1, 0)],
        [c(1, 0, 0), c(1, 1, 0), c(1, 1, 1), c(1, 0, 1)],
        [c(0, 0, 0), c(1, 0, 0), c(1, 0, 1), c(0, 0, 1)],
        [c(0, 1, 0), c(0, 1, 1), c(1, 1, 1), c(1, 1, 0)],
        [c(0, 0, 0), c(0, 1, 0), c(1, 1, 0), c(1, 0, 0)],
        [c(0, 0, 1), c(1, 0, 1), c(1, 1, 1), c(0, 1, 1)],
    ];
    let t = |p: [Vec3; 3]| TriangleDesc {
        positions: p,
        normals: None,
        colors: None,
        material,
        object,
    };
    quads
        .iter()
        .flat_map(|q| [t([q[0], q[1], q[2]]), t([q[0], q[2], q[3]])])
        .collect()
}

#[test]
fn leaving_a_solid_inside_an_equal_priority_solid_entered_later_does_not_refract() {
    // Solid a (ior 3) over solid b (ior 1.2), overlapping for y in [0.8, 0.9], both priority
    // 0, above a white Lambertian floor. Straight down: air/a at y = 1, a/b at 0.9 (b entered
    // last, so b is the medium in the overlap), a's bottom at 0.8 lies inside b (no boundary),
    // b/air at 0.5. Reflected photons go straight back up and meet the same interfaces (the
    // a/b one at 0.8 then, the most recently entered solid being a), so the floor receives
    // the incoherent stack of three interfaces of reflectances R_i = ((n - n')/(n + n'))^2.
    let floor = {
        let (a, b, c, d) = (
            Vec3::new(-2.0, 0.0, -2.0),
            Vec3::new(-2.0, 0.0, 2.0),
            Vec3::new(2.0, 0.0, 2.0),
            Vec3::new(2.0, 0.0, -2.0),
        );
        let t = |p: [Vec3; 3]| TriangleDesc {
            positions: p,
            normals: None,
            colors: None,
            material: 0,
            object: 0,
        };
        vec![t([a, b, c]), t([a, c, d])]
    };
    let mut tris = floor;
    tris.extend(cuboid(
        Vec3::new(-1.0, 0.8, -1.0),
        Vec3::new(1.0, 1.0, 1.0),
        1,
        1,
    ));
    tris.extend(cuboid(
        Vec3::new(-0.9, 0.5, -0.9),
        Vec3::new(0.9, 0.9, 0.9),
        2,
        2,
    ));
    let glass = |ior: f32| Material::Dielectric {
        ior,
        absorption: Vec3::ZERO,
        priority: 0,
    };
    let light = Light {
        name: "l".into(),
        position: Vec3::new(0.1, 2.0, 0.05),
        intensity: Vec3::ONE,
        kind: LightKind::Point,
    };
    let scene = Scene::from_triangles(
        std::path::Path::new("overlapping solids"),
        tris,
        vec![
            Material::Lambert { albedo: Vec3::ONE },
            glass(3.0),
            glass(1.2),
        ],
        vec![light],
        vec![],
    )
    .unwrap();
    let r = |a: f64, b: f64| ((a - b) / (a + b)).powi(2);
    let (r1, r2, r3) = (r(1.0, 3.0), r(3.0, 1.2), r(1.2, 1.0));
    // Two interfaces, then the third: T = T1 T2 / (1 - R1 R2), and R seen from below.
    let t12 = (1.0 - r1) * (1.0 - r2) / (1.0 - r1 * r2);
    let r12_below = r2 + (1.0 - r2).powi(2) * r1 / (1.0 - r1 * r2);
    let expected = t12 * (1.0 - r3) / (1.0 - r12_below * r3);
    let n = 50_000u64;
    let (mut s, mut s2) = (0.0f64, 0.0f64);
    for k in 0..n {
        let mut rng = PhotonRng::new(9, k);
        let o = Vec3::new(0.1, 2.0, 0.05);
        match trace_photon(&scene, o, Vec3::NEG_Y, Vec3::ONE, &mut rng) {
            Fate::Stored(c) => {
                assert!(c.power.is_finite() && c.position.y.abs() < 1e-5);
                assert!(c.incoming.y > 0.999, "incoming {}", c.incoming);
                let p = c.power.x as f64;
                s += p;
                s2 += p * p;
            }
            Fate::Escaped | Fate::Absorbed => {}
            other => panic!("unexpected fate {other:?}"),
        }
    }
    let m = s / n as f64;
    let e = ((s2 / n as f64 - m * m) / n as f64).sqrt();
    eprintln!("transmitted {m} +- {e}, closed form {expected}");
    assert!((m - expected).abs() < 4.0 * e, "{m} +- {e} vs {expected}");
    // A fourth interface (3.0/1.2 at a's bottom) would take about R2 = 18% more: resolved.
    assert!(e < 0.02 * expected);
}

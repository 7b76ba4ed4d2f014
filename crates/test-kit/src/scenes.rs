//! Small scenes built in code: quads, floors, boxes and smooth spheres as triangles, cameras
//! looking at a point, point lights.

use std::path::Path;

use glam::{Mat3, Quat, Vec3};
use scene::{Camera, Light, LightKind, Material, Scene, TriangleDesc};

/// Two triangles for the quad `c[0] c[1] c[2] c[3]` (in order) with vertex normal `n`.
pub fn quad(c: [Vec3; 4], n: Vec3, material: u32, object: u32) -> [TriangleDesc; 2] {
    let t = |a, b, d| TriangleDesc {
        positions: [a, b, d],
        normals: Some([n; 3]),
        colors: None,
        material,
        object,
    };
    [t(c[0], c[1], c[2]), t(c[0], c[2], c[3])]
}

/// The square floor |x|, |z| <= `half` at height `y`, normal +y (object 0).
pub fn floor(half: f32, y: f32, material: u32) -> [TriangleDesc; 2] {
    quad(
        [
            Vec3::new(-half, y, -half),
            Vec3::new(-half, y, half),
            Vec3::new(half, y, half),
            Vec3::new(half, y, -half),
        ],
        Vec3::Y,
        material,
        0,
    )
}

/// A closed axis-aligned box with outward normals (a solid, for dielectrics).
pub fn cuboid(lo: Vec3, hi: Vec3, material: u32, object: u32) -> Vec<TriangleDesc> {
    let c = |i: usize| {
        Vec3::new(
            if i & 1 == 0 { lo.x } else { hi.x },
            if i & 2 == 0 { lo.y } else { hi.y },
            if i & 4 == 0 { lo.z } else { hi.z },
        )
    };
    let faces = [
        ([0, 2, 6, 4], -Vec3::X),
        ([1, 5, 7, 3], Vec3::X),
        ([0, 4, 5, 1], -Vec3::Y),
        ([2, 3, 7, 6], Vec3::Y),
        ([0, 1, 3, 2], -Vec3::Z),
        ([4, 6, 7, 5], Vec3::Z),
    ];
    faces
        .iter()
        .flat_map(|(v, n)| quad([c(v[0]), c(v[1]), c(v[2]), c(v[3])], *n, material, object))
        .collect()
}

/// A UV sphere of `rings` x `segments` with smooth (radial) vertex normals, outward.
pub fn smooth_sphere(
    centre: Vec3,
    r: f32,
    rings: u32,
    segments: u32,
    material: u32,
    object: u32,
) -> Vec<TriangleDesc> {
    let v = |i: u32, j: u32| {
        let (t, p) = (
            std::f32::consts::PI * i as f32 / rings as f32,
            std::f32::consts::TAU * j as f32 / segments as f32,
        );
        // The poles exactly (sin pi is not 0 in f32): their degenerate triangles are dropped
        // below instead of kept as slivers facing anywhere.
        let s = if i == 0 || i == rings { 0.0 } else { t.sin() };
        Vec3::new(s * p.cos(), t.cos(), s * p.sin())
    };
    let mut tris = Vec::new();
    for i in 0..rings {
        for j in 0..segments {
            let (a, b, c, d) = (v(i, j), v(i + 1, j), v(i + 1, j + 1), v(i, j + 1));
            for t in [[a, c, b], [a, d, c]] {
                if (t[1] - t[0]).cross(t[2] - t[0]).length() > 1e-9 {
                    tris.push(TriangleDesc {
                        positions: t.map(|n| centre + r * n),
                        normals: Some(t),
                        colors: None,
                        material,
                        object,
                    });
                }
            }
        }
    }
    tris
}

/// A `w` x `h` perspective camera at `eye` looking at `target`, y up.
pub fn look_at(name: &str, eye: Vec3, target: Vec3, yfov_deg: f32, w: u32, h: u32) -> Camera {
    let f = (target - eye).normalize();
    let r = f.cross(Vec3::Y).normalize();
    let u = r.cross(f);
    Camera {
        name: name.into(),
        position: eye,
        rotation: Quat::from_mat3(&Mat3::from_cols(r, u, -f)),
        yfov: yfov_deg.to_radians(),
        width: w,
        height: h,
    }
}

/// A white point light of `intensity` W/sr.
pub fn point_light(position: Vec3, intensity: f32) -> Light {
    Light {
        name: "light".into(),
        position,
        intensity: Vec3::splat(intensity),
        kind: LightKind::Point,
    }
}

/// A scene of these triangles, materials (indexed by the triangles), lights and cameras.
pub fn scene(
    tris: Vec<TriangleDesc>,
    materials: Vec<Material>,
    lights: Vec<Light>,
    cameras: Vec<Camera>,
) -> Scene {
    Scene::from_triangles(Path::new("test"), tris, materials, lights, cameras)
        .expect("a test scene")
}

/// A glass sphere (radius 0.8 at height 1, `rings` x `segments`, material 1) over a white
/// Lambertian floor 10 wide (material 0), lit by `light`.
pub fn glass_sphere_on_floor(rings: u32, segments: u32, light: Light) -> Scene {
    let mut tris = smooth_sphere(Vec3::new(0.0, 1.0, 0.0), 0.8, rings, segments, 1, 1);
    tris.extend(floor(5.0, 0.0, 0));
    let glass = Material::Dielectric {
        ior: 1.5,
        absorption: Vec3::ZERO,
        priority: 0,
    };
    scene(
        tris,
        vec![Material::Lambert { albedo: Vec3::ONE }, glass],
        vec![light],
        vec![],
    )
}

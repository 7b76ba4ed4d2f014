//! The scenes of SCENES.md, to its numbers.

use glam::{DVec3, Vec3};

use crate::shapes::{annulus, cylinder, quad, uv_sphere};
use crate::{MaterialSpec, ObjectSpec, SceneSpec};

/// Receiver variants: the Lambertian one, then Schlick at these sigmas.
pub const SIGMAS: [(&str, f32); 4] = [("s1", 1.0), ("s0.3", 0.3), ("s0.1", 0.1), ("s0.03", 0.03)];

fn floor(half: f64, material: MaterialSpec) -> ObjectSpec {
    ObjectSpec {
        name: "Floor".into(),
        mesh: quad(
            DVec3::new(-half, 0.0, -half),
            DVec3::new(0.0, 0.0, 2.0 * half),
            DVec3::new(2.0 * half, 0.0, 0.0),
            DVec3::Y,
        ),
        material,
        double_sided: true,
    }
}

fn receiver(color: f32, sigma: Option<f32>) -> MaterialSpec {
    match sigma {
        None => MaterialSpec::Lambert {
            name: "Floor".into(),
            color,
        },
        Some(sigma) => MaterialSpec::Schlick {
            name: "Floor".into(),
            color,
            sigma,
        },
    }
}

pub fn mirror(name: &str, floor_material: MaterialSpec) -> SceneSpec {
    SceneSpec {
        name: name.into(),
        objects: vec![
            floor(2.0, floor_material),
            ObjectSpec {
                name: "Mirror".into(),
                mesh: quad(
                    DVec3::new(-1.0, 0.0, -1.0),
                    DVec3::new(0.0, 1.0, 0.0),
                    DVec3::new(0.0, 0.0, 2.0),
                    DVec3::X,
                ),
                material: MaterialSpec::Mirror {
                    name: "Mirror".into(),
                    reflectance: 1.0,
                },
                double_sided: false,
            },
        ],
        light_position: Vec3::new(-0.5, 0.5, 0.0),
        light_w_per_sr: 1.0,
        eye: Vec3::new(1.8, 1.6, 1.6),
        look_at: Vec3::new(-0.3, 0.0, 0.0),
        yfov_degrees: 45.0,
        width: 512,
        height: 384,
    }
}

pub fn ring(name: &str, sigma: Option<f32>) -> SceneSpec {
    let mut black = cylinder(1.02, 0.0, 0.4, 512, false);
    black.extend(&annulus(1.0, 1.02, 0.4, 512, true));
    SceneSpec {
        name: name.into(),
        objects: vec![
            floor(2.0, receiver(0.8, sigma)),
            ObjectSpec {
                name: "RingInner".into(),
                mesh: cylinder(1.0, 0.0, 0.4, 512, true),
                material: MaterialSpec::Mirror {
                    name: "RingMirror".into(),
                    reflectance: 0.9,
                },
                double_sided: true,
            },
            ObjectSpec {
                name: "RingOuter".into(),
                mesh: black,
                material: MaterialSpec::Black {
                    name: "Black".into(),
                },
                double_sided: true,
            },
        ],
        light_position: Vec3::new(-0.9, 0.5, 0.0),
        light_w_per_sr: 5.0,
        eye: Vec3::new(0.0, 2.4, 1.8),
        look_at: Vec3::new(0.0, 0.0, 0.1),
        yfov_degrees: 45.0,
        width: 640,
        height: 480,
    }
}

pub fn sphere(name: &str, sigma: Option<f32>) -> SceneSpec {
    SceneSpec {
        name: name.into(),
        objects: vec![
            floor(3.0, receiver(0.8, sigma)),
            ObjectSpec {
                name: "Glass".into(),
                mesh: uv_sphere(DVec3::new(0.0, 0.55, 0.0), 0.5, 128, 256),
                material: MaterialSpec::Glass {
                    name: "Glass".into(),
                    ior: 1.5,
                },
                double_sided: true,
            },
        ],
        light_position: Vec3::new(-2.0, 1.85, -0.75),
        light_w_per_sr: 20.0,
        eye: Vec3::new(0.0, 1.8, 3.0),
        look_at: Vec3::new(0.3, 0.2, 0.0),
        yfov_degrees: 45.0,
        width: 640,
        height: 480,
    }
}

/// Every canonical scene: mirror, mirror-schlick, ring and its variants, sphere and its variants.
pub fn canonical() -> Vec<SceneSpec> {
    let mut v = vec![
        mirror(
            "mirror",
            MaterialSpec::Lambert {
                name: "Floor".into(),
                color: 0.5,
            },
        ),
        mirror(
            "mirror-schlick",
            MaterialSpec::Schlick {
                name: "Floor".into(),
                color: 0.5,
                sigma: 0.2,
            },
        ),
        ring("ring", None),
    ];
    v.extend(
        SIGMAS
            .iter()
            .map(|(s, sigma)| ring(&format!("ring-{s}"), Some(*sigma))),
    );
    v.push(sphere("sphere", None));
    v.extend(
        SIGMAS
            .iter()
            .map(|(s, sigma)| sphere(&format!("sphere-{s}"), Some(*sigma))),
    );
    v
}

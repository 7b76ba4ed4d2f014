//! The scenes of docs/scenes.md, to its numbers.

use glam::{DVec3, Vec3};

use crate::revolve::revolve;
use crate::shapes::{annulus, cylinder, quad, uv_sphere};
use crate::snifter::SNIFTER;
use crate::{CameraSpec, MaterialSpec, ObjectSpec, SceneSpec, Volume, sand};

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

/// The one camera of the scenes that have one: named "Camera", yfov 45 degrees.
fn camera(eye: Vec3, look_at: Vec3, width: u32, height: u32) -> CameraSpec {
    CameraSpec {
        name: "Camera".into(),
        eye,
        look_at,
        yfov_degrees: 45.0,
        width,
        height,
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
        cameras: vec![camera(
            Vec3::new(1.8, 1.6, 1.6),
            Vec3::new(-0.3, 0.0, 0.0),
            512,
            384,
        )],
    }
}

/// The ring's views (docs/scenes.md): `Camera` first, then seven more around the ring at other
/// heights and distances, every one seeing the floor inside the ring (one map, eight views).
fn ring_cameras() -> Vec<CameraSpec> {
    let mut v = vec![camera(
        Vec3::new(0.0, 2.4, 1.8),
        Vec3::new(0.0, 0.0, 0.1),
        640,
        480,
    )];
    // (azimuth in degrees from +x towards +z, horizontal distance, height, look-at x, z).
    let around: [(f64, f64, f64, f32, f32); 7] = [
        (0.0, 1.9, 1.7, -0.1, 0.0),
        (45.0, 1.6, 2.8, 0.0, 0.0),
        (135.0, 2.1, 1.9, 0.0, 0.0),
        (180.0, 1.9, 2.0, 0.1, 0.0),
        (225.0, 1.2, 3.2, 0.0, 0.0),
        (270.0, 2.0, 1.6, 0.0, 0.05),
        (300.0, 0.4, 2.6, 0.0, 0.0),
    ];
    for (k, (azimuth, distance, height, x, z)) in around.into_iter().enumerate() {
        let (s, c) = azimuth.to_radians().sin_cos();
        v.push(CameraSpec {
            name: format!("Camera{}", k + 1),
            eye: DVec3::new(distance * c, height, distance * s).as_vec3(),
            look_at: Vec3::new(x, 0.0, z),
            yfov_degrees: 45.0,
            width: 640,
            height: 480,
        });
    }
    v
}

/// The ring scene; `views`: the eight cameras of [`ring_cameras`], else docs/scenes.md's first.
pub fn ring(name: &str, sigma: Option<f32>, views: bool) -> SceneSpec {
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
        cameras: if views {
            ring_cameras()
        } else {
            ring_cameras().into_iter().take(1).collect()
        },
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
                material: MaterialSpec::glass("Glass", 1.5),
                double_sided: true,
            },
        ],
        light_position: Vec3::new(-2.0, 1.85, -0.75),
        light_w_per_sr: 20.0,
        cameras: vec![camera(
            Vec3::new(0.0, 1.8, 3.0),
            Vec3::new(0.3, 0.2, 0.0),
            640,
            480,
        )],
    }
}

/// The cognac scene with `cells` x `cells` quads of sand (the canonical one has
/// [`sand::CELLS`]).
pub fn cognac(name: &str, cells: u32) -> SceneSpec {
    let s = SNIFTER;
    // The foot sits in the sand: its bottom 1 mm under the level patch it stands on.
    let base = DVec3::new(0.0, sand::level() - 0.001, 0.0);
    SceneSpec {
        name: name.into(),
        objects: vec![
            ObjectSpec {
                name: "Sand".into(),
                mesh: sand::mesh(cells),
                material: MaterialSpec::Schlick {
                    name: "Sand".into(),
                    color: 1.0,
                    sigma: 0.4,
                },
                double_sided: true,
            },
            ObjectSpec {
                name: "Snifter".into(),
                mesh: revolve(&s.glass(1), 256, base),
                material: MaterialSpec::Glass {
                    name: "Glass".into(),
                    ior: 1.5,
                    priority: 2,
                    volume: None,
                },
                double_sided: true,
            },
            ObjectSpec {
                name: "Cognac".into(),
                mesh: revolve(&s.cognac(1), 256, base),
                material: MaterialSpec::Glass {
                    name: "Cognac".into(),
                    ior: 1.36,
                    priority: 1,
                    volume: Some(COGNAC_VOLUME),
                },
                double_sided: true,
            },
        ],
        light_position: Vec3::new(-0.45, 0.6, -0.3),
        light_w_per_sr: 2.0,
        cameras: vec![
            CameraSpec {
                name: "wide".into(),
                eye: Vec3::new(0.26, 0.28, 0.4),
                look_at: Vec3::new(0.04, 0.04, 0.02),
                yfov_degrees: 38.0,
                width: 640,
                height: 480,
            },
            CameraSpec {
                name: "caustic".into(),
                eye: Vec3::new(0.2, 0.14, 0.2),
                look_at: Vec3::new(0.05, 0.0, 0.035),
                yfov_degrees: 22.0,
                width: 640,
                height: 480,
            },
        ],
    }
}

/// The cognac's amber: white light keeps (0.9, 0.45, 0.15) of itself over 2 cm.
pub const COGNAC_VOLUME: Volume = Volume {
    attenuation_color: Vec3::new(0.9, 0.45, 0.15),
    attenuation_distance: 0.02,
    thickness: 0.03,
};

/// Every canonical scene: mirror, mirror-schlick, ring and its variants, sphere and its variants,
/// cognac.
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
        ring("ring", None, true),
    ];
    v.extend(
        SIGMAS
            .iter()
            .map(|(s, sigma)| ring(&format!("ring-{s}"), Some(*sigma), false)),
    );
    v.push(sphere("sphere", None));
    v.extend(
        SIGMAS
            .iter()
            .map(|(s, sigma)| sphere(&format!("sphere-{s}"), Some(*sigma))),
    );
    v.push(cognac("cognac", sand::CELLS));
    v
}

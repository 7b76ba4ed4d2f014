//! A light whose proportional share of the photons rounds to zero still gets photons (its
//! caustic would otherwise vanish from the map without a word), the run's statistics say how
//! many each light got, and a light left without any is reported.

use glam::{DVec3, Vec3};
use photon_trace::rng::PhotonRng;
use photon_trace::{Aiming, Emitter, Options, Sequence, Shard, run};
use scene::{Light, LightKind, Material, Scene, TriangleDesc};

/// A glass triangle at the origin, a floor, and point lights of the given intensities.
fn scene_with(intensities: &[f32]) -> Scene {
    let t = |p: [Vec3; 3], material: u32, object: u32| TriangleDesc {
        positions: p,
        normals: None,
        colors: None,
        material,
        object,
    };
    let tris = vec![
        t(
            [
                Vec3::new(-0.5, 0.5, 0.0),
                Vec3::new(0.5, 0.5, 0.0),
                Vec3::new(0.0, 0.5, 0.5),
            ],
            0,
            0,
        ),
        t(
            [
                Vec3::new(-3.0, 0.0, -3.0),
                Vec3::new(-3.0, 0.0, 3.0),
                Vec3::new(3.0, 0.0, 3.0),
            ],
            1,
            1,
        ),
    ];
    let lights = intensities
        .iter()
        .enumerate()
        .map(|(i, &w)| Light {
            name: format!("light{i}"),
            position: Vec3::new(i as f32 * 0.3, 3.0, -0.2),
            intensity: Vec3::splat(w),
            kind: LightKind::Point,
        })
        .collect();
    let materials = vec![
        Material::Mirror {
            reflectance: Vec3::ONE,
        },
        Material::Lambert { albedo: Vec3::ONE },
    ];
    Scene::from_triangles(
        std::path::Path::new("lights"),
        tris,
        materials,
        lights,
        vec![],
    )
    .unwrap()
}

#[test]
fn a_weak_light_whose_share_rounds_to_zero_still_emits_its_power() {
    // Shares of 99.9 and 0.1 photons: the weak light used to get none, and the power the
    // emitted photons carry (exact with one cone per light: every photon of a light has the
    // same weight) fell short by its 1e-3.
    let scene = scene_with(&[1.0, 1e-3]);
    let total = 100;
    let emitter = Emitter::new(&scene, total, Aiming::Cones, Sequence::R2);
    let counts: Vec<u64> = emitter
        .lights
        .iter()
        .map(|l| l.range.end - l.range.start)
        .collect();
    assert_eq!(counts, vec![99, 1]);
    let mut sum = DVec3::ZERO;
    for k in 0..total {
        let e = emitter
            .emit(&scene, 3, k, &mut PhotonRng::new(3, k))
            .unwrap();
        assert!(e.power.is_finite());
        sum += e.power.as_dvec3();
    }
    let expected: f64 = emitter
        .lights
        .iter()
        .map(|l| scene.lights[l.light].intensity.x as f64 * l.aim.total_solid_angle())
        .sum();
    let got = sum.x / total as f64;
    assert!(
        (got / expected - 1.0).abs() < 1e-5,
        "{got} vs {expected}: the weak light's power is missing"
    );
}

#[test]
fn the_statistics_say_how_many_photons_each_light_got() {
    let scene = scene_with(&[1.0, 1e-3]);
    let opts = |photons| Options {
        photons,
        seed: 1,
        shard: Shard::WHOLE,
        aiming: Aiming::Cones,
        sequence: Sequence::R2,
    };
    let (_, stats) = run(&scene, "lights", 0, &opts(1000), Vec::new(), &mut |_| {}).unwrap();
    let per_light: Vec<u64> = stats.lights.iter().map(|l| l.photons).collect();
    assert_eq!(per_light, vec![999, 1]);
    assert!(stats.warnings().is_empty(), "{:?}", stats.warnings());
    assert!(
        stats.summary().contains("light0 999, light1 1"),
        "{}",
        stats.summary()
    );
    // One photon for two lights: the weaker one gets none, and the run says so.
    let (_, stats) = run(&scene, "lights", 0, &opts(1), Vec::new(), &mut |_| {}).unwrap();
    let per_light: Vec<u64> = stats.lights.iter().map(|l| l.photons).collect();
    assert_eq!(per_light, vec![1, 0]);
    let warnings = stats.warnings();
    assert_eq!(warnings.len(), 1, "{warnings:?}");
    assert!(warnings[0].contains("light1"), "{warnings:?}");
}

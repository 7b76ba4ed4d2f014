//! Photons whose first hit goes through their light's buffer meet exactly what they meet
//! through the BVH: the same fates, the same stored photons.

use glam::Vec3;
use photon_trace::rng::PhotonRng;
use photon_trace::{Aiming, Emitter, Sequence, trace_photon, trace_photon_from};
use scene::{Light, LightKind, Scene};
use test_kit::scenes::{glass_sphere_on_floor, point_light};

/// A glass sphere of 18k triangles (enough for coherent order) over a floor, lit from above
/// (a narrow cone: one grid) or from beside it (close by: a wide one, a cube's faces; uniform
/// aiming is the whole sphere, all six).
fn scene_lit_from(light: Light) -> Scene {
    glass_sphere_on_floor(96, 96, light)
}

#[test]
fn first_hits_through_the_buffer_give_the_same_photons() {
    let spot = Light {
        kind: LightKind::Spot {
            direction: Vec3::NEG_Y,
            cos_inner: 0.95,
            cos_outer: 0.9,
        },
        ..point_light(Vec3::new(0.2, 5.0, 0.1), 10.0)
    };
    let lights = [
        point_light(Vec3::new(0.1, 6.0, -0.2), 10.0),
        spot,
        point_light(Vec3::new(0.85, 1.0, 0.0), 10.0),
    ];
    for light in lights {
        let s = scene_lit_from(light);
        assert!(s.triangle_count() >= photon_trace::run::COHERENT_TRIANGLES);
        for aiming in [Aiming::Projected, Aiming::Cones, Aiming::Uniform] {
            // Enough photons for the emitter to build the buffer.
            let emitter = Emitter::new(&s, 1_000_000, aiming, Sequence::R2);
            let buffer = emitter.light_buffer(0);
            assert!(buffer.is_some(), "{aiming:?}");
            let emission = emitter.seeded(3);
            let mut stored = 0;
            for k in 0..20_000 {
                let mut rng = PhotonRng::new(3, k);
                let Some(e) = emission.emit(&s, k, &mut rng) else {
                    continue;
                };
                let mut again = rng.clone();
                let a = trace_photon_from(&s, buffer, e.origin, e.direction, e.power, &mut rng);
                let b = trace_photon(&s, e.origin, e.direction, e.power, &mut again);
                assert_eq!(a, b, "photon {k}, {aiming:?}");
                stored += matches!(a, photon_trace::Fate::Stored(_)) as u32;
            }
            assert!(stored > 100, "{stored} stored, {aiming:?}");
        }
    }
}

#[test]
fn small_runs_keep_the_bvh() {
    let s = scene_lit_from(point_light(Vec3::new(0.1, 6.0, -0.2), 10.0));
    let emitter = Emitter::new(&s, 10_000, Aiming::Projected, Sequence::R2);
    assert!(emitter.light_buffer(0).is_none());
}

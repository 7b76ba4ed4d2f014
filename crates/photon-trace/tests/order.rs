//! Tracing a batch in coherent order (by light and direction, in parallel) gives exactly what
//! tracing its photons one by one in photon order gives: the same caustic photons in the same
//! order and the same counts, across block boundaries, for both emission sequences, two lights
//! and an interleaved shard.

use glam::Vec3;
use photon_trace::{Aiming, Emitter, Sequence, Shard, trace_batch, trace_range};
use scene::{Material, Scene};
use test_kit::scenes::{floor, point_light, quad, scene, smooth_sphere};

/// A smooth glass sphere of `stacks` rings and 2 `stacks` segments and a mirror over a floor, two lights.
fn glass_and_mirror(stacks: u32) -> Scene {
    let mut tris = floor(3.0, 0.0, 0).to_vec();
    tris.extend(smooth_sphere(
        Vec3::new(0.0, 1.0, 0.0),
        0.5,
        stacks,
        2 * stacks,
        1,
        1,
    ));
    tris.extend(quad(
        [
            Vec3::new(1.0, 0.2, -1.0),
            Vec3::new(1.0, 0.2, 1.0),
            Vec3::new(1.5, 1.5, 1.0),
            Vec3::new(1.5, 1.5, -1.0),
        ],
        Vec3::new(-1.0, 0.4, 0.0).normalize(),
        2,
        2,
    ));
    let materials = vec![
        Material::Lambert {
            albedo: Vec3::splat(0.5),
        },
        Material::Dielectric {
            ior: 1.5,
            absorption: Vec3::new(0.1, 0.2, 0.4),
            priority: 0,
        },
        Material::Mirror {
            reflectance: Vec3::splat(0.9),
        },
    ];
    let lights = vec![
        point_light(Vec3::new(0.0, 2.5, 0.0), 1.0),
        point_light(Vec3::new(-1.0, 2.0, 0.5), 0.5),
    ];
    scene(tris, materials, lights, vec![])
}

#[test]
fn coherent_batches_trace_exactly_what_photon_order_does() {
    // Traced in coherent order (40k triangles; 3.6k, whose R2 photons are keyed by their
    // points of the square and emitted when traced), and in photon order (small).
    for stacks in [100, 30, 12] {
        let s = glass_and_mirror(stacks);
        let n = s.triangle_count();
        let coherent = n >= photon_trace::run::COHERENT_TRIANGLES;
        assert_eq!(coherent, stacks >= 30, "{n} triangles");
        let by_point = n < photon_trace::run::POINT_ORDER_TRIANGLES;
        assert_eq!(by_point, stacks <= 30, "{n} triangles");
        same_photons(&s);
    }
}

fn same_photons(s: &Scene) {
    // More than one block of photon_trace::run::BATCH.
    let photons = photon_trace::run::BATCH + 12_345;
    for sequence in [Sequence::R2, Sequence::Random] {
        let emitter = Emitter::new(s, photons, Aiming::Projected, sequence);
        for shard in [Shard::WHOLE, Shard { index: 1, count: 3 }] {
            let n = shard.len(photons);
            let (batch, counts) = trace_batch(s, &emitter, 5, shard, 0..n);
            let mut serial = Vec::new();
            let serial_counts = trace_range(s, &emitter, 5, shard, 0..n, &mut serial);
            assert_eq!(counts, serial_counts, "{sequence} {shard}");
            assert!(counts.stored > 1000, "{counts:?}");
            assert_eq!(batch, serial, "{sequence} {shard}");
        }
    }
}

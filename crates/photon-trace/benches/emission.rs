//! Emission set-up and per-photon emission cost against the number of specular objects: a
//! floor under a grid of small tilted mirrors (each its own object), one point light above.
//! Prints, per mirror count and aiming, the seconds to build the emitter (cones and projection
//! map), and the emission and tracing rates per CPU-second over `PHOTONS` photons.
//!
//! `cargo bench -p photon-trace --bench emission` (`MIRRORS=1,1000,10000`, `PHOTONS=100000`).
//!
//! Then the emitter's set-up (light buffer and projection map included) on the canonical
//! scenes, `SCENES` (default "ring sphere cognac") for a run of `SETUP_PHOTONS` (1e6), best
//! and median of `ROUNDS` (20) builds.

use std::path::Path;
use std::time::Instant;

use glam::Vec3;
use photon_trace::rng::PhotonRng;
use photon_trace::{Aiming, Emitter, Sequence, Shard, trace_batch};
use rayon::prelude::*;
use scene::{Light, LightKind, Material, Scene, TriangleDesc};

/// CPU seconds of this process so far, to the nanosecond.
fn cpu_seconds() -> f64 {
    tool_support::cpu_seconds().expect("a CPU-time clock (CLOCK_PROCESS_CPUTIME_ID)")
}

/// A 4 m floor at y = 0 under `n` mirrors of 4 cm, on a jittered grid over the floor at
/// heights 0.3 to 0.8 m, nearly vertical and turned at random; a point light at (0, 3, 0).
fn many_mirrors(n: usize) -> Scene {
    let mut s = 0x5eed_u64;
    let mut rnd = move || {
        s = s.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = s;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        ((z ^ (z >> 31)) >> 40) as f32 / (1u64 << 24) as f32
    };
    let tri = |p: [Vec3; 3], material, object| TriangleDesc {
        positions: p,
        normals: None,
        colors: None,
        material,
        object,
    };
    let (a, b, c, d) = (
        Vec3::new(-2.0, 0.0, -2.0),
        Vec3::new(2.0, 0.0, -2.0),
        Vec3::new(2.0, 0.0, 2.0),
        Vec3::new(-2.0, 0.0, 2.0),
    );
    let mut tris = vec![tri([a, c, b], 0, 0), tri([a, d, c], 0, 0)];
    let side = (n as f64).sqrt().ceil() as usize;
    for i in 0..n {
        let (gx, gz) = ((i % side) as f32, (i / side) as f32);
        let cell = 3.6 / side as f32;
        let centre = Vec3::new(
            -1.8 + (gx + 0.5 + 0.5 * (rnd() - 0.5)) * cell,
            0.3 + 0.5 * rnd(),
            -1.8 + (gz + 0.5 + 0.5 * (rnd() - 0.5)) * cell,
        );
        // Near-vertical mirrors send the light's downward rays on down to the floor.
        let phi = std::f32::consts::TAU * rnd();
        let normal = Vec3::new(phi.cos(), 0.6 * (rnd() - 0.5), phi.sin()).normalize();
        let u = normal.cross(Vec3::Y).normalize() * 0.02;
        let v = normal.cross(u).normalize() * 0.02;
        let q = [
            centre - u - v,
            centre + u - v,
            centre + u + v,
            centre - u + v,
        ];
        let obj = i as u32 + 1;
        tris.push(tri([q[0], q[1], q[2]], 1, obj));
        tris.push(tri([q[0], q[2], q[3]], 1, obj));
    }
    let materials = vec![
        Material::Lambert {
            albedo: Vec3::splat(0.8),
        },
        Material::Mirror {
            reflectance: Vec3::splat(0.9),
        },
    ];
    let light = Light {
        name: "light".into(),
        position: Vec3::new(0.0, 3.0, 0.0),
        intensity: Vec3::splat(10.0),
        kind: LightKind::Point,
    };
    Scene::from_triangles(
        Path::new("many-mirrors"),
        tris,
        materials,
        vec![light],
        vec![],
    )
    .expect("the many-mirrors scene")
}

fn main() {
    let photons: u64 = std::env::var("PHOTONS")
        .ok()
        .and_then(|s| s.parse::<f64>().ok())
        .map_or(100_000, |v| v as u64);
    let counts: Vec<usize> = std::env::var("MIRRORS")
        .unwrap_or_else(|_| "1,1000,10000".into())
        .split(',')
        .filter_map(|s| s.trim().parse::<f64>().ok())
        .map(|v| v as usize)
        .collect();
    println!(
        "{:>7} {:<9} {:>9} {:>11} {:>11} {:>8}",
        "mirrors", "aiming", "setup_s", "emitted/s", "traced/s", "stored"
    );
    for &n in &counts {
        let scene = many_mirrors(n);
        for aiming in [Aiming::Cones, Aiming::Projected] {
            let t = Instant::now();
            let emitter = Emitter::new(&scene, photons, aiming, Sequence::R2);
            let setup = t.elapsed().as_secs_f64();
            let emission = emitter.seeded(1);
            let c0 = cpu_seconds();
            let emitted: u64 = (0..photons.div_ceil(4096))
                .into_par_iter()
                .map(|c| {
                    (c * 4096..((c + 1) * 4096).min(photons))
                        .filter(|&k| {
                            emission
                                .emit(&scene, k, &mut PhotonRng::new(1, k))
                                .is_some()
                        })
                        .count() as u64
                })
                .sum();
            let emit_rate = emitted as f64 / (cpu_seconds() - c0).max(1e-6);
            let c1 = cpu_seconds();
            let (_, counts) = trace_batch(&scene, &emitter, 1, Shard::WHOLE, 0..photons);
            let trace_rate = photons as f64 / (cpu_seconds() - c1).max(1e-6);
            println!(
                "{n:>7} {:<9} {setup:>9.3} {emit_rate:>11.0} {trace_rate:>11.0} {:>8}",
                format!("{aiming:?}"),
                counts.stored
            );
        }
    }
    canonical_setup();
}

/// The emitter's set-up on the canonical scenes.
fn canonical_setup() {
    let var = |k: &str, d: &str| std::env::var(k).unwrap_or_else(|_| d.into());
    let photons = var("SETUP_PHOTONS", "1e6")
        .parse::<f64>()
        .map_or(1_000_000, |v| v as u64);
    let rounds = var("ROUNDS", "20").parse::<usize>().unwrap_or(20).max(1);
    println!(
        "\n{:<8} {:>10} {:>12} {:>12}",
        "scene", "photons", "best_ms", "median_ms"
    );
    for name in var("SCENES", "ring sphere cognac").split_whitespace() {
        let path = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../scenes")
            .join(format!("{name}.gltf"));
        let scene = Scene::load(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        let mut ms: Vec<f64> = (0..rounds)
            .map(|_| {
                let t = Instant::now();
                std::hint::black_box(Emitter::new(
                    &scene,
                    photons,
                    Aiming::Projected,
                    Sequence::R2,
                ));
                t.elapsed().as_secs_f64() * 1e3
            })
            .collect();
        ms.sort_by(f64::total_cmp);
        println!(
            "{name:<8} {photons:>10} {:>12.2} {:>12.2}",
            ms[0],
            ms[rounds / 2]
        );
    }
}

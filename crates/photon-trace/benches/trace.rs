//! Photons traced per second on the canonical scenes, with 1 and 2 threads, as a ratio to the
//! scene library's raw closest-hit ray rate on the same scene measured in the same run
//! (`Scene::intersect_raw`, incoherent rays: origins uniform in the scene's bounds, directions
//! uniform on the sphere; the rate with the full hit record is printed too).
//!
//! All rates are per CPU-second of this process (the machine is shared; wall-clock rates would
//! measure the other jobs), so 2 threads show the cost of parallelism, not the speed-up. The
//! CPU time is read to the nanosecond (`tool_support::cpu_seconds`).
//!
//! A second baseline replays the very rays the tracer casts (recorded from the same photons, in
//! the order it casts them) through the raw query, first rays through the light buffer where
//! the tracer finds them through one: `rays/photon` and `efficiency` (the replay's time over
//! the tracing time for the same photons) say how close tracing is to pure ray casting.
//! `emitted/s` is emission alone (in the tracer's order), and `most` the efficiency tracing
//! would have if a photon cost no more than its emission and its rays: the ceiling of
//! `efficiency` while every photon is emitted.
//!
//! `cargo bench -p photon-trace --bench trace` (scenes from scenes/; PHOTONS=N to change the
//! photons per measurement).

use std::path::PathBuf;
use std::time::Instant;

use glam::Vec3;
use photon_trace::rng::PhotonRng;
use photon_trace::run::{BATCH, COHERENT_TRIANGLES, keyed_by_point};
use photon_trace::{Aiming, Emitter, Sequence, Shard, trace_batch, trace_photon_observed};
use rayon::prelude::*;
use scene::{Ray, Scene};

/// Wall and CPU seconds of `f` (the wall time again where the CPU clock is missing).
fn timed<T>(f: impl FnOnce() -> T) -> (T, f64, f64) {
    let (c0, t0) = (tool_support::cpu_seconds(), Instant::now());
    let v = f();
    let wall = t0.elapsed().as_secs_f64();
    let cpu = match (c0, tool_support::cpu_seconds()) {
        (Some(a), Some(b)) => b - a,
        _ => wall,
    };
    (v, wall, cpu)
}

fn random_ray(lo: Vec3, hi: Vec3, k: u64) -> Ray {
    let mut r = PhotonRng::new(0xbe7c, k);
    let o = lo + (hi - lo) * Vec3::new(r.next_f32(), r.next_f32(), r.next_f32());
    let z = 1.0 - 2.0 * r.next_f32();
    let s = (1.0 - z * z).max(0.0).sqrt();
    let phi = std::f32::consts::TAU * r.next_f32();
    Ray::new(o, Vec3::new(s * phi.cos(), s * phi.sin(), z))
}

/// Closest-hit rays per second over `n` rays (ray generation included, as in tracing), with
/// the raw query (`full`: false) or with the hit record the tracer uses (`full`: true).
fn ray_rate(scene: &Scene, n: u64, full: bool) -> f64 {
    let (lo, hi) = scene.bounds();
    let task = 4096;
    let (hits, _, cpu) = timed(|| {
        (0..n.div_ceil(task))
            .into_par_iter()
            .map(|c| {
                (c * task..((c + 1) * task).min(n))
                    .map(|k| {
                        let ray = random_ray(lo, hi, k);
                        if full {
                            scene.intersect(&ray).is_some() as u64
                        } else {
                            scene.intersect_raw(&ray).is_some() as u64
                        }
                    })
                    .sum::<u64>()
            })
            .sum::<u64>()
    });
    std::hint::black_box(hits);
    n as f64 / cpu
}

fn photon_rate(scene: &Scene, n: u64, aiming: Aiming) -> (f64, u64) {
    let emitter = Emitter::new(scene, n, aiming, Sequence::R2);
    let ((caustics, counts), _, cpu) =
        timed(|| trace_batch(scene, &emitter, 1, Shard::WHOLE, 0..n));
    std::hint::black_box(caustics);
    (n as f64 / cpu, counts.stored)
}

/// Photons emitted per CPU-second by emission alone (the aiming's sample, the light's power
/// and the generator's state; nothing traced), photons 0..n of seed 1 in blocks as the tracer
/// emits them: on a scene keyed by point in the order of their points, else in photon order
/// with the tracer's prefetch. Only the emission is timed, not the keys and their sort.
fn emit_rate(scene: &Scene, emitter: &Emitter, n: u64) -> f64 {
    let emission = emitter.seeded(1);
    let by_point = keyed_by_point(scene, emitter);
    let (mut cpu, mut emitted) = (0.0, 0u64);
    let (mut keys, mut spare) = (Vec::new(), Vec::new());
    for start in (0..n).step_by(BATCH as usize) {
        let end = (start + BATCH).min(n);
        let mut order: Vec<u64> = (start..end).collect();
        if by_point {
            // Keyed and sorted as the tracer does it (`run::Prepared::prepare`).
            keys.clear();
            keys.extend(order.iter().map(|&k| {
                let (light, point) = emission.point(k).unwrap_or((usize::MAX, [0; 2]));
                photon_trace::coherent::point_key(light, point, (k - start) as usize)
            }));
            photon_trace::coherent::sort(&mut keys, &mut spare);
            order = keys
                .iter()
                .map(|&key| start + photon_trace::coherent::place(key) as u64)
                .collect();
        }
        let (count, _, c) = timed(|| {
            order
                .par_chunks(4096)
                .map(|ks| {
                    let mut count = 0;
                    for (i, &k) in ks.iter().enumerate() {
                        if !by_point {
                            let ahead = |a: usize| ks.get(i + a).copied().unwrap_or(k);
                            emission.prefetch(ahead(8), ahead(4));
                        }
                        let mut rng = PhotonRng::new(1, k);
                        let e = emission.emit(scene, k, &mut rng);
                        count += std::hint::black_box(e).is_some() as u64;
                    }
                    count
                })
                .sum::<u64>()
        });
        cpu += c;
        emitted += count;
    }
    std::hint::black_box(emitted);
    n as f64 / cpu
}

/// A recorded ray, with the light whose buffer the tracer found it through (a photon's first
/// ray, when its light has a buffer).
type Recorded = (Ray, Option<usize>);

/// The rays the tracer casts for photons 0..n (seed 1, as in `photon_rate`), in the order it
/// casts them: by photon, the photons of each block in coherent order where the tracer uses it.
fn record_rays(scene: &Scene, emitter: &Emitter, n: u64) -> Vec<Recorded> {
    let emission = emitter.seeded(1);
    let mut rays = Vec::new();
    let mut block = Vec::new();
    let coherent = scene.triangle_count() >= COHERENT_TRIANGLES;
    for start in (0..n).step_by(BATCH as usize) {
        block.clear();
        for k in start..(start + BATCH).min(n) {
            let mut rng = PhotonRng::new(1, k);
            if let Some(e) = emission.emit(scene, k, &mut rng) {
                let place = (k - start) as usize;
                let key = if coherent {
                    photon_trace::coherent::key(e.light, e.direction, place)
                } else {
                    place as u64
                };
                block.push((key, e, rng));
            }
        }
        // Stable, as the tracer's radix sort: by cell, then in photon order.
        block.sort_by_key(|&(key, ..)| photon_trace::coherent::cell(key));
        for (_, e, rng) in &mut block {
            let mut first = emitter.light_buffer(e.light).map(|_| e.light);
            trace_photon_observed(scene, e.origin, e.direction, e.power, rng, &mut |r| {
                rays.push((*r, first.take()))
            });
        }
    }
    rays
}

/// Raw closest-hit rays per CPU-second over recorded rays (replayed 3 times: they are few),
/// each through what the tracer used for it: its light's buffer or the BVH.
fn replay_rate(scene: &Scene, emitter: &Emitter, rays: &[Recorded]) -> f64 {
    let (hits, _, cpu) = timed(|| {
        (0..3)
            .map(|_| {
                rays.par_chunks(4096)
                    .map(|c| {
                        c.iter()
                            .map(|(r, light)| {
                                let through = light
                                    .and_then(|l| emitter.light_buffer(l))
                                    .and_then(|b| scene.intersect_raw_through(b, r));
                                match through {
                                    Some(hit) => hit.is_some() as u64,
                                    None => scene.intersect_raw(r).is_some() as u64,
                                }
                            })
                            .sum::<u64>()
                    })
                    .sum::<u64>()
            })
            .sum::<u64>()
    });
    std::hint::black_box(hits);
    3.0 * rays.len() as f64 / cpu
}

fn main() {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..");
    let photons: u64 = std::env::var("PHOTONS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(1_000_000);
    println!(
        "{:<8} {:<9} {:>3} {:>11} {:>11} {:>11} {:>6} {:>11} {:>6} {:>6} {:>11} {:>11} {:>6}",
        "scene",
        "aiming",
        "thr",
        "raw rays/s",
        "hit rays/s",
        "photons/s",
        "ratio",
        "replay/s",
        "rays/p",
        "effic.",
        "stored/s",
        "emitted/s",
        "most"
    );
    for name in ["ring", "sphere", "cognac"] {
        let path = root.join(format!("scenes/{name}.gltf"));
        if !path.exists() {
            println!("{name:<8} (no scenes/{name}.gltf)");
            continue;
        }
        let scene = match Scene::load(&path) {
            Ok(s) => s,
            Err(e) => {
                println!("{name:<8} {e}");
                continue;
            }
        };
        for aiming in [Aiming::Cones, Aiming::Projected] {
            let recorded = photons.min(200_000);
            // Emitted for `photons`, as `photon_rate` does: the light buffer is built (or
            // not) as for the traced run, and the replay uses it where the tracer does.
            let emitter = Emitter::new(&scene, photons, aiming, Sequence::R2);
            let rays = record_rays(&scene, &emitter, recorded);
            let per_photon = rays.len() as f64 / recorded as f64;
            for threads in [1, 2] {
                let pool = rayon::ThreadPoolBuilder::new()
                    .num_threads(threads)
                    .build()
                    .expect("thread pool");
                pool.install(|| {
                    // Warm up (page in the BVH), then measure each rate once.
                    ray_rate(&scene, photons / 10, false);
                    let raw = ray_rate(&scene, photons, false);
                    let full = ray_rate(&scene, photons, true);
                    let (traced, stored) = photon_rate(&scene, photons, aiming);
                    let replay = replay_rate(&scene, &emitter, &rays);
                    let emitting = emit_rate(&scene, &emitter, photons);
                    // The efficiency tracing would have if a photon cost no more than its
                    // emission and its rays (no hit records, scattering, records, order).
                    let most = (per_photon / replay) / (per_photon / replay + 1.0 / emitting);
                    // The ratio is against the raw closest-hit rate (the stricter baseline).
                    println!(
                        "{name:<8} {:<9} {threads:>3} {raw:>11.0} {full:>11.0} {traced:>11.0} {:>6.2} {replay:>11.0} {per_photon:>6.2} {:>6.2} {:>11.0} {emitting:>11.0} {most:>6.2}",
                        format!("{aiming:?}"),
                        traced / raw,
                        traced * per_photon / replay,
                        traced * stored as f64 / photons as f64
                    );
                });
            }
        }
    }
}

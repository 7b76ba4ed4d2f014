//! Closest-hit rays per second through the scene layer (`Scene::intersect`, full hit record)
//! against raw queries on the same rays: (a) the scene's own BVH (eight-wide, exact boxes)
//! without the hit record (`Scene::intersect_raw`) and (b) a CWBVH built directly with obvhs over the same
//! world-space triangles, traversed as obvhs's examples do (its Moeller-Trumbore test on tight
//! boxes, where the scene uses the watertight test on slightly padded boxes: (b) includes that
//! cost, (a) does not). 1 and 2 threads.
//!
//! `cargo bench -p scene --bench raycast` (add `-- --quick` for fewer rays and rounds,
//! `-- --rounds N` for more, `-- --one-thread` for the single-thread rows only).

use std::path::Path;
use std::time::{Duration, Instant};

use glam::{Vec3, Vec3A};
use obvhs::{
    BvhBuildParams,
    cwbvh::{CwBvh, builder::build_cwbvh_from_tris},
    ray::{Ray as BvhRay, RayHit},
    triangle::Triangle,
};
use scene::{Material, Ray, Scene, TriangleDesc};

use test_kit::Rng;

/// Incoherent rays: origins spread over the scene's box (lifted above the floor), directions
/// uniform on the sphere.
fn rays(scene: &Scene, n: usize) -> Vec<Ray> {
    let (lo, hi) = scene.bounds();
    let hi = hi.max(lo + Vec3::splat(0.5));
    let mut rng = Rng(42);
    (0..n)
        .map(|_| {
            let o = lo
                + (hi - lo) * Vec3::new(rng.next_f32(), rng.next_f32(), rng.next_f32())
                + Vec3::Y * 0.01;
            Ray::new(o, rng.dir())
        })
        .collect()
}

/// Nanoseconds this thread has been on a CPU (Linux schedstat), so that other processes
/// sharing the cores do not count; None where unavailable.
fn thread_cpu_ns() -> Option<u64> {
    let s = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    s.split_whitespace().next()?.parse().ok()
}

/// Time of one pass of `f` over the rays split among `threads` (on-CPU time of the busiest
/// thread where the system reports it, else wall time), and a checksum.
fn time(rays: &[Ray], threads: usize, f: &(dyn Fn(&Ray) -> f32 + Sync)) -> (Duration, f64) {
    let start = Instant::now();
    let chunk = rays.len().div_ceil(threads);
    let results: Vec<(Option<u64>, f64)> = std::thread::scope(|s| {
        let handles: Vec<_> = rays
            .chunks(chunk)
            .map(|c| {
                s.spawn(move || {
                    let t0 = thread_cpu_ns();
                    let sum = c.iter().map(|r| f(r) as f64).sum::<f64>();
                    let cpu = t0.and_then(|t0| Some(thread_cpu_ns()? - t0));
                    (cpu, sum)
                })
            })
            .collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    });
    let wall = start.elapsed();
    let sum = results.iter().map(|r| r.1).sum();
    let cpu = results.iter().map(|r| r.0).collect::<Option<Vec<u64>>>();
    match cpu {
        Some(c) => (Duration::from_nanos(c.into_iter().max().unwrap_or(0)), sum),
        None => (wall, sum),
    }
}

/// The best time of each variant over `rounds` rounds, the variants interleaved (in a rotating
/// order) so that load from other processes hits them alike; and their checksums.
fn compare(
    rays: &[Ray],
    threads: usize,
    rounds: usize,
    variants: &[&(dyn Fn(&Ray) -> f32 + Sync)],
) -> Vec<(Duration, f64)> {
    let mut best = vec![(Duration::MAX, 0.0); variants.len()];
    for round in 0..rounds {
        for k in 0..variants.len() {
            let v = (k + round) % variants.len();
            let (t, sum) = time(rays, threads, variants[v]);
            best[v] = (best[v].0.min(t), sum);
        }
    }
    best
}

struct Raw {
    bvh: CwBvh,
    tris: Vec<Triangle>,
}

impl Raw {
    fn new(positions: &[[Vec3; 3]]) -> Raw {
        let tris: Vec<Triangle> = positions
            .iter()
            .map(|p| Triangle {
                v0: p[0].into(),
                v1: p[1].into(),
                v2: p[2].into(),
            })
            .collect();
        let params = BvhBuildParams {
            pre_split: false,
            ..BvhBuildParams::medium_build()
        };
        let bvh = build_cwbvh_from_tris(&tris, params, &mut Duration::default());
        let tris = bvh
            .primitive_indices
            .iter()
            .map(|&i| tris[i as usize])
            .collect();
        Raw { bvh, tris }
    }

    fn closest(&self, r: &Ray) -> f32 {
        let ray = BvhRay::new(
            Vec3A::from(r.origin),
            Vec3A::from(r.direction) + Vec3A::ZERO,
            0.0,
            r.t_max,
        );
        let mut hit = RayHit::none();
        if self
            .bvh
            .ray_traverse(ray, &mut hit, |ray, id| self.tris[id].intersect(ray))
        {
            hit.t
        } else {
            0.0
        }
    }
}

/// A 500k-triangle heightfield (rolling hills of a few octaves) over [-2, 2]^2.
fn heightfield(cells: usize) -> Scene {
    let h = |x: f32, z: f32| {
        0.15 * (3.1 * x).sin() * (2.3 * z).cos()
            + 0.05 * (11.0 * x + 1.0).sin() * (9.0 * z).sin()
            + 0.02 * (37.0 * x).cos() * (41.0 * z + 2.0).sin()
    };
    let p = |i: usize, j: usize| {
        let x = -2.0 + 4.0 * i as f32 / cells as f32;
        let z = -2.0 + 4.0 * j as f32 / cells as f32;
        Vec3::new(x, h(x, z), z)
    };
    let mut tris = Vec::with_capacity(2 * cells * cells);
    for i in 0..cells {
        for j in 0..cells {
            let (a, b, c, d) = (p(i, j), p(i + 1, j), p(i + 1, j + 1), p(i, j + 1));
            for positions in [[a, c, b], [a, d, c]] {
                tris.push(TriangleDesc {
                    positions,
                    normals: None,
                    colors: None,
                    material: 0,
                    object: 0,
                });
            }
        }
    }
    let mats = vec![Material::Lambert {
        albedo: Vec3::splat(0.5),
    }];
    Scene::from_triangles(Path::new("heightfield"), tris, mats, vec![], vec![]).unwrap()
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let quick = args.iter().any(|a| a == "--quick");
    let (n, mut rounds) = if quick { (100_000, 3) } else { (300_000, 7) };
    // More rounds make the best time steadier on a busy machine.
    if let Some(r) = args.iter().position(|a| a == "--rounds") {
        rounds = args
            .get(r + 1)
            .and_then(|s| s.parse().ok())
            .expect("--rounds N");
    }
    let thread_counts: &[usize] = if args.iter().any(|a| a == "--one-thread") {
        &[1]
    } else {
        &[1, 2]
    };
    let scenes_dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes");
    let mut scenes: Vec<(String, Scene)> = Vec::new();
    for name in ["ring", "sphere"] {
        let s = Scene::load(&scenes_dir.join(format!("{name}.gltf"))).expect("canonical scene");
        scenes.push((name.to_string(), s));
    }
    let t0 = Instant::now();
    scenes.push(("heightfield".into(), heightfield(500)));
    eprintln!(
        "heightfield: {} triangles, built in {:.2?}",
        scenes[2].1.triangle_count(),
        t0.elapsed()
    );

    let clock = if thread_cpu_ns().is_some() {
        "on-CPU time of the busiest thread"
    } else {
        "wall time"
    };
    println!(
        "closest hit, {n} incoherent rays, best of {rounds} interleaved rounds, {clock}; Mrays/s"
    );
    println!(
        "{:<12} {:>9} {:>3} {:>10} {:>10} {:>10} {:>12} {:>12}",
        "scene", "triangles", "thr", "scene", "scene-raw", "obvhs-raw", "scene/obvhs", "scene/raw"
    );
    for (name, s) in &scenes {
        let positions: Vec<[Vec3; 3]> = s.triangle_positions().collect();
        let raw = Raw::new(&positions);
        let rays = rays(s, n);
        for &threads in thread_counts {
            let scene_layer = |r: &Ray| s.intersect(r).map_or(0.0, |h| h.t);
            let scene_raw = |r: &Ray| s.intersect_raw(r).map_or(0.0, |h| h.1);
            let obvhs_raw = |r: &Ray| raw.closest(r);
            let best = compare(
                &rays,
                threads,
                rounds,
                &[&scene_layer, &scene_raw, &obvhs_raw],
            );
            let [(ts, cs), (tr, cr), (to, co)] = [best[0], best[1], best[2]];
            // The three agree on what they hit (sums of t over all rays).
            assert!((cs - cr).abs() <= 1e-6 * cs.abs().max(1.0), "{cs} vs {cr}");
            assert!((cs - co).abs() <= 1e-3 * cs.abs().max(1.0), "{cs} vs {co}");
            let rate = |t: Duration| n as f64 / t.as_secs_f64() / 1e6;
            println!(
                "{:<12} {:>9} {:>3} {:>10.2} {:>10.2} {:>10.2} {:>12.3} {:>12.3}",
                name,
                s.triangle_count(),
                threads,
                rate(ts),
                rate(tr),
                rate(to),
                ts.as_secs_f64() / to.as_secs_f64(),
                ts.as_secs_f64() / tr.as_secs_f64(),
            );
        }
    }
    println!("(ratios are time per ray, scene layer over the baseline: 1.10 = 10% slower)");
}

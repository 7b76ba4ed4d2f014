use std::time::Instant;
use photon_trace::rng::PhotonRng;
use photon_trace::{Aiming, Emitter, Sequence, trace_photon_observed};
use scene::{Ray, Scene};

fn main() {
    Scene::diag_set(false);
    for name in std::env::args().skip(1) {
        let scene = Scene::load(format!("scenes/{name}.gltf").as_ref()).unwrap();
        let n = 50_000u64;
        let emitter = Emitter::new(&scene, n, Aiming::Projected, Sequence::R2);
        let mut rays = Vec::new();
        for k in 0..n {
            let mut rng = PhotonRng::new(1, k);
            if let Some(e) = emitter.emit(&scene, 1, k, &mut rng) {
                trace_photon_observed(&scene, e.origin, e.direction, e.power, &mut rng, &mut |r| rays.push(*r));
            }
        }
        // Same ray repeated 64 times each (predictable, cached), vs all distinct.
        let m = 2000;
        let mut best_rep = f64::INFINITY;
        let mut best_dist = f64::INFINITY;
        for _ in 0..7 {
            let t = Instant::now();
            let mut c = 0;
            for r in &rays[..m] { for _ in 0..64 { c += scene.intersect_raw(std::hint::black_box(r)).is_some() as u32; } }
            std::hint::black_box(c);
            best_rep = best_rep.min(t.elapsed().as_secs_f64() / (64 * m) as f64 * 1e9);
            let t = Instant::now();
            let mut c = 0;
            for r in &rays { c += scene.intersect_raw(r).is_some() as u32; }
            std::hint::black_box(c);
            best_dist = best_dist.min(t.elapsed().as_secs_f64() / rays.len() as f64 * 1e9);
        }
        let (mut nn, mut nt) = (0u64, 0u64);
        for r in &rays[..m] { let (a, b) = scene.count_traversal(r); nn += a as u64; nt += b as u64; }
        println!("{name}: same ray repeated {best_rep:.0} ns, distinct rays {best_dist:.0} ns; first {m}: nodes {:.1} tris {:.1}", nn as f64 / m as f64, nt as f64 / m as f64);
    }
}

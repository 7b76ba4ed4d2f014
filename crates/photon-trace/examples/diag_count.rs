use glam::Vec3;
use photon_trace::rng::PhotonRng;
use photon_trace::{Aiming, Emitter, Sequence, trace_photon_observed};
use scene::{Ray, Scene};

fn random_ray(lo: Vec3, hi: Vec3, k: u64) -> Ray {
    let mut r = PhotonRng::new(0xbe7c, k);
    let o = lo + (hi - lo) * Vec3::new(r.next_f32(), r.next_f32(), r.next_f32());
    let z = 1.0 - 2.0 * r.next_f32();
    let s = (1.0 - z * z).max(0.0).sqrt();
    let phi = std::f32::consts::TAU * r.next_f32();
    Ray::new(o, Vec3::new(s * phi.cos(), s * phi.sin(), z))
}

fn main() {
    for name in std::env::args().skip(1) {
        let scene = Scene::load(format!("scenes/{name}.gltf").as_ref()).unwrap();
        let n = 100_000u64;
        let emitter = Emitter::new(&scene, n, Aiming::Projected, Sequence::R2);
        let mut by_bounce: Vec<(u64, u64, u64, u64)> = vec![(0, 0, 0, 0); 70];
        for k in 0..n {
            let mut rng = PhotonRng::new(1, k);
            if let Some(e) = emitter.emit(&scene, 1, k, &mut rng) {
                let mut i = 0;
                let mut rays = Vec::new();
                trace_photon_observed(&scene, e.origin, e.direction, e.power, &mut rng, &mut |r| rays.push(*r));
                for r in rays {
                    let (a, b) = scene.count_traversal(&r);
                    let h = scene.intersect(&r).is_some() as u64;
                    let s = &mut by_bounce[i.min(69)];
                    s.0 += 1; s.1 += a as u64; s.2 += b as u64; s.3 += h;
                    i += 1;
                }
            }
        }
        let (lo, hi) = scene.bounds();
        let (mut rn, mut rt, mut rh) = (0u64, 0u64, 0u64);
        for k in 0..n {
            let r = random_ray(lo, hi, k);
            let (a, b) = scene.count_traversal(&r);
            rn += a as u64; rt += b as u64; rh += scene.intersect(&r).is_some() as u64;
        }
        println!("{name}: random rays: nodes {:.1} tris {:.1} hit {:.2}", rn as f64 / n as f64, rt as f64 / n as f64, rh as f64 / n as f64);
        let tot = by_bounce.iter().fold((0, 0, 0, 0), |a, s| (a.0 + s.0, a.1 + s.1, a.2 + s.2, a.3 + s.3));
        println!("{name}: tracer rays: nodes {:.1} tris {:.1} hit {:.2} ({} rays)", tot.1 as f64 / tot.0 as f64, tot.2 as f64 / tot.0 as f64, tot.3 as f64 / tot.0 as f64, tot.0);
        for (i, s) in by_bounce.iter().enumerate().take(6) {
            if s.0 > 0 {
                println!("  ray {i}: {} rays, nodes {:.1} tris {:.1} hit {:.2}", s.0, s.1 as f64 / s.0 as f64, s.2 as f64 / s.0 as f64, s.3 as f64 / s.0 as f64);
            }
        }
    }
}

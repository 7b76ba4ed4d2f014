use std::time::Instant;
use glam::Vec3;
use photon_trace::rng::PhotonRng;
use photon_trace::{Aiming, Emitter, Sequence, trace_photon_observed, Shard, trace_range};
use scene::{Ray, Scene};

fn random_ray(lo: Vec3, hi: Vec3, k: u64) -> Ray {
    let mut r = PhotonRng::new(0xbe7c, k);
    let o = lo + (hi - lo) * Vec3::new(r.next_f32(), r.next_f32(), r.next_f32());
    let z = 1.0 - 2.0 * r.next_f32();
    let s = (1.0 - z * z).max(0.0).sqrt();
    let phi = std::f32::consts::TAU * r.next_f32();
    Ray::new(o, Vec3::new(s * phi.cos(), s * phi.sin(), z))
}

fn best<T>(reps: usize, mut f: impl FnMut() -> T) -> f64 {
    let mut b = f64::INFINITY;
    for _ in 0..reps {
        let t = Instant::now();
        std::hint::black_box(f());
        b = b.min(t.elapsed().as_secs_f64());
    }
    b
}

fn main() {
    for name in std::env::args().skip(1) {
        let t0 = Instant::now();
        let scene = Scene::load(format!("scenes/{name}.gltf").as_ref()).unwrap();
        let load = t0.elapsed().as_secs_f64();
        let n = 200_000u64;
        let emitter = Emitter::new(&scene, n, Aiming::Projected, Sequence::R2);
        let mut rays = Vec::new();
        for k in 0..n {
            let mut rng = PhotonRng::new(1, k);
            if let Some(e) = emitter.emit(&scene, 1, k, &mut rng) {
                trace_photon_observed(&scene, e.origin, e.direction, e.power, &mut rng, &mut |r| rays.push(*r));
            }
        }
        let (lo, hi) = scene.bounds();
        let random: Vec<Ray> = (0..rays.len() as u64).map(|k| random_ray(lo, hi, k)).collect();
        let raw = |rs: &[Ray]| rs.iter().filter(|r| scene.intersect_raw(r).is_some()).count();
        let full = |rs: &[Ray]| rs.iter().filter(|r| scene.intersect(r).is_some()).count();
        let tr = best(5, || raw(&random)) / random.len() as f64 * 1e9;
        let to = best(5, || raw(&rays)) / rays.len() as f64 * 1e9;
        let tof = best(5, || full(&rays)) / rays.len() as f64 * 1e9;
        let emit = best(5, || (0..n).filter_map(|k| { let mut rng = PhotonRng::new(1, k); emitter.emit(&scene, 1, k, &mut rng) }).count()) / n as f64 * 1e9;
        let trace = best(5, || { let mut out = Vec::new(); trace_range(&scene, &emitter, 1, Shard::WHOLE, 0..n, &mut out) }) / n as f64 * 1e9;
        let mut sorted_times = Vec::new();
        for g in [1024usize, 8192, 65536] {
            let mut srays = Vec::new();
            let ems: Vec<(u64, photon_trace::EmittedPhoton, PhotonRng)> = (0..n).filter_map(|k| { let mut rng = PhotonRng::new(1, k); emitter.emit(&scene, 1, k, &mut rng).map(|e| (k, e, rng)) }).collect();
            for chunk in ems.chunks(g) {
                let mut c = chunk.to_vec();
                c.sort_by_key(|(_, e, _)| key(e.direction));
                for (_, e, mut rng) in c {
                    trace_photon_observed(&scene, e.origin, e.direction, e.power, &mut rng, &mut |r| srays.push(*r));
                }
            }
            sorted_times.push(best(5, || raw(&srays)) / srays.len() as f64 * 1e9);
        }
        println!("  sorted in groups 1024/8192/65536: ns/ray {:?}", sorted_times.iter().map(|t| t.round()).collect::<Vec<_>>());
        let rp = rays.len() as f64 / n as f64;
        println!("{name} [{}] load {load:.2}s: ns/ray random {tr:.0} own-raw {to:.0} own-full {tof:.0}; ns/photon emit {emit:.0} trace {trace:.0} = rays-raw {:.0} + rest {:.0}; own/random {:.2} effic {:.2}",
            std::env::var("DIAG_BVH").unwrap_or("medium".into()), to * rp, trace - to * rp, to / tr, to * rp / trace);
    }
}

fn key(d: Vec3) -> u64 {
    // Octahedral map to [0,1]^2 then Morton.
    let a = d / (d.x.abs() + d.y.abs() + d.z.abs());
    let (mut u, mut v) = (a.x, a.z);
    if a.y < 0.0 { let (pu, pv) = (u, v); u = (1.0 - pv.abs()) * pu.signum(); v = (1.0 - pu.abs()) * pv.signum(); }
    let q = |x: f32| (((x * 0.5 + 0.5).clamp(0.0, 1.0)) * 65535.0) as u64;
    spread(q(u)) | (spread(q(v)) << 1)
}
fn spread(mut x: u64) -> u64 {
    x &= 0xffff;
    x = (x | (x << 8)) & 0x00ff00ff;
    x = (x | (x << 4)) & 0x0f0f0f0f;
    x = (x | (x << 2)) & 0x33333333;
    x = (x | (x << 1)) & 0x55555555;
    x
}

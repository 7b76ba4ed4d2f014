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
fn t<T>(f: impl FnOnce() -> T) -> f64 { let t = Instant::now(); std::hint::black_box(f()); t.elapsed().as_secs_f64() }

fn main() {
    let reps: usize = std::env::var("REPS").ok().and_then(|s| s.parse().ok()).unwrap_or(11);
    for name in std::env::args().skip(1) {
        let scene = Scene::load(format!("scenes/{name}.gltf").as_ref()).unwrap();
        let n = 100_000u64;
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
        let trace = || { let mut out = Vec::new(); trace_range(&scene, &emitter, 1, Shard::WHOLE, 0..n, &mut out) };
        let mut res = vec![vec![Vec::new(); 3]; 2];
        for _ in 0..reps {
            for (i, v) in [true, false].into_iter().enumerate() {
                Scene::diag_set(v);
                res[i][0].push(t(|| raw(&random)) / random.len() as f64 * 1e9);
                res[i][1].push(t(|| raw(&rays)) / rays.len() as f64 * 1e9);
                res[i][2].push(t(trace) / n as f64 * 1e9);
            }
        }
        for (i, label) in ["A(obvhs)", "B(ours) "].iter().enumerate() {
            let s: Vec<String> = res[i].iter().map(|v| { let mut v = v.clone(); v.sort_by(f64::total_cmp); format!("{:.0}/{:.0}", v[0], v[v.len() / 2]) }).collect();
            println!("{name:<7} {label} min/median ns: random-ray {} own-ray {} photon {}", s[0], s[1], s[2]);
        }
    }
}

use photon_trace::rng::PhotonRng;
use photon_trace::{Aiming, Emitter, Sequence, trace_photon_observed};
use scene::Scene;
fn main() {
    let name = std::env::args().nth(1).unwrap();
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
    let t = std::time::Instant::now();
    let mut c = 0;
    for _ in 0..40 { for r in &rays { c += scene.intersect_raw(r).is_some() as u32; } }
    println!("{c} {:.0} ns/ray", t.elapsed().as_secs_f64() / (40 * rays.len()) as f64 * 1e9);
}

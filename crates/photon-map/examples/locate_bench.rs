//! Times nearest-photon queries on a map file at photons' own positions, in a coherent order
//! (rows, as a renderer's pixels would ask) and in a random one; 5 rounds each, in this
//! thread's CPU time (so waiting for a core on a shared machine does not count):
//!
//! `R2=4 cargo run --release -p photon-map --example locate_bench -- MAP [N] [QUERIES]`
//!
//! (R2: the squared maximum search radius, default 0.01; ONLY=coherent or ONLY=random.)

use std::time::Instant;

use photon_map::{NearestPhotons, PhotonMap};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let path = std::env::args()
        .nth(1)
        .ok_or("usage: locate_bench MAP [N] [QUERIES]")?;
    let n: usize = std::env::args().nth(2).map_or(Ok(100), |a| a.parse())?;
    let q: usize = std::env::args().nth(3).map_or(Ok(200_000), |a| a.parse())?;
    let t = Instant::now();
    let map = PhotonMap::open(path.as_ref())?;
    println!(
        "{path}: {} photons, {:?}, open {:.3} s",
        map.len(),
        map.layout(),
        t.elapsed().as_secs_f64()
    );
    if map.is_empty() {
        return Ok(());
    }
    // Random photon positions, then the same sorted into rows (a raster-like order).
    let pts: Vec<[f32; 3]> = (0..q)
        .map(|k| {
            map.photons()[(k as u64).wrapping_mul(0x9e37_79b9_7f4a_7c15) as usize % map.len()]
                .position
        })
        .collect();
    let (lo, hi) = map.bounds().unwrap();
    let rows = (q as f32).sqrt() as i64;
    let mut coherent = pts.clone();
    coherent.sort_by_key(|p| {
        let r = ((p[2] - lo.z) / (hi.z - lo.z + 1e-9) * rows as f32) as i64;
        let x = ((p[0] - lo.x) / (hi.x - lo.x + 1e-9) * 1e6) as i64;
        (r, if r % 2 == 0 { x } else { -x })
    });
    let r2: f32 = std::env::var("R2")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(0.01);
    let mut np = NearestPhotons::new(n);
    for round in 0..5 {
        for (name, qs) in [("coherent", &coherent), ("random", &pts)] {
            if std::env::var("ONLY").is_ok_and(|o| o != name) {
                continue;
            }
            let cpu = cpu_seconds();
            let t = Instant::now();
            let mut found = 0usize;
            for x in qs.iter() {
                map.locate(glam::Vec3::from_array(*x), r2, &mut np);
                found += np.len();
            }
            let s = t.elapsed().as_secs_f64();
            let s = cpu.map_or(s, |c0| cpu_seconds().unwrap_or(0.0) - c0);
            println!(
                "round {round} {name:9}: {:.3} us/query, mean found {:.1}",
                s / qs.len() as f64 * 1e6,
                found as f64 / qs.len() as f64
            );
        }
    }
    Ok(())
}

/// This thread's time on a CPU (Linux schedstat, nanoseconds), so that time spent waiting
/// for a core on a shared machine does not count.
fn cpu_seconds() -> Option<f64> {
    let s = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    Some(s.split_whitespace().next()?.parse::<f64>().ok()? * 1e-9)
}

//! Opens a photon map (memory-mapped, fully validated) and times the opening and a batch of
//! nearest-photon queries at random photons' positions:
//!
//! `cargo run --release -p photon-map --example open_map -- ring.pm [N]`

use std::time::Instant;

use photon_map::{NearestPhotons, PhotonMap};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let path = std::env::args().nth(1).ok_or("usage: open_map MAP [N]")?;
    let n: usize = std::env::args().nth(2).map_or(Ok(100), |a| a.parse())?;
    let t = Instant::now();
    let map = PhotonMap::open(path.as_ref())?;
    let t_open = t.elapsed().as_secs_f64();
    println!(
        "{path}: {} photons, layout {:?}, {} emitted, opened and validated in {t_open:.3} s",
        map.len(),
        map.layout(),
        map.header().photons_emitted
    );
    if map.is_empty() {
        return Ok(());
    }
    let mut np = NearestPhotons::new(n);
    let queries = 20_000;
    let (mut found, mut r2) = (0usize, 0f64);
    let t = Instant::now();
    for k in 0..queries {
        let i = (k as u64).wrapping_mul(0x9e37_79b9_7f4a_7c15) as usize % map.len();
        map.locate(map.photons()[i].position(), 0.25, &mut np);
        found += np.len();
        r2 += np.max_dist2() as f64;
    }
    let secs = t.elapsed().as_secs_f64();
    println!(
        "{queries} queries of N = {n}: {:.1} kq/s, {:.1} photons found on average, mean r^2 {:.3e}",
        queries as f64 / secs / 1e3,
        found as f64 / queries as f64,
        r2 / queries as f64
    );
    Ok(())
}

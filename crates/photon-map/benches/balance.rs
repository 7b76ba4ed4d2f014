//! Balancing time on one and on two threads, both layouts, on the synthetic caustic-like
//! photons of `examples/make_stream.rs` (80 % along a cardioid on the floor, 20 % uniform), and
//! a check that both thread counts give the same bytes. The array is allocated as
//! photon-balance allocates it (`advise_huge_pages`).
//!
//! `cargo bench -p photon-map --bench balance` (`BALANCE_N=2e7` photons, `ROUNDS=3`, best kept;
//! the machine is shared, so read the ratios).

use std::time::Instant;

use glam::Vec3;
use photon_map::{Photon, balance, balance_bucketed};

/// CPU seconds of this process so far (utime + stime, 100 Hz ticks).
fn cpu_seconds() -> f64 {
    let stat = std::fs::read_to_string("/proc/self/stat").unwrap_or_default();
    let fields: Vec<&str> = stat
        .rsplit_once(')')
        .map(|(_, rest)| rest.split_whitespace().collect())
        .unwrap_or_default();
    let tick = |i: usize| {
        fields
            .get(i - 3)
            .and_then(|v| v.parse::<f64>().ok())
            .unwrap_or(0.0)
    };
    (tick(14) + tick(15)) / 100.0
}

fn photons(n: usize) -> Vec<Photon> {
    let mut s = 0x1234_5678_9abc_def0u64;
    let mut rnd = move || {
        s = s.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = s;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        ((z ^ (z >> 31)) >> 40) as f32 / (1u64 << 24) as f32
    };
    (0..n)
        .map(|_| {
            let p = if rnd() < 0.2 {
                Vec3::new(rnd() * 4.0 - 2.0, 0.0, rnd() * 4.0 - 2.0)
            } else {
                let t = rnd() * std::f32::consts::TAU;
                let r = 0.5 * (1.0 - t.cos());
                Vec3::new(
                    r * t.cos() + 0.5 + 0.01 * (rnd() - 0.5),
                    0.0,
                    r * t.sin() + 0.01 * (rnd() - 0.5),
                )
            };
            Photon::new(p, Vec3::splat(rnd()), Vec3::Y)
        })
        .collect()
}

fn main() {
    let n = std::env::var("BALANCE_N")
        .ok()
        .and_then(|s| s.parse::<f64>().ok())
        .map_or(20_000_000, |v| v as usize);
    let rounds: usize = std::env::var("ROUNDS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(3);
    let input = photons(n);
    println!("{n} photons, best of {rounds}");
    println!(
        "{:<9} {:>9} {:>9} {:>7} {:>9} {:>9}",
        "layout", "1 thread", "2 threads", "ratio", "cpu 1", "cpu 2"
    );
    let layouts = std::env::var("LAYOUTS").unwrap_or_else(|_| "bucketed heap".into());
    for layout in layouts.split_whitespace() {
        let mut best = [f64::INFINITY; 2];
        let mut cpu = [f64::INFINITY; 2];
        let mut out: [Vec<Photon>; 2] = [Vec::new(), Vec::new()];
        for _ in 0..rounds {
            for (t, threads) in [1usize, 2].into_iter().enumerate() {
                let pool = rayon::ThreadPoolBuilder::new()
                    .num_threads(threads)
                    .build()
                    .expect("thread pool");
                // As photon-balance allocates it: on huge pages where the kernel allows.
                let mut ps = Vec::with_capacity(n);
                photon_map::advise_huge_pages(&mut ps);
                ps.extend_from_slice(&input);
                let (start, c0) = (Instant::now(), cpu_seconds());
                pool.install(|| match layout {
                    "heap" => balance(&mut ps),
                    _ => balance_bucketed(&mut ps, photon_map::DEFAULT_BUCKET as usize),
                });
                best[t] = best[t].min(start.elapsed().as_secs_f64());
                cpu[t] = cpu[t].min(cpu_seconds() - c0);
                out[t] = ps;
            }
        }
        assert!(out[0] == out[1], "{layout}: 1 and 2 threads differ");
        println!(
            "{layout:<9} {:>9.3} {:>9.3} {:>7.2} {:>9.3} {:>9.3}",
            best[0],
            best[1],
            best[0] / best[1],
            cpu[0],
            cpu[1]
        );
    }
}

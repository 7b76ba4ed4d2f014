//! Writes a synthetic photon stream (caustic-like: 80 % along a cardioid on the floor, 20 %
//! uniform) to stdout, for measuring `photon-balance` on large inputs without a scene:
//!
//! `cargo run --release -p photon-map --example make_stream -- 10000000 | photon-balance -o big.pm`

use std::io::{BufWriter, Write};

use glam::Vec3;
use photon_map::{Photon, StreamInfo, StreamWriter};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let n: u64 = match std::env::args().nth(1) {
        Some(a) => a.parse::<f64>()? as u64,
        None => 1_000_000,
    };
    let mut s = 0x1234_5678_9abc_def0u64;
    let mut rnd = move || {
        s = s.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = s;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        ((z ^ (z >> 31)) >> 40) as f32 / (1u64 << 24) as f32
    };
    let info = StreamInfo {
        scene_hash: 0,
        seed: 0,
        shard: (0, 1),
        tool: "make_stream".into(),
    };
    let stdout = std::io::stdout().lock();
    let mut w = StreamWriter::new(BufWriter::with_capacity(1 << 20, stdout), info)?;
    for _ in 0..n {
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
        w.push(&Photon::new(p, Vec3::splat(rnd()), Vec3::Y))?;
    }
    w.finish(n * 2)?.flush()?;
    Ok(())
}

//! The colour of the caustic in rendered views (the cognac scene's check that it is amber-red):
//!
//! `cargo run --release -p scene-gen --example caustic_colour -- out/cognac-*.exr`
//!
//! For each EXR, over the pixels of its caustic layer brighter than `--fraction` (default 0.25)
//! of the layer's 99.9th percentile of luminance: the mean caustic RGB, and the same divided
//! by the colour of directly lit receivers in that image (pixels with direct light and almost
//! no caustic), which takes out the receiver's own colour and leaves the tint of the light
//! that made the caustic (white light gives about 1 : 1 : 1). Both normalised to red = 1.
//! One JSON line per file.

use anyhow::{Context, Result, bail};
use caustic_render::output::read_exr;
use glam::{DVec3, Vec3};

fn luminance(c: Vec3) -> f32 {
    0.2126 * c.x + 0.7152 * c.y + 0.0722 * c.z
}

fn main() -> Result<()> {
    let mut fraction = 0.25f32;
    let mut files = Vec::new();
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        if a == "--fraction" {
            fraction = args
                .next()
                .and_then(|s| s.parse().ok())
                .context("--fraction F")?;
        } else {
            files.push(a);
        }
    }
    if files.is_empty() {
        bail!("usage: caustic_colour [--fraction F] VIEW.exr...");
    }
    for f in files {
        let l = read_exr(f.as_ref())?;
        let mut lum: Vec<f32> = l
            .caustic
            .iter()
            .map(|&c| luminance(c))
            .filter(|&y| y > 0.0)
            .collect();
        if lum.is_empty() {
            bail!("{f}: no caustic");
        }
        lum.sort_by(f32::total_cmp);
        let top = lum[((lum.len() - 1) as f64 * 0.999) as usize];
        let threshold = fraction * top;
        let (mut caustic, mut n) = (DVec3::ZERO, 0usize);
        let (mut lit, mut m) = (DVec3::ZERO, 0usize);
        for (c, d) in l.caustic.iter().zip(&l.direct) {
            if luminance(*c) >= threshold {
                caustic += c.as_dvec3();
                n += 1;
            } else if luminance(*d) > 0.0 && luminance(*c) < 0.01 * threshold {
                lit += d.as_dvec3();
                m += 1;
            }
        }
        let caustic = caustic / n as f64;
        let norm = |v: DVec3| v / v.x;
        let mut line = format!(
            "{{\"file\": {f:?}, \"pixels\": {n}, \"threshold\": {threshold:.4e}, \
             \"caustic_rgb\": [{:.4e}, {:.4e}, {:.4e}], \"caustic_rgb_over_red\": [1, {:.3}, {:.3}]",
            caustic.x,
            caustic.y,
            caustic.z,
            norm(caustic).y,
            norm(caustic).z
        );
        if m > 0 {
            let tint = norm(caustic / (lit / m as f64));
            line += &format!(
                ", \"lit_pixels\": {m}, \"light_tint_over_red\": [1, {:.3}, {:.3}]",
                tint.y, tint.z
            );
        }
        println!("{line}}}");
    }
    Ok(())
}

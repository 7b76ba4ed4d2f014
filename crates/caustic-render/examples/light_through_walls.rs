//! Light through walls on the `ring` scene: the mean caustic radiance on the floor in a band
//! just outside the ring's outer wall (where no caustic photon can land: the wall is black
//! outside and the light is inside), as a fraction of the mean inside the ring. A disc that
//! grows until it holds N photons reaches across the 2 cm wall; a footprint does not.
//!
//!     cargo run --release -p caustic-render --example light_through_walls -- \
//!         scenes/ring.gltf out/ring.exr [--band 0.05]
//!
//! Prints one JSON line: inside and band means, their ratio, pixel counts.

use std::path::PathBuf;

use anyhow::{Context, Result, bail};
use caustic_render::output::read_exr;
use scene::Scene;

fn main() -> Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let (Some(scene), Some(exr)) = (args.first(), args.get(1)) else {
        bail!("usage: light_through_walls SCENE.gltf RENDER.exr [--band METRES]");
    };
    let band: f32 = match args.iter().position(|a| a == "--band") {
        Some(i) => args.get(i + 1).context("--band needs a value")?.parse()?,
        None => 0.05,
    };
    let scene = Scene::load(&PathBuf::from(scene))?;
    let layers = read_exr(&PathBuf::from(exr))?;
    let mut camera = scene
        .cameras
        .first()
        .context("the scene has no camera")?
        .clone();
    camera.width = layers.width;
    camera.height = layers.height;
    // The ring of SCENES.md: inner wall radius 1.0, outer 1.02, floor at y = 0.
    let (inner, outer) = (1.0f32, 1.02f32);
    let (mut sum_in, mut n_in, mut sum_band, mut n_band) = (0f64, 0usize, 0f64, 0usize);
    for y in 0..layers.height {
        for x in 0..layers.width {
            let ray = camera.ray(x as f32 + 0.5, y as f32 + 0.5);
            let Some(hit) = scene.intersect(&ray) else {
                continue;
            };
            if hit.position.y.abs() > 1e-4 || !scene.material(&hit).receives_caustics() {
                continue;
            }
            let r = (hit.position.x * hit.position.x + hit.position.z * hit.position.z).sqrt();
            let l = layers.caustic[layers.index(x, y)].element_sum() as f64 / 3.0;
            if r < inner {
                sum_in += l;
                n_in += 1;
            } else if r > outer && r < outer + band {
                sum_band += l;
                n_band += 1;
            }
        }
    }
    if n_in == 0 || n_band == 0 {
        bail!("no floor pixels inside the ring or in the band: is this the ring scene?");
    }
    let (mean_in, mean_band) = (sum_in / n_in as f64, sum_band / n_band as f64);
    println!(
        "{{\"inside_mean\": {mean_in:e}, \"band_mean\": {mean_band:e}, \"ratio\": {:e}, \
         \"inside_pixels\": {n_in}, \"band_pixels\": {n_band}, \"band_m\": {band}}}",
        mean_band / mean_in
    );
    Ok(())
}

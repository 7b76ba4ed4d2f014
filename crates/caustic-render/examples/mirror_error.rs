//! The mirror scene's error study (used by scripts/mirror-error):
//!
//! - `mirror_error photons SCENE --emitted N -o STREAM`: the mirror scene's caustic photons
//!   generated analytically (no photon tracer), as a photon stream for photon-balance;
//! - `mirror_error compare SCENE EXR`: the caustic layer of a rendered view against the closed
//!   form of docs/scenes.md, as one JSON line.

use std::path::PathBuf;

use anyhow::{Context, Result};
use caustic_compare::closed_form::{MirrorSetup, caustic_error};
use caustic_render::output::read_exr;
use clap::{Parser, Subcommand};
use photon_map::{StreamInfo, StreamWriter};
use scene::Scene;

#[derive(Parser)]
struct Cli {
    #[command(subcommand)]
    cmd: Cmd,
}

#[derive(Subcommand)]
enum Cmd {
    /// Write the analytic caustic photons of the mirror scene as a photon stream.
    Photons {
        scene: PathBuf,
        #[arg(long, default_value_t = 1_000_000)]
        emitted: u64,
        #[arg(long, default_value_t = 1)]
        seed: u64,
        #[arg(short, long)]
        output: PathBuf,
    },
    /// Compare a rendered EXR's caustic layer with the closed form.
    Compare {
        scene: PathBuf,
        exr: PathBuf,
        /// Camera index the EXR was rendered from.
        #[arg(long, default_value_t = 0)]
        camera: usize,
        /// Pixels kept must have every pixel within this many pixels on the lit floor.
        #[arg(long, default_value_t = 3)]
        margin_px: u32,
        /// ... and lie this far (metres, on the floor) inside the caustic's edges.
        #[arg(long, default_value_t = 0.0)]
        margin_m: f32,
    },
}

fn main() -> Result<()> {
    match Cli::parse().cmd {
        Cmd::Photons {
            scene,
            emitted,
            seed,
            output,
        } => {
            let s = Scene::load(&scene).map_err(|e| anyhow::anyhow!("{e}"))?;
            let mut rng = caustic_render::sampling::Rng::new(seed, 0x6d69_7272_6f72);
            let photons = MirrorSetup::from_scene(&s, &scene)?.photons(emitted, || rng.next_f32());
            let info = StreamInfo {
                scene_hash: scene::scene_hash(&scene)?,
                seed,
                shard: (0, 1),
                tool: "mirror_error (analytic)".into(),
            };
            let file = std::fs::File::create(&output)
                .with_context(|| format!("{}: cannot create", output.display()))?;
            let mut w = StreamWriter::new(std::io::BufWriter::new(file), info)?;
            w.push_all(&photons)?;
            w.finish(emitted)?;
            eprintln!("{} photons stored of {emitted} emitted", photons.len());
        }
        Cmd::Compare {
            scene,
            exr,
            camera,
            margin_px,
            margin_m,
        } => {
            let s = Scene::load(&scene).map_err(|e| anyhow::anyhow!("{e}"))?;
            let layers = read_exr(&exr)?;
            let cam = s
                .cameras
                .get(camera)
                .context("no such camera")?
                .with_resolution(layers.width, layers.height);
            let setup = MirrorSetup::from_scene(&s, &scene)?;
            let err = caustic_error(&s, &cam, &layers.caustic, &setup, margin_px, margin_m)?;
            println!("{}", serde_json::to_string(&err)?);
        }
    }
    Ok(())
}

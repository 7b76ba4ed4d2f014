//! Writes the canonical scenes: `scene-gen scenes/` (re)creates every scenes/<name>.gltf + .bin.

use std::path::PathBuf;

use anyhow::Context;
use clap::Parser;

/// Generate the canonical scenes of SCENES.md as glTF 2.0 (.gltf + .bin).
#[derive(Parser)]
#[command(version, about)]
struct Args {
    /// Directory to write into (created if missing).
    out: PathBuf,
    /// Only these scenes (default: all).
    #[arg(long)]
    only: Vec<String>,
}

fn main() -> anyhow::Result<()> {
    let args = Args::parse();
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("creating {}", args.out.display()))?;
    for spec in scene_gen::canonical() {
        if !args.only.is_empty() && !args.only.contains(&spec.name) {
            continue;
        }
        let files = scene_gen::write(&spec, &args.out)
            .with_context(|| format!("writing scene {} into {}", spec.name, args.out.display()))?;
        eprintln!(
            "scene-gen: {} ({} triangles)",
            files.gltf.display(),
            files.triangles
        );
    }
    Ok(())
}

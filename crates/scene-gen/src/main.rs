//! Writes the canonical scenes: `scene-gen scenes/` (re)creates every scenes/<name>.gltf + .bin.

use std::path::PathBuf;

use anyhow::{Context, bail};
use clap::Parser;

/// Generate the canonical scenes of docs/scenes.md as glTF 2.0 (.gltf + .bin).
#[derive(Parser)]
#[command(version, about)]
struct Args {
    /// Directory to write into (created if missing).
    out: PathBuf,
    /// Only these scenes (default: all).
    #[arg(long)]
    only: Vec<String>,
    /// Write only the cognac scene, with CELLS x CELLS quads of sand (2 CELLS^2 triangles;
    /// the canonical scene has 256), as `cognac-detail<CELLS>` so the canonical file is never
    /// replaced: 708 gives 1M triangles of sand, 1415 4M.
    #[arg(long, value_name = "CELLS")]
    detail: Option<u32>,
}

fn main() -> anyhow::Result<()> {
    let args = Args::parse();
    let specs = match args.detail {
        Some(cells) => {
            if !(1..=8192).contains(&cells) {
                bail!("--detail {cells}: give 1 to 8192 cells a side");
            }
            vec![scene_gen::canonical::cognac(
                &format!("cognac-detail{cells}"),
                cells,
            )]
        }
        None => scene_gen::canonical(),
    };
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("creating {}", args.out.display()))?;
    for spec in specs {
        if args.detail.is_none() && !args.only.is_empty() && !args.only.contains(&spec.name) {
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

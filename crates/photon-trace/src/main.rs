//! photon-trace: writes the caustic photon stream of a scene (see the `photon_trace` crate).

use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::{Context, Result, bail};
use clap::Parser;
use clap::builder::TypedValueParser;
use photon_trace::output::{is_broken_pipe, write_atomically};
use photon_trace::{Aiming, Options, RunStats, Sequence, Shard, run};

/// Emit photons towards the specular objects of a glTF scene, follow them through mirrors and
/// glass, and write the caustic photons (an unbalanced photon stream) to stdout or a file.
#[derive(Parser, Debug)]
#[command(version)]
struct Args {
    /// The scene (glTF 2.0).
    scene: PathBuf,
    /// Photons emitted by the whole run (all shards together).
    #[arg(long, default_value_t = 1_000_000)]
    photons: u64,
    /// Random seed: the same seed gives the same photons whatever the thread count.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Trace only part I of N (0-based) of the run's photon sequence.
    #[arg(long, default_value = "0/1")]
    shard: Shard,
    /// Output file (written atomically); stdout when absent.
    #[arg(short, long)]
    output: Option<PathBuf>,
    /// Write the run's statistics as JSON.
    #[arg(long)]
    stats: Option<PathBuf>,
    /// Where to emit: projected (default), cones, or uniform over the sphere (for checking that
    /// aiming does not bias; converges far more slowly).
    #[arg(long, hide = true, value_enum, default_value_t = Aiming::Projected)]
    emission: Aiming,
    /// Where the photons' emission directions come from: r2 (default), a randomly shifted
    /// low-discrepancy sequence that spreads them evenly (lower error at the same photon
    /// count), or random (independent random numbers).
    #[arg(long, default_value_t = Sequence::R2,
          value_parser = clap::builder::PossibleValuesParser::new(Sequence::NAMES)
              .map(|s| s.parse::<Sequence>().expect("a listed name")))]
    sequence: Sequence,
}

fn main() -> ExitCode {
    match real_main() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) if is_broken_pipe(e.as_ref()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("photon-trace: {e:#}");
            ExitCode::FAILURE
        }
    }
}

fn real_main() -> Result<()> {
    let args = Args::parse();
    if args.output.is_none() && std::io::stdout().is_terminal() {
        bail!(
            "refusing to write a binary photon stream to a terminal: redirect stdout or use -o FILE"
        );
    }
    let scene = scene::Scene::load(&args.scene).map_err(|e| anyhow::anyhow!("{e}"))?;
    for w in scene.warnings() {
        eprintln!("photon-trace: warning: {w}");
    }
    let hash = photon_map::scene_hash(&args.scene)
        .with_context(|| format!("reading {}", args.scene.display()))?;
    let opts = Options {
        photons: args.photons,
        seed: args.seed,
        shard: args.shard,
        aiming: args.emission,
        sequence: args.sequence,
    };
    if !scene.has_specular() {
        eprintln!(
            "photon-trace: {}: no specular object, so no caustic: writing an empty photon map",
            args.scene.display()
        );
    }
    let name = args.scene.display().to_string();
    let shard_photons = args.shard.len(args.photons);
    let bar = progress_bar(shard_photons);
    let mut tick = |done: u64| {
        if let Some(b) = &bar {
            b.set_position(done);
        }
    };
    let stats = match &args.output {
        Some(path) => write_atomically(path, |w| -> Result<_> {
            let (w, stats) = run(&scene, &name, hash, &opts, w, &mut tick)?;
            Ok((stats, w))
        })
        .with_context(|| format!("writing {}", path.display()))?,
        None => {
            // Block-buffered: stdout's own buffer flushes at every newline byte.
            let out = std::io::BufWriter::with_capacity(1 << 20, std::io::stdout().lock());
            let (mut out, stats) =
                run(&scene, &name, hash, &opts, out, &mut tick).context("writing stdout")?;
            out.flush().context("writing stdout")?;
            stats
        }
    };
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    eprintln!("{}", stats.summary());
    if let Some(path) = &args.stats {
        write_stats(path, &stats)?;
    }
    Ok(())
}

fn progress_bar(total: u64) -> Option<indicatif::ProgressBar> {
    if !std::io::stderr().is_terminal() {
        return None;
    }
    let bar = indicatif::ProgressBar::new(total);
    if let Ok(style) =
        indicatif::ProgressStyle::with_template("{bar:40} {pos}/{len} photons {per_sec} eta {eta}")
    {
        bar.set_style(style);
    }
    Some(bar)
}

fn write_stats(path: &Path, stats: &RunStats) -> Result<()> {
    write_atomically(path, |mut w| -> Result<_> {
        serde_json::to_writer_pretty(&mut w, stats)?;
        w.write_all(b"\n")?;
        Ok(((), w))
    })
    .with_context(|| format!("writing {}", path.display()))
}

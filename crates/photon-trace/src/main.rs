//! photon-trace: writes the caustic photon stream of a scene (see the `photon_trace` crate).

use std::io::Write;
use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{Context, Result};
use clap::builder::TypedValueParser;
use clap::{Parser, ValueEnum};
use photon_trace::{Aiming, Options, Sequence, Shard, run};
use tool_support::{Output, refuse_terminal, warn, write_json};

const TOOL: &str = "photon-trace";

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
    #[arg(long, hide = true, value_enum, default_value_t = AimingArg::Projected)]
    emission: AimingArg,
    /// Where the photons' emission directions come from: r2 (default), a randomly shifted
    /// low-discrepancy sequence that spreads them evenly (lower error at the same photon
    /// count), or random (independent random numbers).
    #[arg(long, default_value_t = Sequence::R2,
          value_parser = clap::builder::PossibleValuesParser::new(Sequence::NAMES)
              .map(|s| s.parse::<Sequence>().expect("a listed name")))]
    sequence: Sequence,
}

#[derive(Clone, Copy, Debug, ValueEnum)]
enum AimingArg {
    Uniform,
    Cones,
    Projected,
}

impl From<AimingArg> for Aiming {
    fn from(a: AimingArg) -> Aiming {
        match a {
            AimingArg::Uniform => Aiming::Uniform,
            AimingArg::Cones => Aiming::Cones,
            AimingArg::Projected => Aiming::Projected,
        }
    }
}

fn main() -> ExitCode {
    tool_support::finish(TOOL, real_main())
}

fn real_main() -> Result<()> {
    let args = Args::parse();
    if args.output.is_none() {
        refuse_terminal("photon stream")?;
    }
    // Read once: a pipe gives both the scene and its identity.
    let source = scene::SceneSource::read(&args.scene)?;
    let scene = scene::Scene::from_source(&source)?;
    for w in scene.warnings() {
        warn(TOOL, w);
    }
    let hash = scene::scene_hash_of(&args.scene, &source.bytes)
        .with_context(|| format!("reading {}", args.scene.display()))?;
    drop(source);
    let opts = Options {
        photons: args.photons,
        seed: args.seed,
        shard: args.shard,
        aiming: args.emission.into(),
        sequence: args.sequence,
    };
    if !scene.has_specular() {
        eprintln!(
            "{TOOL}: {}: no specular object, so no caustic: writing an empty photon map",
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
    let mut stats = match &args.output {
        Some(path) => {
            let mut out = Output::create(path)?;
            let (_, stats) = run(&scene, &name, hash, &opts, &mut out, &mut tick)?;
            out.commit()?;
            stats
        }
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
    stats.peak_rss_bytes = tool_support::peak_rss_bytes();
    eprintln!("{}", stats.summary());
    for w in stats.warnings() {
        eprintln!("photon-trace: warning: {w}");
    }
    if let Some(path) = &args.stats {
        write_json(path, &stats)
            .context("the photons are written and in place, but not the statistics")?;
    }
    Ok(())
}

fn progress_bar(total: u64) -> Option<indicatif::ProgressBar> {
    if !std::io::IsTerminal::is_terminal(&std::io::stderr()) {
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

//! `photon-balance`: reads one or more photon streams (stdin when none is named), merges
//! them, balances the kd-tree in place and writes the map to `-o FILE` (atomically) or
//! stdout. Layouts: by default the balanced tree in in-order layout with leaf buckets (the
//! fastest to search); `--heap` the paper's left-balanced heap; `--unbalanced` the
//! arrival-order tree of the paper's comparison. The work is `photon_map::build_map`.
//!
//! ```text
//! photon-trace scenes/ring.gltf --photons 1000000 | photon-balance > ring.pm
//! photon-balance shard-*.pms -o ring.pm --stats ring.balance.json
//! ```

use std::io::{self, Write};
use std::path::PathBuf;
use std::time::Instant;

use anyhow::{Context, Result};
use clap::Parser;
use photon_map::{Input, TreeLayout, build_map};
use serde::Serialize;
use tool_support::{Output, peak_rss_bytes, refuse_terminal, warn, write_json};

const TOOL: &str = "photon-balance";

/// Merges photon streams (from photon-trace) and writes the balanced photon map.
#[derive(Parser)]
#[command(version, about)]
struct Args {
    /// Photon streams to merge ("-" or none: stdin).
    inputs: Vec<PathBuf>,
    /// Write the map here (atomically) instead of stdout.
    #[arg(short, long)]
    output: Option<PathBuf>,
    /// Write the arrival-order (unbalanced) tree of the paper's comparison.
    #[arg(long, conflicts_with = "heap")]
    unbalanced: bool,
    /// Write the paper's left-balanced kd-tree in heap order (children of node i at 2i and
    /// 2i+1) instead of the default bucketed in-order layout.
    #[arg(long)]
    heap: bool,
    /// Leaf bucket size of the default layout.
    #[arg(long, default_value_t = photon_map::DEFAULT_BUCKET,
          value_parser = clap::value_parser!(u32).range(1..=4096))]
    bucket: u32,
    /// Also write the report as JSON to this file.
    #[arg(long)]
    stats: Option<PathBuf>,
}

/// The report (`--stats`).
#[derive(Serialize)]
struct BalanceStats {
    photons: usize,
    photons_emitted: u64,
    inputs: usize,
    layout: &'static str,
    seconds: f64,
    read_seconds: f64,
    balance_seconds: f64,
    write_seconds: f64,
    peak_rss_bytes: Option<u64>,
    bytes_per_photon: u32,
}

fn main() -> std::process::ExitCode {
    tool_support::finish(TOOL, run(Args::parse()))
}

fn run(args: Args) -> Result<()> {
    if args.output.is_none() {
        refuse_terminal("photon map")?;
    }
    let t0 = Instant::now();
    let inputs: Vec<Input> = if args.inputs.is_empty() {
        vec![Input::Stdin]
    } else {
        args.inputs.iter().cloned().map(Input::from_arg).collect()
    };
    let layout = if args.unbalanced {
        TreeLayout::ArrivalOrder
    } else if args.heap {
        TreeLayout::Heap
    } else {
        TreeLayout::Bucketed
    };
    // Opened first, so a bad output name is said before the inputs are read.
    let mut output = args.output.as_deref().map(Output::create).transpose()?;
    let built = build_map(&inputs, layout, args.bucket)?;
    for w in &built.warnings {
        warn(TOOL, w);
    }

    let t2 = Instant::now();
    match output.take() {
        Some(mut out) => {
            built.write(&mut out)?;
            out.commit()?;
        }
        None => {
            let mut w = io::BufWriter::with_capacity(1 << 20, io::stdout().lock());
            built.write(&mut w)?;
            w.flush().context("writing the photon map to stdout")?;
        }
    }
    let write_seconds = t2.elapsed().as_secs_f64();
    let seconds = t0.elapsed().as_secs_f64();
    let rss = peak_rss_bytes();
    let (layout_name, layout_key) = match layout {
        TreeLayout::ArrivalOrder => ("unbalanced (arrival-order tree)", "unbalanced"),
        TreeLayout::Heap => ("balanced (heap)", "heap"),
        TreeLayout::Bucketed => ("balanced (bucketed)", "bucketed"),
    };
    eprintln!(
        "{TOOL}: {} photons from {} input(s) ({} emitted), {layout_name}: read {:.3} s, {} {:.3} s, \
         write {write_seconds:.3} s, total {seconds:.3} s, peak RSS {}",
        built.photons.len(),
        inputs.len(),
        built.header.photons_emitted,
        built.seconds_read,
        if args.unbalanced { "build" } else { "balance" },
        built.seconds_balance,
        rss.map_or("unknown".to_string(), |b| format!(
            "{:.1} MiB",
            b as f64 / 1048576.0
        )),
    );
    if let Some(path) = &args.stats {
        let stats = BalanceStats {
            photons: built.photons.len(),
            photons_emitted: built.header.photons_emitted,
            inputs: inputs.len(),
            layout: layout_key,
            seconds,
            read_seconds: built.seconds_read,
            balance_seconds: built.seconds_balance,
            write_seconds,
            peak_rss_bytes: rss,
            bytes_per_photon: built.bytes_per_photon(),
        };
        write_json(path, &stats)
            .context("the map is written and in place, but not the statistics")?;
    }
    Ok(())
}

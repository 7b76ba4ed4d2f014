//! `photon-balance`: reads one or more photon streams (stdin when none is named), merges
//! them, balances the kd-tree in place and writes the map to `-o FILE` (atomically) or
//! stdout. Layouts: by default the balanced tree in in-order layout with leaf buckets (the
//! fastest to search); `--heap` the paper's left-balanced heap; `--unbalanced` the
//! arrival-order tree of the paper's comparison.
//!
//! ```text
//! photon-trace scenes/ring.gltf --photons 1000000 | photon-balance > ring.pm
//! photon-balance shard-*.pms -o ring.pm --stats ring.balance.json
//! ```

use std::fs::File;
use std::io::{self, BufReader, BufWriter, IsTerminal, Read, Write};
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result, bail};
use clap::Parser;
use photon_map::{Layout, Photon, StreamReader, build_unbalanced, merge_headers, write_map};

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

/// Peak resident set size of this process (VmHWM), in bytes.
fn peak_rss_bytes() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}

/// Writes `path` via a temporary file in the same directory and a rename, so readers never
/// see a half-written file.
fn write_atomically(
    path: &Path,
    write: impl FnOnce(&mut BufWriter<File>) -> Result<()>,
) -> Result<()> {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    let name = path.file_name().context("output path has no file name")?;
    let tmp = dir.join(format!(
        ".{}.tmp.{}",
        name.to_string_lossy(),
        std::process::id()
    ));
    let result = (|| -> Result<()> {
        let file = File::create(&tmp).with_context(|| format!("creating {}", tmp.display()))?;
        let mut w = BufWriter::with_capacity(1 << 20, file);
        write(&mut w)?;
        let file = w.into_inner().map_err(|e| e.into_error())?;
        file.sync_all()?;
        std::fs::rename(&tmp, path)?;
        Ok(())
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result.with_context(|| format!("writing {}", path.display()))
}

fn read_input(name: &str, r: impl Read, photons: &mut Vec<Photon>) -> Result<photon_map::Header> {
    let mut reader = StreamReader::new(BufReader::with_capacity(1 << 20, r), name)?;
    let mut capacity = photons.capacity();
    while reader.read_chunk(photons)? > 0 {
        // Grown (a pipe, whose size is unknown): the new part on huge pages too.
        if photons.capacity() != capacity {
            capacity = photons.capacity();
            photon_map::advise_huge_pages(photons);
        }
    }
    Ok(reader.header().clone())
}

fn layout_name(layout: Layout) -> &'static str {
    match layout {
        Layout::Unbalanced => "unbalanced (arrival-order tree)",
        Layout::Balanced => "balanced (heap)",
        Layout::Bucketed => "balanced (bucketed)",
        Layout::Stream => "stream",
    }
}

fn main() -> std::process::ExitCode {
    match run(Args::parse()) {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            // One line: the whole context chain, no backtrace.
            eprintln!("photon-balance: error: {e:#}");
            std::process::ExitCode::FAILURE
        }
    }
}

fn run(args: Args) -> Result<()> {
    if args.output.is_none() && io::stdout().is_terminal() {
        bail!(
            "refusing to write a binary photon map to a terminal: use -o FILE or redirect stdout"
        );
    }
    let t0 = Instant::now();
    let names: Vec<PathBuf> = if args.inputs.is_empty() {
        vec![PathBuf::from("-")]
    } else {
        args.inputs.clone()
    };
    // Reserve once from the file sizes (an upper bound) so the array never doubles.
    let size_hint: u64 = names
        .iter()
        .filter(|p| p.as_os_str() != "-")
        .filter_map(|p| std::fs::metadata(p).ok())
        .map(|m| m.len() / 20)
        .sum();
    let mut photons: Vec<Photon> = Vec::new();
    photons
        .try_reserve_exact(size_hint as usize)
        .context("not enough memory for the photons")?;
    photon_map::advise_huge_pages(&mut photons);
    let mut headers = Vec::new();
    for p in &names {
        let (name, header) = if p.as_os_str() == "-" {
            (
                "stdin".to_string(),
                read_input("stdin", io::stdin().lock(), &mut photons)?,
            )
        } else {
            let name = p.display().to_string();
            let file = File::open(p).with_context(|| format!("reading photon file {name}"))?;
            let h = read_input(&name, file, &mut photons)?;
            (name, h)
        };
        headers.push((name, header));
    }
    let layout = if args.unbalanced {
        Layout::Unbalanced
    } else if args.heap {
        Layout::Balanced
    } else {
        Layout::Bucketed
    };
    let (mut header, warnings) = merge_headers(&headers, layout)?;
    header.bucket = if layout == Layout::Bucketed {
        args.bucket
    } else {
        0
    };
    for w in &warnings {
        eprintln!("photon-balance: warning: {w}");
    }
    if header.photons_stored != photons.len() as u64 {
        bail!(
            "internal error: headers count {} photons, {} were read",
            header.photons_stored,
            photons.len()
        );
    }
    let t_read = t0.elapsed().as_secs_f64();

    let t1 = Instant::now();
    let links = match layout {
        Layout::Unbalanced => Some(build_unbalanced(&mut photons)),
        Layout::Balanced => {
            photon_map::balance(&mut photons);
            None
        }
        _ => {
            photon_map::balance_bucketed(&mut photons, args.bucket as usize);
            None
        }
    };
    let t_balance = t1.elapsed().as_secs_f64();

    let t2 = Instant::now();
    let write = |w: &mut dyn Write| -> Result<()> {
        write_map(w, &header, &photons, links.as_deref())?;
        Ok(())
    };
    match &args.output {
        Some(path) => write_atomically(path, |w| write(w))?,
        None => {
            let stdout = io::stdout().lock();
            let mut w = BufWriter::with_capacity(1 << 20, stdout);
            write(&mut w).context("writing the photon map to stdout")?;
            w.flush().context("writing the photon map to stdout")?;
        }
    }
    let t_write = t2.elapsed().as_secs_f64();
    let total = t0.elapsed().as_secs_f64();
    let rss = peak_rss_bytes();

    eprintln!(
        "photon-balance: {} photons from {} input(s) ({} emitted), {}: read {:.3} s, {} {:.3} s, \
         write {:.3} s, total {:.3} s, peak RSS {}",
        photons.len(),
        headers.len(),
        header.photons_emitted,
        layout_name(layout),
        t_read,
        if args.unbalanced { "build" } else { "balance" },
        t_balance,
        t_write,
        total,
        rss.map_or("unknown".to_string(), |b| format!(
            "{:.1} MiB",
            b as f64 / 1048576.0
        )),
    );
    if let Some(path) = &args.stats {
        let stats = serde_json::json!({
            "photons": photons.len(),
            "photons_emitted": header.photons_emitted,
            "inputs": headers.len(),
            "layout": match layout {
                Layout::Unbalanced => "unbalanced",
                Layout::Balanced => "heap",
                _ => "bucketed",
            },
            "seconds": total,
            "read_seconds": t_read,
            "balance_seconds": t_balance,
            "write_seconds": t_write,
            "peak_rss_bytes": rss,
            "bytes_per_photon": 20 + if args.unbalanced { 8 } else { 0 },
        });
        write_atomically(path, |w| {
            serde_json::to_writer_pretty(&mut *w, &stats)?;
            writeln!(w)?;
            Ok(())
        })?;
    }
    Ok(())
}

//! caustic-study: the error-against-time study, its references, its plot and the paper's table
//! (see the library's docs). scripts/error-vs-time, scripts/make-references and
//! scripts/paper-table build the workspace in release mode and call it.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result, bail};
use caustic_study::progressive::{self, PassesAs, ProgressiveConfig};
use caustic_study::references::{self, ReferenceConfig};
use caustic_study::stages::{Stages, parse_count};
use caustic_study::sweep::{self, find_reference};
use caustic_study::{paper_table, plot, settings};
use clap::{Parser, Subcommand, ValueEnum};

#[derive(Parser)]
#[command(version, about)]
struct Cli {
    #[command(subcommand)]
    cmd: Cmd,
}

/// `--passes-as`: the library's [`PassesAs`] (clap stays in the binary).
#[derive(Clone, Copy, Debug, ValueEnum)]
enum PassesArg {
    Seeds,
    Shards,
}

#[derive(Subcommand)]
enum Cmd {
    /// Error against run time: writes OUTDIR/error-vs-time.csv and OUTDIR/error-vs-time.png.
    Sweep {
        /// Small photon counts and a few settings (for CI).
        #[arg(long)]
        quick: bool,
        #[arg(default_value = "out/error-vs-time")]
        outdir: PathBuf,
        /// The references' cache (made there when missing; --quick makes small ones in
        /// OUTDIR/references instead).
        #[arg(long, default_value = "references")]
        references: PathBuf,
        #[arg(long, default_value_t = 2)]
        threads: usize,
        /// Image size (default 640x480; 320x240 with --quick).
        #[arg(long)]
        resolution: Option<String>,
        /// Scenes (comma-separated) instead of mirror,mirror-schlick,ring,sphere.
        #[arg(long, value_delimiter = ',')]
        scenes: Option<Vec<String>>,
        /// Photons emitted (comma-separated, e.g. 1e4,1e5) instead of the table's.
        #[arg(long, value_delimiter = ',', value_parser = parse_count)]
        photons: Option<Vec<u64>>,
        /// Only these settings of the table (comma-separated names).
        #[arg(long, value_delimiter = ',')]
        settings: Option<Vec<String>>,
        /// The many-views study's scene (`none`: no such study).
        #[arg(long, default_value = "ring")]
        views_scene: String,
        /// Passed to every render, after the setting's flags.
        #[arg(last = true)]
        extra: Vec<String>,
    },
    /// Plots a CSV the sweep wrote.
    Plot {
        csv: PathBuf,
        #[arg(short, long)]
        output: Option<PathBuf>,
    },
    /// Makes the references of scenes (default: ring, sphere, their Schlick variants, and
    /// cognac when scenes/cognac.gltf exists).
    References {
        /// Small references (1e6 photons a seed).
        #[arg(long)]
        quick: bool,
        #[arg(long, default_value = "references")]
        dir: PathBuf,
        /// Photons emitted for each of the two seeds.
        #[arg(long, value_parser = parse_count)]
        photons: Option<u64>,
        /// The most photons in one map.
        #[arg(long, value_parser = parse_count, default_value = "2e7")]
        map_photons: u64,
        #[arg(long, default_value = "640x480")]
        resolution: String,
        #[arg(long, default_value_t = 2)]
        threads: usize,
        /// Scene names (in scenes/).
        scenes: Vec<String>,
    },
    /// Error against time of progressive maps: PASSES maps (runs of seeds 1, 2, ..., or the
    /// shards of one run), each balanced on its own, the image after 1, 2, 4, ... maps
    /// compared with the reference; writes OUTDIR/progressive.csv and prints the log-log slope
    /// of error against time.
    Progressive {
        #[arg(default_value = "out/progressive")]
        outdir: PathBuf,
        #[arg(long, default_value = "ring")]
        scene: String,
        #[arg(long, default_value_t = 64)]
        passes: usize,
        #[arg(long, value_parser = parse_count, default_value = "2.5e5")]
        pass_photons: u64,
        /// A setting of the study's table (its trace and render flags).
        #[arg(long, default_value = "auto-32")]
        setting: String,
        /// How the passes are traced: runs of their own seeds (each an evenly spread
        /// low-discrepancy set), or the shards of one run (together exactly its photons).
        #[arg(long, value_enum, default_value_t = PassesArg::Seeds)]
        passes_as: PassesArg,
        #[arg(long, default_value = "references")]
        references: PathBuf,
        #[arg(long, default_value = "640x480")]
        resolution: String,
        #[arg(long, default_value_t = 2)]
        threads: usize,
    },
    /// The paper's table: OUTDIR/paper-table.md and .csv, and a PNG a scene.
    PaperTable {
        #[arg(default_value = "out/paper-table")]
        outdir: PathBuf,
        #[arg(long, value_parser = parse_count, default_value = "1e6")]
        photons: u64,
        /// `ring` is also traced with this many times the photons.
        #[arg(long, default_value_t = 100)]
        factor: u64,
        #[arg(long, default_value_t = 2)]
        threads: usize,
        /// Passed to every render.
        #[arg(last = true)]
        extra: Vec<String>,
    },
}

/// Photons a seed of a full reference, and of a quick one.
const REFERENCE_PHOTONS: u64 = 40_000_000;
const QUICK_REFERENCE_PHOTONS: u64 = 1_000_000;

fn main() -> std::process::ExitCode {
    tool_support::finish("caustic-study", real_main())
}

fn log(line: &str) {
    eprintln!("{line}");
}

fn reference_scenes(names: &[String]) -> Result<Vec<PathBuf>> {
    let names: Vec<String> = if names.is_empty() {
        let mut v: Vec<String> = ["ring", "ring-s1", "ring-s0.3", "ring-s0.1", "ring-s0.03"]
            .iter()
            .chain(&[
                "sphere",
                "sphere-s1",
                "sphere-s0.3",
                "sphere-s0.1",
                "sphere-s0.03",
            ])
            .map(|s| s.to_string())
            .collect();
        if Path::new("scenes/cognac.gltf").exists() {
            v.push("cognac".into());
        }
        v
    } else {
        names.to_vec()
    };
    names
        .iter()
        .map(|n| {
            let p = PathBuf::from(format!("scenes/{n}.gltf"));
            if !p.exists() {
                bail!("{}: no such scene", p.display());
            }
            Ok(p)
        })
        .collect()
}

fn real_main() -> Result<()> {
    match Cli::parse().cmd {
        Cmd::Sweep {
            quick,
            outdir,
            references,
            threads,
            resolution,
            scenes,
            photons,
            settings: only,
            views_scene,
            extra,
        } => {
            let t0 = Instant::now();
            let resolution =
                resolution.unwrap_or_else(|| if quick { "320x240" } else { "640x480" }.into());
            let stages = Stages::beside_this_program(threads)?;
            let quick_refs = outdir.join("references");
            let dirs = if quick {
                vec![references.clone(), quick_refs.clone()]
            } else {
                vec![references.clone()]
            };
            let mut cfg = sweep::default_config(outdir.clone(), quick, dirs);
            cfg.resolution = resolution.clone();
            cfg.extra = extra;
            if let Some(s) = scenes {
                cfg.scenes = s;
            }
            if let Some(p) = photons {
                cfg.photons = p;
            }
            if let Some(names) = only {
                let all = settings::settings(false);
                cfg.settings = names
                    .iter()
                    .map(|n| {
                        all.iter()
                            .find(|s| &s.name == n)
                            .cloned()
                            .with_context(|| format!("no setting {n} in the table"))
                    })
                    .collect::<Result<_>>()?;
            }
            cfg.views_scene = (views_scene != "none").then_some(views_scene);
            // References missing: made now (small ones for --quick).
            let mut missing = Vec::new();
            for s in cfg.scenes.iter().chain(&cfg.views_scene) {
                if s != "mirror"
                    && s != "mirror-schlick"
                    && !missing.contains(s)
                    && find_reference(&cfg.reference_dirs, s, &resolution)?.is_none()
                {
                    missing.push(s.clone());
                }
            }
            if !missing.is_empty() {
                let (dir, photons) = if quick {
                    (quick_refs, QUICK_REFERENCE_PHOTONS)
                } else {
                    (references, REFERENCE_PHOTONS)
                };
                log(&format!(
                    "making the references of {} in {} ({} photons a seed)",
                    missing.join(", "),
                    dir.display(),
                    caustic_study::stages::show_count(photons)
                ));
                let rc = ReferenceConfig {
                    dir,
                    photons,
                    map_photons: 20_000_000,
                    render_flags: references::render_flags(),
                    resolution: resolution.clone(),
                };
                references::make(&stages, &rc, &reference_scenes(&missing)?, &mut |l| log(l))?;
            }
            let rows = sweep::sweep(&stages, &cfg, &mut |l| log(l))?;
            let csv = outdir.join("error-vs-time.csv");
            let png = outdir.join("error-vs-time.png");
            plot::plot(&plot::points(&sweep::read_csv(&csv)?)?, &png)?;
            log(&format!(
                "{} runs in {:.0} s: wrote {} and {}",
                rows.len(),
                t0.elapsed().as_secs_f64(),
                csv.display(),
                png.display()
            ));
        }
        Cmd::Plot { csv, output } => {
            let png = output.unwrap_or_else(|| csv.with_extension("png"));
            plot::plot(&plot::points(&sweep::read_csv(&csv)?)?, &png)?;
            log(&format!("wrote {}", png.display()));
        }
        Cmd::References {
            quick,
            dir,
            photons,
            map_photons,
            resolution,
            threads,
            scenes,
        } => {
            let stages = Stages::beside_this_program(threads)?;
            let rc = ReferenceConfig {
                dir,
                photons: photons.unwrap_or(if quick {
                    QUICK_REFERENCE_PHOTONS
                } else {
                    REFERENCE_PHOTONS
                }),
                map_photons,
                render_flags: references::render_flags(),
                resolution,
            };
            log(&format!(
                "references: {} photons a seed, renderer flags {:?}",
                caustic_study::stages::show_count(rc.photons),
                rc.render_flags.join(" ")
            ));
            let infos =
                references::make(&stages, &rc, &reference_scenes(&scenes)?, &mut |l| log(l))?;
            for i in infos {
                for c in &i.cameras {
                    println!(
                        "{}: own error (rel_rmse) {:.4}, seeds against each other {:.4} (bias {:+.4}), {} photons a seed, {:.0} s",
                        c.file,
                        c.own_rel_rmse,
                        c.seeds_rel_rmse,
                        c.seeds_bias,
                        i.photons_per_seed,
                        i.seconds
                    );
                }
            }
        }
        Cmd::Progressive {
            outdir,
            scene,
            passes,
            pass_photons,
            setting,
            passes_as,
            references,
            resolution,
            threads,
        } => {
            let stages = Stages::beside_this_program(threads)?;
            let setting = settings::settings(false)
                .into_iter()
                .find(|s| s.name == setting)
                .with_context(|| format!("no setting {setting} in the table"))?;
            let cfg = ProgressiveConfig {
                out: outdir,
                scene: reference_scenes(std::slice::from_ref(&scene))?.remove(0),
                passes,
                photons_per_pass: pass_photons,
                setting,
                passes_as: match passes_as {
                    PassesArg::Seeds => PassesAs::Seeds,
                    PassesArg::Shards => PassesAs::Shards,
                },
                resolution,
                reference_dirs: vec![references],
            };
            let points = progressive::progressive(&stages, &cfg, &mut |l| log(l))?;
            let (raw, corrected) = progressive::slopes(&points);
            let show = |s: Option<f64>| s.map_or("-".to_string(), |s| format!("{s:.3}"));
            println!(
                "{scene} {}: log-log slope of rel_rmse against total seconds {} ({} with the reference's own error taken out), over {:.1} to {:.1} s; wrote {}",
                cfg.setting.name,
                show(raw),
                show(corrected),
                points.first().map_or(0.0, |p| p.seconds_total),
                points.last().map_or(0.0, |p| p.seconds_total),
                progressive::csv_path(&cfg.out).display()
            );
        }
        Cmd::PaperTable {
            outdir,
            photons,
            factor,
            threads,
            extra,
        } => {
            let stages = Stages::beside_this_program(threads)?;
            paper_table::table(
                &stages,
                Path::new("scenes"),
                photons,
                factor,
                &extra,
                &outdir,
                &mut |l| log(l),
            )?;
            print!(
                "{}",
                std::fs::read_to_string(outdir.join("paper-table.md"))?
            );
        }
    }
    Ok(())
}

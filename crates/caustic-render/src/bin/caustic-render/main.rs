//! caustic-render: renders a scene with its caustic photon map (see the library's docs).

use std::path::PathBuf;

mod limits;
mod run;

use anyhow::{Context, Result, bail};
use caustic_render::estimate::{Filter, Kernel};
use caustic_render::view::Adaptive;
use caustic_render::whitted::TraceSettings;
use clap::{Parser, ValueEnum};
use run::{CameraChoice, Options, run};

#[derive(Clone, Copy, Debug, ValueEnum)]
enum EstimateArg {
    /// The paper's: the N nearest photons (--nearest) within R, per eye sample.
    Knn,
    /// The pixel's footprint (ray differentials through mirrors and glass), once per pixel:
    /// the pixel's box-filtered radiance; the paper's disc where the footprint is unusable.
    Footprint,
    /// The larger of the footprint and the disc of --min-photons photons (at most --max-blur
    /// footprints wide): the footprint wherever it holds enough photons.
    Auto,
}

#[derive(Clone, Copy, Debug, ValueEnum)]
enum FilterArg {
    /// Every photon in the disc weighs 1 (the paper's estimate).
    None,
    /// Cone filter: weight 1 - d/(k r), normalised by (1 - 2/(3k)) pi r^2 (see --cone-k).
    Cone,
}

/// Ray traces a glTF scene with its caustic photon map: direct light with shadow rays, mirrors
/// and glass followed from the eye, and the caustic radiance estimate with the receiver's BRDF
/// applied to each photon's own incoming direction.
///
/// Writes a one-part float32 EXR (channels R,G,B = beauty; direct.*, caustic.*, specular.*)
/// in W/(m^2 sr), no exposure applied, and an sRGB PNG preview of the beauty layer.
/// receiver.Y is the fraction of a pixel's samples whose first hit receives caustics.
/// Layers: direct and caustic are summed along the whole specular eye path;
/// beauty = direct + caustic; specular = the part of beauty reached through at least one
/// mirror or glass bounce.
#[derive(Parser, Debug)]
#[command(version, about, long_about)]
struct Cli {
    /// The scene (glTF 2.0).
    scene: PathBuf,

    /// The photon map (from photon-balance); checked against the scene file. Several
    /// (`--map a.pm --map b.pm`, e.g. other seeds or the shards of one trace, each balanced)
    /// are rendered in turn, one in memory at a time, and accumulated by their emitted
    /// photons; the images are rewritten after each, so the best image so far is always on
    /// disk; disc kernels shrink from map to map.
    #[arg(long = "map", required_unless_present = "maps")]
    map: Vec<PathBuf>,

    /// A file listing more maps, one path a line (`-`: stdin), read as the render goes: a FIFO
    /// lets a tracer feed maps as it makes them.
    #[arg(long)]
    maps: Option<PathBuf>,

    /// Stop after the map at which every view's caustic has a predicted relative error (from
    /// the photons its estimates used: about 1/sqrt(photons) a pixel) at most this; otherwise
    /// say how many photons would reach it.
    #[arg(long)]
    target_error: Option<f64>,

    /// Camera to render: its name, its index in the scene (0: the first), or `all` (scene, BVH
    /// and map are loaded once for all views).
    #[arg(long, default_value = "0")]
    camera: CameraChoice,

    /// Image size WxH for every view (default: the camera's extras, else 640 wide).
    #[arg(long, value_parser = parse_resolution)]
    resolution: Option<(u32, u32)>,

    /// Stratified jittered samples per pixel (a jittered grid when a square, else N-rooks).
    #[arg(long, default_value_t = 4)]
    spp: usize,

    /// Adaptive sampling: after --spp samples, pixels whose beauty contrast |a-b|/(a+b) to a
    /// neighbour exceeds --adaptive-threshold get --adaptive-spp more samples.
    #[arg(long)]
    adaptive: bool,

    /// Contrast above which a pixel is refined (pairs darker than 1e-3 of the image's mean
    /// luminance never count).
    #[arg(long, default_value_t = 0.1)]
    adaptive_threshold: f32,

    /// Extra samples per refined pixel (default 3 x --spp).
    #[arg(long)]
    adaptive_spp: Option<usize>,

    /// The caustic estimate's kernel.
    #[arg(long, value_enum, default_value_t = EstimateArg::Auto)]
    estimate: EstimateArg,

    /// N of the paper's estimate (--estimate knn; and --estimate footprint where a footprint
    /// is unusable): photons used by each caustic radiance estimate.
    #[arg(long, default_value_t = 100)]
    nearest: usize,

    /// N_min of --estimate auto: a footprint holding fewer photons gives way to the disc of
    /// this many, when that disc is larger.
    #[arg(long, default_value_t = 32)]
    min_photons: usize,

    /// --estimate auto's disc is at most this many footprint radii wide (so in a dense map it
    /// never blurs more than a few pixels, nor reaches across walls), unless the map is so
    /// sparse that the disc of --min-photons at its mean density is wider.
    #[arg(long, default_value_t = 4.0)]
    max_blur: f32,

    /// R: largest search radius in metres; where fewer than N photons lie within R the estimate
    /// divides by pi R^2. Default: 2.5% of the scene's bounding-box diagonal.
    #[arg(long)]
    max_radius: Option<f32>,

    /// Photon weighting inside the search disc.
    #[arg(long, value_enum, default_value_t = FilterArg::None)]
    filter: FilterArg,

    /// k >= 1 of the cone filter.
    #[arg(long, default_value_t = 1.1)]
    cone_k: f32,

    /// Mirror/glass bounces followed along an eye path.
    #[arg(long, default_value_t = TraceSettings::default().max_depth)]
    max_depth: u32,

    /// EXR output; `{camera}` is replaced by the camera's name (with several views and no
    /// `{camera}`, `-<camera>` is added before the extension). Default: <scene stem>.exr.
    #[arg(short, long)]
    output: Option<String>,

    /// PNG preview path or pattern (default: the EXR's name with .png).
    #[arg(long)]
    png: Option<String>,

    /// Do not write the PNG preview.
    #[arg(long, conflicts_with = "png")]
    no_png: bool,

    /// PNG exposure: `auto` (the 99th percentile of the beauty's luminance maps to white) or
    /// stops (the preview is beauty x 2^exposure, sRGB, clipped). The EXR never has exposure.
    #[arg(long, default_value = "auto", allow_negative_numbers = true, value_parser = parse_exposure)]
    exposure: Exposure,

    /// Write the run's statistics (per view: seconds_render, rays, lookups...) as JSON.
    #[arg(long)]
    stats: Option<PathBuf>,

    /// Render even if the map was traced from another scene file.
    #[arg(long)]
    force: bool,

    /// Seed of the sample jitter.
    #[arg(long, default_value_t = 0)]
    seed: u64,

    /// Worker threads (default: all cores).
    #[arg(long)]
    threads: Option<usize>,
}

fn parse_resolution(s: &str) -> Result<(u32, u32), String> {
    let (w, h) = s
        .split_once(['x', 'X'])
        .ok_or_else(|| format!("{s:?} is not WxH"))?;
    let w: u32 = w
        .trim()
        .parse()
        .map_err(|_| format!("bad width in {s:?}"))?;
    let h: u32 = h
        .trim()
        .parse()
        .map_err(|_| format!("bad height in {s:?}"))?;
    if w == 0 || h == 0 || w > 65_536 || h > 65_536 {
        return Err(format!("resolution {s:?} out of range"));
    }
    Ok((w, h))
}

/// `--exposure`: None is `auto`, otherwise a finite number of stops.
#[derive(Clone, Copy, Debug)]
struct Exposure(Option<f32>);

fn parse_exposure(s: &str) -> Result<Exposure, String> {
    if s == "auto" {
        return Ok(Exposure(None));
    }
    match s.parse::<f32>() {
        Ok(v) if v.is_finite() => Ok(Exposure(Some(v))),
        _ => Err(format!("expected `auto` or a number of stops, got `{s}`")),
    }
}

const TOOL: &str = "caustic-render";

fn main() -> std::process::ExitCode {
    tool_support::finish(TOOL, real_main())
}

fn real_main() -> Result<()> {
    let cli = Cli::parse();
    if let Some(n) = cli.threads {
        limits::check_threads(n)?;
        rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build_global()?;
    }
    if let Some(t) = cli.target_error
        && !(t.is_finite() && t > 0.0)
    {
        bail!("--target-error must be a positive number, not {t}");
    }
    let mut opts = Options::new(cli.scene, cli.map);
    opts.map_list = cli.maps;
    opts.target_error = cli.target_error;
    opts.camera = cli.camera;
    opts.resolution = cli.resolution;
    opts.spp = cli.spp;
    opts.adaptive = cli.adaptive.then(|| Adaptive {
        threshold: cli.adaptive_threshold,
        extra_spp: cli.adaptive_spp.unwrap_or(3 * cli.spp),
    });
    opts.nearest = cli.nearest;
    opts.kernel = match cli.estimate {
        EstimateArg::Knn => Kernel::Knn,
        EstimateArg::Footprint => Kernel::Footprint,
        EstimateArg::Auto => Kernel::Auto,
    };
    opts.min_photons = cli.min_photons;
    opts.max_blur = cli.max_blur;
    opts.max_radius = cli.max_radius;
    opts.filter = match cli.filter {
        FilterArg::None => Filter::None,
        FilterArg::Cone => Filter::Cone { k: cli.cone_k },
    };
    opts.trace.max_depth = cli.max_depth;
    opts.output = cli.output;
    opts.png = cli.png;
    opts.no_png = cli.no_png;
    opts.exposure = cli.exposure.0;
    opts.force = cli.force;
    opts.seed = cli.seed;
    opts.stats = cli.stats.clone();
    let stats = run(&opts, |line| eprintln!("{TOOL}: {line}"))?;
    if let Some(path) = &cli.stats {
        tool_support::write_json(path, &stats)
            .context("the images are written and in place, but not the statistics")?;
    }
    Ok(())
}

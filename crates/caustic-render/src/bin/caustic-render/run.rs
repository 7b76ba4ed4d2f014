//! One run of the renderer: load the scene (and its BVH) and the map once, check that the map
//! was traced from this scene, render every view asked for, write the EXR and PNG of each, and
//! report.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result, bail};
use caustic_render::estimate::{EstimateSettings, Filter, Kernel};
use caustic_render::output::{auto_exposure, write_exr, write_png};
use caustic_render::stats::{RenderStats, ViewStats};
use caustic_render::view::{Adaptive, Progress, ViewSettings, render_view};
use caustic_render::whitted::{CausticMap, TraceSettings, Whitted};
use photon_map::{PhotonMap, TreeLayout};
use scene::{Camera, Scene};

/// The default maximum search radius as a fraction of the scene's bounding-box diagonal.
pub const DEFAULT_MAX_RADIUS_FRACTION: f32 = 0.025;

/// Which cameras to render.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum CameraChoice {
    Index(usize),
    Name(String),
    All,
}

impl std::str::FromStr for CameraChoice {
    type Err = std::convert::Infallible;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Ok(if s == "all" {
            CameraChoice::All
        } else if let Ok(i) = s.parse() {
            CameraChoice::Index(i)
        } else {
            CameraChoice::Name(s.to_string())
        })
    }
}

/// Everything a run needs (the binary fills it from the command line).
#[derive(Clone, Debug)]
pub struct Options {
    pub scene: PathBuf,
    pub map: PathBuf,
    pub camera: CameraChoice,
    pub resolution: Option<(u32, u32)>,
    pub spp: usize,
    pub adaptive: Option<Adaptive>,
    pub kernel: Kernel,
    pub nearest: usize,
    pub min_photons: usize,
    pub max_blur: f32,
    /// None: DEFAULT_MAX_RADIUS_FRACTION of the scene's bounding-box diagonal.
    pub max_radius: Option<f32>,
    pub filter: Filter,
    pub trace: TraceSettings,
    /// EXR path or pattern with `{camera}`; None: `<scene stem>.exr` (`<stem>-{camera}.exr`
    /// for several views).
    pub output: Option<String>,
    /// PNG path or pattern; None: beside the EXR, same name.
    pub png: Option<String>,
    pub no_png: bool,
    /// PNG exposure in stops; None: automatic ([`caustic_render::output::auto_exposure`]).
    pub exposure: Option<f32>,
    pub force: bool,
    pub seed: u64,
    /// Where the statistics go (written by the caller; named here so no image overwrites it).
    pub stats: Option<PathBuf>,
}

impl Options {
    /// The defaults documented in `--help`.
    pub fn new(scene: PathBuf, map: PathBuf) -> Options {
        Options {
            scene,
            map,
            camera: CameraChoice::Index(0),
            resolution: None,
            spp: 4,
            adaptive: None,
            kernel: Kernel::Auto,
            nearest: 100,
            min_photons: 32,
            max_blur: 4.0,
            max_radius: None,
            filter: Filter::None,
            trace: TraceSettings::default(),
            output: None,
            png: None,
            no_png: false,
            exposure: None,
            force: false,
            seed: 0,
            stats: None,
        }
    }
}

/// A loaded scene and map, reusable for any number of views.
pub struct Loaded {
    pub scene: Scene,
    pub map: PhotonMap,
    pub seconds_load_scene: f64,
    pub seconds_load_map: f64,
}

/// Loads the scene and the map and checks that the map was traced from this scene file
/// (refused unless `force`).
pub fn load(scene_path: &Path, map_path: &Path, force: bool) -> Result<Loaded> {
    let t = Instant::now();
    // Read once: a pipe gives both the scene and its identity.
    let source = scene::SceneSource::read(scene_path)?;
    let scene = Scene::from_source(&source)?;
    let seconds_load_scene = t.elapsed().as_secs_f64();
    let t = Instant::now();
    // The error names the file already.
    let map = PhotonMap::open(map_path)?;
    let seconds_load_map = t.elapsed().as_secs_f64();
    let hash = photon_map::scene_hash_of(scene_path, &source.bytes).with_context(|| {
        format!(
            "{}: cannot read the scene to identify it",
            scene_path.display()
        )
    })?;
    let map_hash = map.header().scene_hash;
    if map_hash != hash && !force {
        bail!(
            "{}: this photon map was traced from another scene (scene hash {map_hash:016x}, \
             {} has {hash:016x}); trace it again, or pass --force to render anyway",
            map_path.display(),
            scene_path.display()
        );
    }
    Ok(Loaded {
        scene,
        map,
        seconds_load_scene,
        seconds_load_map,
    })
}

/// A file-name-safe form of a camera's name (or `camera<i>` when it has none).
pub fn camera_label(camera: &Camera, index: usize) -> String {
    let s: String = camera
        .name
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '_' || c == '.' {
                c
            } else {
                '_'
            }
        })
        .collect();
    if s.is_empty() {
        format!("camera{index}")
    } else {
        s
    }
}

/// The output path of one view: `{camera}` in `pattern` replaced by `label`; with several views
/// and no `{camera}`, `-<label>` is inserted before the extension so views do not overwrite
/// each other.
pub fn output_path(pattern: &str, label: &str, many: bool) -> PathBuf {
    if pattern.contains("{camera}") {
        return PathBuf::from(pattern.replace("{camera}", label));
    }
    if !many {
        return PathBuf::from(pattern);
    }
    let p = Path::new(pattern);
    let stem = p
        .file_stem()
        .map(|s| s.to_string_lossy())
        .unwrap_or_default();
    let name = match p.extension() {
        Some(ext) => format!("{stem}-{label}.{}", ext.to_string_lossy()),
        None => format!("{stem}-{label}"),
    };
    p.with_file_name(name)
}

/// The cameras to render, with their indices.
pub fn select_cameras<'a>(
    scene: &'a Scene,
    choice: &CameraChoice,
) -> Result<Vec<(usize, &'a Camera)>> {
    let cams = &scene.cameras;
    if cams.is_empty() {
        bail!("the scene has no camera");
    }
    let names = || {
        cams.iter()
            .enumerate()
            .map(|(i, c)| format!("{i}:{}", c.name))
            .collect::<Vec<_>>()
            .join(", ")
    };
    Ok(match choice {
        CameraChoice::All => cams.iter().enumerate().collect(),
        CameraChoice::Index(i) => match cams.get(*i) {
            Some(c) => vec![(*i, c)],
            None => bail!("no camera {i}: the scene has {} ({})", cams.len(), names()),
        },
        CameraChoice::Name(n) => match cams.iter().position(|c| &c.name == n) {
            Some(i) => vec![(i, &cams[i])],
            None => bail!("no camera named {n:?}; the scene has {}", names()),
        },
    })
}

/// The maximum radius: given, or the default fraction of the scene's size.
pub fn max_radius(scene: &Scene, given: Option<f32>) -> f32 {
    given.unwrap_or_else(|| {
        let (lo, hi) = scene.bounds();
        let d = (hi - lo).length();
        if d.is_finite() && d > 0.0 {
            DEFAULT_MAX_RADIUS_FRACTION * d
        } else {
            0.1
        }
    })
}

/// Runs the renderer; `log` receives the lines meant for stderr.
pub fn run(opts: &Options, mut log: impl FnMut(&str)) -> Result<RenderStats> {
    crate::limits::check_flags(opts)?;
    if opts.spp == 0 {
        bail!("--spp must be at least 1");
    }
    if opts.nearest == 0 {
        bail!("--nearest must be at least 1");
    }
    if opts.min_photons == 0 {
        bail!("--min-photons must be at least 1");
    }
    if !(opts.max_blur.is_finite() && opts.max_blur >= 1.0) {
        bail!(
            "--max-blur must be a number of at least 1, not {}",
            opts.max_blur
        );
    }
    if let Some(r) = opts.max_radius
        && !(r.is_finite() && r > 0.0)
    {
        bail!("--max-radius must be a positive number, not {r}");
    }
    if let Filter::Cone { k } = opts.filter
        && !(k.is_finite() && k >= 1.0)
    {
        bail!("the cone filter's k must be at least 1, not {k}");
    }
    let loaded = load(&opts.scene, &opts.map, opts.force)?;
    crate::limits::check_views(opts, &loaded.scene)?;
    for w in loaded.scene.warnings() {
        log(&format!("warning: {}: {w}", opts.scene.display()));
    }
    render_loaded(opts, &loaded, log)
}

/// Renders every view asked for from an already loaded scene and map.
pub fn render_loaded(
    opts: &Options,
    loaded: &Loaded,
    mut log: impl FnMut(&str),
) -> Result<RenderStats> {
    let scene = &loaded.scene;
    let map = &loaded.map;
    let estimate = EstimateSettings {
        kernel: opts.kernel,
        nearest: opts.nearest,
        max_radius: max_radius(scene, opts.max_radius),
        filter: opts.filter,
        min_photons: opts.min_photons,
        max_blur: opts.max_blur,
    };
    let header = map.header();
    log(&format!(
        "loaded scene {} in {:.3} s, map {} in {:.3} s: {} photons stored of {} emitted{}",
        opts.scene.display(),
        loaded.seconds_load_scene,
        opts.map.display(),
        loaded.seconds_load_map,
        map.len(),
        header.photons_emitted,
        if map.is_empty() {
            " (empty: no caustic pass)"
        } else {
            ""
        }
    ));
    let caustics = CausticMap::new(map, estimate);
    let tracer = Whitted {
        scene,
        caustics,
        settings: opts.trace,
    };
    let views = plan_views(opts, scene)?;
    let mut stats = RenderStats {
        scene: opts.scene.display().to_string(),
        map: opts.map.display().to_string(),
        photons_stored: map.len() as u64,
        photons_emitted: header.photons_emitted,
        map_balanced: is_balanced(map),
        seconds_load_scene: loaded.seconds_load_scene,
        seconds_load_map: loaded.seconds_load_map,
        estimate: match estimate.kernel {
            Kernel::Knn => "knn",
            Kernel::Footprint => "footprint",
            Kernel::Auto => "auto",
        }
        .into(),
        nearest: estimate.nearest,
        min_photons: estimate.min_photons,
        max_blur: estimate.max_blur,
        max_radius: estimate.max_radius,
        filter: match opts.filter {
            Filter::None => "none".into(),
            Filter::Cone { k } => format!("cone k={k}"),
        },
        spp: opts.spp,
        adaptive: opts.adaptive.is_some(),
        threads: rayon::current_num_threads(),
        views: Vec::new(),
    };
    for ViewPlan {
        index,
        label,
        camera,
        exr_path,
        png_path,
    } in views
    {
        let progress = ProgressBar::new();
        let t = Instant::now();
        let view = render_view(
            &tracer,
            &camera,
            &ViewSettings {
                spp: opts.spp,
                adaptive: opts.adaptive,
                seed: opts.seed ^ index as u64,
            },
            &progress,
        );
        let seconds_render = t.elapsed().as_secs_f64();
        progress.0.finish_and_clear();
        write_exr(&exr_path, &view.layers)?;
        if let Some(p) = &png_path {
            let exposure = opts.exposure.unwrap_or_else(|| auto_exposure(&view.layers));
            write_png(p, &view.layers, exposure)?;
        }
        let mut vs = ViewStats::new(&label, camera.width, camera.height, &view.counters);
        vs.seconds_render = seconds_render;
        vs.seconds_load = loaded.seconds_load_scene + loaded.seconds_load_map;
        vs.pixels_refined = view.pixels_refined;
        vs.output = exr_path.display().to_string();
        log(&vs.line());
        if vs.non_finite_samples > 0 {
            log(&format!(
                "BUG: {} non-finite samples were dropped from view {label}",
                vs.non_finite_samples
            ));
        }
        stats.views.push(vs);
    }
    Ok(stats)
}

/// One view to render and where its images go.
struct ViewPlan {
    index: usize,
    label: String,
    camera: Camera,
    exr_path: PathBuf,
    png_path: Option<PathBuf>,
}

/// The views asked for, with their output names checked before any rendering: the EXR named
/// `.exr` (or a special file), the PNG `.png`, no two outputs the same file, every output's
/// directory existing.
fn plan_views(opts: &Options, scene: &Scene) -> Result<Vec<ViewPlan>> {
    let cameras = select_cameras(scene, &opts.camera)?;
    let many = cameras.len() > 1;
    let stem = opts
        .scene
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "render".into());
    let exr_pattern = opts.output.clone().unwrap_or(format!("{stem}.exr"));
    let mut seen = std::collections::HashSet::new();
    let mut views = Vec::new();
    for (index, cam) in cameras {
        let mut label = camera_label(cam, index);
        if !seen.insert(label.clone()) {
            label = format!("{label}-{index}");
            seen.insert(label.clone());
        }
        let mut camera = cam.clone();
        if let Some((w, h)) = opts.resolution {
            camera.width = w;
            camera.height = h;
        }
        if camera.width == 0 || camera.height == 0 {
            bail!(
                "camera {label}: empty resolution {}x{}",
                camera.width,
                camera.height
            );
        }
        let exr_path = output_path(&exr_pattern, &label, many);
        let png_path = if opts.no_png {
            None
        } else {
            Some(match &opts.png {
                Some(p) => output_path(p, &label, many),
                None => exr_path.with_extension("png"),
            })
        };
        check_extension(&exr_path, "-o", "exr")?;
        if let Some(p) = &png_path {
            check_extension(p, "--png", "png")?;
        }
        views.push(ViewPlan {
            index,
            label,
            camera,
            exr_path,
            png_path,
        });
    }
    let mut outputs: Vec<(String, &Path)> = Vec::new();
    for v in &views {
        outputs.push((format!("-o ({})", v.label), &v.exr_path));
        if let Some(p) = &v.png_path {
            outputs.push((format!("--png ({})", v.label), p));
        }
    }
    if let Some(p) = &opts.stats {
        outputs.push(("--stats".into(), p));
    }
    let named: Vec<(&str, &Path)> = outputs.iter().map(|(o, p)| (o.as_str(), *p)).collect();
    tool_support::check_distinct(&named)?;
    for (option, path) in &named {
        let dir = match path.parent() {
            Some(d) if !d.as_os_str().is_empty() => d,
            _ => Path::new("."),
        };
        if !dir.is_dir() {
            bail!(
                "{option} {}: the directory {} does not exist",
                path.display(),
                dir.display()
            );
        }
    }
    Ok(views)
}

/// An image written under a name that says another format would mislead every reader: the
/// EXR must end in `.exr` and the preview in `.png` (special files such as /dev/null aside).
fn check_extension(path: &Path, option: &str, ext: &str) -> Result<()> {
    let special = std::fs::metadata(path).is_ok_and(|m| !m.is_file() && !m.is_dir());
    let ok = path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case(ext));
    if !ok && !special {
        bail!(
            "{option} {}: the name must end in .{ext} (it is written as {})",
            path.display(),
            ext.to_uppercase()
        );
    }
    Ok(())
}

fn is_balanced(map: &PhotonMap) -> bool {
    map.layout() != TreeLayout::ArrivalOrder
}

/// The tiles done, drawn on stderr only when it is a terminal (indicatif hides it otherwise).
struct ProgressBar(indicatif::ProgressBar);

impl ProgressBar {
    fn new() -> ProgressBar {
        let pb = indicatif::ProgressBar::new(0);
        pb.set_style(
            indicatif::ProgressStyle::with_template("{bar:40} {pos}/{len} tiles {elapsed}")
                .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        );
        ProgressBar(pb)
    }
}

impl Progress for ProgressBar {
    fn pass(&self, tiles: u64) {
        self.0.set_length(tiles);
        self.0.set_position(0);
    }
    fn tile_done(&self) {
        self.0.inc(1);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn output_names_for_one_and_many_views() {
        assert_eq!(
            output_path("out/ring-{camera}.exr", "top", true),
            PathBuf::from("out/ring-top.exr")
        );
        assert_eq!(
            output_path("out/ring.exr", "top", false),
            PathBuf::from("out/ring.exr")
        );
        assert_eq!(
            output_path("out/ring.exr", "top", true),
            PathBuf::from("out/ring-top.exr")
        );
        assert_eq!(output_path("ring", "a", true), PathBuf::from("ring-a"));
    }

    #[test]
    fn camera_choice_and_labels() {
        assert_eq!("all".parse::<CameraChoice>(), Ok(CameraChoice::All));
        assert_eq!("2".parse::<CameraChoice>(), Ok(CameraChoice::Index(2)));
        assert_eq!(
            "Camera.001".parse::<CameraChoice>(),
            Ok(CameraChoice::Name("Camera.001".into()))
        );
        let mut c = Camera {
            name: "my cam/1".into(),
            position: glam::Vec3::ZERO,
            rotation: glam::Quat::IDENTITY,
            yfov: 1.0,
            width: 4,
            height: 3,
        };
        assert_eq!(camera_label(&c, 0), "my_cam_1");
        c.name.clear();
        assert_eq!(camera_label(&c, 3), "camera3");
    }
}

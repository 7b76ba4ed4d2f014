//! One run of the renderer: load the scene (and its BVH) and the map once, check that the map
//! was traced from this scene, render every view asked for, write the EXR and PNG of each, and
//! report.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result, bail};
use caustic_render::estimate::{EstimateSettings, Filter, Kernel};
use caustic_render::film::Layers;
use caustic_render::output::{auto_exposure, write_exr, write_png};
use caustic_render::progressive::{Accumulation, auto_disc_photons, disc_photons};
use caustic_render::stats::{Counters, MapStats, RenderStats, ViewStats};
use caustic_render::view::{Adaptive, Progress, ViewSettings, render_view};
use caustic_render::whitted::{CausticMap, Terms, TraceSettings, Whitted};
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
    /// The maps, rendered in turn and accumulated (progressive maps).
    pub maps: Vec<PathBuf>,
    /// A file listing more maps, one path a line, read as the render goes (a FIFO lets a
    /// tracer feed maps as they are made); `-` is stdin.
    pub map_list: Option<PathBuf>,
    /// Stop after the map at which every view's predicted relative error is below this.
    pub target_error: Option<f64>,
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
    pub fn new(scene: PathBuf, maps: Vec<PathBuf>) -> Options {
        Options {
            scene,
            maps,
            map_list: None,
            target_error: None,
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

/// Opens a map and checks that it was traced from the scene whose hash is `scene_hash`
/// (refused unless `force`).
fn open_map(path: &Path, scene: &Path, scene_hash: u64, force: bool) -> Result<PhotonMap> {
    // The error names the file already (and says what a directory or a pipe is not).
    let map = PhotonMap::open(path)?;
    let map_hash = map.header().scene_hash;
    if map_hash != scene_hash && !force {
        bail!(
            "{}: this photon map was traced from another scene (scene hash {map_hash:016x}, \
             {} has {scene_hash:016x}); trace it again, or pass --force to render anyway",
            path.display(),
            scene.display()
        );
    }
    Ok(map)
}

/// The maps to render: those named, then those listed in the list file as it is read.
struct MapSource {
    named: std::vec::IntoIter<PathBuf>,
    list: Option<Box<dyn std::io::BufRead>>,
    list_name: String,
}

impl MapSource {
    fn new(opts: &Options) -> Result<MapSource> {
        let list: Option<Box<dyn std::io::BufRead>> = match &opts.map_list {
            None => None,
            Some(p) if p.as_os_str() == "-" => {
                Some(Box::new(std::io::BufReader::new(std::io::stdin())))
            }
            Some(p) => Some(Box::new(std::io::BufReader::new(
                std::fs::File::open(p)
                    .with_context(|| format!("{}: cannot read the map list", p.display()))?,
            ))),
        };
        Ok(MapSource {
            named: opts.maps.clone().into_iter(),
            list,
            list_name: opts
                .map_list
                .as_ref()
                .map(|p| p.display().to_string())
                .unwrap_or_default(),
        })
    }

    /// Whether exactly one map is known in advance and no list can add more.
    fn single(opts: &Options) -> bool {
        opts.maps.len() == 1 && opts.map_list.is_none()
    }

    fn next_map(&mut self) -> Result<Option<PathBuf>> {
        if let Some(p) = self.named.next() {
            return Ok(Some(p));
        }
        let Some(list) = &mut self.list else {
            return Ok(None);
        };
        loop {
            let mut line = String::new();
            if list
                .read_line(&mut line)
                .with_context(|| format!("{}: reading the map list", self.list_name))?
                == 0
            {
                return Ok(None);
            }
            let line = line.trim();
            if !line.is_empty() && !line.starts_with('#') {
                return Ok(Some(PathBuf::from(line)));
            }
        }
    }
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
    let t = Instant::now();
    // Read once: a pipe gives both the scene and its identity.
    let source = scene::SceneSource::read(&opts.scene)?;
    let scene = Scene::from_source(&source)?;
    let seconds_load_scene = t.elapsed().as_secs_f64();
    crate::limits::check_views(opts, &scene)?;
    for w in scene.warnings() {
        log(&format!("warning: {}: {w}", opts.scene.display()));
    }
    let scene_hash = scene::scene_hash_of(&opts.scene, &source.bytes).with_context(|| {
        format!(
            "{}: cannot read the scene to identify it",
            opts.scene.display()
        )
    })?;
    let views = plan_views(opts, &scene)?;
    let estimate = EstimateSettings {
        kernel: opts.kernel,
        nearest: opts.nearest,
        max_radius: max_radius(&scene, opts.max_radius),
        filter: opts.filter,
        min_photons: opts.min_photons,
        max_blur: opts.max_blur,
    };
    let single = MapSource::single(opts);
    let mut source = MapSource::new(opts)?;
    let mut stats = RenderStats {
        scene: opts.scene.display().to_string(),
        seconds_load_scene,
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
        ..Default::default()
    };
    let mut states: Vec<ViewState> = views
        .into_iter()
        .map(|plan| {
            let pixels = plan.camera.width as usize * plan.camera.height as usize;
            ViewState {
                stats: ViewStats {
                    camera: plan.label.clone(),
                    width: plan.camera.width,
                    height: plan.camera.height,
                    output: plan.exr_path.display().to_string(),
                    seconds_load: seconds_load_scene,
                    ..Default::default()
                },
                plan,
                direct: None,
                accumulation: Accumulation::new(pixels),
                counters: Counters::default(),
            }
        })
        .collect();
    let mut first_emitted = 0;
    while let Some(path) = source.next_map()? {
        let t = Instant::now();
        let map = open_map(&path, &opts.scene, scene_hash, opts.force)?;
        let seconds_load_map = t.elapsed().as_secs_f64();
        let header = map.header();
        let index = stats.maps.len();
        if index == 0 {
            first_emitted = header.photons_emitted;
            stats.map = path.display().to_string();
            stats.map_balanced = is_balanced(&map);
            stats.seconds_load_map = seconds_load_map;
        }
        let so_far = stats.photons_emitted + header.photons_emitted;
        // Disc kernels shrink from map to map (the first map's disc is the one asked for);
        // the auto kernel's disc is that of all the photons so far (progressive.rs).
        let pass_estimate = EstimateSettings {
            nearest: disc_photons(
                estimate.nearest,
                first_emitted,
                header.photons_emitted,
                so_far,
            ),
            min_photons: if index == 0 {
                estimate.min_photons
            } else {
                auto_disc_photons(estimate.min_photons, header.photons_emitted, so_far)
            },
            ..estimate
        };
        log(&format!(
            "map {} {}: {} photons stored of {} emitted, loaded in {:.3} s{}",
            index + 1,
            path.display(),
            map.len(),
            header.photons_emitted,
            seconds_load_map,
            if map.is_empty() {
                " (empty: no caustic pass)"
            } else {
                ""
            }
        ));
        stats.photons_stored += map.len() as u64;
        stats.photons_emitted = so_far;
        let caustics = CausticMap::new(&map, pass_estimate);
        let tracer = Whitted {
            scene: &scene,
            caustics,
            settings: opts.trace,
        };
        let mut errors = Vec::new();
        for state in &mut states {
            let plan = &state.plan;
            let settings = |terms| ViewSettings {
                spp: opts.spp,
                adaptive: opts.adaptive,
                seed: opts.seed ^ plan.index as u64,
                terms,
            };
            let progress = ProgressBar::new();
            let t = Instant::now();
            if state.direct.is_none() && !single {
                let no_caustics = Whitted {
                    caustics: None,
                    ..tracer
                };
                let direct_only = Terms {
                    direct: true,
                    caustic: false,
                };
                let view = render_view(
                    &no_caustics,
                    &plan.camera,
                    &settings(direct_only),
                    &progress,
                );
                state.counters.add(&view.counters);
                state.stats.pixels_refined += view.pixels_refined;
                state.direct = Some(view.layers);
            }
            let terms = if single {
                Terms::ALL
            } else {
                Terms {
                    direct: false,
                    caustic: true,
                }
            };
            let view = render_view(&tracer, &plan.camera, &settings(terms), &progress);
            progress.0.finish_and_clear();
            state.stats.seconds_render += t.elapsed().as_secs_f64();
            state.counters.add(&view.counters);
            state
                .accumulation
                .add(&view.layers, &view.photons, header.photons_emitted);
            let image = if single {
                state.stats.pixels_refined += view.pixels_refined;
                view.layers
            } else {
                let direct = state.direct.as_ref().expect("rendered above");
                state.accumulation.image(direct)
            };
            write_exr(&plan.exr_path, &image)?;
            if let Some(p) = &plan.png_path {
                let exposure = opts.exposure.unwrap_or_else(|| auto_exposure(&image));
                write_png(p, &image, exposure)?;
            }
            let error = state.accumulation.predicted_error(receiver_pixels(&image));
            state.stats.predicted_rel_error = error;
            errors.push(error);
        }
        let worst = errors.iter().flatten().copied().fold(0.0f64, f64::max);
        stats.maps.push(MapStats {
            map: path.display().to_string(),
            photons_emitted: header.photons_emitted,
            photons_stored: map.len() as u64,
            seconds_load: seconds_load_map,
            nearest: pass_estimate.nearest,
            min_photons: pass_estimate.min_photons,
            predicted_rel_error: errors.iter().flatten().copied().reduce(f64::max),
        });
        if !single {
            log(&format!(
                "after {} map(s), {} photons emitted: predicted relative error {worst:.4} (worst view)",
                index + 1,
                so_far
            ));
        }
        if let Some(target) = opts.target_error
            && errors.iter().all(|e| e.is_none_or(|e| e <= target))
        {
            log(&format!(
                "the target error {target} is reached after {} map(s) ({so_far} photons emitted)",
                index + 1
            ));
            stats.target_reached = Some(true);
            break;
        }
    }
    if stats.maps.is_empty() {
        bail!("no photon map to render (give --map, or a --maps list that names one)");
    }
    if let Some(target) = opts.target_error
        && stats.target_reached.is_none()
    {
        stats.target_reached = Some(false);
        let worst = stats
            .maps
            .last()
            .and_then(|m| m.predicted_rel_error)
            .unwrap_or(0.0);
        if worst > 0.0 {
            // The error falls as one over the square root of the photons.
            let needed = stats.photons_emitted as f64 * (worst / target).powi(2);
            log(&format!(
                "the target error {target} is not reached (predicted {worst:.4}): about {:.3e} \
                 photons emitted in all would reach it",
                needed
            ));
        }
    }
    for state in states {
        let mut vs = ViewStats::new(
            &state.plan.label,
            state.plan.camera.width,
            state.plan.camera.height,
            &state.counters,
        );
        vs.seconds_render = state.stats.seconds_render;
        vs.seconds_load = seconds_load_scene + stats.seconds_load_map;
        vs.pixels_refined = state.stats.pixels_refined;
        vs.output = state.stats.output.clone();
        vs.predicted_rel_error = state.stats.predicted_rel_error;
        log(&vs.line());
        if vs.non_finite_samples > 0 {
            log(&format!(
                "BUG: {} non-finite samples were dropped from view {}",
                vs.non_finite_samples, state.plan.label
            ));
        }
        stats.views.push(vs);
    }
    Ok(stats)
}

/// A view's state across maps.
struct ViewState {
    plan: ViewPlan,
    /// The direct-only render (progressive runs).
    direct: Option<Layers>,
    accumulation: Accumulation,
    counters: Counters,
    stats: ViewStats,
}

/// The pixels where the camera sees a caustic receiver (the `receiver.Y` mask): the
/// predicted error's denominator, as the study's rel_rmse has it.
fn receiver_pixels(image: &Layers) -> impl Iterator<Item = usize> + '_ {
    (0..image.receiver.len()).filter(|&i| image.receiver[i] > 0.0)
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

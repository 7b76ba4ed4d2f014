//! The error-against-time sweep: per scene and photon count, one trace and one balance, then
//! one render per estimator setting, each compared with the scene's reference (the closed form
//! for the mirror scenes, a reference EXR otherwise); and the many-views study (every camera of
//! `ring` rendered from one map). One CSV row a run, the stages' seconds from their `--stats`.

use std::io::Write;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use caustic_compare::files::{Prepared, Reference, Request, prepare};

use crate::references::{self, ReferenceInfo};
use crate::settings::{self, Setting};
use crate::stages::{Stages, show_count};

/// The CSV's columns, in order.
pub const COLUMNS: &[&str] = &[
    "scene",
    "estimate",
    "photons",
    "photons_stored",
    "nearest",
    "max_radius",
    "filter",
    "spp",
    "views",
    "seconds_trace",
    "seconds_balance",
    "seconds_load",
    "seconds_render",
    "seconds_total",
    "rel_rmse",
    "bias",
    "pixel_rel_rms",
    "pixels",
    "non_finite",
    "reference_rel_rmse",
    "reference",
];

/// One run: a map rendered with one setting (from one camera, or from all of them).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Row {
    pub scene: String,
    pub estimate: String,
    pub photons: u64,
    pub photons_stored: u64,
    pub nearest: u64,
    pub max_radius: f64,
    pub filter: String,
    pub spp: u64,
    pub views: usize,
    pub seconds_trace: f64,
    pub seconds_balance: f64,
    /// Scene and map loading in the renderer (once for all views).
    pub seconds_load: f64,
    /// All views together.
    pub seconds_render: f64,
    /// trace + balance + load + render.
    pub seconds_total: f64,
    pub rel_rmse: f64,
    pub bias: f64,
    pub pixel_rel_rms: f64,
    pub pixels: usize,
    pub non_finite: usize,
    /// The reference's own error (0 for the closed form).
    pub reference_rel_rmse: f64,
    /// `closed-form` or the reference files' scene.
    pub reference: String,
}

impl Row {
    pub fn csv(&self) -> String {
        format!(
            "{},{},{},{},{},{:.6},{},{},{},{:.4},{:.4},{:.4},{:.4},{:.4},{:.6},{:+.6},{:.6},{},{},{:.6},{}",
            self.scene,
            self.estimate,
            self.photons,
            self.photons_stored,
            self.nearest,
            self.max_radius,
            self.filter.replace(',', ";"),
            self.spp,
            self.views,
            self.seconds_trace,
            self.seconds_balance,
            self.seconds_load,
            self.seconds_render,
            self.seconds_total,
            self.rel_rmse,
            self.bias,
            self.pixel_rel_rms,
            self.pixels,
            self.non_finite,
            self.reference_rel_rmse,
            self.reference
        )
    }
}

#[derive(Clone, Debug)]
pub struct SweepConfig {
    pub out: PathBuf,
    pub scenes_dir: PathBuf,
    /// Closed-form scenes (mirror, mirror-schlick) and reference scenes (ring, sphere).
    pub scenes: Vec<String>,
    pub photons: Vec<u64>,
    pub settings: Vec<Setting>,
    /// The many-views study: scene, photon counts, setting.
    pub views_scene: Option<String>,
    pub views_photons: Vec<u64>,
    pub views_settings: Vec<Setting>,
    pub resolution: String,
    /// Flags added to every render (after the setting's).
    pub extra: Vec<String>,
    /// Where references are looked up, in order.
    pub reference_dirs: Vec<PathBuf>,
}

/// The most photons a scene is swept to: cognac traces about ten times slower a photon than
/// the others (4.6 rays through glass and liquid, 131k sand triangles), so it stops at 3e6 to
/// keep the full sweep within its time.
fn max_photons(scene: &str) -> u64 {
    if scene == "cognac" {
        3_000_000
    } else {
        u64::MAX
    }
}

fn is_closed_form(scene: &str) -> bool {
    scene == "mirror" || scene == "mirror-schlick"
}

/// What one scene's renders are compared with.
enum Target {
    ClosedForm(PathBuf),
    Exr(PathBuf, ReferenceInfo),
}

impl Target {
    fn request(&self, render: &Path, camera: &str, index: usize) -> Result<(Request, f64, String)> {
        Ok(match self {
            Target::ClosedForm(scene) => (
                Request::new(
                    render.to_path_buf(),
                    Reference::ClosedForm {
                        scene: scene.clone(),
                        camera: index,
                        margin_px: 3,
                        margin_m: 0.1,
                    },
                ),
                0.0,
                "closed-form".into(),
            ),
            Target::Exr(dir, info) => {
                let c = info
                    .cameras
                    .iter()
                    .find(|c| c.camera == camera)
                    .with_context(|| {
                        format!("no reference of {} for camera {camera}", info.scene)
                    })?;
                (
                    Request::new(render.to_path_buf(), Reference::Exr(dir.join(&c.file))),
                    c.own_rel_rmse,
                    format!("{}/{}", dir.display(), c.file),
                )
            }
        })
    }
}

/// The reference of `scene`, from the first directory that has it.
pub fn find_reference(
    dirs: &[PathBuf],
    scene: &str,
    resolution: &str,
) -> Result<Option<(PathBuf, ReferenceInfo)>> {
    for d in dirs {
        if let Some(info) = references::load(d, scene, resolution)? {
            return Ok(Some((d.clone(), info)));
        }
    }
    Ok(None)
}

/// Runs the sweep; `log` gets a progress line per run. Writes `out/error-vs-time.csv` as it
/// goes (a row a run) and returns the rows.
pub fn sweep(stages: &Stages, cfg: &SweepConfig, log: &mut dyn FnMut(&str)) -> Result<Vec<Row>> {
    std::fs::create_dir_all(&cfg.out).with_context(|| format!("creating {}", cfg.out.display()))?;
    let work = tempfile::Builder::new()
        .prefix(".sweep-")
        .tempdir_in(&cfg.out)
        .context("creating a work directory")?;
    let w = work.path();
    let mut targets = Vec::new();
    for s in cfg.scenes.iter().chain(&cfg.views_scene) {
        let path = cfg.scenes_dir.join(format!("{s}.gltf"));
        if !path.exists() {
            bail!("{}: no such scene", path.display());
        }
        let t = if is_closed_form(s) {
            Target::ClosedForm(path.clone())
        } else {
            let (dir, info) = find_reference(&cfg.reference_dirs, s, &cfg.resolution)?
                .with_context(|| {
                    format!(
                        "no reference of {s} at {}: run scripts/make-references",
                        cfg.resolution
                    )
                })?;
            Target::Exr(dir, info)
        };
        targets.push((s.clone(), path, t));
    }
    let total = cfg
        .scenes
        .iter()
        .map(|s| cfg.photons.iter().filter(|&&p| p <= max_photons(s)).count())
        .sum::<usize>()
        * cfg.settings.len()
        + cfg
            .views_scene
            .as_ref()
            .map_or(0, |_| cfg.views_photons.len() * cfg.views_settings.len());
    let csv_path = cfg.out.join("error-vs-time.csv");
    let tmp_csv = w.join("error-vs-time.csv");
    let mut csv = std::fs::File::create(&tmp_csv)?;
    writeln!(csv, "{}", COLUMNS.join(","))?;
    let mut rows = Vec::new();
    let mut done = 0;
    let mut emit = |row: Row, csv: &mut std::fs::File, log: &mut dyn FnMut(&str)| -> Result<()> {
        done += 1;
        log(&format!(
            "[{done}/{total}] {} {} {} photons{}: trace {:.2} s, balance {:.2} s, render {:.2} s, total {:.2} s: rel_rmse {:.4} (reference's own {:.4}), bias {:+.4}",
            row.scene,
            row.estimate,
            show_count(row.photons),
            if row.views > 1 {
                format!(", {} views", row.views)
            } else {
                String::new()
            },
            row.seconds_trace,
            row.seconds_balance,
            row.seconds_render,
            row.seconds_total,
            row.rel_rmse,
            row.reference_rel_rmse,
            row.bias
        ));
        writeln!(csv, "{}", row.csv())?;
        csv.flush()?;
        rows.push(row);
        Ok(())
    };
    let one_scene = cfg.scenes.len();
    for (si, (scene, path, target)) in targets.iter().enumerate() {
        let views_study = si >= one_scene;
        let (counts, settings): (&[u64], Vec<&Setting>) = if views_study {
            (&cfg.views_photons, cfg.views_settings.iter().collect())
        } else {
            (&cfg.photons, cfg.settings.iter().collect())
        };
        // Settings with the same emission share one traced map.
        let mut groups: Vec<(&Vec<String>, Vec<&Setting>)> = Vec::new();
        for setting in &settings {
            match groups.iter_mut().find(|(t, _)| **t == setting.trace) {
                Some((_, g)) => g.push(setting),
                None => groups.push((&setting.trace, vec![setting])),
            }
        }
        for &photons in counts.iter().filter(|&&p| p <= max_photons(scene)) {
            for (trace_flags, group) in &groups {
                let map = w.join("m.pm");
                let (t, b) = stages.trace_to_map(path, photons, 1, trace_flags, w, &map)?;
                for setting in group {
                    let mut args = setting.flags.clone();
                    args.extend([
                        "--resolution".to_string(),
                        cfg.resolution.clone(),
                        "--no-png".into(),
                    ]);
                    args.extend([
                        "--camera".to_string(),
                        if views_study {
                            "all".into()
                        } else {
                            "0".into()
                        },
                    ]);
                    args.extend(cfg.extra.iter().cloned());
                    let pattern = w.join("r-{camera}.exr");
                    let r = stages.render(
                        path,
                        &map,
                        &args,
                        &pattern.to_string_lossy(),
                        &w.join("r.json"),
                    )?;
                    if views_study && r.views.len() < 2 {
                        log(&format!(
                            "{scene} has one camera: no many-views study (it needs the scene's cameras, rendered with --camera all)"
                        ));
                        break;
                    }
                    let mut prepared: Vec<Prepared> = Vec::new();
                    let mut own2 = 0.0;
                    let mut names: Vec<String> = Vec::new();
                    for (vi, v) in r.views.iter().enumerate() {
                        let (req, own, name) = target.request(&v.output, &v.camera, vi)?;
                        prepared.push(prepare(&req)?);
                        own2 += own * own;
                        if !names.contains(&name) {
                            names.push(name);
                        }
                        std::fs::remove_file(&v.output).ok();
                    }
                    let reference = names.join(" ");
                    // All views' pixels together (one metric over their union).
                    let c = Prepared::stack(&prepared).compare()?;
                    let seconds_render: f64 = r.views.iter().map(|v| v.seconds_render).sum();
                    let row = Row {
                        scene: scene.clone(),
                        estimate: setting.name.clone(),
                        photons: t.photons_emitted,
                        photons_stored: b.photons,
                        nearest: r.nearest,
                        max_radius: r.max_radius,
                        filter: r.filter.clone(),
                        spp: r.spp,
                        views: r.views.len(),
                        seconds_trace: t.seconds,
                        seconds_balance: b.seconds,
                        seconds_load: r.seconds_load,
                        seconds_render,
                        seconds_total: t.seconds + b.seconds + r.seconds_load + seconds_render,
                        rel_rmse: c.rel_rmse,
                        bias: c.bias,
                        pixel_rel_rms: c.pixel_rel_rms,
                        pixels: c.pixels,
                        non_finite: c.non_finite,
                        reference_rel_rmse: (own2 / r.views.len() as f64).sqrt(),
                        reference,
                    };
                    emit(row, &mut csv, log)?;
                }
                std::fs::remove_file(&map).ok();
            }
        }
    }
    drop(csv);
    std::fs::rename(&tmp_csv, &csv_path)
        .with_context(|| format!("writing {}", csv_path.display()))?;
    Ok(rows)
}

/// The default configuration (`quick`: small counts, a few settings).
pub fn default_config(out: PathBuf, quick: bool, reference_dirs: Vec<PathBuf>) -> SweepConfig {
    let all = settings::settings(false);
    SweepConfig {
        out,
        scenes_dir: PathBuf::from("scenes"),
        scenes: if quick {
            vec!["mirror", "mirror-schlick", "ring", "sphere"]
        } else {
            vec!["mirror", "mirror-schlick", "ring", "sphere", "cognac"]
        }
        .into_iter()
        .map(String::from)
        .collect(),
        photons: if quick {
            settings::PHOTONS_QUICK
        } else {
            settings::PHOTONS
        }
        .to_vec(),
        settings: settings::settings(quick),
        views_scene: Some("ring".into()),
        views_photons: if quick {
            settings::VIEWS_PHOTONS_QUICK
        } else {
            settings::VIEWS_PHOTONS
        }
        .to_vec(),
        views_settings: settings::VIEWS_SETTINGS
            .iter()
            .map(|v| {
                all.iter()
                    .find(|s| s.name == *v)
                    .cloned()
                    .expect("the views settings are in the table")
            })
            .collect(),
        resolution: "640x480".into(),
        extra: Vec::new(),
        reference_dirs,
    }
}

/// Reads a CSV the sweep wrote (by column name, so added columns do no harm).
pub fn read_csv(path: &Path) -> Result<Vec<std::collections::HashMap<String, String>>> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    let mut lines = text.lines();
    let header: Vec<String> = lines
        .next()
        .with_context(|| format!("{}: empty", path.display()))?
        .split(',')
        .map(String::from)
        .collect();
    let mut out = Vec::new();
    for (i, l) in lines.enumerate() {
        if l.trim().is_empty() {
            continue;
        }
        let cells: Vec<&str> = l.split(',').collect();
        if cells.len() != header.len() {
            bail!(
                "{}: line {} has {} cells, the header {}",
                path.display(),
                i + 2,
                cells.len(),
                header.len()
            );
        }
        out.push(
            header
                .iter()
                .cloned()
                .zip(cells.iter().map(|c| c.to_string()))
                .collect(),
        );
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_row_has_every_column_and_reads_back() {
        let row = Row {
            scene: "ring".into(),
            estimate: "knn-100".into(),
            photons: 1000,
            filter: "cone k=1.1".into(),
            views: 1,
            rel_rmse: 0.25,
            ..Default::default()
        };
        let line = row.csv();
        assert_eq!(line.split(',').count(), COLUMNS.len());
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("x.csv");
        std::fs::write(&p, format!("{}\n{line}\n", COLUMNS.join(","))).unwrap();
        let back = read_csv(&p).unwrap();
        assert_eq!(back[0]["estimate"], "knn-100");
        assert_eq!(back[0]["rel_rmse"].parse::<f64>().unwrap(), 0.25);
        // The required columns are all there.
        for c in "scene,estimate,photons,nearest,max_radius,spp,views,seconds_trace,seconds_balance,seconds_render,seconds_total,rel_rmse,bias".split(',') {
            assert!(COLUMNS.contains(&c), "{c}");
        }
    }
}

//! References made by the project itself: far more photons than the study uses, rendered
//! with the pixel-footprint estimate (the pixel's box-filtered radiance, the quantity every
//! render is judged against, with no blur of its own), from two independent sets of photon
//! maps (two seeds), so that each reference comes with its own error.
//!
//! The footprint estimate is linear in the photons (a sum over the photons in each pixel's
//! footprint), so averaging the renders of several maps, weighted by their emitted photons, is
//! the render of one map holding all their photons: references of any size are made in
//! bounded memory.
//!
//! Own error: with A and B the references of the two seeds and F = (A + B) / 2 the one kept,
//! F's noise is rmse(A - B) / 2 (independent errors of equal size), which is exactly
//! `rel_rmse` of A against F. It measures noise, not the blur of the radius.
//!
//! The Schlick variants of a scene share its photons (the floor's BRDF plays no part in
//! tracing, which is checked by tracing a few photons of both): their maps are traced once and
//! rendered with `--force`.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result, bail};
use caustic_compare::compare::compare;
use caustic_compare::exr_file::Channels;
use caustic_compare::files::RECEIVER;
use serde::{Deserialize, Serialize};

use crate::stages::{Stages, show_count};

/// The renderer's flags for references (the environment variable `REFERENCE_FLAGS` replaces
/// them): the footprint estimate, once per pixel (the direct light's samples play no part in
/// the caustic layer).
pub const REFERENCE_RENDER_FLAGS: &str = "--estimate footprint --spp 1";

/// The flags in force: `REFERENCE_FLAGS` or the default.
pub fn render_flags() -> Vec<String> {
    std::env::var("REFERENCE_FLAGS")
        .ok()
        .filter(|s| !s.trim().is_empty())
        .unwrap_or_else(|| REFERENCE_RENDER_FLAGS.to_string())
        .split_whitespace()
        .map(String::from)
        .collect()
}

#[derive(Clone, Debug)]
pub struct ReferenceConfig {
    pub dir: PathBuf,
    /// Photons emitted for each of the two seeds.
    pub photons: u64,
    /// The most photons in one map (memory: 20 bytes a stored photon).
    pub map_photons: u64,
    pub render_flags: Vec<String>,
    pub resolution: String,
}

/// Trace seeds of the two references (the study's runs use seed 1: never one of these).
pub const SEEDS: [u64; 2] = [1001, 2001];

/// One camera's reference.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CameraReference {
    pub camera: String,
    /// The EXR, in the references' directory.
    pub file: String,
    /// rel_rmse of the kept reference (its noise), caustic layer, receiver mask.
    pub own_rel_rmse: f64,
    /// rel_rmse of seed A's reference against seed B's (caustic-compare's figure).
    pub seeds_rel_rmse: f64,
    /// bias of A against B (should be within the noise).
    pub seeds_bias: f64,
    pub pixels: usize,
}

/// What a scene's references are and how they were made (`<scene>.json` beside the EXRs).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ReferenceInfo {
    pub scene: String,
    /// The scene whose photon maps were rendered (a Schlick variant uses its base's).
    pub traced_from: String,
    pub resolution: String,
    pub render_flags: String,
    pub photons_per_seed: u64,
    pub maps_per_seed: usize,
    pub seeds: [u64; 2],
    pub seconds: f64,
    pub cameras: Vec<CameraReference>,
}

pub fn info_path(dir: &Path, scene: &str) -> PathBuf {
    dir.join(format!("{scene}.json"))
}

/// The references of `scene` in `dir`, if made at `resolution`.
pub fn load(dir: &Path, scene: &str, resolution: &str) -> Result<Option<ReferenceInfo>> {
    let p = info_path(dir, scene);
    if !p.exists() {
        return Ok(None);
    }
    let text = std::fs::read_to_string(&p).with_context(|| format!("reading {}", p.display()))?;
    let info: ReferenceInfo = serde_json::from_str(&text)
        .with_context(|| format!("{}: not a reference's description", p.display()))?;
    if info.resolution != resolution {
        return Ok(None);
    }
    if info.cameras.iter().any(|c| !dir.join(&c.file).exists()) {
        return Ok(None);
    }
    Ok(Some(info))
}

fn scene_name(path: &Path) -> String {
    path.file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default()
}

/// The scene a Schlick variant `<base>-s<sigma>` shares its photons with, if that file exists.
fn base_candidate(path: &Path) -> Option<PathBuf> {
    let name = scene_name(path);
    let (base, sigma) = name.rsplit_once("-s")?;
    sigma.parse::<f64>().ok()?;
    let p = path.with_file_name(format!("{base}.gltf"));
    p.exists().then_some(p)
}

/// Whether two scenes trace the same photons: a few traced from each with one seed, compared
/// record by record.
fn same_photons(stages: &Stages, a: &Path, b: &Path, work: &Path) -> Result<bool> {
    let mut maps = Vec::new();
    for (i, s) in [a, b].iter().enumerate() {
        let map = work.join(format!("same-{i}.pm"));
        stages.trace_to_map(s, 20_000, 7, &[], work, &map)?;
        maps.push(photon_map::PhotonMap::open(&map).map_err(|e| anyhow::anyhow!("{e}"))?);
    }
    Ok(!maps[0].is_empty() && maps[0].photons() == maps[1].photons())
}

/// The per-pixel weighted mean of several renders' channels.
fn average(files: &[(PathBuf, f64)]) -> Result<Channels> {
    let total: f64 = files.iter().map(|f| f.1).sum();
    let mut acc: Option<(Channels, Vec<Vec<f64>>)> = None;
    for (path, weight) in files {
        let c = Channels::read(path)?;
        let (first, sums) = acc.get_or_insert_with(|| {
            let sums = c.planes.iter().map(|p| vec![0.0; p.len()]).collect();
            (c.clone(), sums)
        });
        if c.names != first.names || (c.width, c.height) != (first.width, first.height) {
            bail!("{}: not the channels of the other renders", path.display());
        }
        for (s, p) in sums.iter_mut().zip(&c.planes) {
            for (a, &v) in s.iter_mut().zip(p) {
                *a += weight / total * v as f64;
            }
        }
    }
    let (mut out, sums) = acc.context("no render to average")?;
    for (p, s) in out.planes.iter_mut().zip(sums) {
        *p = s.into_iter().map(|v| v as f32).collect();
    }
    Ok(out)
}

fn receiver(c: &Channels, what: &Path) -> Result<Vec<bool>> {
    Ok(c.get(RECEIVER)
        .with_context(|| format!("{}: no {RECEIVER}", what.display()))?
        .iter()
        .map(|&f| f >= 1.0 - 1e-6)
        .collect())
}

/// Makes the references of `scenes` (glTF paths) into `cfg.dir`.
pub fn make(
    stages: &Stages,
    cfg: &ReferenceConfig,
    scenes: &[PathBuf],
    log: &mut dyn FnMut(&str),
) -> Result<Vec<ReferenceInfo>> {
    std::fs::create_dir_all(&cfg.dir).with_context(|| format!("creating {}", cfg.dir.display()))?;
    let work = tempfile::Builder::new()
        .prefix(".references-")
        .tempdir_in(&cfg.dir)
        .context("creating a work directory")?;
    let w = work.path();
    // Group the scenes by the photons they share.
    let mut groups: Vec<(PathBuf, Vec<PathBuf>)> = Vec::new();
    for s in scenes {
        let base = match base_candidate(s) {
            Some(b) if same_photons(stages, &b, s, w)? => b,
            _ => s.clone(),
        };
        match groups.iter_mut().find(|g| g.0 == base) {
            Some(g) => g.1.push(s.clone()),
            None => groups.push((base, vec![s.clone()])),
        }
    }
    let maps_per_seed = cfg.photons.div_ceil(cfg.map_photons.max(1)) as usize;
    let mut infos = Vec::new();
    for (base, members) in &groups {
        let t0 = Instant::now();
        let base_name = scene_name(base);
        // renders[member][seed] = [(file pattern prefix, emitted)]
        let mut renders: Vec<[Vec<(String, f64)>; 2]> = vec![Default::default(); members.len()];
        let mut left = [cfg.photons; 2];
        for k in 0..maps_per_seed {
            for (si, seed) in SEEDS.iter().enumerate() {
                let n = left[si].min(cfg.map_photons);
                left[si] -= n;
                let map = w.join("ref.pm");
                let (t, b) = stages.trace_to_map(base, n, seed + k as u64, &[], w, &map)?;
                for (mi, m) in members.iter().enumerate() {
                    let name = scene_name(m);
                    let prefix = format!("{name}-{si}-{k}");
                    let mut args = cfg.render_flags.clone();
                    args.extend(
                        [
                            "--camera",
                            "all",
                            "--resolution",
                            &cfg.resolution,
                            "--seed",
                            &(100 * si + k).to_string(),
                            "--no-png",
                        ]
                        .map(String::from),
                    );
                    if m != base {
                        args.push("--force".into());
                    }
                    let pattern = w.join(format!("{prefix}-{{camera}}.exr"));
                    let r = stages.render(
                        m,
                        &map,
                        &args,
                        &pattern.to_string_lossy(),
                        &w.join("r.json"),
                    )?;
                    let secs: f64 = r.views.iter().map(|v| v.seconds_render).sum();
                    log(&format!(
                        "reference {name}: seed {} map {}/{maps_per_seed}: {} photons emitted, {} stored, trace {:.1} s, balance {:.1} s, {} views rendered in {secs:.1} s",
                        seed + k as u64,
                        k + 1,
                        show_count(t.photons_emitted),
                        b.photons,
                        t.seconds,
                        b.seconds,
                        r.views.len()
                    ));
                    renders[mi][si].push((prefix, t.photons_emitted as f64));
                }
                std::fs::remove_file(&map).ok();
            }
        }
        for (mi, m) in members.iter().enumerate() {
            let name = scene_name(m);
            // The cameras rendered: the files of the first map.
            let first = &renders[mi][0][0].0;
            let mut cameras: Vec<String> = std::fs::read_dir(w)?
                .filter_map(|e| e.ok())
                .filter_map(|e| {
                    let f = e.file_name().to_string_lossy().into_owned();
                    f.strip_prefix(&format!("{first}-"))
                        .and_then(|c| c.strip_suffix(".exr"))
                        .map(String::from)
                })
                .collect();
            cameras.sort();
            let mut out = Vec::new();
            for cam in &cameras {
                let seed_avg = |si: usize| {
                    let files: Vec<(PathBuf, f64)> = renders[mi][si]
                        .iter()
                        .map(|(p, n)| (w.join(format!("{p}-{cam}.exr")), *n))
                        .collect();
                    average(&files)
                };
                let (a, b) = (seed_avg(0)?, seed_avg(1)?);
                let file = format!("{name}-{cam}.exr");
                let path = cfg.dir.join(&file);
                let mut f = a.clone();
                for (pf, pb) in f.planes.iter_mut().zip(&b.planes) {
                    for (x, y) in pf.iter_mut().zip(pb) {
                        *x = 0.5 * (*x + y);
                    }
                }
                let la = a.layer("caustic", &path)?;
                let lb = b.layer("caustic", &path)?;
                let lf = f.layer("caustic", &path)?;
                let mask: Vec<bool> = receiver(&a, &path)?
                    .iter()
                    .zip(receiver(&b, &path)?)
                    .map(|(x, y)| *x && y)
                    .collect();
                let own = compare(&la, &lf, &mask, a.width, &file)?;
                let seeds = compare(&la, &lb, &mask, a.width, &file)?;
                f.write(&path, true)?;
                log(&format!(
                    "reference {file}: own error (rel_rmse) {:.4}; seed A against seed B: rel_rmse {:.4}, bias {:+.4}",
                    own.rel_rmse, seeds.rel_rmse, seeds.bias
                ));
                out.push(CameraReference {
                    camera: cam.clone(),
                    file,
                    own_rel_rmse: own.rel_rmse,
                    seeds_rel_rmse: seeds.rel_rmse,
                    seeds_bias: seeds.bias,
                    pixels: own.pixels,
                });
            }
            for seed_renders in &renders[mi] {
                for (p, _) in seed_renders {
                    for cam in &cameras {
                        std::fs::remove_file(w.join(format!("{p}-{cam}.exr"))).ok();
                    }
                }
            }
            let info = ReferenceInfo {
                scene: name.clone(),
                traced_from: base_name.clone(),
                resolution: cfg.resolution.clone(),
                render_flags: cfg.render_flags.join(" "),
                photons_per_seed: cfg.photons,
                maps_per_seed,
                seeds: SEEDS,
                seconds: t0.elapsed().as_secs_f64(),
                cameras: out,
            };
            let mut text = serde_json::to_string_pretty(&info)?;
            text.push('\n');
            caustic_compare::write_atomically(&info_path(&cfg.dir, &name), text.as_bytes())?;
            infos.push(info);
        }
    }
    Ok(infos)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn variants_name_their_base() {
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(dir.path().join("ring.gltf"), "{}").unwrap();
        let v = dir.path().join("ring-s0.3.gltf");
        assert_eq!(base_candidate(&v), Some(dir.path().join("ring.gltf")));
        assert_eq!(base_candidate(&dir.path().join("sphere-s1.gltf")), None);
        assert_eq!(
            base_candidate(&dir.path().join("mirror-schlick.gltf")),
            None
        );
    }

    #[test]
    fn weighted_average_of_renders() {
        let dir = tempfile::tempdir().unwrap();
        let mk = |name: &str, v: f32| {
            let p = dir.path().join(name);
            Channels {
                width: 2,
                height: 1,
                names: vec!["caustic.R".into()],
                planes: vec![vec![v, 2.0 * v]],
            }
            .write(&p, false)
            .unwrap();
            p
        };
        let a = mk("a.exr", 1.0);
        let b = mk("b.exr", 4.0);
        let avg = average(&[(a, 1e6), (b, 2e6)]).unwrap();
        assert_eq!(avg.planes[0], vec![3.0, 6.0]);
    }
}

//! Error against time of progressive maps: `passes` maps, each traced and balanced on its
//! own, and the image after the first 1, 2, 4, ... maps compared with the scene's reference.
//! The passes are runs of their own seeds (the default), or the shards of one run. Seeds are
//! better with the low-discrepancy emission: each pass is then a whole R2 set, evenly spread,
//! where the first k of n interleaved shards of one run are the photons of k residues modulo n,
//! a Kronecker sequence of step n times R2's, which for many n is no more even than random
//! points (ring, 128 shards of 2.5e5 photons, footprint kernel: 2.45 after one map against the
//! single run's 0.79 at 3e5). The time of the image after k maps is what a user waits for it:
//! the k passes' trace and balance seconds and the render of k maps in turn (scene and maps loaded, every map
//! rendered), all from the stages' `--stats`. The log-log slope of error against that time is
//! the figure of merit: -1/2 is a consistent estimate's, 0 a kernel's blur that no photon
//! removes.

use std::io::Write;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use caustic_compare::files::{Prepared, Reference, Request, prepare};

use crate::settings::Setting;
use crate::stages::{Stages, show_count};
use crate::sweep::find_reference;

/// What the study runs.
#[derive(Clone, Debug)]
pub struct ProgressiveConfig {
    pub out: PathBuf,
    /// Path of the scene; its reference is looked up by the file's stem.
    pub scene: PathBuf,
    pub passes: usize,
    pub photons_per_pass: u64,
    pub setting: Setting,
    pub passes_as: PassesAs,
    pub resolution: String,
    pub reference_dirs: Vec<PathBuf>,
}

/// How the passes are traced.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PassesAs {
    /// Pass i is a run of its own of the photons a pass, seed 1 + i.
    Seeds,
    /// Pass i is shard i/passes of one run of passes x the photons a pass (seed 1).
    Shards,
}

/// The image after `maps` maps.
#[derive(Clone, Debug, PartialEq)]
pub struct Point {
    pub maps: usize,
    pub photons: u64,
    pub seconds_trace: f64,
    pub seconds_balance: f64,
    pub seconds_load: f64,
    pub seconds_render: f64,
    pub seconds_total: f64,
    pub rel_rmse: f64,
    pub bias: f64,
    pub reference_rel_rmse: f64,
}

impl Point {
    /// The error with the reference's own (independent) error taken out in quadrature.
    pub fn corrected_rel_rmse(&self) -> f64 {
        (self.rel_rmse * self.rel_rmse - self.reference_rel_rmse * self.reference_rel_rmse)
            .max(0.0)
            .sqrt()
    }
}

pub const COLUMNS: &[&str] = &[
    "maps",
    "photons",
    "seconds_trace",
    "seconds_balance",
    "seconds_load",
    "seconds_render",
    "seconds_total",
    "rel_rmse",
    "bias",
    "reference_rel_rmse",
    "corrected_rel_rmse",
];

/// 1, 2, 4, ... up to `passes`, and `passes` itself.
pub fn checkpoints(passes: usize) -> Vec<usize> {
    let mut v: Vec<usize> = std::iter::successors(Some(1usize), |k| k.checked_mul(2))
        .take_while(|&k| k <= passes)
        .collect();
    if v.last() != Some(&passes) && passes > 0 {
        v.push(passes);
    }
    v
}

/// Least-squares slope of ln(y) against ln(x) over the points with both positive; None with
/// fewer than two such points or no spread in x.
pub fn log_log_slope(points: &[(f64, f64)]) -> Option<f64> {
    let p: Vec<(f64, f64)> = points
        .iter()
        .filter(|(x, y)| *x > 0.0 && *y > 0.0 && x.is_finite() && y.is_finite())
        .map(|(x, y)| (x.ln(), y.ln()))
        .collect();
    if p.len() < 2 {
        return None;
    }
    let n = p.len() as f64;
    let (mx, my) = (
        p.iter().map(|q| q.0).sum::<f64>() / n,
        p.iter().map(|q| q.1).sum::<f64>() / n,
    );
    let sxx: f64 = p.iter().map(|q| (q.0 - mx) * (q.0 - mx)).sum();
    let sxy: f64 = p.iter().map(|q| (q.0 - mx) * (q.1 - my)).sum();
    (sxx > 0.0).then(|| sxy / sxx)
}

/// Runs the study; writes `out/progressive.csv` and returns the points.
pub fn progressive(
    stages: &Stages,
    cfg: &ProgressiveConfig,
    log: &mut dyn FnMut(&str),
) -> Result<Vec<Point>> {
    if cfg.passes == 0 || cfg.photons_per_pass == 0 {
        bail!("progressive: passes and photons a pass must be positive");
    }
    let name = cfg
        .scene
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .context("the scene has no file name")?;
    let (ref_dir, info) = find_reference(&cfg.reference_dirs, &name, &cfg.resolution)?
        .with_context(|| {
            format!(
                "no reference of {name} at {}: run scripts/make-references {name}",
                cfg.resolution
            )
        })?;
    std::fs::create_dir_all(&cfg.out).with_context(|| format!("creating {}", cfg.out.display()))?;
    let work = tempfile::Builder::new()
        .prefix(".progressive-")
        .tempdir_in(&cfg.out)
        .context("creating a work directory")?;
    let w = work.path();
    let total = cfg
        .photons_per_pass
        .checked_mul(cfg.passes as u64)
        .context("too many photons")?;

    // The passes: runs of their own seeds, or the shards of one run of `total` photons.
    let mut maps = Vec::new();
    let mut trace_s = Vec::new();
    let mut balance_s = Vec::new();
    let mut emitted = Vec::new();
    for i in 0..cfg.passes {
        let map = w.join(format!("m{i}.pm"));
        let mut flags = cfg.setting.trace.clone();
        let (photons, seed) = match cfg.passes_as {
            PassesAs::Seeds => (cfg.photons_per_pass, 1 + i as u64),
            PassesAs::Shards => {
                flags.extend(["--shard".into(), format!("{i}/{}", cfg.passes)]);
                (total, 1)
            }
        };
        let (t, b) = stages.trace_to_map(&cfg.scene, photons, seed, &flags, w, &map)?;
        trace_s.push(t.seconds);
        balance_s.push(b.seconds);
        emitted.push(t.photons_emitted);
        maps.push(map);
    }
    log(&format!(
        "{name}: {} passes of {} photons traced and balanced ({:.1} s + {:.1} s)",
        cfg.passes,
        show_count(cfg.photons_per_pass),
        trace_s.iter().sum::<f64>(),
        balance_s.iter().sum::<f64>()
    ));

    let camera = info
        .cameras
        .first()
        .context("the reference has no camera")?;
    let csv_path = cfg.out.join("progressive.csv");
    let tmp_csv = w.join("progressive.csv");
    let mut csv = std::fs::File::create(&tmp_csv)?;
    writeln!(csv, "{}", COLUMNS.join(","))?;
    let mut points = Vec::new();
    for k in checkpoints(cfg.passes) {
        let mut args = cfg.setting.flags.clone();
        for m in &maps[1..k] {
            args.extend(["--map".into(), m.to_string_lossy().into_owned()]);
        }
        args.extend([
            "--resolution".into(),
            cfg.resolution.clone(),
            "--camera".into(),
            camera.camera.clone(),
            "--no-png".into(),
        ]);
        let r = stages.render(
            &cfg.scene,
            &maps[0],
            &args,
            &w.join("r.exr").to_string_lossy(),
            &w.join("r.json"),
        )?;
        let view = r.views.first().context("the render has no view")?;
        let c = Prepared::stack(&[prepare(&Request::new(
            view.output.clone(),
            Reference::Exr(ref_dir.join(&camera.file)),
        ))?])
        .compare()?;
        std::fs::remove_file(&view.output).ok();
        let (st, sb) = (
            trace_s[..k].iter().sum::<f64>(),
            balance_s[..k].iter().sum::<f64>(),
        );
        let p = Point {
            maps: k,
            photons: emitted[..k].iter().sum(),
            seconds_trace: st,
            seconds_balance: sb,
            seconds_load: r.seconds_load,
            seconds_render: view.seconds_render,
            seconds_total: st + sb + r.seconds_load + view.seconds_render,
            rel_rmse: c.rel_rmse,
            bias: c.bias,
            reference_rel_rmse: camera.own_rel_rmse,
        };
        log(&format!(
            "{name} {} after {k} maps ({} photons): {:.2} s, rel_rmse {:.4} (reference's own {:.4}; without it {:.4}), bias {:+.4}",
            cfg.setting.name,
            show_count(p.photons),
            p.seconds_total,
            p.rel_rmse,
            p.reference_rel_rmse,
            p.corrected_rel_rmse(),
            p.bias
        ));
        writeln!(
            csv,
            "{},{},{:.4},{:.4},{:.4},{:.4},{:.4},{:.6},{:.6},{:.6},{:.6}",
            p.maps,
            p.photons,
            p.seconds_trace,
            p.seconds_balance,
            p.seconds_load,
            p.seconds_render,
            p.seconds_total,
            p.rel_rmse,
            p.bias,
            p.reference_rel_rmse,
            p.corrected_rel_rmse()
        )?;
        points.push(p);
    }
    drop(csv);
    std::fs::rename(&tmp_csv, &csv_path)
        .with_context(|| format!("writing {}", csv_path.display()))?;
    Ok(points)
}

/// The slopes of error against total time: as measured, and with the reference's own error
/// taken out.
pub fn slopes(points: &[Point]) -> (Option<f64>, Option<f64>) {
    let raw: Vec<(f64, f64)> = points
        .iter()
        .map(|p| (p.seconds_total, p.rel_rmse))
        .collect();
    let corrected: Vec<(f64, f64)> = points
        .iter()
        .map(|p| (p.seconds_total, p.corrected_rel_rmse()))
        .collect();
    (log_log_slope(&raw), log_log_slope(&corrected))
}

/// Where the CSV goes under `out`.
pub fn csv_path(out: &Path) -> PathBuf {
    out.join("progressive.csv")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn checkpoints_are_powers_of_two_and_the_last_pass() {
        assert_eq!(checkpoints(1), vec![1]);
        assert_eq!(checkpoints(8), vec![1, 2, 4, 8]);
        assert_eq!(checkpoints(12), vec![1, 2, 4, 8, 12]);
        assert!(checkpoints(0).is_empty());
    }

    #[test]
    fn slope_of_a_power_law_is_its_exponent() {
        let p: Vec<(f64, f64)> = (1..20)
            .map(|i| {
                let x = i as f64 * 3.7;
                (x, 2.5 * x.powf(-0.5))
            })
            .collect();
        assert!((log_log_slope(&p).unwrap() + 0.5).abs() < 1e-12);
        assert_eq!(log_log_slope(&p[..1]), None);
        assert_eq!(log_log_slope(&[(1.0, 1.0), (1.0, 2.0)]), None);
        // Non-positive or non-finite points are left out, not propagated.
        let mut q = p.clone();
        q.push((0.0, 1.0));
        q.push((5.0, f64::NAN));
        assert!((log_log_slope(&q).unwrap() + 0.5).abs() < 1e-12);
    }

    #[test]
    fn corrected_error_takes_the_reference_out_in_quadrature() {
        let p = Point {
            maps: 1,
            photons: 1,
            seconds_trace: 0.0,
            seconds_balance: 0.0,
            seconds_load: 0.0,
            seconds_render: 0.0,
            seconds_total: 1.0,
            rel_rmse: 0.05,
            bias: 0.0,
            reference_rel_rmse: 0.03,
        };
        assert!((p.corrected_rel_rmse() - 0.04).abs() < 1e-12);
        let q = Point {
            rel_rmse: 0.02,
            ..p
        };
        assert_eq!(q.corrected_rel_rmse(), 0.0);
    }
}

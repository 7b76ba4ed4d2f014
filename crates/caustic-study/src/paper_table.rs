//! The paper's table redone: per scene, the photons stored, the trace, balance and render
//! seconds, and the render from the unbalanced map of the same photons (`photon-balance
//! --unbalanced`, the arrival-order tree of the paper's comparison); plus `ring` with many more
//! photons (the paper's point: the render time hardly moves).

use std::path::{Path, PathBuf};

use anyhow::{Context, Result};

use crate::stages::{Stages, show_count};

#[derive(Clone, Debug, Default, PartialEq)]
pub struct TableRow {
    pub scene: String,
    pub photons_emitted: u64,
    pub photons_stored: u64,
    pub seconds_trace: f64,
    pub seconds_balance: f64,
    pub seconds_render: f64,
    pub seconds_unbalanced_build: f64,
    pub seconds_render_unbalanced: f64,
}

pub const CSV_COLUMNS: &str = "scene,photons_emitted,photons_stored,seconds_trace,seconds_balance,seconds_render,seconds_unbalanced_build,seconds_render_unbalanced";

impl TableRow {
    pub fn csv(&self) -> String {
        format!(
            "{},{},{},{:.3},{:.3},{:.3},{:.3},{:.3}",
            self.scene,
            self.photons_emitted,
            self.photons_stored,
            self.seconds_trace,
            self.seconds_balance,
            self.seconds_render,
            self.seconds_unbalanced_build,
            self.seconds_render_unbalanced
        )
    }

    pub fn markdown(&self) -> String {
        format!(
            "| {} | {} | {} | {:.2} | {:.2} | {:.2} | {:.2} | {:.2} | {:.2} |",
            self.scene,
            show_count(self.photons_emitted),
            self.photons_stored,
            self.seconds_trace,
            self.seconds_balance,
            self.seconds_render,
            self.seconds_unbalanced_build,
            self.seconds_render_unbalanced,
            self.seconds_render_unbalanced / self.seconds_render.max(1e-9)
        )
    }
}

pub const MARKDOWN_HEADER: &str = "| scene | photons emitted | photons stored | trace (s) | balance (s) | render (s) | unbalanced tree (s) | render, unbalanced (s) | unbalanced / balanced |\n|---|---|---|---|---|---|---|---|---|";

/// One row: trace, balance both ways, render from both maps (the balanced map's PNG is kept as
/// `out/<label>.png`). `render_args` go to caustic-render as they are.
pub fn row(
    stages: &Stages,
    scene: &Path,
    label: &str,
    photons: u64,
    render_args: &[String],
    out: &Path,
    work: &Path,
) -> Result<TableRow> {
    let stream = work.join("p.pms");
    let map = work.join("p.pm");
    let unbalanced = work.join("p-unbalanced.pm");
    let t = stages.trace(scene, photons, 1, &[], &stream, &work.join("t.json"))?;
    let b = stages.balance(
        std::slice::from_ref(&stream),
        &map,
        false,
        &work.join("b.json"),
    )?;
    let u = stages.balance(
        std::slice::from_ref(&stream),
        &unbalanced,
        true,
        &work.join("u.json"),
    )?;
    std::fs::remove_file(&stream).ok();
    let png = out.join(format!("{label}.png"));
    let mut args = render_args.to_vec();
    args.extend(["--png".to_string(), png.display().to_string()]);
    let exr = work.join("p.exr");
    let r = stages.render(
        scene,
        &map,
        &args,
        &exr.to_string_lossy(),
        &work.join("r.json"),
    )?;
    let mut args = render_args.to_vec();
    args.push("--no-png".into());
    let ru = stages.render(
        scene,
        &unbalanced,
        &args,
        &exr.to_string_lossy(),
        &work.join("ru.json"),
    )?;
    for p in [&map, &unbalanced, &exr] {
        std::fs::remove_file(p).ok();
    }
    Ok(TableRow {
        scene: label.to_string(),
        photons_emitted: t.photons_emitted,
        photons_stored: b.photons,
        seconds_trace: t.seconds,
        seconds_balance: b.seconds,
        seconds_render: r.views.first().context("no view rendered")?.seconds_render,
        seconds_unbalanced_build: u.seconds,
        seconds_render_unbalanced: ru.views.first().context("no view rendered")?.seconds_render,
    })
}

/// The scenes of the table that exist under `scenes_dir`.
pub fn scenes(scenes_dir: &Path) -> Vec<(String, PathBuf)> {
    [
        "ring",
        "ring-s1",
        "ring-s0.3",
        "ring-s0.1",
        "ring-s0.03",
        "sphere",
        "cognac",
    ]
    .iter()
    .map(|s| (s.to_string(), scenes_dir.join(format!("{s}.gltf"))))
    .filter(|(_, p)| p.exists())
    .collect()
}

/// The whole table: writes `out/paper-table.csv` and `out/paper-table.md`.
#[allow(clippy::too_many_arguments)]
pub fn table(
    stages: &Stages,
    scenes_dir: &Path,
    photons: u64,
    factor: u64,
    render_args: &[String],
    out: &Path,
    log: &mut dyn FnMut(&str),
) -> Result<Vec<TableRow>> {
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    let work = tempfile::Builder::new()
        .prefix(".paper-table-")
        .tempdir_in(out)?;
    let mut jobs: Vec<(String, PathBuf, u64)> = scenes(scenes_dir)
        .into_iter()
        .map(|(n, p)| (n, p, photons))
        .collect();
    if factor > 1 {
        let ring = scenes_dir.join("ring.gltf");
        jobs.push((format!("ring-x{factor}"), ring, photons * factor));
    }
    let mut rows = Vec::new();
    for (i, (label, path, n)) in jobs.iter().enumerate() {
        let r = row(stages, path, label, *n, render_args, out, work.path())?;
        log(&format!(
            "[{}/{}] {label}: {} emitted, {} stored: trace {:.2} s, balance {:.2} s, render {:.2} s; unbalanced: build {:.2} s, render {:.2} s",
            i + 1,
            jobs.len(),
            show_count(r.photons_emitted),
            r.photons_stored,
            r.seconds_trace,
            r.seconds_balance,
            r.seconds_render,
            r.seconds_unbalanced_build,
            r.seconds_render_unbalanced
        ));
        rows.push(r);
    }
    let mut csv = format!("{CSV_COLUMNS}\n");
    let mut md = format!("{MARKDOWN_HEADER}\n");
    for r in &rows {
        csv.push_str(&r.csv());
        csv.push('\n');
        md.push_str(&r.markdown());
        md.push('\n');
    }
    caustic_compare::write_atomically(&out.join("paper-table.csv"), csv.as_bytes())?;
    caustic_compare::write_atomically(&out.join("paper-table.md"), md.as_bytes())?;
    Ok(rows)
}

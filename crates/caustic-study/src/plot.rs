//! The study's plot: rel_rmse against total seconds, log-log, one panel per scene (and one per
//! many-views study, against seconds per view), one curve per estimator setting in order of
//! photons, the Pareto front (no other run both faster and more accurate) marked, and the
//! reference's own error as a grey line. Drawn into a bitmap with an embedded font (DejaVu
//! Sans), so it needs no font on the machine.

use std::collections::BTreeMap;
use std::path::Path;

use anyhow::{Context, Result, anyhow};
use plotters::prelude::*;

/// One point of the plot.
#[derive(Clone, Debug, PartialEq)]
pub struct Point {
    pub panel: String,
    pub setting: String,
    pub photons: u64,
    /// Seconds (per view for a many-views panel).
    pub seconds: f64,
    pub rel_rmse: f64,
    pub reference_rel_rmse: f64,
}

/// The points of a CSV the sweep wrote.
pub fn points(rows: &[std::collections::HashMap<String, String>]) -> Result<Vec<Point>> {
    rows.iter()
        .map(|r| {
            let get = |k: &str| {
                r.get(k)
                    .with_context(|| format!("the CSV has no column {k}"))
            };
            let num = |k: &str| -> Result<f64> {
                get(k)?
                    .parse::<f64>()
                    .with_context(|| format!("column {k}: not a number"))
            };
            let views = num("views")?.max(1.0);
            let scene = get("scene")?.clone();
            Ok(Point {
                panel: if views > 1.0 {
                    format!("{scene}, {views} views (seconds per view)")
                } else {
                    scene
                },
                setting: get("estimate")?.clone(),
                photons: num("photons")? as u64,
                seconds: num("seconds_total")? / views,
                rel_rmse: num("rel_rmse")?,
                reference_rel_rmse: num("reference_rel_rmse").unwrap_or(0.0),
            })
        })
        .collect()
}

/// Indices of the Pareto front of `pts` (lower seconds and lower error are better), by
/// increasing seconds.
pub fn pareto_front(pts: &[(f64, f64)]) -> Vec<usize> {
    let mut order: Vec<usize> = (0..pts.len()).collect();
    order.sort_by(|&a, &b| {
        pts[a]
            .0
            .total_cmp(&pts[b].0)
            .then(pts[a].1.total_cmp(&pts[b].1))
    });
    let mut best = f64::INFINITY;
    let mut front = Vec::new();
    for i in order {
        if pts[i].1 < best {
            best = pts[i].1;
            front.push(i);
        }
    }
    front
}

fn register_font() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        // The embedded font is valid TrueType; a failure here would be a broken build.
        let _ = plotters::style::register_font(
            "sans-serif",
            FontStyle::Normal,
            dejavu::sans::regular(),
        );
    });
}

/// Both axes are logarithmic: points are drawn at (log10 x, log10 y) on linear axes, whose
/// evenly spaced ticks are labelled with the values (plotters' log axes label only decades).
fn lg((x, y): (f64, f64)) -> (f64, f64) {
    (x.log10(), y.log10())
}

/// A tick label with 2 significant digits.
fn short(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        return format!("{v}");
    }
    let digits = (1 - v.abs().log10().floor() as i32).max(0) as usize;
    format!("{v:.digits$}")
}

fn range(v: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = v
        .filter(|x| x.is_finite() && *x > 0.0)
        .fold((f64::INFINITY, 0f64), |(lo, hi), x| (lo.min(x), hi.max(x)));
    if lo > hi {
        return (0.1, 1.0);
    }
    (lo / 1.3, hi * 1.3)
}

/// Draws the PNG of `points` (written atomically).
pub fn plot(points: &[Point], path: &Path) -> Result<()> {
    register_font();
    let mut panels: Vec<(String, Vec<&Point>)> = Vec::new();
    for p in points {
        match panels.iter_mut().find(|(n, _)| n == &p.panel) {
            Some((_, v)) => v.push(p),
            None => panels.push((p.panel.clone(), vec![p])),
        }
    }
    if panels.is_empty() {
        anyhow::bail!("nothing to plot");
    }
    let cols = panels.len().min(3);
    let rows = panels.len().div_ceil(cols);
    // A panel: the chart, and its legend to the right of it (16 settings would cover the
    // curves inside).
    let (pw, ph, legend_w) = (720u32, 460u32, 170u32);
    let (w, h) = (pw * cols as u32, ph * rows as u32);
    let mut buf = vec![255u8; (w * h * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| anyhow!("{e}"))?;
        let areas = root.split_evenly((rows, cols));
        for (panel, (name, pts)) in areas.iter().zip(&panels) {
            let (area, legend_area) = panel.split_horizontally(pw - legend_w);
            let mut legend: Vec<(String, RGBAColor)> = Vec::new();
            let (x0, x1) = range(pts.iter().map(|p| p.seconds));
            let (y0, y1) = range(
                pts.iter()
                    .map(|p| p.rel_rmse)
                    .chain(pts.iter().map(|p| p.reference_rel_rmse)),
            );
            let mut chart = ChartBuilder::on(&area)
                .caption(name, ("sans-serif", 18))
                .margin(12)
                .x_label_area_size(38)
                .y_label_area_size(56)
                .build_cartesian_2d(x0.log10()..x1.log10(), y0.log10()..y1.log10())
                .map_err(|e| anyhow!("{e}"))?;
            chart
                .configure_mesh()
                .x_desc("seconds (trace + balance + render)")
                .y_desc("rel_rmse")
                .x_labels(8)
                .y_labels(8)
                .x_label_formatter(&|v| short(10f64.powf(*v)))
                .y_label_formatter(&|v| short(10f64.powf(*v)))
                .label_style(("sans-serif", 12))
                .axis_desc_style(("sans-serif", 13))
                .draw()
                .map_err(|e| anyhow!("{e}"))?;
            let own = pts
                .iter()
                .map(|p| p.reference_rel_rmse)
                .fold(0f64, f64::max);
            if own > 0.0 {
                chart
                    .draw_series(LineSeries::new(
                        [lg((x0, own)), lg((x1, own))],
                        RGBColor(150, 150, 150).stroke_width(2),
                    ))
                    .map_err(|e| anyhow!("{e}"))?;
                legend.push((
                    format!("reference's own {own:.3}"),
                    RGBColor(150, 150, 150).to_rgba(),
                ));
            }
            let mut by_setting: BTreeMap<&str, Vec<&Point>> = BTreeMap::new();
            for p in pts {
                by_setting.entry(p.setting.as_str()).or_default().push(p);
            }
            for (k, (setting, mut sp)) in by_setting.into_iter().enumerate() {
                sp.sort_by_key(|p| p.photons);
                let colour = Palette99::pick(k).to_rgba();
                chart
                    .draw_series(LineSeries::new(
                        sp.iter().map(|p| lg((p.seconds, p.rel_rmse))),
                        colour.stroke_width(2),
                    ))
                    .map_err(|e| anyhow!("{e}"))?;
                legend.push((setting.to_string(), colour));
                chart
                    .draw_series(
                        sp.iter()
                            .map(|p| Circle::new(lg((p.seconds, p.rel_rmse)), 3, colour.filled())),
                    )
                    .map_err(|e| anyhow!("{e}"))?;
            }
            let xy: Vec<(f64, f64)> = pts.iter().map(|p| (p.seconds, p.rel_rmse)).collect();
            let front: Vec<(f64, f64)> = pareto_front(&xy).into_iter().map(|i| xy[i]).collect();
            chart
                .draw_series(DashedLineSeries::new(
                    front.iter().map(|&p| lg(p)),
                    6,
                    4,
                    BLACK.stroke_width(1),
                ))
                .map_err(|e| anyhow!("{e}"))?;
            legend.push(("Pareto front".into(), BLACK.to_rgba()));
            chart
                .draw_series(
                    front
                        .iter()
                        .map(|&p| Circle::new(lg(p), 6, BLACK.stroke_width(2))),
                )
                .map_err(|e| anyhow!("{e}"))?;
            for (i, (label, colour)) in legend.iter().enumerate() {
                let y = 40 + 17 * i as i32;
                legend_area
                    .draw(&PathElement::new([(4, y), (24, y)], colour.stroke_width(3)))
                    .map_err(|e| anyhow!("{e}"))?;
                legend_area
                    .draw(&Text::new(
                        label.as_str(),
                        (30, y - 6),
                        ("sans-serif", 12).into_font(),
                    ))
                    .map_err(|e| anyhow!("{e}"))?;
            }
        }
        root.present().map_err(|e| anyhow!("{e}"))?;
    }
    let mut png = Vec::new();
    {
        use image::ImageEncoder;
        image::codecs::png::PngEncoder::new(&mut png)
            .write_image(&buf, w, h, image::ExtendedColorType::Rgb8)
            .map_err(|e| anyhow!("encoding {}: {e}", path.display()))?;
    }
    caustic_compare::write_atomically(path, &png)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pareto_front_keeps_the_undominated_points() {
        let pts = [
            (1.0, 0.5),
            (2.0, 0.6),
            (3.0, 0.2),
            (0.5, 0.9),
            (4.0, 0.2),
            (5.0, 0.1),
        ];
        assert_eq!(pareto_front(&pts), vec![3, 0, 2, 5]);
        assert!(pareto_front(&[]).is_empty());
    }

    #[test]
    fn draws_a_png_with_text_and_no_system_font() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("p.png");
        let mut pts = Vec::new();
        for (panel, own) in [
            ("mirror", 0.0),
            ("ring", 0.02),
            ("ring, 8 views (seconds per view)", 0.02),
        ] {
            for (k, s) in ["knn-50", "knn-100"].iter().enumerate() {
                for (i, n) in [10_000u64, 100_000, 1_000_000].iter().enumerate() {
                    pts.push(Point {
                        panel: panel.into(),
                        setting: s.to_string(),
                        photons: *n,
                        seconds: 0.5 * (i + 1) as f64 * (k + 1) as f64,
                        rel_rmse: 0.5 / (i + 1) as f64,
                        reference_rel_rmse: own,
                    });
                }
            }
        }
        plot(&pts, &path).unwrap();
        let img = image::open(&path).unwrap().to_rgb8();
        assert_eq!(img.dimensions(), (3 * 720, 460));
        // Dark pixels (text, axes) and coloured ones (curves) are there.
        let dark = img.pixels().filter(|p| p.0.iter().all(|&c| c < 60)).count();
        let coloured = img
            .pixels()
            .filter(|p| p.0.iter().max().unwrap() - p.0.iter().min().unwrap() > 100)
            .count();
        assert!(dark > 2000 && coloured > 500, "{dark} {coloured}");
        assert!(plot(&[], &path).is_err());
    }
}

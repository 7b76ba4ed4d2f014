//! A comparison of files: one layer of a rendered EXR against a reference EXR or the closed
//! form, over a mask (by default the pixels whose eye rays all first hit a caustic receiver,
//! from the render's `receiver.Y` channel, and the reference's when it has one).

use std::path::{Path, PathBuf};

use serde::Serialize;

use crate::CompareError;
use crate::closed_form::{MirrorSetup, reference};
use crate::compare::{Comparison, compare};
use crate::exr_file::Channels;

/// The channel of the receiver mask (caustic-render writes it).
pub const RECEIVER: &str = "receiver.Y";

/// What the render is compared with.
#[derive(Clone, Debug, PartialEq)]
pub enum Reference {
    Exr(PathBuf),
    /// The closed form of the mirror scenes ([`crate::closed_form`]), seen by the scene's
    /// camera `camera` at the render's resolution.
    ClosedForm {
        scene: PathBuf,
        camera: usize,
        margin_px: u32,
        margin_m: f32,
    },
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MaskChoice {
    /// Pixels whose samples' first hits all receive caustics.
    Receiver,
    /// Every pixel (the closed form still keeps only its own region).
    All,
}

#[derive(Clone, Debug, PartialEq)]
pub struct Request {
    pub render: PathBuf,
    pub reference: Reference,
    /// The layer compared: `caustic`, `direct`, `specular`, `beauty`...
    pub layer: String,
    pub mask: MaskChoice,
}

impl Request {
    pub fn new(render: PathBuf, reference: Reference) -> Request {
        Request {
            render,
            reference,
            layer: "caustic".into(),
            mask: MaskChoice::Receiver,
        }
    }
}

/// The two images and the mask, ready to be compared (several views can be stacked).
#[derive(Clone, Debug, PartialEq)]
pub struct Prepared {
    pub width: usize,
    pub height: usize,
    pub render: Vec<f32>,
    pub reference: Vec<f32>,
    pub mask: Vec<bool>,
    /// How the reference is named in messages.
    pub reference_name: String,
}

impl Prepared {
    /// The views one above the other (one image `width` wide), so that the figures are those
    /// of all their pixels together.
    pub fn stack(views: &[Prepared]) -> Prepared {
        let mut out = views[0].clone();
        for v in &views[1..] {
            assert_eq!(v.width, out.width, "stacked views have one width");
            out.height += v.height;
            out.render.extend(&v.render);
            out.reference.extend(&v.reference);
            out.mask.extend(&v.mask);
        }
        out.reference_name = views
            .iter()
            .map(|v| v.reference_name.as_str())
            .collect::<Vec<_>>()
            .join(" + ");
        out
    }

    pub fn compare(&self) -> Result<Comparison, CompareError> {
        compare(
            &self.render,
            &self.reference,
            &self.mask,
            self.width,
            &self.reference_name,
        )
    }

    /// L - L_ref per pixel (the diff image).
    /// The energy at the reference's focus: the sums of render and reference over the
    /// masked pixels within `radius` pixels of the reference's brightest masked pixel, that
    /// pixel, and their ratio (render over reference). None without a lit masked pixel.
    pub fn focus(&self, radius: f64) -> Option<Focus> {
        let (peak, _) = self
            .reference
            .iter()
            .enumerate()
            .filter(|(i, v)| self.mask[*i] && v.is_finite())
            .max_by(|a, b| a.1.total_cmp(b.1))?;
        let (px, py) = ((peak % self.width) as f64, (peak / self.width) as f64);
        let (mut render, mut reference) = (0f64, 0f64);
        for i in 0..self.reference.len() {
            let (x, y) = ((i % self.width) as f64, (i / self.width) as f64);
            if self.mask[i] && (x - px).hypot(y - py) <= radius && self.render[i].is_finite() {
                render += self.render[i] as f64;
                reference += self.reference[i] as f64;
            }
        }
        (reference > 0.0).then(|| Focus {
            pixel: [peak % self.width, peak / self.width],
            radius,
            render,
            reference,
            ratio: render / reference,
        })
    }

    pub fn error(&self) -> Vec<f32> {
        self.render
            .iter()
            .zip(&self.reference)
            .map(|(l, r)| l - r)
            .collect()
    }
}

fn receiver_mask(c: &Channels) -> Option<Vec<bool>> {
    // All samples: a pixel on a receiver's edge mixes it with what is behind.
    c.get(RECEIVER)
        .map(|m| m.iter().map(|&f| f >= 1.0 - 1e-6).collect())
}

/// Reads and masks the images of `req`.
pub fn prepare(req: &Request) -> Result<Prepared, CompareError> {
    let rc = Channels::read(&req.render)?;
    let render = rc.layer(&req.layer, &req.render)?;
    let (w, h) = (rc.width, rc.height);
    let render_mask = receiver_mask(&rc);
    let (reference, mut mask, reference_name) = match &req.reference {
        Reference::Exr(path) => {
            let c = Channels::read(path)?;
            if (c.width, c.height) != (w, h) {
                return Err(CompareError::SizeMismatch {
                    render: req.render.display().to_string(),
                    rw: w,
                    rh: h,
                    reference: path.display().to_string(),
                    w: c.width,
                    h: c.height,
                });
            }
            let values = c.layer(&req.layer, path)?;
            let mask = match req.mask {
                MaskChoice::All => vec![true; w * h],
                MaskChoice::Receiver => {
                    let mut m = render_mask.clone().ok_or(CompareError::NoReceiverMask {
                        path: req.render.clone(),
                    })?;
                    if let Some(r) = receiver_mask(&c) {
                        m.iter_mut().zip(r).for_each(|(a, b)| *a &= b);
                    }
                    m
                }
            };
            (values, mask, path.display().to_string())
        }
        Reference::ClosedForm {
            scene,
            camera,
            margin_px,
            margin_m,
        } => {
            let s = load_scene(scene)?;
            let setup = MirrorSetup::from_scene(&s, scene)?;
            let cam = s.cameras.get(*camera).ok_or_else(|| CompareError::Scene {
                path: scene.clone(),
                message: format!("no camera {camera} (the scene has {})", s.cameras.len()),
            })?;
            let cam = cam.with_resolution(w as u32, h as u32);
            let r = reference(&s, &cam, &setup, *margin_px, *margin_m);
            (
                r.values,
                r.mask,
                format!("the closed form of {}", scene.display()),
            )
        }
    };
    if let (Reference::ClosedForm { .. }, MaskChoice::Receiver, Some(m)) =
        (&req.reference, req.mask, &render_mask)
    {
        mask.iter_mut().zip(m).for_each(|(a, b)| *a &= b);
    }
    Ok(Prepared {
        width: w,
        height: h,
        render,
        reference,
        mask,
        reference_name,
    })
}

fn load_scene(path: &Path) -> Result<scene::Scene, CompareError> {
    scene::Scene::load(path).map_err(|e| CompareError::Scene {
        path: path.to_path_buf(),
        message: e.to_string(),
    })
}

/// The report of one comparison (the tool's JSON).
/// The energy at a focus (see [`Prepared::focus`]).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Focus {
    pub pixel: [usize; 2],
    pub radius: f64,
    pub render: f64,
    pub reference: f64,
    pub ratio: f64,
}

#[derive(Clone, Debug, Serialize)]
pub struct Report {
    pub render: String,
    pub reference: String,
    pub layer: String,
    pub mask: String,
    pub width: usize,
    pub height: usize,
    #[serde(flatten)]
    pub comparison: Comparison,
    /// With `--focus-px`: the energy at the reference's focus.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub focus: Option<Focus>,
}

impl Report {
    pub fn new(req: &Request, p: &Prepared, comparison: Comparison) -> Report {
        Report {
            render: req.render.display().to_string(),
            reference: p.reference_name.clone(),
            layer: req.layer.clone(),
            mask: match req.mask {
                MaskChoice::Receiver => "receiver".into(),
                MaskChoice::All => "all".into(),
            },
            width: p.width,
            height: p.height,
            comparison,
            focus: None,
        }
    }

    /// The one line printed on stdout.
    pub fn line(&self) -> String {
        let c = &self.comparison;
        format!(
            "{} vs {} ({} layer, {} mask): {} pixels, rel_rmse {:.4}, bias {:+.4}, \
             pixel_rel_rms {:.4}, largest error {:+.4e} at ({}, {}) (reference {:.4e}), \
             {} non-finite",
            self.render,
            self.reference,
            self.layer,
            self.mask,
            c.pixels,
            c.rel_rmse,
            c.bias,
            c.pixel_rel_rms,
            c.max_error,
            c.max_error_pixel[0],
            c.max_error_pixel[1],
            c.max_error_reference,
            c.non_finite
        )
    }
}

/// Reads, masks and compares.
pub fn compare_files(req: &Request) -> Result<(Report, Prepared), CompareError> {
    let p = prepare(req)?;
    let c = p.compare()?;
    Ok((Report::new(req, &p, c), p))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_focus_is_the_references_peak_and_its_disc() {
        // 5 x 5, a reference peak at (3, 1); the render holds 90% of it there and the rest
        // one pixel away, inside the disc of radius 1.5, and light outside the disc too.
        let (w, h) = (5, 5);
        let mut reference = vec![1.0f32; w * h];
        reference[w + 3] = 100.0;
        let mut render = reference.clone();
        render[w + 3] = 90.0;
        render[w + 2] += 10.0;
        render[4 * w] = 50.0;
        let p = Prepared {
            width: w,
            height: h,
            render,
            reference,
            mask: vec![true; w * h],
            reference_name: "r".into(),
        };
        let f = p.focus(1.5).unwrap();
        assert_eq!(f.pixel, [3, 1]);
        // The disc holds (3,1) and its 8 neighbours: 100 + 8 in the reference.
        assert_eq!(f.reference, 108.0);
        assert_eq!(f.render, 108.0);
        assert_eq!(f.ratio, 1.0);
        let dark = Prepared {
            reference: vec![0.0; w * h],
            ..p
        };
        assert!(dark.focus(2.0).is_none());
    }
}

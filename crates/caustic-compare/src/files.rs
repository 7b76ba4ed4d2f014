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

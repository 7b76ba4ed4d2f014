//! The metric, the same wherever an error is reported: over the pixels of a mask, with L a
//! pixel's value in the render and L_ref in the reference (each the mean of its R, G and B),
//!
//! - `rel_rmse` = sqrt(mean((L - L_ref)^2)) / mean(L_ref),
//! - `bias`     = mean(L - L_ref) / mean(L_ref),
//! - `pixel_rel_rms` = sqrt(mean(((L - L_ref) / L_ref)^2)) over the masked pixels where L_ref is
//!   at least [`SMOOTH_FLOOR`] of mean(L_ref): the unweighted per-pixel error, meaningful for
//!   smooth references (the closed form); near a reference's zeros it is dominated by them.
//!
//! Non-finite render pixels are counted and left out; a non-finite reference is an error.

use serde::Serialize;

use crate::CompareError;

/// A pixel's value: the mean of its three channels. The lights and receivers of the canonical
/// scenes are grey, where this is the luminance too; for coloured ones it weighs the three
/// radiometric channels equally.
pub fn channel_mean(rgb: [f32; 3]) -> f32 {
    (rgb[0] + rgb[1] + rgb[2]) / 3.0
}

/// Pixels darker than this fraction of mean(L_ref) are left out of `pixel_rel_rms`.
pub const SMOOTH_FLOOR: f64 = 0.01;

/// The figures of one comparison.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct Comparison {
    /// Pixels compared (masked and finite in the render).
    pub pixels: usize,
    pub rel_rmse: f64,
    pub bias: f64,
    pub pixel_rel_rms: f64,
    /// Pixels that `pixel_rel_rms` is taken over.
    pub pixel_rel_rms_pixels: usize,
    /// L - L_ref at the pixel where |L - L_ref| is largest, that pixel (x, y) and L_ref there.
    pub max_error: f64,
    pub max_error_pixel: [usize; 2],
    pub max_error_reference: f64,
    /// Non-finite pixels of the render (over the whole image), left out of the figures.
    pub non_finite: usize,
    pub mean_render: f64,
    pub mean_reference: f64,
}

/// Compares `render` with `reference` (row-major, `width` wide) over `mask`.
pub fn compare(
    render: &[f32],
    reference: &[f32],
    mask: &[bool],
    width: usize,
    what: &str,
) -> Result<Comparison, CompareError> {
    assert_eq!(render.len(), reference.len());
    assert_eq!(render.len(), mask.len());
    let width = width.max(1);
    let bad: Vec<usize> = (0..reference.len())
        .filter(|&i| !reference[i].is_finite())
        .collect();
    if let Some(&first) = bad.first() {
        return Err(CompareError::NonFiniteReference {
            what: what.to_string(),
            count: bad.len(),
            x: first % width,
            y: first / width,
        });
    }
    let non_finite = render.iter().filter(|v| !v.is_finite()).count();
    let pixels: Vec<usize> = (0..render.len())
        .filter(|&i| mask[i] && render[i].is_finite())
        .collect();
    if pixels.is_empty() {
        return Err(CompareError::EmptyMask);
    }
    let n = pixels.len() as f64;
    let (mut sum_l, mut sum_r, mut sum_sq) = (0f64, 0f64, 0f64);
    let (mut max_abs, mut max_at) = (-1f64, pixels[0]);
    for &i in &pixels {
        let (l, r) = (render[i] as f64, reference[i] as f64);
        sum_l += l;
        sum_r += r;
        sum_sq += (l - r) * (l - r);
        if (l - r).abs() > max_abs {
            max_abs = (l - r).abs();
            max_at = i;
        }
    }
    let mean_ref = sum_r / n;
    if mean_ref.is_nan() || mean_ref <= 0.0 {
        return Err(CompareError::ZeroReference { mean: mean_ref });
    }
    let (mut rel2, mut rel_n) = (0f64, 0usize);
    for &i in &pixels {
        let (l, r) = (render[i] as f64, reference[i] as f64);
        if r >= SMOOTH_FLOOR * mean_ref {
            rel2 += ((l - r) / r).powi(2);
            rel_n += 1;
        }
    }
    Ok(Comparison {
        pixels: pixels.len(),
        rel_rmse: (sum_sq / n).sqrt() / mean_ref,
        bias: (sum_l - sum_r) / n / mean_ref,
        pixel_rel_rms: if rel_n > 0 {
            (rel2 / rel_n as f64).sqrt()
        } else {
            0.0
        },
        pixel_rel_rms_pixels: rel_n,
        max_error: render[max_at] as f64 - reference[max_at] as f64,
        max_error_pixel: [max_at % width, max_at / width],
        max_error_reference: reference[max_at] as f64,
        non_finite,
        mean_render: sum_l / n,
        mean_reference: mean_ref,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_known_offset_gives_the_known_bias_and_rel_rmse() {
        // Reference 1, 2, 3, 4 (mean 2.5); render = reference + 0.25: bias = rel_rmse = 0.1.
        let r = [1.0, 2.0, 3.0, 4.0];
        let l = r.map(|v| v + 0.25);
        let c = compare(&l, &r, &[true; 4], 2, "t").unwrap();
        assert_eq!(c.pixels, 4);
        assert!((c.bias - 0.1).abs() < 1e-12, "{c:?}");
        assert!((c.rel_rmse - 0.1).abs() < 1e-12, "{c:?}");
        // Per pixel 0.25/1, 0.25/2, 0.25/3, 0.25/4.
        let want = ((0.0625 + 0.015625 + 0.0625 / 9.0 + 0.00390625) / 4f64).sqrt();
        assert!((c.pixel_rel_rms - want).abs() < 1e-12);
        // A zero-mean error: no bias, rel_rmse = 0.5 / 2.5.
        let l = [1.5, 1.5, 3.5, 3.5];
        let c = compare(&l, &r, &[true; 4], 2, "t").unwrap();
        assert!(
            c.bias.abs() < 1e-12 && (c.rel_rmse - 0.2).abs() < 1e-12,
            "{c:?}"
        );
    }

    #[test]
    fn mask_non_finite_and_largest_error() {
        let r = [1.0, 1.0, 1.0, 100.0, 1.0, 1.0];
        let l = [1.0, f32::NAN, 3.0, 0.0, 1.5, f32::INFINITY];
        let mask = [true, true, true, false, true, true];
        let c = compare(&l, &r, &mask, 3, "t").unwrap();
        assert_eq!((c.pixels, c.non_finite), (3, 2));
        assert_eq!((c.max_error, c.max_error_pixel), (2.0, [2, 0]));
        assert!((c.bias - 2.5 / 3.0).abs() < 1e-12);
        assert!(compare(&l, &r, &[false; 6], 3, "t").is_err());
    }

    #[test]
    fn bad_references_are_errors() {
        let l = [1.0, 2.0];
        let e = compare(&l, &[1.0, f32::NAN], &[true; 2], 2, "ref.exr")
            .unwrap_err()
            .to_string();
        assert!(e.contains("ref.exr") && e.contains("(1, 0)"), "{e}");
        let e = compare(&l, &[0.0, 0.0], &[true; 2], 2, "r").unwrap_err();
        assert!(matches!(e, CompareError::ZeroReference { .. }));
    }

    #[test]
    fn dark_reference_pixels_are_left_out_of_the_per_pixel_error() {
        let r = [1.0, 1.0, 1e-4];
        let l = [1.1, 0.9, 1.0];
        let c = compare(&l, &r, &[true; 3], 3, "t").unwrap();
        assert_eq!(c.pixel_rel_rms_pixels, 2);
        assert!((c.pixel_rel_rms - 0.1).abs() < 1e-6);
    }
}

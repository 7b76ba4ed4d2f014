//! The signed error as a false-colour image, since people would rather look than read: render
//! brighter than the reference in red to yellow, darker in blue to cyan, black where they
//! agree, dark grey outside the mask. The colour saturates at `scale` (by default the 99th
//! percentile of |L - L_ref| over the mask, so a few outliers do not wash the image out).

use std::path::Path;

use crate::CompareError;

/// The default scale: the 99th percentile of |error| over the mask (1 when it is zero).
pub fn default_scale(error: &[f32], mask: &[bool]) -> f64 {
    let mut e: Vec<f32> = error
        .iter()
        .zip(mask)
        .filter(|(v, m)| **m && v.is_finite())
        .map(|(v, _)| v.abs())
        .collect();
    if e.is_empty() {
        return 1.0;
    }
    let k = ((e.len() - 1) as f64 * 0.99) as usize;
    let (_, p, _) = e.select_nth_unstable_by(k, f32::total_cmp);
    if *p > 0.0 { *p as f64 } else { 1.0 }
}

/// The sRGB colour of an error `e` at `scale`.
pub fn colour(e: f32, scale: f64, masked: bool) -> [u8; 3] {
    if !masked {
        return [40, 40, 40];
    }
    if !e.is_finite() {
        return [255, 0, 255];
    }
    let t = (e as f64 / scale).clamp(-1.0, 1.0);
    // Square root: small errors stay visible.
    let a = t.abs().sqrt();
    let ramp = |x: f64| (x.clamp(0.0, 1.0) * 255.0 + 0.5) as u8;
    if t >= 0.0 {
        [ramp(2.0 * a), ramp(2.0 * a - 1.0), 0]
    } else {
        [0, ramp(2.0 * a - 1.0), ramp(2.0 * a)]
    }
}

/// Writes the PNG of `error` = L - L_ref (row-major, `width` x `height`).
pub fn write_png(
    path: &Path,
    width: usize,
    height: usize,
    error: &[f32],
    mask: &[bool],
    scale: f64,
) -> Result<(), CompareError> {
    use image::ImageEncoder;
    let rgb: Vec<u8> = error
        .iter()
        .zip(mask)
        .flat_map(|(&e, &m)| colour(e, scale, m))
        .collect();
    let mut bytes = Vec::new();
    image::codecs::png::PngEncoder::new(&mut bytes)
        .write_image(
            &rgb,
            width as u32,
            height as u32,
            image::ExtendedColorType::Rgb8,
        )
        .map_err(|e| CompareError::Write {
            path: path.to_path_buf(),
            message: e.to_string(),
        })?;
    crate::atomic::write_atomically(path, &bytes)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn signs_and_saturation() {
        assert_eq!(colour(0.0, 1.0, true), [0, 0, 0]);
        assert_eq!(colour(5.0, 1.0, true), [255, 255, 0]);
        assert_eq!(colour(-5.0, 1.0, true), [0, 255, 255]);
        let [r, g, b] = colour(0.1, 1.0, true);
        assert!(r > 0 && g == 0 && b == 0);
        let [r, g, b] = colour(-0.1, 1.0, true);
        assert!(r == 0 && g == 0 && b > 0);
        assert_eq!(colour(1.0, 1.0, false), [40, 40, 40]);
        let e: Vec<f32> = (0..100).map(|i| i as f32).collect();
        assert_eq!(default_scale(&e, &[true; 100]), 98.0);
    }
}

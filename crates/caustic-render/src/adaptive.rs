//! Adaptive sampling: after a first pass of `--spp` samples, pixels whose beauty differs from a
//! neighbour's by more than a contrast threshold get extra samples. The paper notes its renders
//! took longer on glossy floors for that reason: caustic edges and glossy highlights are where
//! neighbouring pixels differ.

use glam::Vec3;

/// Rec. 709 luminance.
pub fn luminance(c: Vec3) -> f32 {
    0.2126 * c.x + 0.7152 * c.y + 0.0722 * c.z
}

/// Contrast of two luminances, `|a - b| / (a + b)` in [0, 1] (Mitchell's measure); two pixels
/// darker than `floor` together are never said to differ (noise in the black).
pub fn contrast(a: f32, b: f32, floor: f32) -> f32 {
    let s = a.max(0.0) + b.max(0.0);
    if s <= floor { 0.0 } else { (a - b).abs() / s }
}

/// The pixels to refine: those with a contrast above `threshold` to any of their 8 neighbours.
/// `floor` is an absolute luminance below which a pair counts as black.
pub fn pixels_to_refine(
    width: u32,
    height: u32,
    beauty: &[Vec3],
    threshold: f32,
    floor: f32,
) -> Vec<bool> {
    let (w, h) = (width as i64, height as i64);
    let lum: Vec<f32> = beauty.iter().map(|&c| luminance(c)).collect();
    let mut refine = vec![false; lum.len()];
    for y in 0..h {
        for x in 0..w {
            let a = lum[(y * w + x) as usize];
            'n: for dy in -1..=1 {
                for dx in -1..=1 {
                    let (nx, ny) = (x + dx, y + dy);
                    if (dx, dy) == (0, 0) || nx < 0 || ny < 0 || nx >= w || ny >= h {
                        continue;
                    }
                    if contrast(a, lum[(ny * w + nx) as usize], floor) > threshold {
                        refine[(y * w + x) as usize] = true;
                        break 'n;
                    }
                }
            }
        }
    }
    refine
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_edge_is_refined_on_both_sides_and_flat_areas_are_not() {
        // 6x4 image: left half 0.1, right half 1.0.
        let (w, h) = (6u32, 4u32);
        let img: Vec<Vec3> = (0..w * h)
            .map(|i| Vec3::splat(if i % w < 3 { 0.1 } else { 1.0 }))
            .collect();
        let r = pixels_to_refine(w, h, &img, 0.1, 1e-4);
        for y in 0..h {
            for x in 0..w {
                assert_eq!(r[(y * w + x) as usize], x == 2 || x == 3, "({x},{y})");
            }
        }
    }

    #[test]
    fn black_noise_is_not_refined() {
        let img = vec![Vec3::ZERO, Vec3::splat(1e-7), Vec3::ZERO, Vec3::splat(2e-7)];
        assert!(pixels_to_refine(2, 2, &img, 0.1, 1e-5).iter().all(|&b| !b));
    }
}

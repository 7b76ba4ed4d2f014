//! The film: per-pixel sums of the layers, and the finished layer images.
//!
//! Layer semantics (each one is summed along the whole specular eye path of a sample):
//! - `direct`: light from the point and spot lights at the receivers reached, with shadow rays
//!   (glass casts a dark shadow here: light through glass arrives only through the caustic map);
//! - `caustic`: the caustic radiance estimate at the receivers reached;
//! - `beauty` = `direct` + `caustic` (point lights are not visible and nothing else emits);
//! - `specular`: the part of `beauty` reached through at least one mirror or dielectric bounce
//!   (so it overlaps `direct` and `caustic`; `beauty - specular` is what receivers seen directly
//!   contribute).
//! - `receiver`: the fraction of the pixel's samples whose eye ray's first hit is a material that
//!   receives caustics (a mask: the pixels where comparing the caustic layer with a reference
//!   means something, without the scene).

use glam::Vec3;

/// One eye sample's radiance, split by layer.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Sample {
    pub direct: Vec3,
    pub caustic: Vec3,
    /// The part of `direct + caustic` that arrived through at least one specular bounce.
    pub specular: Vec3,
    /// Photons the caustic estimates used (the estimate's own noise is about one over its
    /// square root).
    pub photons: u32,
    /// Whether the eye ray's first hit receives caustics.
    pub receiver: bool,
}

impl Sample {
    pub fn beauty(&self) -> Vec3 {
        self.direct + self.caustic
    }
    pub fn is_finite(&self) -> bool {
        self.direct.is_finite() && self.caustic.is_finite() && self.specular.is_finite()
    }
}

/// Sum of the finite samples of one pixel: the eye samples, and the eye paths that estimate the
/// caustic once for the whole pixel over its footprint (with the footprint kernels).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PixelSum {
    pub direct: Vec3,
    pub caustic: Vec3,
    pub specular: Vec3,
    /// Samples whose first hit receives caustics.
    pub receivers: u32,
    pub samples: u32,
    /// The per-pixel caustic paths: their caustic, its part through a specular bounce, count.
    pub pixel_caustic: Vec3,
    pub pixel_specular: Vec3,
    pub pixel_paths: u32,
    /// Photons used by the caustic estimates, summed over the samples and paths.
    pub photons: u64,
}

impl PixelSum {
    /// Adds a sample; a non-finite one is dropped and `false` returned (the caller counts it:
    /// it is a bug, never an image value).
    pub fn add(&mut self, s: &Sample) -> bool {
        if !s.is_finite() {
            return false;
        }
        self.direct += s.direct;
        self.caustic += s.caustic;
        self.specular += s.specular;
        self.receivers += u32::from(s.receiver);
        self.samples += 1;
        self.photons += s.photons as u64;
        true
    }

    /// Adds the caustic of a per-pixel caustic path (its direct term was not gathered); a
    /// non-finite one is dropped and `false` returned.
    pub fn add_pixel_path(&mut self, s: &Sample) -> bool {
        if !s.is_finite() {
            return false;
        }
        self.pixel_caustic += s.caustic;
        self.pixel_specular += s.specular;
        self.pixel_paths += 1;
        self.photons += s.photons as u64;
        true
    }

    pub fn merge(&mut self, other: &PixelSum) {
        self.direct += other.direct;
        self.caustic += other.caustic;
        self.specular += other.specular;
        self.receivers += other.receivers;
        self.samples += other.samples;
        self.pixel_caustic += other.pixel_caustic;
        self.pixel_specular += other.pixel_specular;
        self.pixel_paths += other.pixel_paths;
        self.photons += other.photons;
    }

    /// Photons the pixel's caustic estimate used, per estimate.
    pub fn photons_per_estimate(&self) -> f32 {
        let estimates = if self.pixel_paths > 0 {
            self.pixel_paths
        } else {
            self.samples
        };
        if estimates == 0 {
            0.0
        } else {
            self.photons as f32 / estimates as f32
        }
    }

    /// The pixel's mean: of the eye samples, plus the mean of the per-pixel caustic paths.
    pub fn mean(&self) -> Sample {
        let mut m = Sample::default();
        if self.samples > 0 {
            let inv = 1.0 / self.samples as f32;
            m.direct = self.direct * inv;
            m.caustic = self.caustic * inv;
            m.specular = self.specular * inv;
        }
        if self.pixel_paths > 0 {
            let inv = 1.0 / self.pixel_paths as f32;
            m.caustic += self.pixel_caustic * inv;
            m.specular += self.pixel_specular * inv;
        }
        // Every sample's first hit receives caustics (the fraction is in `Layers`).
        m.receiver = self.samples > 0 && self.receivers == self.samples;
        m
    }
}

/// Finished layer images, row-major from the top-left pixel.
#[derive(Clone, Debug, PartialEq)]
pub struct Layers {
    pub width: u32,
    pub height: u32,
    pub beauty: Vec<Vec3>,
    pub direct: Vec<Vec3>,
    pub caustic: Vec<Vec3>,
    pub specular: Vec<Vec3>,
    /// Fraction of each pixel's samples whose first hit receives caustics.
    pub receiver: Vec<f32>,
}

impl Layers {
    pub fn from_sums(width: u32, height: u32, sums: &[PixelSum]) -> Layers {
        assert_eq!(sums.len(), width as usize * height as usize);
        let means: Vec<Sample> = sums.iter().map(PixelSum::mean).collect();
        Layers {
            width,
            height,
            // Beauty is formed from the averaged layers, so it is their sum exactly.
            beauty: means.iter().map(|m| m.direct + m.caustic).collect(),
            direct: means.iter().map(|m| m.direct).collect(),
            caustic: means.iter().map(|m| m.caustic).collect(),
            specular: means.iter().map(|m| m.specular).collect(),
            receiver: sums
                .iter()
                .map(|s| {
                    if s.samples == 0 {
                        0.0
                    } else {
                        s.receivers as f32 / s.samples as f32
                    }
                })
                .collect(),
        }
    }

    pub fn index(&self, x: u32, y: u32) -> usize {
        y as usize * self.width as usize + x as usize
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn non_finite_samples_are_dropped() {
        let mut p = PixelSum::default();
        assert!(p.add(&Sample {
            direct: Vec3::ONE,
            caustic: Vec3::splat(2.0),
            specular: Vec3::ZERO,
            photons: 3,
            receiver: true,
        }));
        assert!(!p.add(&Sample {
            direct: Vec3::new(f32::NAN, 0.0, 0.0),
            ..Default::default()
        }));
        assert!(!p.add(&Sample {
            caustic: Vec3::new(0.0, f32::INFINITY, 0.0),
            ..Default::default()
        }));
        assert_eq!(p.samples, 1);
        let l = Layers::from_sums(1, 1, &[p, PixelSum::default()][..1]);
        assert_eq!(l.beauty[0], Vec3::splat(3.0));
        assert_eq!(l.receiver[0], 1.0, "the dropped samples do not count");
    }

    #[test]
    fn beauty_is_direct_plus_caustic() {
        let mut p = PixelSum::default();
        for i in 0..7 {
            p.add(&Sample {
                direct: Vec3::splat(0.1 * i as f32),
                caustic: Vec3::new(0.3, 1e-3 * i as f32, 7.0),
                specular: Vec3::splat(0.05),
                photons: i,
                receiver: i % 2 == 0,
            });
        }
        let l = Layers::from_sums(1, 1, &[p]);
        assert_eq!(l.beauty[0], l.direct[0] + l.caustic[0]);
        assert_eq!(p.photons_per_estimate(), 3.0);
        // A per-pixel caustic path's caustic is its own mean, added to the samples'.
        let mut q = PixelSum::default();
        q.add(&Sample {
            direct: Vec3::ONE,
            ..Default::default()
        });
        q.add(&Sample {
            direct: Vec3::splat(3.0),
            ..Default::default()
        });
        q.add_pixel_path(&Sample {
            caustic: Vec3::splat(5.0),
            specular: Vec3::splat(1.0),
            photons: 40,
            ..Default::default()
        });
        let m = q.mean();
        assert_eq!(
            (m.direct, m.caustic, m.specular),
            (Vec3::splat(2.0), Vec3::splat(5.0), Vec3::ONE)
        );
        assert_eq!(q.photons_per_estimate(), 40.0);
        assert_eq!(l.receiver[0], 4.0 / 7.0);
        let empty = Layers::from_sums(1, 1, &[PixelSum::default()]);
        assert_eq!(empty.beauty[0], Vec3::ZERO);
    }
}

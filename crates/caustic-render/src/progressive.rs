//! Progressive maps (docs/algorithm.md): independent photon maps (other seeds, or
//! the shards of one trace each balanced on its own) rendered in turn, one in memory at a time,
//! their caustic estimates accumulated with weights proportional to their emitted photons, so
//! the image after k maps is the estimate from all their photons and a render can be stopped
//! at any map with the best image so far.
//!
//! With the footprint kernel the accumulation is exactly the estimate over all the maps'
//! photons (the per-map estimates are sums of photon powers over the same footprints). Disc
//! kernels shrink from map to map as in probabilistic progressive photon mapping (Knaus and
//! Zwicker 2011): the disc of map i holds N_i = N (n_i / n_1) (E_i / n_1)^(alpha - 1) photons,
//! n_i its emitted count and E_i the count emitted by maps 1..=i, so its area shrinks like
//! E_i^(alpha - 1) and the bias vanishes as maps accumulate. The auto kernel's disc is only
//! its fallback where the footprint holds too few photons, so it follows the single map of all
//! the photons so far instead: map i asks for N_min n_i / E_i photons (at least 2), the disc
//! that holds N_min of all of them, and the footprint wherever it holds as many; with
//! Knaus and Zwicker's slower shrinking, per-map discs of sparse maps kept a blur that all the
//! later maps could not take out (ring, 128 maps of 2.5e5 photons: 0.33 against the merged
//! map's 0.053).

use glam::Vec3;

use crate::film::Layers;

/// Knaus and Zwicker's alpha: the disc's area shrinks like (maps so far)^(alpha - 1).
pub const ALPHA: f64 = 2.0 / 3.0;

/// Photons the disc of a map of `emitted` photons holds, for `base` on the first map of
/// `first` photons, when `so_far` photons (this map's included) have been emitted.
pub fn disc_photons(base: usize, first: u64, emitted: u64, so_far: u64) -> usize {
    if first == 0 || emitted == 0 {
        return base.max(1);
    }
    let share = emitted as f64 / first as f64;
    let shrink = (so_far as f64 / first as f64).powf(ALPHA - 1.0);
    ((base as f64 * share * shrink).round() as usize).max(1)
}

/// Photons the auto kernel's disc holds in a map of `emitted` photons, for `base` (N_min) in
/// a single map, when `so_far` photons (this map's included) have been emitted: the share of
/// N_min this map's photons hold of all of them, at least 2 (the disc leaves its farthest
/// photon out, so 1 would always estimate 0).
pub fn auto_disc_photons(base: usize, emitted: u64, so_far: u64) -> usize {
    if emitted == 0 || so_far == 0 {
        return base.max(2);
    }
    let share = emitted as f64 / so_far.max(emitted) as f64;
    ((base as f64 * share).round() as usize).max(2)
}

/// The caustic of one view, accumulated over maps.
#[derive(Clone, Debug)]
pub struct Accumulation {
    /// Photons emitted by the maps accumulated.
    pub emitted: u64,
    pub maps: u32,
    /// Sums over maps of emitted x caustic (and of its part through a specular bounce).
    caustic: Vec<Vec3>,
    specular: Vec<Vec3>,
    /// Photons the estimates used, summed over maps.
    photons: Vec<f32>,
}

impl Accumulation {
    pub fn new(pixels: usize) -> Accumulation {
        Accumulation {
            emitted: 0,
            maps: 0,
            caustic: vec![Vec3::ZERO; pixels],
            specular: vec![Vec3::ZERO; pixels],
            photons: vec![0.0; pixels],
        }
    }

    /// Adds the caustic-only render `pass` of a map of `emitted` photons, whose estimates
    /// used `photons` photons per pixel.
    pub fn add(&mut self, pass: &Layers, photons: &[f32], emitted: u64) {
        assert_eq!(pass.caustic.len(), self.caustic.len());
        let w = emitted as f32;
        for (acc, c) in self.caustic.iter_mut().zip(&pass.caustic) {
            *acc += *c * w;
        }
        for (acc, c) in self.specular.iter_mut().zip(&pass.specular) {
            *acc += *c * w;
        }
        for (acc, n) in self.photons.iter_mut().zip(photons) {
            *acc += n;
        }
        self.emitted += emitted;
        self.maps += 1;
    }

    /// The image so far: `direct` (a direct-only render) with the accumulated caustic.
    pub fn image(&self, direct: &Layers) -> Layers {
        let inv = if self.emitted > 0 {
            1.0 / self.emitted as f32
        } else {
            0.0
        };
        let caustic: Vec<Vec3> = self.caustic.iter().map(|&c| c * inv).collect();
        Layers {
            width: direct.width,
            height: direct.height,
            beauty: direct
                .direct
                .iter()
                .zip(&caustic)
                .map(|(&d, &c)| d + c)
                .collect(),
            direct: direct.direct.clone(),
            specular: direct
                .specular
                .iter()
                .zip(&self.specular)
                .map(|(&d, &c)| d + c * inv)
                .collect(),
            caustic,
            receiver: direct.receiver.clone(),
        }
    }

    /// The relative error the caustic still has, predicted from the photon counts: each
    /// pixel's estimate has a relative standard error of about 1 / sqrt(photons it used), so
    /// sqrt(mean(L^2 / photons)) / mean(L) over `pixels` (the receiver pixels; the study's
    /// rel_rmse, its noise part). None with no caustic.
    pub fn predicted_error(&self, pixels: impl Iterator<Item = usize>) -> Option<f64> {
        let inv = if self.emitted > 0 {
            1.0 / self.emitted as f64
        } else {
            return None;
        };
        let (mut n, mut sum, mut var) = (0usize, 0f64, 0f64);
        for i in pixels {
            let l = (self.caustic[i].element_sum() / 3.0) as f64 * inv;
            n += 1;
            sum += l;
            if l > 0.0 {
                var += l * l / (self.photons[i] as f64).max(1.0);
            }
        }
        (n > 0 && sum > 0.0).then(|| (var / n as f64).sqrt() / (sum / n as f64))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn layers(c: f32, spec: f32) -> Layers {
        let n = 4;
        Layers {
            width: 2,
            height: 2,
            beauty: vec![Vec3::splat(c); n],
            direct: vec![Vec3::ZERO; n],
            caustic: vec![Vec3::splat(c); n],
            specular: vec![Vec3::splat(spec); n],
            receiver: vec![1.0; n],
        }
    }

    #[test]
    fn maps_weigh_by_their_emitted_photons() {
        let mut acc = Accumulation::new(4);
        acc.add(&layers(1.0, 0.5), &[10.0; 4], 1000);
        acc.add(&layers(4.0, 1.0), &[30.0; 4], 3000);
        let mut direct = layers(0.0, 0.25);
        direct.direct = vec![Vec3::splat(2.0); 4];
        let img = acc.image(&direct);
        // (1 x 1000 + 4 x 3000) / 4000.
        assert!((img.caustic[0].x - 3.25).abs() < 1e-6);
        assert_eq!(img.beauty[0], img.direct[0] + img.caustic[0]);
        assert!((img.specular[0].x - (0.25 + (0.5 + 3.0) / 4.0)).abs() < 1e-6);
        assert_eq!((acc.maps, acc.emitted), (2, 4000));
        // Every pixel used 40 photons: the predicted error is 1/sqrt(40).
        let e = acc.predicted_error(0..4).unwrap();
        assert!((e - 1.0 / 40f64.sqrt()).abs() < 1e-9, "{e}");
        assert!(Accumulation::new(4).predicted_error(0..4).is_none());
    }

    #[test]
    fn the_disc_shrinks_like_knaus_and_zwicker_say() {
        assert_eq!(disc_photons(32, 1000, 1000, 1000), 32);
        // Eight equal maps: N_8 = 32 / 8^(1/3) = 16.
        assert_eq!(disc_photons(32, 1000, 1000, 8000), 16);
        // A map twice the first's size holds twice the photons at the same density.
        assert_eq!(
            disc_photons(32, 1000, 2000, 3000),
            (64.0 / 3f64.cbrt()).round() as usize
        );
        assert_eq!(disc_photons(1, 10, 10, 1_000_000), 1);
        assert_eq!(disc_photons(32, 0, 0, 0), 32);
    }

    #[test]
    fn the_auto_disc_holds_n_min_of_all_photons_so_far() {
        assert_eq!(auto_disc_photons(32, 1000, 1000), 32);
        // The fourth of four equal maps: a quarter of N_min.
        assert_eq!(auto_disc_photons(32, 1000, 4000), 8);
        // A map of half the photons so far: half of N_min.
        assert_eq!(auto_disc_photons(32, 2000, 4000), 16);
        // Never fewer than 2; nothing emitted: N_min itself.
        assert_eq!(auto_disc_photons(32, 1000, 128_000), 2);
        assert_eq!(auto_disc_photons(32, 0, 0), 32);
        assert_eq!(auto_disc_photons(1, 0, 0), 2);
    }
}

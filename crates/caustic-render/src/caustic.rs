//! The caustic radiance at a receiver point: which kernel the estimate averages over (the
//! paper's disc of N photons, the pixel's footprint, or the larger of the footprint and a
//! small disc) and the map searches that gather its photons.
//!
//! The footprint estimate (docs/algorithm.md, "The pixel-footprint estimate"):
//!
//! ```text
//! L_pixel(x, w_r) ~= 1/A * sum_{p in footprint} f_r(x, w_r, w_p) dPhi_p
//! ```
//!
//! over the photons whose projection on the tangent plane falls inside the pixel's footprint
//! parallelogram of area A (and within its circumscribed ball, so photons on other surfaces
//! are left out): the pixel's box-filtered radiance, what a light tracer splatting into the
//! pixel computes, with an error that falls as 1/sqrt(photons) instead of stalling at a
//! disc's blur of the caustic's folds.

use glam::Vec3;
use photon_map::{NearestPhotons, PhotonMap, RangeSearch};
use scene::Footprint;

use crate::estimate::{Estimate, EstimateSettings, Filter, Kernel, over_area, radiance_estimate};
use crate::stats::Counters;

/// The caustic map as the integrator uses it: the map, where its photons can be found, and the
/// estimate's parameters.
pub struct CausticMap<'a> {
    pub map: &'a PhotonMap,
    /// The map's bounding box grown by the maximum radius: no search outside it.
    pub lo: Vec3,
    pub hi: Vec3,
    pub estimate: EstimateSettings,
    pub power_scale: f32,
    /// The radius of the disc that would hold N_min photons were the map's photons spread
    /// evenly over its bounding box's largest face: `--estimate auto`'s disc may always grow
    /// this far (see [`CausticMap::radiance`]).
    pub spread_radius: f32,
}

/// The radius of the disc holding `photons` of `stored` spread evenly over the largest face of
/// the box `lo..hi` (0 for a box with no area): it shrinks as 1/sqrt(stored), as the mean
/// spacing of the map's photons does.
pub fn spread_radius(lo: Vec3, hi: Vec3, stored: usize, photons: usize) -> f32 {
    let e = (hi - lo).max(Vec3::ZERO);
    let face = (e.x as f64 * e.y as f64)
        .max(e.y as f64 * e.z as f64)
        .max(e.z as f64 * e.x as f64);
    if stored == 0 || !face.is_finite() {
        return 0.0;
    }
    (photons as f64 * face / (std::f64::consts::PI * stored as f64)).sqrt() as f32
}

/// The search buffers of one thread.
pub struct CausticScratch {
    pub nearest: NearestPhotons,
    pub range: RangeSearch,
}

impl CausticScratch {
    pub fn new(settings: &EstimateSettings) -> CausticScratch {
        CausticScratch {
            nearest: NearestPhotons::new(settings.disc_photons()),
            range: RangeSearch::new(),
        }
    }
}

/// The receiver's BRDF for the viewer's direction, as a function of a photon's incoming
/// direction; `constant` when it does not depend on it (Lambert), so it is evaluated once.
pub struct Brdf<'f> {
    pub constant: Option<Vec3>,
    pub f: &'f dyn Fn(Vec3) -> Vec3,
}

impl Brdf<'_> {
    #[inline]
    fn eval(&self, wp: Vec3) -> Vec3 {
        match self.constant {
            Some(c) => c,
            None => (self.f)(wp),
        }
    }
}

impl<'a> CausticMap<'a> {
    /// None for an empty map: then there is no caustic pass at all. A search for more photons
    /// than the map holds (`nearest` or `min_photons` above its size) is cut to one more than
    /// it holds: it still never fills, so every estimate is the same, and its buffers no
    /// larger than the map.
    pub fn new(map: &'a PhotonMap, mut estimate: EstimateSettings) -> Option<CausticMap<'a>> {
        let (lo, hi) = map.bounds()?;
        if map.is_empty() {
            return None;
        }
        let cap = map.len().saturating_add(1);
        estimate.nearest = estimate.nearest.min(cap);
        estimate.min_photons = estimate.min_photons.min(cap);
        let grow = Vec3::splat(estimate.max_radius);
        let spread_radius = spread_radius(lo, hi, map.len(), estimate.min_photons);
        Some(CausticMap {
            map,
            lo: lo - grow,
            hi: hi + grow,
            estimate,
            power_scale: map.power_scale(),
            spread_radius,
        })
    }

    pub fn may_have_photons_near(&self, x: Vec3) -> bool {
        x.cmpge(self.lo).all() && x.cmple(self.hi).all()
    }

    /// Whether the estimate is made once per pixel over its footprint (not per eye sample).
    pub fn per_pixel(&self) -> bool {
        self.estimate.kernel != Kernel::Knn
    }

    /// The caustic radiance leaving the receiver point `x` (unit normal `n` facing the
    /// viewer) towards the viewer, with the pixel's `footprint` there when known, and the
    /// number of photons the estimate used.
    pub fn radiance(
        &self,
        x: Vec3,
        n: Vec3,
        footprint: Option<&Footprint>,
        brdf: &Brdf,
        st: &mut CausticScratch,
        counters: &mut Counters,
    ) -> (Vec3, usize) {
        if !self.may_have_photons_near(x) {
            counters.lookups_skipped += 1;
            return (Vec3::ZERO, 0);
        }
        let s = &self.estimate;
        let usable = footprint.filter(|f| f.circumradius <= s.max_radius);
        let e = match (s.kernel, usable) {
            (Kernel::Knn, _) | (Kernel::Footprint, None) => {
                self.disc(x, n, s.nearest, s.max_radius, s.filter, brdf, st)
            }
            (Kernel::Auto, None) => {
                counters.disc_estimates += 1;
                self.unbiased_disc(x, n, s.max_radius, brdf, st)
            }
            (Kernel::Footprint, Some(fp)) => {
                counters.footprint_estimates += 1;
                self.footprint(fp, n, brdf, st)
            }
            (Kernel::Auto, Some(fp)) => {
                let inside = self.footprint(fp, n, brdf, st);
                if inside.found >= s.min_photons {
                    counters.footprint_estimates += 1;
                    inside
                } else {
                    // Too few photons for the footprint alone: the disc holding N_min, if it
                    // is the larger kernel, no wider than max_blur footprints or the disc of
                    // N_min at the map's mean density, whichever is larger. The first bound
                    // keeps a dense map's discs from reaching across walls into light (the
                    // ring's floor outside its wall); the second lets a sparse map's discs be
                    // as large as they must to hold N_min photons (capped at a few footprints,
                    // a smooth caustic of 1e4 photons had 30 times the paper's error).
                    let cap = (s.max_blur * (fp.area / std::f32::consts::PI).sqrt())
                        .max(self.spread_radius)
                        .min(s.max_radius);
                    let disc = self.unbiased_disc(x, n, cap, brdf, st);
                    if disc.radius * disc.radius * std::f32::consts::PI > fp.area {
                        counters.disc_estimates += 1;
                        disc
                    } else {
                        counters.footprint_estimates += 1;
                        inside
                    }
                }
            }
        };
        counters.photon_lookups += 1;
        counters.photons_found += e.found as u64;
        counters.radius_sum += e.radius as f64;
        (e.radiance, e.found)
    }

    /// The footprint estimate: `found` counts the photons inside that face the surface;
    /// `radius` is that of the disc of the footprint's area.
    fn footprint(&self, fp: &Footprint, n: Vec3, brdf: &Brdf, st: &mut CausticScratch) -> Estimate {
        let mut sum = Vec3::ZERO;
        let mut found = 0;
        let r2 = fp.circumradius * fp.circumradius;
        // Grown by a relative ulp so that the ball's rounding never drops a corner photon.
        let r2 = r2 * (1.0 + 4.0 * f32::EPSILON);
        self.map
            .for_each_within(fp.centre, r2, &mut st.range, |p, _| {
                let q = p.position();
                if fp.contains(q) {
                    let wp = p.incoming();
                    if wp.dot(n) > 0.0 {
                        sum += brdf.eval(wp) * p.power();
                        found += 1;
                    }
                }
            });
        Estimate {
            radiance: over_area(sum, self.power_scale, fp.area),
            radius: (fp.area / std::f32::consts::PI).sqrt(),
            found,
        }
    }

    /// The disc of the `min_photons` nearest photons within `max_radius`, with the farthest one
    /// (the one on the disc's edge) left out of the sum: for photons spread evenly,
    /// E[(N - 1) / (pi r_N^2)] is the density itself, where the paper's N / (pi r_N^2) is
    /// N / (N - 1) too high (3% at N = 32). With fewer than N found, the fixed-radius estimate.
    fn unbiased_disc(
        &self,
        x: Vec3,
        n: Vec3,
        max_radius: f32,
        brdf: &Brdf,
        st: &mut CausticScratch,
    ) -> Estimate {
        let r2 = max_radius * max_radius;
        self.map.locate(x, r2, &mut st.nearest);
        let full = st.nearest.is_full();
        let far2 = st.nearest.max_dist2();
        if full && far2 <= 0.0 {
            return self.gather_disc(x, n, max_radius, brdf, st);
        }
        let (d2, skip) = if full {
            // The farthest photon: the first one at the largest distance.
            let far = st.nearest.distances2().iter().position(|&d| d == far2);
            (far2, far)
        } else {
            (r2, None)
        };
        let mut sum = Vec3::ZERO;
        for (i, (p, _)) in st.nearest.iter().enumerate() {
            let wp = p.incoming();
            if Some(i) != skip && wp.dot(n) > 0.0 {
                sum += brdf.eval(wp) * p.power();
            }
        }
        let area = std::f32::consts::PI * d2;
        Estimate {
            radiance: over_area(sum, self.power_scale, area),
            radius: d2.sqrt(),
            found: st.nearest.len(),
        }
    }

    /// Every photon within `radius`, over the disc's area (for photons piled on one point).
    fn gather_disc(
        &self,
        x: Vec3,
        n: Vec3,
        radius: f32,
        brdf: &Brdf,
        st: &mut CausticScratch,
    ) -> Estimate {
        let r2 = radius * radius;
        let mut sum = Vec3::ZERO;
        let mut found = 0;
        self.map.for_each_within(x, r2, &mut st.range, |p, _| {
            let wp = p.incoming();
            found += 1;
            if wp.dot(n) > 0.0 {
                sum += brdf.eval(wp) * p.power();
            }
        });
        Estimate {
            radiance: over_area(sum, self.power_scale, std::f32::consts::PI * r2),
            radius,
            found,
        }
    }

    /// The disc estimate of the `n_disc` nearest photons within `max_radius` (the paper's).
    #[allow(clippy::too_many_arguments)]
    fn disc(
        &self,
        x: Vec3,
        n: Vec3,
        n_disc: usize,
        max_radius: f32,
        filter: Filter,
        brdf: &Brdf,
        st: &mut CausticScratch,
    ) -> Estimate {
        // The scratch buffer was made for this many (CausticScratch::new).
        debug_assert_eq!(n_disc.max(1), st.nearest.capacity());
        let settings = EstimateSettings {
            nearest: st.nearest.capacity(),
            max_radius,
            filter,
            ..self.estimate
        };
        let r2 = max_radius * max_radius;
        self.map.locate(x, r2, &mut st.nearest);
        if st.nearest.is_full() && st.nearest.max_dist2() <= 0.0 {
            // N photons piled on the point itself: the density is not N / (pi 0^2) but what
            // the whole disc of radius R holds, so gather all of it (not just the N).
            return self.gather_disc(x, n, max_radius, brdf, st);
        }
        radiance_estimate(
            n,
            st.nearest.found(),
            st.nearest.distances2(),
            &settings,
            self.power_scale,
            |wp| brdf.eval(wp),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spread_radius_holds_the_photons_at_the_mean_density() {
        // 1e4 photons over a 2 m x 1 m floor (a thin box): 32 of them fill pi r^2 = 32 * 2e-4.
        let (lo, hi) = (Vec3::new(0.0, 0.0, 0.0), Vec3::new(2.0, 1e-3, 1.0));
        let r = spread_radius(lo, hi, 10_000, 32);
        assert!((std::f32::consts::PI * r * r - 32.0 * 2.0 / 10_000.0).abs() < 1e-7);
        // It scales with the scene and falls as 1/sqrt(photons stored).
        let r2 = spread_radius(lo * 1e3, hi * 1e3, 10_000, 32);
        assert!((r2 / r - 1e3).abs() < 1e-2);
        let r4 = spread_radius(lo, hi, 40_000, 32);
        assert!((r / r4 - 2.0).abs() < 1e-5);
        // No area, no photons: no spread.
        assert_eq!(spread_radius(Vec3::ZERO, Vec3::ZERO, 100, 32), 0.0);
        assert_eq!(spread_radius(lo, hi, 0, 32), 0.0);
    }
}

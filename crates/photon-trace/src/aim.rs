//! The emission region of one light (the paper: "a large number of photons towards all the
//! specular objects"). Each specular object, seen from the light, is a cone of directions
//! ([`crate::cone`]); photons are emitted only inside the union of these cones. A cone is chosen
//! with probability proportional to its solid angle and a direction drawn uniformly inside it,
//! so the density at a direction `w` is `n(w) / sum(Omega)` where `n(w)` counts the cones
//! holding `w`: the photon's weight `sum(Omega) / n(w)` is the inverse of that density, which
//! keeps overlapping cones from counting twice and makes the estimate unbiased over the union.
//! `n(w)` is counted over the cones that [`ConeGrid`] lists for `w`, so it costs the same with
//! ten thousand objects as with one.
//!
//! A projection map ([`crate::projection`]) is mixed in, when it helps, to put most photons
//! through the directions that actually see a specular surface.
//!
//! Directions come from random numbers ([`Aim::sample`]) or from a point of the unit square
//! ([`Aim::sample_at`], for low-discrepancy emission); both have the same density.

use glam::{DVec3, Vec3};
use rayon::prelude::*;

use crate::cone::{Bounds, Cone};
use crate::cone_grid::{ConeGrid, MIN_CONES};
use crate::projection::ProjectionMap;
use crate::rng::PhotonRng;

/// The largest f64 below 1.
const ONE_BELOW: f64 = 1.0 - f64::EPSILON / 2.0;

/// The emission region of one light: a union of cones (one cone, the sphere, for uniform
/// emission).
#[derive(Clone, Debug)]
pub struct Aim {
    cones: Vec<Cone>,
    /// Cumulative solid angles, for choosing a cone in proportion to its solid angle.
    cumulative: Vec<f64>,
    /// The cones indexed by direction, when there are enough of them to pay.
    grid: Option<ConeGrid>,
    /// A projection map mixed in with weight [`MAP_FRACTION`].
    map: Option<ProjectionMap>,
    /// With a map: the weight of a direction drawn from it, by the number of cones holding
    /// it (up to [`MAP_WEIGHTS`]), computed once as [`Aim::map_weight`] computes the others.
    map_weights: Vec<f64>,
}

/// The cone counts whose map weights [`Aim::with_map`] tabulates.
const MAP_WEIGHTS: usize = 64;

/// Fraction of the photons drawn from the projection map when there is one; the rest come from
/// the cones, which keeps the density positive wherever the map might have missed an object.
pub const MAP_FRACTION: f32 = 0.9;

impl Aim {
    /// Emission over the whole sphere of directions (the unaimed reference).
    pub fn uniform() -> Aim {
        Aim::from_cones(vec![Cone::sphere()])
    }

    /// Emission towards the objects seen from `light`.
    pub fn towards(light: Vec3, objects: &[Bounds]) -> Aim {
        let cones = objects
            .par_iter()
            .with_min_len(64)
            .map(|o| {
                let sphere = Cone::bounding(light, o.center, o.radius);
                match Cone::around_box(light, o.min, o.max) {
                    Some(b) if b.solid_angle() < sphere.solid_angle() => b,
                    _ => sphere,
                }
            })
            .collect::<Vec<_>>();
        // One cone over the whole sphere makes the others redundant.
        if cones.iter().any(|c| c.cos_max() <= -1.0) {
            return Aim::uniform();
        }
        Aim::from_cones(cones)
    }

    /// Emission inside one cone.
    pub fn cone(cone: Cone) -> Aim {
        Aim::from_cones(vec![cone])
    }

    fn from_cones(cones: Vec<Cone>) -> Aim {
        let mut acc = 0.0;
        let cumulative = cones
            .iter()
            .map(|c| {
                acc += c.solid_angle();
                acc
            })
            .collect();
        let grid = (cones.len() > MIN_CONES).then(|| ConeGrid::new(&cones));
        Aim {
            cones,
            cumulative,
            grid,
            map: None,
            map_weights: Vec::new(),
        }
    }

    pub fn is_empty(&self) -> bool {
        self.cones.is_empty()
    }

    pub fn cones(&self) -> &[Cone] {
        &self.cones
    }

    /// Mixes in a projection map (when it covers clearly less than the cones: otherwise it
    /// would not help). Returns whether it was kept.
    pub fn with_map(&mut self, map: Option<ProjectionMap>) -> bool {
        self.map = map.filter(|m| m.solid_angle() < 0.7 * self.total_solid_angle());
        self.map_weights = match &self.map {
            Some(m) => (0..=self.cones.len().min(MAP_WEIGHTS))
                .map(|n| Self::map_weight(m, n, self.total_solid_angle()))
                .collect(),
            None => Vec::new(),
        };
        self.map.is_some()
    }

    pub fn map(&self) -> Option<&ProjectionMap> {
        self.map.as_ref()
    }

    /// Whether a cone holds the direction.
    pub fn contains(&self, w: Vec3) -> bool {
        let wd = w.as_dvec3();
        match &self.grid {
            Some(g) => g.candidates(wd).any(|i| self.cones[i].contains(wd)),
            None => self.cones.iter().any(|c| c.contains(wd)),
        }
    }

    /// How many cones hold the direction, not counting cone `skip` (pass `usize::MAX` to
    /// count them all).
    #[inline]
    fn holding(&self, wd: DVec3, skip: usize) -> usize {
        if let [cone] = self.cones.as_slice() {
            return (skip != 0 && cone.contains(wd)) as usize;
        }
        match &self.grid {
            Some(g) => g
                .candidates(wd)
                .filter(|&j| j != skip && self.cones[j].contains(wd))
                .count(),
            None => self
                .cones
                .iter()
                .enumerate()
                .filter(|&(j, c)| j != skip && c.contains(wd))
                .count(),
        }
    }

    /// Sum of the cones' solid angles (an upper bound of the union's).
    pub fn total_solid_angle(&self) -> f64 {
        self.cumulative.last().copied().unwrap_or(0.0)
    }

    /// A direction and its weight, the inverse of its density (steradians): `sum(Omega) / n(w)`
    /// over the union of the cones, or with a projection map the inverse of the mixture's
    /// density. None when there are no cones.
    pub fn sample(&self, rng: &mut PhotonRng) -> Option<(Vec3, f64)> {
        let total = self.total_solid_angle();
        if total <= 0.0 {
            return None;
        }
        let Some(map) = &self.map else {
            return Some(self.sample_cones(rng, total));
        };
        let f = MAP_FRACTION as f64;
        let cone_density = |w: Vec3| self.holding(w.as_dvec3(), usize::MAX) as f64 / total;
        let (w, density) = if rng.next_f32() < MAP_FRACTION {
            let (w, cell) = map.sample(rng.next_f64(), rng.next_f32(), rng.next_f32());
            (w, f * map.density(cell) + (1.0 - f) * cone_density(w))
        } else {
            let (w, inv) = self.sample_cones(rng, total);
            (w, f * map.density(map.cell_of(w)) + (1.0 - f) / inv)
        };
        Some((w, 1.0 / density))
    }

    fn sample_cones(&self, rng: &mut PhotonRng, total: f64) -> (Vec3, f64) {
        let i = if self.cones.len() == 1 {
            0
        } else {
            self.cone_at(rng.next_f64() * total)
        };
        let w = self.cones[i].sample(rng.next_f64(), rng.next_f32());
        (w, self.weight_in_cone(w, i, total))
    }

    /// The cone whose share of `[0, total)` holds `pick`.
    fn cone_at(&self, pick: f64) -> usize {
        self.cumulative
            .partition_point(|&c| c <= pick)
            .min(self.cones.len() - 1)
    }

    /// The union's weight `sum(Omega) / n(w)` at a direction drawn in cone `i`.
    fn weight_in_cone(&self, w: Vec3, i: usize, total: f64) -> f64 {
        // The chosen cone holds w by construction (rounding aside): count it without a test.
        total / (1 + self.holding(w.as_dvec3(), i)) as f64
    }

    /// [`Aim::sample`] from a point `(u, v)` of the unit square instead of random numbers,
    /// through a map that is measure-preserving (so a uniform point gives exactly the density
    /// of [`Aim::sample`], and the same weight) and as continuous as it can be, so that a
    /// well-stratified set of points gives well-stratified directions: `u` is split between the
    /// projection map and the cones in the mixture's proportions, then between the cones in
    /// proportion to their solid angles, and the rest of it and `v` place the direction inside
    /// the map's cells ([`ProjectionMap::sample_at`]) or the cone ([`Cone::sample_square`]).
    pub fn sample_at(&self, u: f64, v: f64) -> Option<(Vec3, f64)> {
        let total = self.total_solid_angle();
        if total <= 0.0 {
            return None;
        }
        let Some(map) = &self.map else {
            return Some(self.cones_at(u, v, total));
        };
        let f = MAP_FRACTION as f64;
        if u < f {
            // The map's cell is marked: its density is the map's constant.
            let (w, _) = map.sample_at(u / f, v);
            let n = self.holding(w.as_dvec3(), usize::MAX);
            let weight = match self.map_weights.get(n) {
                Some(&weight) => weight,
                None => Self::map_weight(map, n, total),
            };
            return Some((w, weight));
        }
        let (w, inv) = self.cones_at(((u - f) / (1.0 - f)).min(ONE_BELOW), v, total);
        let density = f * map.density(map.cell_of(w)) + (1.0 - f) / inv;
        Some((w, 1.0 / density))
    }

    /// The weight (inverse density) of a direction in a marked cell of `map` that `n` cones
    /// hold, `total` their solid angle.
    fn map_weight(map: &ProjectionMap, n: usize, total: f64) -> f64 {
        let f = MAP_FRACTION as f64;
        1.0 / (f * map.marked_density() + (1.0 - f) * (n as f64 / total))
    }

    /// Asks for the memory [`Aim::sample_at`] reads at random for the point `bits` of the
    /// square in 64-bit fixed point (the projection map's cells, in two steps: see
    /// [`ProjectionMap::prefetch`]).
    #[inline]
    pub fn prefetch(&self, bits: [u64; 2], cell: bool) {
        // MAP_FRACTION of 2^64, and 2^32 / MAP_FRACTION.
        const F: u64 = (MAP_FRACTION as f64 * 18_446_744_073_709_551_616.0) as u64;
        const INV_F: u64 = (4_294_967_296.0 / MAP_FRACTION as f64) as u64;
        if let Some(map) = &self.map
            && bits[0] < F
        {
            // u / MAP_FRACTION as a fraction of 2^32 (below it, as u < F).
            let u = ((bits[0] >> 32) * INV_F) >> 32;
            map.prefetch(u, bits[1], cell);
        }
    }

    fn cones_at(&self, u: f64, v: f64, total: f64) -> (Vec3, f64) {
        let (i, u) = if self.cones.len() == 1 {
            (0, u)
        } else {
            let pick = u * total;
            let i = self.cone_at(pick);
            let below = if i == 0 { 0.0 } else { self.cumulative[i - 1] };
            let within = (pick - below) / (self.cumulative[i] - below);
            (i, within.clamp(0.0, ONE_BELOW))
        };
        let w = self.cones[i].sample_square(u, v);
        (w, self.weight_in_cone(w, i, total))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    #[test]
    fn inside_the_sphere_means_all_directions() {
        let c = Cone::bounding(Vec3::ZERO, Vec3::new(0.1, 0.0, 0.0), 0.5);
        assert_eq!(c.solid_angle(), 4.0 * PI);
        let aim = Aim::towards(
            Vec3::ZERO,
            &[
                Bounds::sphere(Vec3::new(0.1, 0.0, 0.0), 0.5),
                Bounds::sphere(Vec3::new(5.0, 0.0, 0.0), 1.0),
            ],
        );
        assert_eq!(aim.cones().len(), 1);
        assert_eq!(aim.total_solid_angle(), 4.0 * PI);
    }

    #[test]
    fn samples_lie_in_the_cones() {
        let spheres = [
            (Vec3::new(3.0, 1.0, 0.0), 0.7),
            (Vec3::new(-1.0, 0.0, 4.0), 1.5),
        ];
        let bounds: Vec<Bounds> = spheres.iter().map(|&(c, r)| Bounds::sphere(c, r)).collect();
        let aim = Aim::towards(Vec3::ZERO, &bounds);
        for k in 0..10_000 {
            let mut rng = PhotonRng::new(1, k);
            let (w, _) = aim.sample(&mut rng).unwrap();
            assert!((w.length() - 1.0).abs() < 1e-5);
            // The ray from the light along w meets one of the spheres.
            let hits = spheres.iter().any(|&(c, r)| {
                let t = c.dot(w);
                (c - w * t).length() <= r * 1.0001
            });
            assert!(hits, "direction {w} misses every sphere");
        }
    }

    /// The weights integrate a function over the union exactly once: check the union's solid
    /// angle for two overlapping cones against a brute-force count over the sphere.
    #[test]
    fn overlapping_cones_are_not_counted_twice() {
        let spheres = [
            Bounds::sphere(Vec3::new(2.0, 0.0, 0.0), 1.2),
            Bounds::sphere(Vec3::new(2.0, 0.8, 0.0), 1.2),
        ];
        let aim = Aim::towards(Vec3::ZERO, &spheres);
        let n = 400_000u64;
        let (mut s, mut s2) = (0.0, 0.0);
        for k in 0..n {
            let (_, wgt) = aim.sample(&mut PhotonRng::new(9, k)).unwrap();
            s += wgt;
            s2 += wgt * wgt;
        }
        let est = s / n as f64;
        let err = ((s2 / n as f64 - est * est) / n as f64).sqrt();
        // Brute force: the fraction of uniform directions inside either cone.
        let m = 2_000_000u64;
        let inside = (0..m)
            .filter(|&k| {
                let w = Cone::sphere().sample(
                    PhotonRng::new(11, k).next_f64(),
                    PhotonRng::new(12, k).next_f32(),
                );
                aim.cones().iter().any(|c| c.contains(w.as_dvec3()))
            })
            .count() as f64;
        let p = inside / m as f64;
        let brute = 4.0 * PI * p;
        let brute_err = 4.0 * PI * (p * (1.0 - p) / m as f64).sqrt();
        let bound = 4.0 * (err * err + brute_err * brute_err).sqrt();
        assert!(
            (est - brute).abs() < bound,
            "union {est} +- {err} vs brute force {brute} +- {brute_err}"
        );
        // And it is clearly less than the sum of the two cones (the overlap is large).
        assert!(est < 0.8 * aim.total_solid_angle());
    }

    /// With a projection map mixed in, the weights still integrate exactly once over the cones'
    /// union, also where the map missed part of it.
    #[test]
    fn the_map_mixture_keeps_every_integral() {
        let spheres = [
            Bounds::sphere(Vec3::new(2.0, 0.0, 0.0), 1.0),
            Bounds::sphere(Vec3::new(2.0, 1.0, 0.5), 1.0),
        ];
        let mut aim = Aim::towards(Vec3::ZERO, &spheres);
        // A map that sees only part of the first cone (as if it missed an object).
        let part = |d: Vec3| d.x > 0.9 && d.y < 0.0;
        let map = ProjectionMap::build(128, 256, part);
        assert!(aim.with_map(map));
        let n = 400_000u64;
        let (mut all, mut all2, mut inside, mut inside2) = (0.0, 0.0, 0.0, 0.0);
        for k in 0..n {
            let (w, wgt) = aim.sample(&mut PhotonRng::new(31, k)).unwrap();
            if aim.contains(w) {
                all += wgt;
                all2 += wgt * wgt;
            }
            if part(w) {
                inside += wgt;
                inside2 += wgt * wgt;
            }
        }
        let mean_err = |s: f64, s2: f64| {
            let m = s / n as f64;
            (m, ((s2 / n as f64 - m * m) / n as f64).sqrt())
        };
        let (union, union_err) = mean_err(all, all2);
        let (partial, partial_err) = mean_err(inside, inside2);
        // Brute force over uniform directions.
        let m = 2_000_000u64;
        let (mut in_union, mut in_part) = (0u64, 0u64);
        for k in 0..m {
            let mut r = PhotonRng::new(32, k);
            let w = Cone::sphere().sample(r.next_f64(), r.next_f32());
            in_union += aim.contains(w) as u64;
            in_part += part(w) as u64;
        }
        for (est, err, hits, what) in [
            (union, union_err, in_union, "union"),
            (partial, partial_err, in_part, "mapped part"),
        ] {
            let p = hits as f64 / m as f64;
            let brute = 4.0 * PI * p;
            let brute_err = 4.0 * PI * (p * (1.0 - p) / m as f64).sqrt();
            let bound = 4.0 * (err * err + brute_err * brute_err).sqrt();
            assert!(
                (est - brute).abs() < bound,
                "{what}: {est} +- {err} vs brute force {brute} +- {brute_err}"
            );
        }
    }

    #[test]
    fn uniform_weight_is_four_pi() {
        let aim = Aim::uniform();
        let (_, w) = aim.sample(&mut PhotonRng::new(0, 0)).unwrap();
        assert_eq!(w, 4.0 * PI);
    }

    /// Draws from an aim: its random numbers, a uniform random point of the unit square, or
    /// the R2 sequence's points.
    #[derive(Clone, Copy, Debug)]
    enum Sampler {
        Random,
        Square,
        R2,
    }

    fn draw(aim: &Aim, sampler: Sampler, k: u64) -> (Vec3, f64) {
        match sampler {
            Sampler::Random => aim.sample(&mut PhotonRng::new(51, k)),
            Sampler::Square => {
                let mut r = PhotonRng::new(52, k);
                aim.sample_at(r.next_f64(), r.next_f64())
            }
            Sampler::R2 => {
                let [u, v] = crate::sequence::r2(53, 0, k);
                aim.sample_at(u, v)
            }
        }
        .unwrap()
    }

    /// Thirty overlapping cones (enough for the cone grid), alone and with a projection map
    /// that misses part of them: every sampler's weights integrate the union, the mapped part
    /// and a half-space exactly once (against a brute-force count over uniform directions;
    /// the photons' own standard error, an overestimate for R2, bounds the difference).
    #[test]
    fn every_sampler_integrates_the_union_once_through_the_grid() {
        let mut r = PhotonRng::new(50, 0);
        let spheres: Vec<Bounds> = (0..30)
            .map(|_| {
                let c = Vec3::new(2.0, 2.0 * r.next_f32() - 1.0, 2.0 * r.next_f32() - 1.0);
                Bounds::sphere(c, 0.2 + 0.3 * r.next_f32())
            })
            .collect();
        let cones_only = Aim::towards(Vec3::ZERO, &spheres);
        assert!(cones_only.grid.is_some());
        let part = |d: Vec3| d.y > 0.0 && d.x > 0.85;
        let mut mapped = cones_only.clone();
        assert!(mapped.with_map(ProjectionMap::build(128, 256, part)));
        let half = |d: Vec3| d.z > 0.1;
        let regions: [(&str, &dyn Fn(Vec3) -> bool); 3] = [
            ("union", &|d| cones_only.contains(d)),
            ("mapped part", &|d| cones_only.contains(d) && part(d)),
            ("half-space", &|d| cones_only.contains(d) && half(d)),
        ];
        // Brute force: the fractions of 2,000,000 uniform directions in each region.
        let m = 2_000_000u64;
        let mut hits = [0u64; 3];
        for k in 0..m {
            let mut r = PhotonRng::new(54, k);
            let w = Cone::sphere().sample(r.next_f64(), r.next_f32());
            if cones_only.contains(w) {
                for (h, (_, f)) in hits.iter_mut().zip(&regions) {
                    *h += f(w) as u64;
                }
            }
        }
        let exact: Vec<(f64, f64)> = hits
            .iter()
            .map(|&h| {
                let p = h as f64 / m as f64;
                (4.0 * PI * p, 4.0 * PI * (p * (1.0 - p) / m as f64).sqrt())
            })
            .collect();
        let n = 200_000u64;
        for aim in [&cones_only, &mapped] {
            for sampler in [Sampler::Random, Sampler::Square, Sampler::R2] {
                let mut sums = [(0.0, 0.0); 3];
                for k in 0..n {
                    let (w, wgt) = draw(aim, sampler, k);
                    // Inside a cone (to rounding) unless drawn from the map, whose grown cells
                    // may reach past the cones (harmless: no object there).
                    let near = |c: &Cone| w.as_dvec3().dot(c.axis()) >= c.cos_max() - 1e-6;
                    assert!(
                        aim.map.is_some() || aim.cones.iter().any(near),
                        "{sampler:?}: {w} outside the cones"
                    );
                    for (i, (_, f)) in regions.iter().enumerate() {
                        if f(w) {
                            sums[i].0 += wgt;
                            sums[i].1 += wgt * wgt;
                        }
                    }
                }
                for (i, (what, _)) in regions.iter().enumerate() {
                    let est = sums[i].0 / n as f64;
                    let err = ((sums[i].1 / n as f64 - est * est) / n as f64).sqrt();
                    let (b, be) = exact[i];
                    let bound = 4.0 * (err * err + be * be).sqrt();
                    assert!(
                        (est - b).abs() < bound,
                        "{sampler:?}, map {}: {what} {est} +- {err} vs brute force {b} +- {be}",
                        aim.map.is_some()
                    );
                }
            }
        }
    }

    /// The grid counts exactly what testing every cone counts.
    #[test]
    fn the_grid_counts_what_every_cone_counts() {
        let mut r = PhotonRng::new(60, 0);
        // 500 spheres around the light at distances 1 to 7, some overlapping.
        let spheres: Vec<Bounds> = (0..500)
            .map(|_| {
                let d = Cone::sphere().sample(r.next_f64(), r.next_f32());
                let c = d * (1.0 + 6.0 * r.next_f32());
                Bounds::sphere(c, 0.05 + 0.4 * r.next_f32())
            })
            .collect();
        let aim = Aim::towards(Vec3::ZERO, &spheres);
        assert!(aim.grid.is_some());
        for k in 0..50_000 {
            let (w, _) = draw(&aim, Sampler::R2, k);
            let wd = w.as_dvec3();
            let all = aim.cones.iter().filter(|c| c.contains(wd)).count();
            assert_eq!(aim.holding(wd, usize::MAX), all);
        }
    }
}

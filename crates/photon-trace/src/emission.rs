//! Emission towards the specular objects (the paper: "a large number of photons towards all the
//! specular objects"). Each specular object's bounding sphere, seen from the light, is a cone of
//! directions; photons are emitted only inside the union of these cones. A cone is chosen with
//! probability proportional to its solid angle and a direction drawn uniformly inside it, so the
//! density at a direction `w` is `n(w) / sum(Omega)` where `n(w)` counts the cones holding `w`:
//! the photon's weight `sum(Omega) / n(w)` is the inverse of that density, which keeps overlapping
//! cones from counting twice and makes the estimate unbiased over the union.
//!
//! An object's cone is the narrower of two that both contain every direction towards it: the
//! cone of its bounding sphere, and (for a light outside its bounding box) a cone around the
//! box's eight corners (a cone narrower than a hemisphere is convex, so holding the corners it
//! holds the whole box). The box cone is what keeps a light close to a flat mirror, or above a
//! ring, from falling back to the whole sphere of directions.

use glam::{DVec3, Vec3};

use crate::projection::ProjectionMap;
use crate::rng::PhotonRng;

/// A cone of directions around `axis`: all `w` with `w . axis >= cos_max`.
#[derive(Clone, Copy, Debug)]
pub struct Cone {
    axis: DVec3,
    cos_max: f64,
    /// `1 - cos_max`, computed without cancellation for narrow cones.
    one_minus_cos: f64,
    /// An orthonormal frame around the axis, for sampling.
    frame: [Vec3; 3],
}

impl Cone {
    fn new(axis: DVec3, cos_max: f64, one_minus_cos: f64) -> Cone {
        let (t, b) = axis.any_orthonormal_pair();
        Cone {
            axis,
            cos_max,
            one_minus_cos,
            frame: [t.as_vec3(), b.as_vec3(), axis.as_vec3()],
        }
    }

    /// The whole sphere of directions.
    pub fn sphere() -> Cone {
        Cone::new(DVec3::Y, -1.0, 2.0)
    }

    /// The cone of unit `axis` and half-angle cosine `cos_max` (e.g. a spot light's).
    pub fn around(axis: Vec3, cos_max: f32) -> Cone {
        let cos_max = (cos_max as f64).clamp(-1.0, 1.0);
        Cone::new(axis.as_dvec3().normalize(), cos_max, 1.0 - cos_max)
    }

    /// The cone of directions from `from` that meet the sphere (`centre`, `radius`); the whole
    /// sphere of directions when `from` lies inside it.
    pub fn bounding(from: Vec3, centre: Vec3, radius: f32) -> Cone {
        let d = (centre - from).as_dvec3();
        let dist = d.length();
        let r = radius as f64;
        // (Also when the distance is NaN or infinite.)
        if !dist.is_finite()
            || dist.partial_cmp(&(r * (1.0 + 1e-6))) != Some(std::cmp::Ordering::Greater)
        {
            return Cone::sphere();
        }
        let s2 = (r / dist) * (r / dist);
        // 1 - sqrt(1 - s2) = s2 / (1 + sqrt(1 - s2)).
        let one_minus_cos = s2 / (1.0 + (1.0 - s2).sqrt());
        Cone::new(d / dist, 1.0 - one_minus_cos, one_minus_cos)
    }

    /// A cone from `from` holding every point of the box `[min, max]`, or None when `from` is
    /// in (or on) the box or no cone narrower than a hemisphere holds it.
    pub fn around_box(from: Vec3, min: Vec3, max: Vec3) -> Option<Cone> {
        let (from, min, max) = (from.as_dvec3(), min.as_dvec3(), max.as_dvec3());
        let margin = 1e-6 * (max - min).length().max(1e-3);
        if from.cmpge(min - margin).all() && from.cmple(max + margin).all() {
            return None;
        }
        let dirs: Vec<DVec3> = (0..8)
            .map(|i| {
                let c = DVec3::new(
                    if i & 1 == 0 { min.x } else { max.x },
                    if i & 2 == 0 { min.y } else { max.y },
                    if i & 4 == 0 { min.z } else { max.z },
                );
                (c - from).normalize()
            })
            .collect();
        // Badoiu-Clarkson iteration towards the smallest enclosing cone's axis: step towards
        // the farthest corner with shrinking steps. Any axis gives a valid cone; this one is
        // near the narrowest.
        let mut axis = dirs.iter().sum::<DVec3>().normalize_or(dirs[0]);
        for it in 1..=300 {
            let far = dirs
                .iter()
                .min_by(|a, b| a.dot(axis).total_cmp(&b.dot(axis)))
                .copied()
                .unwrap_or(axis);
            axis = (axis + (far - axis) / (it as f64 + 1.0)).normalize_or(axis);
        }
        let cos_max = dirs.iter().map(|d| d.dot(axis)).fold(1.0f64, f64::min);
        // Widened a little for rounding; must stay narrower than a hemisphere to be convex.
        let cos_max = cos_max - 1e-9;
        if !cos_max.is_finite() || cos_max <= 1e-3 {
            return None;
        }
        Some(Cone::new(axis, cos_max, 1.0 - cos_max))
    }

    /// Solid angle in steradians: 2 pi (1 - cos_max).
    pub fn solid_angle(&self) -> f64 {
        2.0 * std::f64::consts::PI * self.one_minus_cos
    }

    pub fn contains(&self, w: DVec3) -> bool {
        w.dot(self.axis) >= self.cos_max
    }

    /// A direction uniform in the cone from two uniform numbers.
    fn sample(&self, u1: f64, u2: f32) -> Vec3 {
        // s = 1 - cos(theta) in [0, 1 - cos_max]; sin from s(2 - s) keeps narrow cones exact.
        let s = u1 * self.one_minus_cos;
        let cos_t = (1.0 - s) as f32;
        let sin_t = (s * (2.0 - s)).max(0.0).sqrt() as f32;
        let (sp, cp) = (std::f32::consts::TAU * u2).sin_cos();
        let [t, b, a] = self.frame;
        (t * (sin_t * cp) + b * (sin_t * sp) + a * cos_t).normalize()
    }
}

/// What emission aims at: an object's bounding sphere and bounding box.
#[derive(Clone, Copy, Debug)]
pub struct Bounds {
    pub center: Vec3,
    pub radius: f32,
    pub min: Vec3,
    pub max: Vec3,
}

impl Bounds {
    /// A sphere (with its box).
    pub fn sphere(center: Vec3, radius: f32) -> Bounds {
        Bounds {
            center,
            radius,
            min: center - radius,
            max: center + radius,
        }
    }
}

/// The emission region of one light: a union of cones (one cone, the sphere, for uniform
/// emission).
#[derive(Clone, Debug)]
pub struct Aim {
    cones: Vec<Cone>,
    /// Cumulative solid angles, for choosing a cone in proportion to its solid angle.
    cumulative: Vec<f64>,
    /// A projection map mixed in with weight [`MAP_FRACTION`].
    map: Option<ProjectionMap>,
}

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
            .iter()
            .map(|o| {
                let sphere = Cone::bounding(light, o.center, o.radius);
                match Cone::around_box(light, o.min, o.max) {
                    Some(b) if b.solid_angle() < sphere.solid_angle() => b,
                    _ => sphere,
                }
            })
            .collect::<Vec<_>>();
        // One cone over the whole sphere makes the others redundant.
        if cones.iter().any(|c| c.cos_max <= -1.0) {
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
        Aim {
            cones,
            cumulative,
            map: None,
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
        self.map.is_some()
    }

    pub fn map(&self) -> Option<&ProjectionMap> {
        self.map.as_ref()
    }

    /// Whether a cone holds the direction.
    pub fn contains(&self, w: Vec3) -> bool {
        let wd = w.as_dvec3();
        self.cones.iter().any(|c| c.contains(wd))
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
        let cone_density = |w: Vec3| {
            let wd = w.as_dvec3();
            self.cones.iter().filter(|c| c.contains(wd)).count() as f64 / total
        };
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
            let pick = rng.next_f64() * total;
            self.cumulative
                .iter()
                .position(|&c| pick < c)
                .unwrap_or(self.cones.len() - 1)
        };
        let w = self.cones[i].sample(rng.next_f64(), rng.next_f32());
        // The chosen cone holds w by construction (rounding aside): count it without a test.
        let wd = w.as_dvec3();
        let others = self
            .cones
            .iter()
            .enumerate()
            .filter(|&(j, c)| j != i && c.contains(wd))
            .count();
        (w, total / (1 + others) as f64)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    #[test]
    fn narrow_cone_solid_angle_is_accurate() {
        // Sphere of radius r at distance d: Omega = 2 pi (1 - sqrt(1 - r^2/d^2)) ~ pi r^2/d^2.
        let c = Cone::bounding(Vec3::ZERO, Vec3::new(0.0, 0.0, 1000.0), 0.01);
        let approx = PI * 1e-4 / 1e6;
        assert!((c.solid_angle() / approx - 1.0).abs() < 1e-6);
    }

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

    /// Slab test: whether the ray from `o` along `d` meets the box.
    fn ray_meets_box(o: DVec3, d: DVec3, lo: DVec3, hi: DVec3) -> bool {
        let (mut t0, mut t1) = (0.0f64, f64::INFINITY);
        for a in 0..3 {
            if d[a].abs() < 1e-300 {
                if o[a] < lo[a] || o[a] > hi[a] {
                    return false;
                }
                continue;
            }
            let (mut ta, mut tb) = ((lo[a] - o[a]) / d[a], (hi[a] - o[a]) / d[a]);
            if ta > tb {
                std::mem::swap(&mut ta, &mut tb);
            }
            t0 = t0.max(ta);
            t1 = t1.min(tb);
        }
        t0 <= t1
    }

    #[test]
    fn box_cones_hold_every_direction_towards_the_box() {
        // The mirror scene's light and mirror, the ring's light and ring, a box seen from afar
        // and a flat box seen nearly edge-on.
        let cases = [
            (
                Vec3::new(-0.5, 0.5, 0.0),
                Vec3::new(-1.0, 0.0, -1.0),
                Vec3::new(-1.0, 1.0, 1.0),
            ),
            (
                Vec3::new(-0.9, 0.5, 0.0),
                Vec3::new(-1.02, 0.0, -1.02),
                Vec3::new(1.02, 0.4, 1.02),
            ),
            (
                Vec3::new(5.0, 3.0, -2.0),
                Vec3::new(-1.0, 0.0, -1.0),
                Vec3::new(1.0, 0.5, 1.0),
            ),
            (
                Vec3::new(0.0, 0.05, 3.0),
                Vec3::new(-1.0, 0.0, -1.0),
                Vec3::new(1.0, 0.0, 1.0),
            ),
        ];
        for (light, lo, hi) in cases {
            let cone = Cone::around_box(light, lo, hi).expect("a light outside the box");
            assert!(cone.solid_angle() < 2.0 * PI);
            let (o, lo, hi) = (light.as_dvec3(), lo.as_dvec3(), hi.as_dvec3());
            let mut meets = 0;
            for k in 0..200_000 {
                let mut r = PhotonRng::new(21, k);
                let w = Cone::sphere().sample(r.next_f64(), r.next_f32()).as_dvec3();
                if ray_meets_box(o, w, lo, hi) {
                    meets += 1;
                    assert!(cone.contains(w), "direction {w} towards the box is outside");
                }
            }
            assert!(meets > 0);
        }
        // The mirror scene: far narrower than the sphere the bounding-sphere cone falls back to.
        let c = Cone::around_box(
            Vec3::new(-0.5, 0.5, 0.0),
            Vec3::new(-1.0, 0.0, -1.0),
            Vec3::new(-1.0, 1.0, 1.0),
        )
        .unwrap();
        assert!(c.solid_angle() < 0.35 * 4.0 * PI, "{}", c.solid_angle());
        // Inside the box there is no cone.
        assert!(Cone::around_box(Vec3::ZERO, Vec3::splat(-1.0), Vec3::ONE).is_none());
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
}

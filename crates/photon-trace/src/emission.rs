//! Emission towards the specular objects (the paper: "a large number of photons towards all the
//! specular objects"). Each specular object's bounding sphere, seen from the light, is a cone of
//! directions; photons are emitted only inside the union of these cones. A cone is chosen with
//! probability proportional to its solid angle and a direction drawn uniformly inside it, so the
//! density at a direction `w` is `n(w) / sum(Omega)` where `n(w)` counts the cones holding `w`:
//! the photon's weight `sum(Omega) / n(w)` is the inverse of that density, which keeps overlapping
//! cones from counting twice and makes the estimate unbiased over the union.

use glam::{DVec3, Vec3};

use crate::rng::PhotonRng;

/// A cone of directions around `axis`: all `w` with `w . axis >= cos_max`.
#[derive(Clone, Copy, Debug)]
pub struct Cone {
    axis: DVec3,
    cos_max: f64,
    /// `1 - cos_max`, computed without cancellation for narrow cones.
    one_minus_cos: f64,
}

impl Cone {
    /// The whole sphere of directions.
    pub fn sphere() -> Cone {
        Cone {
            axis: DVec3::Y,
            cos_max: -1.0,
            one_minus_cos: 2.0,
        }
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
        Cone {
            axis: d / dist,
            cos_max: 1.0 - one_minus_cos,
            one_minus_cos,
        }
    }

    /// Solid angle in steradians: 2 pi (1 - cos_max).
    pub fn solid_angle(&self) -> f64 {
        2.0 * std::f64::consts::PI * self.one_minus_cos
    }

    pub fn contains(&self, w: DVec3) -> bool {
        w.dot(self.axis) >= self.cos_max
    }

    /// A direction uniform in the cone from two uniform numbers.
    fn sample(&self, u1: f64, u2: f64) -> DVec3 {
        let cos_t = 1.0 - u1 * self.one_minus_cos;
        let sin_t = (1.0 - cos_t * cos_t).max(0.0).sqrt();
        let phi = 2.0 * std::f64::consts::PI * u2;
        let (t, b) = self.axis.any_orthonormal_pair();
        (t * (sin_t * phi.cos()) + b * (sin_t * phi.sin()) + self.axis * cos_t).normalize()
    }
}

/// The emission region of one light: a union of cones (one cone, the sphere, for uniform
/// emission).
#[derive(Clone, Debug)]
pub struct Aim {
    cones: Vec<Cone>,
    /// Cumulative solid angles, for choosing a cone in proportion to its solid angle.
    cumulative: Vec<f64>,
}

impl Aim {
    /// Emission over the whole sphere of directions (the unaimed reference).
    pub fn uniform() -> Aim {
        Aim::from_cones(vec![Cone::sphere()])
    }

    /// Emission towards the bounding spheres `(centre, radius)` seen from `light`.
    pub fn towards(light: Vec3, spheres: &[(Vec3, f32)]) -> Aim {
        let cones = spheres
            .iter()
            .map(|&(c, r)| Cone::bounding(light, c, r))
            .collect::<Vec<_>>();
        // One cone over the whole sphere makes the others redundant.
        if cones.iter().any(|c| c.cos_max <= -1.0) {
            return Aim::uniform();
        }
        Aim::from_cones(cones)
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
        Aim { cones, cumulative }
    }

    pub fn is_empty(&self) -> bool {
        self.cones.is_empty()
    }

    pub fn cones(&self) -> &[Cone] {
        &self.cones
    }

    /// Sum of the cones' solid angles (an upper bound of the union's).
    pub fn total_solid_angle(&self) -> f64 {
        self.cumulative.last().copied().unwrap_or(0.0)
    }

    /// A direction in the union of the cones and its weight, the inverse of its density
    /// (steradians): `sum(Omega) / n(w)`. None when there are no cones.
    pub fn sample(&self, rng: &mut PhotonRng) -> Option<(Vec3, f64)> {
        let total = self.total_solid_angle();
        if total <= 0.0 {
            return None;
        }
        let pick = rng.next_f64() * total;
        let i = self
            .cumulative
            .iter()
            .position(|&c| pick < c)
            .unwrap_or(self.cones.len() - 1);
        let w = self.cones[i].sample(rng.next_f64(), rng.next_f64());
        // The chosen cone holds w by construction (rounding aside): count it without a test.
        let others = self
            .cones
            .iter()
            .enumerate()
            .filter(|&(j, c)| j != i && c.contains(w))
            .count();
        Some((w.as_vec3(), total / (1 + others) as f64))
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
                (Vec3::new(0.1, 0.0, 0.0), 0.5),
                (Vec3::new(5.0, 0.0, 0.0), 1.0),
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
        let aim = Aim::towards(Vec3::ZERO, &spheres);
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
            (Vec3::new(2.0, 0.0, 0.0), 1.2),
            (Vec3::new(2.0, 0.8, 0.0), 1.2),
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
                    PhotonRng::new(12, k).next_f64(),
                );
                aim.cones().iter().any(|c| c.contains(w))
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

    #[test]
    fn uniform_weight_is_four_pi() {
        let aim = Aim::uniform();
        let (_, w) = aim.sample(&mut PhotonRng::new(0, 0)).unwrap();
        assert_eq!(w, 4.0 * PI);
    }
}

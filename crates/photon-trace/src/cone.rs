//! Cones of directions from a light: the region emission aims at for one specular object
//! (see [`crate::aim`] for their union).
//!
//! An object's cone is the narrower of two that both contain every direction towards it: the
//! cone of its bounding sphere, and (for a light outside its bounding box) a cone around the
//! box's eight corners (a cone narrower than a hemisphere is convex, so holding the corners it
//! holds the whole box). The box cone is what keeps a light close to a flat mirror, or above a
//! ring, from falling back to the whole sphere of directions.

use glam::{DVec3, Vec3};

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
        let dirs: [DVec3; 8] = std::array::from_fn(|i| {
            let c = DVec3::new(
                if i & 1 == 0 { min.x } else { max.x },
                if i & 2 == 0 { min.y } else { max.y },
                if i & 4 == 0 { min.z } else { max.z },
            );
            (c - from).normalize()
        });
        // Badoiu-Clarkson iteration towards the smallest enclosing cone's axis: step towards
        // the farthest corner with shrinking steps. Any axis gives a valid cone; this one is
        // near the narrowest.
        let mut axis = dirs.iter().sum::<DVec3>().normalize_or(dirs[0]);
        for it in 1..=300 {
            // The first corner of least dot product (each dot product computed once).
            let mut far = dirs[0];
            let mut least = far.dot(axis);
            for d in &dirs[1..] {
                let v = d.dot(axis);
                if v.total_cmp(&least).is_lt() {
                    (far, least) = (*d, v);
                }
            }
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

    /// The unit axis.
    pub fn axis(&self) -> DVec3 {
        self.axis
    }

    /// The cosine of the half-angle.
    pub fn cos_max(&self) -> f64 {
        self.cos_max
    }

    /// A direction uniform in the cone from two uniform numbers (polar: `u1` from the axis
    /// out, `u2` around it; the independent random emission's mapping).
    pub fn sample(&self, u1: f64, u2: f32) -> Vec3 {
        // s = 1 - cos(theta) in [0, 1 - cos_max]; sin from s(2 - s) keeps narrow cones exact.
        let s = u1 * self.one_minus_cos;
        let cos_t = (1.0 - s) as f32;
        let sin_t = (s * (2.0 - s)).max(0.0).sqrt() as f32;
        let (sp, cp) = (std::f32::consts::TAU * u2).sin_cos();
        let [t, b, a] = self.frame;
        (t * (sin_t * cp) + b * (sin_t * sp) + a * cos_t).normalize()
    }

    /// A direction uniform in the cone from a point of the unit square, through Shirley and
    /// Chiu's concentric map onto the disc (radius squared to `1 - cos(theta)`, angle to the
    /// angle around the axis): area-preserving and continuous, with little distortion, so a
    /// well-stratified point set stays well stratified over the cone.
    pub fn sample_square(&self, a: f64, b: f64) -> Vec3 {
        use std::f64::consts::FRAC_PI_4;
        let (x, y) = (2.0 * a - 1.0, 2.0 * b - 1.0);
        // The disc point r (cos phi, sin phi), r possibly negative: phi = psi near the x
        // axis, pi / 2 - psi near the y axis, with |psi| <= pi / 4.
        let (r, (sp, cp)) = if x == 0.0 && y == 0.0 {
            (0.0, (0.0, 1.0))
        } else if x.abs() > y.abs() {
            (x, sin_cos_quarter(FRAC_PI_4 * (y / x)))
        } else {
            let (s, c) = sin_cos_quarter(FRAC_PI_4 * (x / y));
            (y, (c, s))
        };
        let s = (r * r).min(1.0) * self.one_minus_cos;
        let cos_t = 1.0 - s;
        // sin(theta) from s (2 - s) keeps narrow cones exact; the sign of r carries over.
        let sin_t = (s * (2.0 - s)).max(0.0).sqrt().copysign(r);
        let [t, b, n] = self.frame;
        (t.as_dvec3() * (sin_t * cp) + b.as_dvec3() * (sin_t * sp) + n.as_dvec3() * cos_t)
            .as_vec3()
            .normalize()
    }
}

/// The sine and cosine of `psi` in [-pi / 4, pi / 4], from their Taylor series to psi^13 / 13!
/// and psi^14 / 14! (the first terms left out are below 1e-13, far below the f32 direction's
/// rounding). libm's `sincosf`, which this replaces, was an eighth of the emission's time on
/// `sphere`.
#[inline]
fn sin_cos_quarter(psi: f64) -> (f64, f64) {
    // 1 / n! for the terms, as constants: Horner's rule then multiplies only.
    const S: [f64; 6] = [
        1.0 / 6.0,
        1.0 / 120.0,
        1.0 / 5040.0,
        1.0 / 362_880.0,
        1.0 / 39_916_800.0,
        1.0 / 6_227_020_800.0,
    ];
    const C: [f64; 7] = [
        1.0 / 2.0,
        1.0 / 24.0,
        1.0 / 720.0,
        1.0 / 40_320.0,
        1.0 / 3_628_800.0,
        1.0 / 479_001_600.0,
        1.0 / 87_178_291_200.0,
    ];
    let p2 = psi * psi;
    let mut s = S[5];
    for &k in S[..5].iter().rev() {
        s = k - p2 * s;
    }
    let mut c = C[6];
    for &k in C[..6].iter().rev() {
        c = k - p2 * c;
    }
    (psi * (1.0 - p2 * s), 1.0 - p2 * c)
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::PhotonRng;
    use std::f64::consts::PI;

    #[test]
    fn quarter_sine_and_cosine_match_libm() {
        let n = 100_000;
        for i in 0..=n {
            let psi = (i as f64 / n as f64 * 2.0 - 1.0) * std::f64::consts::FRAC_PI_4;
            let (s, c) = sin_cos_quarter(psi);
            assert!(
                (s - psi.sin()).abs() < 1e-13,
                "sin {psi}: {s} vs {}",
                psi.sin()
            );
            assert!(
                (c - psi.cos()).abs() < 1e-13,
                "cos {psi}: {c} vs {}",
                psi.cos()
            );
        }
    }

    #[test]
    fn narrow_cone_solid_angle_is_accurate() {
        // Sphere of radius r at distance d: Omega = 2 pi (1 - sqrt(1 - r^2/d^2)) ~ pi r^2/d^2.
        let c = Cone::bounding(Vec3::ZERO, Vec3::new(0.0, 0.0, 1000.0), 0.01);
        let approx = PI * 1e-4 / 1e6;
        assert!((c.solid_angle() / approx - 1.0).abs() < 1e-6);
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

    /// Both mappings give uniform directions over the cone: the mean of a few functions of the
    /// angle from the axis and around it matches the exact cap averages.
    #[test]
    fn both_mappings_are_uniform_over_the_cone() {
        let cone = Cone::around(Vec3::new(0.3, -0.5, 0.8).normalize(), 0.6);
        let axis = cone.axis();
        let (t, _) = axis.any_orthonormal_pair();
        let n = 200_000u64;
        for polar in [true, false] {
            let (mut c1, mut c2, mut around) = (0.0, 0.0, 0.0);
            for k in 0..n {
                let mut r = PhotonRng::new(40, k);
                let w = if polar {
                    cone.sample(r.next_f64(), r.next_f32())
                } else {
                    cone.sample_square(r.next_f64(), r.next_f64())
                }
                .as_dvec3();
                assert!(cone.contains(w + axis * 1e-6), "{w} outside the cone");
                let c = w.dot(axis);
                c1 += c;
                c2 += c * c;
                around += w.dot(t);
            }
            let nf = n as f64;
            // cos(theta) is uniform on [cos_max, 1].
            let m = 0.6f64;
            let (e1, e2) = ((1.0 + m) / 2.0, (1.0 + m + m * m) / 3.0);
            // Standard errors: cos(theta) has variance (1 - m)^2 / 12 < 0.014.
            assert!((c1 / nf - e1).abs() < 5.0 * (0.014 / nf).sqrt(), "{polar}");
            assert!((c2 / nf - e2).abs() < 5.0 * (0.03 / nf).sqrt(), "{polar}");
            assert!((around / nf).abs() < 5.0 * (0.5 / nf).sqrt(), "{polar}");
        }
    }

    /// The concentric map is continuous: nearby points of the square give nearby directions
    /// (away from the square's diagonals' ends there is no seam).
    #[test]
    fn the_concentric_map_is_continuous() {
        let cone = Cone::around(Vec3::Z, 0.2);
        let h = 1e-7;
        for i in 0..200 {
            for j in 0..200 {
                let (a, b) = ((i as f64 + 0.31) / 200.0, (j as f64 + 0.73) / 200.0);
                let w = cone.sample_square(a, b);
                for (da, db) in [(h, 0.0), (0.0, h)] {
                    let d = (cone.sample_square(a + da, b + db) - w).length();
                    assert!(d < 1e-4, "jump of {d} at ({a}, {b})");
                }
            }
        }
    }
}

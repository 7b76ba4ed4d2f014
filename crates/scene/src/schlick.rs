//! The Schlick BRDF of the paper's non-Lambertian receivers, exactly as the paper writes it
//! (docs/algorithm.md, "The Schlick BRDF"):
//!
//! ```text
//! f_r = c [ (1 - G(v) G(v'))/pi + G(v) G(v')/(4 pi v v') * sigma / (1 + sigma t^2 - t^2)^2 ]
//! G(u) = u / (sigma - sigma u + u),  v = n.w_r, v' = n.w_i, t = n.h
//! ```
//!
//! Evaluated without 0/0: G(u)/u = 1/(sigma + (1 - sigma) u) is finite for sigma > 0 at every
//! u in [0, 1], so the specular term is written with it instead of dividing G(v)G(v') by v v'.
//!
//! Evaluated without cancellation near the peak: in f32, t = n.h carries a rounding of about
//! 1e-7, comparable to 1 - t^2 ~ sigma at the peak when sigma is below 1e-4 (36% off at sigma
//! 1e-6), and v = n.w_r near grazing carries an absolute rounding comparable to sigma, to which
//! G(v) is sensitive when v is about sigma. So 1 - t^2 is formed as |n x h|^2 / |h|^2 from the
//! unnormalised half vector (no difference of nearly equal numbers), and everything is computed
//! in f64 from the f32 inputs (one division, no square root: no slower than the f32 form). The
//! result is within 2e-7 of the formula evaluated in f64 (tested within 1e-3 for sigma from 1e-6
//! to 1, at any angle, grazing included).
//!
//! At sigma = 1 the model is NOT Lambertian: f_r = 1/(4 pi) + (1 - v v')/pi, which is below 1/pi
//! when v v' > 1/4 (a quarter of it, 1/(4 pi), at normal incidence and view) and above it when
//! v v' < 1/4 (up to 5/(4 pi) at grazing angles). Its directional albedo is 7/12 at normal
//! incidence and 5/4 at grazing incidence: more than 1, as the paper's form is. It is
//! implemented as written, not "fixed"; use the Lambert receiver for energy-exact references.

use glam::Vec3;

/// The smallest sigma the model is evaluated at; smaller values are clamped to it (the peak of
/// the lobe grows like 1/sigma, and the tests cover [SIGMA_MIN, 1]).
pub const SIGMA_MIN: f32 = 1e-6;

/// f_r / c for unit `n`, `wo` (towards the viewer, w_r) and `wi` (towards the light, w_i).
/// Zero when either direction is below the surface (the caller orients `n`).
pub fn brdf(sigma: f32, n: Vec3, wo: Vec3, wi: Vec3) -> f32 {
    let s = sigma.clamp(SIGMA_MIN, 1.0) as f64;
    // f64 from the f32 inputs: products of f32 values are exact in f64.
    let (n, wo, wi) = (n.as_dvec3(), wo.as_dvec3(), wi.as_dvec3());
    let v = n.dot(wo);
    let vp = n.dot(wi);
    if v <= 0.0 || vp <= 0.0 || v.is_nan() || vp.is_nan() {
        return 0.0;
    }
    // Cosines below 1e-30 (products of subnormal f32 components) are 0 to the inputs'
    // precision; raising them keeps every term below in f64's range.
    let v = v.clamp(1e-30, 1.0);
    let vp = vp.clamp(1e-30, 1.0);
    // With the unnormalised half vector h = w_r + w_i: t^2 = (n.h)^2 / (|n x h|^2 + (n.h)^2)
    // and 1 - t^2 = |n x h|^2 / (the same), so 1 + sigma t^2 - t^2 = (c + sigma p) / q with no
    // cancellation (c = |n x h|^2, p = (n.h)^2 = (v + v')^2, q = c + p).
    let h = wo + wi;
    let c = n.cross(h).length_squared();
    let p = (v + vp) * (v + vp);
    let q = c + p;
    let e = c + s * p; // (1 + sigma t^2 - t^2) q, >= sigma q
    // G(u)/u = 1/(sigma + (1 - sigma) u), finite for sigma > 0; one division for all terms:
    // G(v) G(v') = v v' / (A B), and G(v) G(v') / (v v') Z(t) = sigma q^2 / (A B e^2).
    let ab = (s + (1.0 - s) * v) * (s + (1.0 - s) * vp);
    let inv = 1.0 / (ab * e * e);
    let gg = v * vp * e * e * inv; // G(v) G(v'), in [0, 1]
    let specular = s * q * q * inv;
    use std::f64::consts::{FRAC_1_PI, PI};
    ((1.0 - gg) * FRAC_1_PI + specular / (4.0 * PI)) as f32
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;
    use std::f32::consts::{FRAC_1_PI, PI};

    /// Unit direction at polar angle theta (from +y) and azimuth phi.
    fn dir(theta: f32, phi: f32) -> Vec3 {
        Vec3::new(
            theta.sin() * phi.cos(),
            theta.cos(),
            theta.sin() * phi.sin(),
        )
    }

    const SIGMAS: [f32; 7] = [1e-6, 1e-5, 1e-3, 0.03, 0.1, 0.5, 1.0];

    #[test]
    fn reciprocal_non_negative_and_finite_everywhere_including_grazing() {
        let n = Vec3::Y;
        let thetas = [
            0.0,
            0.3,
            0.8,
            1.2,
            1.5,
            1.57,
            std::f32::consts::FRAC_PI_2 - 1e-4,
            std::f32::consts::FRAC_PI_2,
        ];
        for &s in &SIGMAS {
            for &ta in &thetas {
                for &tb in &thetas {
                    for k in 0..8 {
                        let wo = dir(ta, 0.0);
                        let wi = dir(tb, k as f32 * 0.785);
                        let f = brdf(s, n, wo, wi);
                        let g = brdf(s, n, wi, wo);
                        assert!(f.is_finite() && f >= 0.0, "sigma {s} {ta} {tb}: {f}");
                        assert!((f - g).abs() <= 1e-5 * f.abs().max(1.0), "{f} vs {g}");
                    }
                }
            }
        }
    }

    #[test]
    fn exactly_grazing_and_mirror_configurations_stay_finite() {
        let n = Vec3::Y;
        for &s in &SIGMAS {
            // v = v' = 0, both grazing, mirror pair: t = 1, the 0/0 case of G.
            let f = brdf(s, n, Vec3::X, -Vec3::X);
            assert!(f.is_finite() && f >= 0.0);
            // Normal incidence and view: t = 1, the peak.
            let p = brdf(s, n, Vec3::Y, Vec3::Y);
            assert!(p.is_finite() && p > 0.0);
            // Same grazing direction twice.
            assert!(brdf(s, n, Vec3::X, Vec3::X).is_finite());
            // Cosines of subnormal size, a grazing mirror pair: the peak, 1/sigma^3 at most.
            for tiny in [1e-45f32, 1e-40, 1e-30, 1e-20] {
                let f = brdf(s, n, Vec3::new(1.0, tiny, 0.0), Vec3::new(-1.0, tiny, 0.0));
                let g = brdf(
                    s,
                    Vec3::ONE.normalize(),
                    Vec3::new(1.0, tiny, -1.0).normalize(),
                    Vec3::new(-1.0, tiny, 1.0).normalize(),
                );
                assert!(
                    f.is_finite() && f >= 0.0 && g.is_finite() && g >= 0.0,
                    "{s} {tiny}: {f} {g}"
                );
            }
        }
    }

    #[test]
    fn sigma_one_closed_form_and_difference_from_lambert() {
        let n = Vec3::Y;
        for (ta, tb) in [(0.0f32, 0.0f32), (0.5, 1.0), (1.4, 0.2), (1.5, 1.5)] {
            let (wo, wi) = (dir(ta, 0.0), dir(tb, 2.0));
            let (v, vp) = (ta.cos(), tb.cos());
            let expect = 1.0 / (4.0 * PI) + (1.0 - v * vp) / PI;
            assert!((brdf(1.0, n, wo, wi) - expect).abs() < 1e-6);
        }
        // Below Lambert's 1/pi at normal incidence (a quarter of it), above it at grazing.
        let normal = brdf(1.0, n, Vec3::Y, Vec3::Y);
        assert!((normal - 0.25 * FRAC_1_PI).abs() < 1e-7);
        assert!(brdf(1.0, n, dir(1.5, 0.0), dir(1.5, 1.0)) > FRAC_1_PI);
    }

    /// Directional albedo integral of f_r cos(theta_i) over the hemisphere (midpoint rule in
    /// cos theta and phi).
    fn albedo(sigma: f32, wo: Vec3, steps: usize) -> f64 {
        let n = Vec3::Y;
        let mut sum = 0.0f64;
        let (nu, np) = (steps, 2 * steps);
        for i in 0..nu {
            let mu = (i as f64 + 0.5) / nu as f64;
            for j in 0..np {
                let phi = (j as f64 + 0.5) / np as f64 * std::f64::consts::TAU;
                let s = (1.0 - mu * mu).sqrt();
                let wi = Vec3::new((s * phi.cos()) as f32, mu as f32, (s * phi.sin()) as f32);
                sum += brdf(sigma, n, wo, wi) as f64 * mu;
            }
        }
        sum * std::f64::consts::TAU / (nu * np) as f64
    }

    #[test]
    fn sigma_one_albedo_is_seven_twelfths_at_normal_and_five_quarters_at_grazing() {
        assert!((albedo(1.0, Vec3::Y, 200) - 7.0 / 12.0).abs() < 1e-3);
        assert!(
            (albedo(1.0, dir(std::f32::consts::FRAC_PI_2 - 1e-4, 0.0), 200) - 1.25).abs() < 2e-3
        );
    }

    /// The same formula in f64 on the same (f32) inputs: the reference for the precision bound.
    fn brdf_f64(sigma: f32, n: Vec3, wo: Vec3, wi: Vec3) -> f64 {
        let sigma = sigma.clamp(SIGMA_MIN, 1.0) as f64;
        // The formula is written for a unit n: normalised here in f64 (an f32 unit vector is
        // unit to about 1e-7, which alone moves 1 - t^2 by as much as sigma = 1e-6).
        let (n, wo, wi) = (n.as_dvec3().normalize(), wo.as_dvec3(), wi.as_dvec3());
        let (v, vp) = (n.dot(wo), n.dot(wi));
        if v <= 0.0 || vp <= 0.0 {
            return 0.0;
        }
        let (v, vp) = (v.min(1.0), vp.min(1.0));
        let t = n.dot((wo + wi).normalize()).clamp(0.0, 1.0);
        let g = |u: f64| u / (sigma - sigma * u + u);
        let gg = g(v) * g(vp);
        let d = 1.0 + sigma * t * t - t * t;
        (1.0 - gg) / std::f64::consts::PI
            + gg / (4.0 * std::f64::consts::PI * v * vp) * sigma / (d * d)
    }

    /// SplitMix64, for reproducible random configurations.
    struct Rng(u64);
    impl Rng {
        fn next(&mut self) -> f64 {
            self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
            let mut z = self.0;
            z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
            ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
        }
        fn unit(&mut self) -> glam::DVec3 {
            loop {
                let p = glam::DVec3::new(self.next(), self.next(), self.next()) * 2.0 - 1.0;
                let l = p.length();
                if l > 0.1 && l < 1.0 {
                    return p / l;
                }
            }
        }
    }

    #[test]
    fn within_a_thousandth_of_f64_down_to_sigma_1e_minus_6_at_any_angle() {
        // Random normals (not axis-aligned), views from normal to grazing (cos down to 1e-7),
        // light directions about the mirror direction within a few lobe widths (sqrt(sigma)
        // radians) and anywhere in the hemisphere.
        let mut rng = Rng(12);
        let mut worst = (0.0f64, 0.0f32);
        for &sigma in &[1e-6f32, 3e-6, 1e-5, 1e-4, 1e-3, 0.03, 0.3, 1.0] {
            for _ in 0..20_000 {
                let n = rng.unit();
                let (a, b) = n.any_orthonormal_pair();
                let cos_o = if rng.next() < 0.5 {
                    rng.next()
                } else {
                    10f64.powf(-7.0 * rng.next())
                };
                let phi = rng.next() * std::f64::consts::TAU;
                let sin_o = (1.0 - cos_o * cos_o).sqrt();
                let wo = n * cos_o + (a * phi.cos() + b * phi.sin()) * sin_o;
                let wi = if rng.next() < 0.7 {
                    let mirror = 2.0 * n.dot(wo) * n - wo;
                    let tilt = 4.0 * (sigma as f64).sqrt() * rng.next();
                    let axis = mirror.cross(rng.unit()).normalize();
                    glam::DQuat::from_axis_angle(axis, tilt) * mirror
                } else {
                    let u = rng.unit();
                    if u.dot(n) < 0.0 { -u } else { u }
                };
                let (n, wo, wi) = (n.as_vec3(), wo.as_vec3(), wi.as_vec3());
                let f = brdf(sigma, n, wo, wi) as f64;
                let r = brdf_f64(sigma, n, wo, wi);
                assert!(f.is_finite() && f >= 0.0);
                let rel = if r > 0.0 { (f - r).abs() / r } else { f };
                if rel > worst.0 {
                    worst = (rel, sigma);
                }
            }
        }
        eprintln!("worst relative error {:e} at sigma {:e}", worst.0, worst.1);
        assert!(
            worst.0 < 1e-3,
            "worst relative error {:e} at sigma {:e}",
            worst.0,
            worst.1
        );
    }

    #[test]
    fn lobe_concentrates_about_the_mirror_direction_as_sigma_falls() {
        let n = Vec3::Y;
        let wo = dir(0.6, 0.0);
        let mirror = Vec3::new(-wo.x, wo.y, -wo.z);
        let off = dir(0.6, PI - 0.2); // 0.2 rad of azimuth away from the mirror direction
        let mut last_ratio = 0.0;
        let mut last_peak = 0.0;
        for s in [0.3f32, 0.1, 0.03, 0.01, 1e-3, 1e-4, 1e-6] {
            let peak = brdf(s, n, wo, mirror);
            let ratio = peak / brdf(s, n, wo, off);
            assert!(peak > last_peak, "peak grows as sigma falls ({s})");
            assert!(ratio > last_ratio, "lobe narrows as sigma falls ({s})");
            last_peak = peak;
            last_ratio = ratio;
        }
        // The peak grows like 1/sigma.
        let r = brdf(1e-4, n, wo, mirror) / brdf(1e-5, n, wo, mirror);
        assert!((r - 0.1).abs() < 0.01, "{r}");
        // The fraction of the reflected energy in a 10-degree cone about the mirror direction
        // tends to all of the specular part.
        let cone = |s: f32| {
            let (mut inside, mut total) = (0.0f64, 0.0f64);
            let steps = 400;
            for i in 0..steps {
                let mu = (i as f64 + 0.5) / steps as f64;
                for j in 0..2 * steps {
                    let phi = (j as f64 + 0.5) / (2 * steps) as f64 * std::f64::consts::TAU;
                    let sn = (1.0 - mu * mu).sqrt();
                    let wi = Vec3::new((sn * phi.cos()) as f32, mu as f32, (sn * phi.sin()) as f32);
                    let spec = brdf(s, n, wo, wi) as f64 * mu;
                    total += spec;
                    if wi.dot(mirror) > 10f32.to_radians().cos() {
                        inside += spec;
                    }
                }
            }
            inside / total
        };
        assert!(cone(0.001) > cone(0.03));
        assert!(cone(0.03) > cone(0.3));
    }
}

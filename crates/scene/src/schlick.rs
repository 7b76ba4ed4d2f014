//! The Schlick BRDF the paper uses for its non-Lambertian receivers, exactly as DESIGN.md writes it:
//!
//! ```text
//! f_r = c [ (1 - G(v) G(v'))/pi + G(v) G(v')/(4 pi v v') * sigma / (1 + sigma t^2 - t^2)^2 ]
//! G(u) = u / (sigma - sigma u + u),  v = n.w_r, v' = n.w_i, t = n.h
//! ```
//!
//! Evaluated without 0/0: G(u)/u = 1/(sigma + (1 - sigma) u) is finite for sigma > 0 at every
//! u in [0, 1], so the specular term is written with it instead of dividing G(v)G(v') by v v';
//! and 1 + sigma t^2 - t^2 is formed as (1 - t)(1 + t) + sigma t^2, which keeps its
//! precision near t = 1 where the lobe peaks (value sigma, so Z(1) = 1/sigma).
//!
//! At sigma = 1 the model is NOT Lambertian: f_r = 1/(4 pi) + (1 - v v')/pi, which is below 1/pi
//! when v v' > 1/4 (a quarter of it, 1/(4 pi), at normal incidence and view) and above it when
//! v v' < 1/4 (up to 5/(4 pi) at grazing angles). Its directional albedo is 7/12 at normal
//! incidence and 5/4 at grazing incidence: more than 1, as the paper's form is. It is
//! implemented as written, not "fixed"; use the Lambert receiver for energy-exact references.

use std::f32::consts::{FRAC_1_PI, PI};

use glam::Vec3;

/// The smallest sigma the model is evaluated at; smaller values are clamped to it (the peak of
/// the lobe grows like 1/sigma, and the tests cover [SIGMA_MIN, 1]).
pub const SIGMA_MIN: f32 = 1e-6;

/// f_r / c for unit `n`, `wo` (towards the viewer, w_r) and `wi` (towards the light, w_i).
/// Zero when either direction is below the surface (the caller orients `n`).
pub fn brdf(sigma: f32, n: Vec3, wo: Vec3, wi: Vec3) -> f32 {
    let sigma = sigma.clamp(SIGMA_MIN, 1.0);
    let v = n.dot(wo);
    let vp = n.dot(wi);
    if v <= 0.0 || vp <= 0.0 || v.is_nan() || vp.is_nan() {
        return 0.0;
    }
    let v = v.min(1.0);
    let vp = vp.min(1.0);
    let t = n.dot((wo + wi).normalize_or_zero()).clamp(0.0, 1.0);
    // G(u)/u, finite for sigma > 0.
    let g_over_u = |u: f32| 1.0 / (sigma + (1.0 - sigma) * u);
    let a = g_over_u(v);
    let b = g_over_u(vp);
    let gg = (v * a) * (vp * b); // G(v) G(v'), in [0, 1]
    let d = (1.0 - t) * (1.0 + t) + sigma * t * t; // 1 + sigma t^2 - t^2, >= sigma
    let z = sigma / (d * d);
    (1.0 - gg) * FRAC_1_PI + a * b * z / (4.0 * PI)
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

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

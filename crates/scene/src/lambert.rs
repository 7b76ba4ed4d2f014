//! The ideal Lambertian receiver, f_r = c / pi: the reference for closed-form checks.

use std::f32::consts::FRAC_1_PI;

use glam::Vec3;

/// f_r of a Lambertian surface of albedo `albedo` for unit `n`, `wo`, `wi`;
/// zero when either direction is below the surface (the caller orients `n`).
pub fn brdf(albedo: Vec3, n: Vec3, wo: Vec3, wi: Vec3) -> Vec3 {
    if n.dot(wo) <= 0.0 || n.dot(wi) <= 0.0 {
        return Vec3::ZERO;
    }
    albedo * FRAC_1_PI
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn constant_above_and_zero_below() {
        let c = Vec3::new(0.8, 0.5, 0.2);
        let wo = Vec3::new(0.0, 1.0, 0.0);
        let wi = Vec3::new(0.6, 0.8, 0.0);
        assert_eq!(brdf(c, Vec3::Y, wo, wi), c * FRAC_1_PI);
        assert_eq!(brdf(c, Vec3::Y, wo, -wi), Vec3::ZERO);
    }
}

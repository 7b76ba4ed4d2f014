//! The smooth dielectric: exact Fresnel reflectance for unpolarised light, refraction by
//! Snell's law, total internal reflection.

use glam::Vec3;

/// Unpolarised Fresnel reflectance (the mean of the s and p reflectances) for light arriving
/// at cos(theta_i) = `cos_i` (its absolute value is used) from a medium of index `eta_i` into
/// one of index `eta_t`. 1 under total internal reflection.
pub fn fresnel(cos_i: f32, eta_i: f32, eta_t: f32) -> f32 {
    let (rs, rp) = fresnel_sp(cos_i, eta_i, eta_t);
    0.5 * (rs + rp)
}

/// The s- and p-polarised reflectances (Rs, Rp), each 1 under total internal reflection.
pub fn fresnel_sp(cos_i: f32, eta_i: f32, eta_t: f32) -> (f32, f32) {
    let cos_i = cos_i.abs().min(1.0);
    let sin2_t = (eta_i / eta_t).powi(2) * (1.0 - cos_i * cos_i).max(0.0);
    if sin2_t >= 1.0 {
        return (1.0, 1.0);
    }
    let cos_t = (1.0 - sin2_t).sqrt();
    let rs = (eta_i * cos_i - eta_t * cos_t) / (eta_i * cos_i + eta_t * cos_t);
    let rp = (eta_t * cos_i - eta_i * cos_t) / (eta_t * cos_i + eta_i * cos_t);
    // Both denominators vanish only at cos_i = cos_t = 0, i.e. grazing incidence into an
    // optically denser-or-equal medium, where the reflectance tends to 1.
    let (rs, rp) = (rs * rs, rp * rp);
    if rs.is_nan() || rp.is_nan() {
        return (1.0, 1.0);
    }
    (rs.min(1.0), rp.min(1.0))
}

/// Refracts the unit travel direction `d` through a surface of unit normal `n` (either side:
/// it is flipped to face against `d`), with `eta_ratio` = eta_i / eta_t. None under total
/// internal reflection.
pub fn refract(d: Vec3, n: Vec3, eta_ratio: f32) -> Option<Vec3> {
    refract_dot(d, n, d.dot(n), eta_ratio)
}

/// [`refract`] given `dn` = `d . n` (a caller that has the product for its reflection too).
#[inline(always)]
pub(crate) fn refract_dot(d: Vec3, n: Vec3, dn: f32, eta_ratio: f32) -> Option<Vec3> {
    // Flipping n negates the product exactly (round to nearest is symmetric).
    let (n, cos_i) = if dn > 0.0 { (-n, dn) } else { (n, -dn) };
    let sin2_t = eta_ratio * eta_ratio * (1.0 - cos_i * cos_i).max(0.0);
    if sin2_t >= 1.0 {
        return None;
    }
    let cos_t = (1.0 - sin2_t).sqrt();
    Some((eta_ratio * d + (eta_ratio * cos_i - cos_t) * n).normalize())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn normal_incidence_matches_the_closed_form() {
        for n in [1.33f32, 1.36, 1.5, 2.42] {
            let r0 = ((n - 1.0) / (n + 1.0)).powi(2);
            assert!((fresnel(1.0, 1.0, n) - r0).abs() < 1e-6);
            assert!((fresnel(1.0, n, 1.0) - r0).abs() < 1e-6);
        }
        // Tabulated: glass 1.5 reflects 4 %.
        assert!((fresnel(1.0, 1.0, 1.5) - 0.04).abs() < 1e-6);
    }

    #[test]
    fn brewster_angle_leaves_only_the_s_part() {
        for (ni, nt) in [(1.0f32, 1.5f32), (1.5, 1.0), (1.5, 1.36)] {
            let theta_b = (nt / ni).atan();
            let (rs, rp) = fresnel_sp(theta_b.cos(), ni, nt);
            assert!(rp < 1e-10, "{rp}");
            assert!((fresnel(theta_b.cos(), ni, nt) - 0.5 * rs).abs() < 1e-7);
        }
        // Tabulated: air to glass 1.5 at Brewster's angle (56.31 degrees), Rs = 0.1479.
        let (rs, _) = fresnel_sp(1.5f32.atan().cos(), 1.0, 1.5);
        assert!((rs - 0.1479).abs() < 1e-3, "{rs}");
    }

    #[test]
    fn total_internal_reflection_beyond_the_critical_angle() {
        let crit = (1.0f32 / 1.5).asin();
        assert_eq!(fresnel((crit + 1e-3).cos(), 1.5, 1.0), 1.0);
        assert!(fresnel((crit - 1e-2).cos(), 1.5, 1.0) < 1.0);
        let d = Vec3::new((crit + 1e-3).sin(), -(crit + 1e-3).cos(), 0.0);
        assert!(refract(d, Vec3::Y, 1.5).is_none());
        let d = Vec3::new((crit - 1e-3).sin(), -(crit - 1e-3).cos(), 0.0);
        assert!(refract(d, Vec3::Y, 1.5).is_some());
        // Grazing incidence reflects everything from either side.
        assert!((fresnel(0.0, 1.0, 1.5) - 1.0).abs() < 1e-6);
    }

    #[test]
    fn refraction_obeys_snell() {
        let theta = 0.7f32;
        let d = Vec3::new(theta.sin(), -theta.cos(), 0.0);
        for n in [Vec3::Y, -Vec3::Y] {
            let t = refract(d, n, 1.0 / 1.5).unwrap();
            assert!((t.length() - 1.0).abs() < 1e-6);
            assert!(t.y < 0.0);
            assert!((theta.sin() - 1.5 * t.x).abs() < 1e-6, "sin_i = 1.5 sin_t");
        }
        // Index ratio 1: straight through.
        assert!((refract(d, Vec3::Y, 1.0).unwrap() - d).length() < 1e-6);
    }
}

//! The perfect mirror: reflection about the normal.

use glam::Vec3;

/// Reflects the travel direction `d` about the unit normal `n` (either side):
/// the result travels away from the surface on the side `d` came from.
pub fn reflect(d: Vec3, n: Vec3) -> Vec3 {
    reflect_dot(d, n, d.dot(n))
}

/// [`reflect`] given `dn` = `d . n`.
#[inline(always)]
pub(crate) fn reflect_dot(d: Vec3, n: Vec3, dn: f32) -> Vec3 {
    d - 2.0 * dn * n
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reflection_keeps_tangent_and_flips_normal_component() {
        let n = Vec3::Y;
        let d = Vec3::new(0.6, -0.8, 0.0);
        let r = reflect(d, n);
        assert!((r - Vec3::new(0.6, 0.8, 0.0)).length() < 1e-6);
        // The side of the normal does not matter.
        assert!((reflect(d, -n) - r).length() < 1e-6);
        assert!((r.length() - 1.0).abs() < 1e-6);
    }
}

//! Point and spot lights (KHR_lights_punctual), in radiometric units: radiant intensity in
//! W/sr per channel = glTF intensity (candela) x colour / 683, as Blender's importer converts.

use std::f32::consts::PI;

use glam::Vec3;

/// Luminous efficacy used to turn candela into W/sr.
pub const LUMENS_PER_WATT: f32 = 683.0;

/// The narrowest smooth falloff band the glTF reference formula allows (in cosine).
const MIN_FALLOFF: f32 = 0.001;

#[derive(Clone, Debug, PartialEq)]
pub struct Light {
    pub name: String,
    pub position: Vec3,
    /// Radiant intensity on the axis (spot) or in every direction (point), W/sr per channel.
    pub intensity: Vec3,
    pub kind: LightKind,
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub enum LightKind {
    Point,
    /// `direction`: unit axis (the node's -Z); cosines of the glTF inner and outer cone angles.
    Spot {
        direction: Vec3,
        cos_inner: f32,
        cos_outer: f32,
    },
}

impl Light {
    /// Radiant intensity (W/sr) emitted in the unit direction `dir_from_light`, including the
    /// glTF spot falloff: ((cos - cos_outer) / (cos_inner - cos_outer))^2 clamped to [0, 1].
    pub fn radiant_intensity(&self, dir_from_light: Vec3) -> Vec3 {
        match self.kind {
            LightKind::Point => self.intensity,
            LightKind::Spot {
                direction,
                cos_inner,
                cos_outer,
            } => self.intensity * spot_falloff(direction.dot(dir_from_light), cos_inner, cos_outer),
        }
    }

    /// Total emitted power in W, as the mean over the colour channels (the photon tracer
    /// distributes photons over lights by it).
    pub fn power(&self) -> f32 {
        let mean = (self.intensity.x + self.intensity.y + self.intensity.z) / 3.0;
        mean * self.solid_angle()
    }

    /// The integral of the falloff over the sphere of directions (4 pi for a point light).
    pub fn solid_angle(&self) -> f32 {
        match self.kind {
            LightKind::Point => 4.0 * PI,
            LightKind::Spot {
                cos_inner,
                cos_outer,
                ..
            } => {
                // The falloff is ((c - c_o)/w)^2 on [c_o, c_o + w] and 1 above it.
                let w = (cos_inner - cos_outer).max(MIN_FALLOFF);
                let top = (cos_outer + w).min(1.0);
                let ramp = ((top - cos_outer).powi(3)) / (3.0 * w * w);
                2.0 * PI * (ramp + (1.0 - top))
            }
        }
    }
}

/// The glTF smooth spot falloff.
pub fn spot_falloff(cos: f32, cos_inner: f32, cos_outer: f32) -> f32 {
    let scale = 1.0 / (cos_inner - cos_outer).max(MIN_FALLOFF);
    let a = ((cos - cos_outer) * scale).clamp(0.0, 1.0);
    a * a
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn point_light_power_is_four_pi_intensity() {
        let l = Light {
            name: "p".into(),
            position: Vec3::ZERO,
            intensity: Vec3::splat(5.0),
            kind: LightKind::Point,
        };
        assert_eq!(l.radiant_intensity(Vec3::X), Vec3::splat(5.0));
        assert!((l.power() - 20.0 * PI).abs() < 1e-4);
    }

    #[test]
    fn spot_power_matches_a_numerical_integral_of_its_falloff() {
        for (inner, outer) in [
            (0.3f32, 0.5f32),
            (0.5, 0.5),
            (0.0, 1.2),
            (1.0, std::f32::consts::FRAC_PI_2 - 1e-4),
        ] {
            let l = Light {
                name: "s".into(),
                position: Vec3::ZERO,
                intensity: Vec3::ONE,
                kind: LightKind::Spot {
                    direction: -Vec3::Z,
                    cos_inner: inner.cos(),
                    cos_outer: outer.cos(),
                },
            };
            // Integrate over cos(angle to the axis), uniform in solid angle.
            let n = 200_000;
            let mut sum = 0.0f64;
            for i in 0..n {
                let c = -1.0 + 2.0 * (i as f64 + 0.5) / n as f64;
                let s = (1.0 - c * c).sqrt();
                let d = Vec3::new(s as f32, 0.0, -c as f32);
                sum += l.radiant_intensity(d).x as f64;
            }
            let numeric = sum * 2.0 / n as f64 * 2.0 * std::f64::consts::PI;
            assert!(
                (numeric - l.power() as f64).abs() < 1e-3 * numeric.max(1e-3),
                "{inner} {outer}"
            );
            // Full intensity inside the inner cone, none outside the outer one.
            assert_eq!(l.radiant_intensity(-Vec3::Z), Vec3::ONE);
            assert_eq!(l.radiant_intensity(Vec3::Z), Vec3::ZERO);
        }
    }
}

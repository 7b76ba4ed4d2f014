//! The four kinds of material (plus black) and the glTF mapping of docs/scenes.md, tested in order:
//! smooth dielectric, perfect mirror, Schlick receiver, Lambertian receiver.

use glam::Vec3;

use crate::{lambert, schlick};

/// What a surface does to light.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Material {
    /// Perfect specular reflection with a reflectance colour.
    Mirror { reflectance: Vec3 },
    /// Smooth dielectric, a solid whose normals point out of it. `absorption` is Beer's law
    /// sigma_a per metre (per channel); `priority` decides which medium is present where two
    /// overlap (higher wins; see [`crate::MediumStack`]).
    Dielectric {
        ior: f32,
        absorption: Vec3,
        priority: i32,
    },
    /// The paper's Schlick receiver with colour c and roughness sigma in (0, 1].
    Schlick { color: Vec3, sigma: f32 },
    /// Lambertian receiver, f_r = albedo / pi.
    Lambert { albedo: Vec3 },
    /// Absorbs everything.
    Black,
}

impl Material {
    /// Mirrors and dielectrics: the S in the paths L S+ D.
    pub fn is_specular(&self) -> bool {
        matches!(self, Material::Mirror { .. } | Material::Dielectric { .. })
    }

    /// Surfaces where caustic photons are stored and the estimate is made.
    pub fn receives_caustics(&self) -> bool {
        matches!(self, Material::Schlick { .. } | Material::Lambert { .. })
    }

    /// f_r for unit `n` (oriented towards `wo`'s side by the caller), `wo` towards the viewer and
    /// `wi` towards the light, times the hit's vertex colour `color`. Zero for specular
    /// materials (their reflection is a delta, handled by the tracers) and black.
    pub fn brdf(&self, n: Vec3, wo: Vec3, wi: Vec3, color: Vec3) -> Vec3 {
        match *self {
            Material::Schlick { color: c, sigma } => c * color * schlick::brdf(sigma, n, wo, wi),
            Material::Lambert { albedo } => lambert::brdf(albedo * color, n, wo, wi),
            _ => Vec3::ZERO,
        }
    }
}

/// The parts of a glTF material the mapping reads, with `None` where the file is silent.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MaterialDesc {
    pub base_color: Option<Vec3>,
    pub metallic: Option<f32>,
    pub roughness: Option<f32>,
    /// KHR_materials_transmission transmissionFactor.
    pub transmission: Option<f32>,
    /// KHR_materials_ior ior.
    pub ior: Option<f32>,
    /// KHR_materials_volume (attenuationColor, attenuationDistance).
    pub attenuation: Option<(Vec3, f32)>,
    /// extras.schlick_sigma.
    pub schlick_sigma: Option<f64>,
    /// extras.priority.
    pub priority: Option<i64>,
}

/// Roughness below which a metal is a perfect mirror, and above which a dielectric's roughness
/// is ignored with a warning.
pub const SMOOTH_ROUGHNESS: f32 = 0.1;

/// Maps a glTF material to one of ours exactly as docs/scenes.md says, with the glTF defaults for
/// absent factors (metallic 1, roughness 1, baseColor 1, ior 1.5). Returns the material and
/// warnings; an error for values that make no sense (a sigma outside (0, 1]).
pub fn map_material(d: &MaterialDesc) -> Result<(Material, Vec<String>), String> {
    let mut warnings = Vec::new();
    let base = d
        .base_color
        .unwrap_or(Vec3::ONE)
        .clamp(Vec3::ZERO, Vec3::ONE);
    let metallic = d.metallic.unwrap_or(1.0);
    let roughness = d.roughness.unwrap_or(1.0).clamp(0.0, 1.0);
    for (name, v) in [("metallicFactor", metallic), ("roughnessFactor", roughness)] {
        if !v.is_finite() {
            return Err(format!("{name} is not finite"));
        }
    }
    if d.transmission.unwrap_or(0.0) >= 0.5 {
        let ior = d.ior.unwrap_or(1.5);
        if !(ior.is_finite() && ior >= 1.0) {
            return Err(format!("ior {ior} is not a finite value >= 1"));
        }
        if roughness > SMOOTH_ROUGHNESS {
            warnings.push(format!(
                "roughness {roughness} of a transmissive material ignored: it is a smooth dielectric"
            ));
        }
        let absorption = match d.attenuation {
            // glTF's default: no absorption.
            Some((_, dist)) if dist == f32::INFINITY => Vec3::ZERO,
            Some((color, dist)) if dist > 0.0 && color.is_finite() => {
                // A zero channel would be infinite absorption; 1e-6 is opaque enough.
                let c = color.clamp(Vec3::splat(1e-6), Vec3::ONE);
                Vec3::new(-c.x.ln(), -c.y.ln(), -c.z.ln()) / dist
            }
            Some((color, dist)) => {
                return Err(format!(
                    "KHR_materials_volume attenuationDistance {dist} (colour {color}) is not a \
                     positive distance with a finite colour"
                ));
            }
            None => Vec3::ZERO,
        };
        let priority = d
            .priority
            .unwrap_or(0)
            .clamp(i32::MIN as i64, i32::MAX as i64) as i32;
        return Ok((
            Material::Dielectric {
                ior,
                absorption,
                priority,
            },
            warnings,
        ));
    }
    if let Some(t) = d.transmission.filter(|&t| t > 0.0) {
        warnings.push(format!(
            "transmission {t} below 0.5 ignored: the surface is opaque"
        ));
    }
    if metallic >= 0.5 && roughness < SMOOTH_ROUGHNESS {
        return Ok((Material::Mirror { reflectance: base }, warnings));
    }
    if base == Vec3::ZERO {
        return Ok((Material::Black, warnings));
    }
    let sigma = match d.schlick_sigma {
        Some(s) if s > 0.0 && s <= 1.0 => Some(s as f32),
        Some(s) => return Err(format!("extras.schlick_sigma {s} is not in (0, 1]")),
        None if roughness < 1.0 => Some(roughness.powi(4)),
        None => None,
    };
    match sigma {
        Some(s) => {
            if s < schlick::SIGMA_MIN {
                warnings.push(format!(
                    "Schlick sigma {s} (roughness {roughness}) raised to {}",
                    schlick::SIGMA_MIN
                ));
            }
            let sigma = s.max(schlick::SIGMA_MIN);
            Ok((Material::Schlick { color: base, sigma }, warnings))
        }
        None => Ok((Material::Lambert { albedo: base }, warnings)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn map(d: MaterialDesc) -> Material {
        map_material(&d).unwrap().0
    }

    #[test]
    fn absent_factors_take_the_gltf_defaults() {
        // metallic 1, roughness 1: a rough metal, i.e. a Lambertian receiver of colour 1.
        assert_eq!(
            map(MaterialDesc::default()),
            Material::Lambert { albedo: Vec3::ONE }
        );
        // A Blender mirror: only roughness 0 written, metallic defaults to 1.
        let m = map(MaterialDesc {
            roughness: Some(0.0),
            ..Default::default()
        });
        assert_eq!(
            m,
            Material::Mirror {
                reflectance: Vec3::ONE
            }
        );
        // A Blender floor: metallic 0 written, roughness default 1.
        let m = map(MaterialDesc {
            metallic: Some(0.0),
            base_color: Some(Vec3::splat(0.8)),
            ..Default::default()
        });
        assert_eq!(
            m,
            Material::Lambert {
                albedo: Vec3::splat(0.8)
            }
        );
    }

    #[test]
    fn mapping_order_and_values() {
        let glass = map(MaterialDesc {
            transmission: Some(1.0),
            roughness: Some(0.0),
            ..Default::default()
        });
        assert_eq!(
            glass,
            Material::Dielectric {
                ior: 1.5,
                absorption: Vec3::ZERO,
                priority: 0
            }
        );
        // Transmission wins over metal.
        let m = map(MaterialDesc {
            transmission: Some(0.5),
            metallic: Some(1.0),
            roughness: Some(0.0),
            ior: Some(1.36),
            attenuation: Some((Vec3::new(0.5, 0.25, 1.0), 2.0)),
            priority: Some(-3),
            ..Default::default()
        });
        let Material::Dielectric {
            ior,
            absorption,
            priority,
        } = m
        else {
            panic!("{m:?}")
        };
        assert_eq!((ior, priority), (1.36, -3));
        let expect = Vec3::new(2f32.ln() / 2.0, 4f32.ln() / 2.0, 0.0);
        assert!((absorption - expect).length() < 1e-6);
        // Below one half it is not a dielectric.
        let d = MaterialDesc {
            transmission: Some(0.4),
            roughness: Some(0.0),
            ..Default::default()
        };
        let (m, w) = map_material(&d).unwrap();
        assert!(matches!(m, Material::Mirror { .. }));
        assert_eq!(w.len(), 1, "partial transmission is reported");
        // Glossy non-metal: sigma = roughness^4.
        let m = map(MaterialDesc {
            metallic: Some(0.0),
            roughness: Some(0.5),
            ..Default::default()
        });
        assert_eq!(
            m,
            Material::Schlick {
                color: Vec3::ONE,
                sigma: 0.0625
            }
        );
        // schlick_sigma wins over roughness 1.
        let m = map(MaterialDesc {
            metallic: Some(0.0),
            schlick_sigma: Some(0.2),
            base_color: Some(Vec3::splat(0.5)),
            ..Default::default()
        });
        assert_eq!(
            m,
            Material::Schlick {
                color: Vec3::splat(0.5),
                sigma: 0.2
            }
        );
        // A zero base colour absorbs everything.
        let m = map(MaterialDesc {
            metallic: Some(0.0),
            base_color: Some(Vec3::ZERO),
            ..Default::default()
        });
        assert_eq!(m, Material::Black);
        // Rough metal: a receiver.
        let m = map(MaterialDesc {
            roughness: Some(0.3),
            ..Default::default()
        });
        assert!(matches!(m, Material::Schlick { .. }));
    }

    #[test]
    fn bad_sigma_is_an_error_and_rough_glass_a_warning() {
        assert!(
            map_material(&MaterialDesc {
                schlick_sigma: Some(0.0),
                ..Default::default()
            })
            .is_err()
        );
        assert!(
            map_material(&MaterialDesc {
                schlick_sigma: Some(1.5),
                ..Default::default()
            })
            .is_err()
        );
        let (_, w) = map_material(&MaterialDesc {
            transmission: Some(1.0),
            ..Default::default()
        })
        .unwrap();
        assert_eq!(w.len(), 1);
    }

    #[test]
    fn brdf_applies_the_vertex_colour_and_is_zero_for_specular() {
        let l = Material::Lambert {
            albedo: Vec3::splat(0.5),
        };
        let c = Vec3::new(1.0, 0.5, 0.0);
        let f = l.brdf(Vec3::Y, Vec3::Y, Vec3::Y, c);
        assert!((f - Vec3::new(0.5, 0.25, 0.0) / std::f32::consts::PI).length() < 1e-7);
        let m = Material::Mirror {
            reflectance: Vec3::ONE,
        };
        assert_eq!(m.brdf(Vec3::Y, Vec3::Y, Vec3::Y, Vec3::ONE), Vec3::ZERO);
        assert!(m.is_specular() && !m.receives_caustics());
        assert!(!Material::Black.receives_caustics() && !Material::Black.is_specular());
    }
}

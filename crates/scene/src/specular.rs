//! Specular scattering, one model for both directions: what a perfect mirror or a smooth
//! dielectric does to a photon or an eye ray arriving along `d`. The photon tracer follows one
//! branch (Russian roulette on Fresnel), the eye tracer follows both, and ray differentials are
//! transferred through the branch they belong to, so light paths and camera paths cannot
//! disagree about a surface (pbrt's `BSDF::Sample_f` serves its path tracer, light tracer and
//! photon pass the same way).
//!
//! The shading-normal rule, the same for mirrors and glass: the interaction is computed about
//! the interpolated (shading) normal, turned to the side of the geometric surface the ray comes
//! from; where that normal faces away from the ray, or where a branch it gives would leave on
//! the wrong side of the geometric surface (a reflection into the solid, a refraction that does
//! not cross; both happen near silhouettes of smooth meshes), the whole interaction, Fresnel
//! term and both directions, is computed about the geometric normal instead. So every branch
//! leaves on the side it must and the weights of a dielectric always sum to one.

use glam::Vec3;

use crate::RayDifferential;
use crate::dielectric::{fresnel, refract_dot};
use crate::medium::{Crossing, Interface, Medium, MediumStack};
use crate::mirror::reflect_dot;
use crate::{Hit, Material, reflect};

/// One outgoing branch of a specular interaction.
#[derive(Clone, Copy, Debug)]
pub struct Branch {
    /// Unit travel direction.
    pub direction: Vec3,
    /// Fraction of the incoming power (or radiance) it carries: the mirror's reflectance, or
    /// Fresnel's F for a dielectric's reflection and 1 - F for its refraction.
    pub weight: Vec3,
    /// The unit normal the direction was computed about, facing the side the ray came from.
    pub normal: Vec3,
    /// Whether `normal` is the interpolated one (it varies over the surface, which ray
    /// differentials account for) or the flat geometric one.
    pub shading: bool,
    /// eta_i / eta_t for a refraction (which crosses into [`Boundary::through`]); None for a
    /// reflection.
    pub eta: Option<f32>,
}

impl Branch {
    /// The ray differential of this branch (Igehy 1999) for a ray that arrived along unit `d`
    /// with `at_hit` its differential at the hit (derivatives of the hit point and of `d`), and
    /// `dn` the derivatives of the unit shading normal along `at_hit.dp` (see
    /// `Scene::shading_normal_derivatives`; not used when the branch took the geometric normal,
    /// which does not vary over a triangle). None when it is not finite (a refraction at the
    /// critical angle).
    pub fn differential(
        &self,
        d: Vec3,
        at_hit: &RayDifferential,
        hit: &Hit,
        dn: [Vec3; 2],
    ) -> Option<RayDifferential> {
        let n = self.normal;
        // The derivatives of the normal this branch used, which may be the flipped one.
        let dn = if !self.shading {
            [Vec3::ZERO; 2]
        } else if n.dot(hit.shading_normal) < 0.0 {
            dn.map(|v| -v)
        } else {
            dn
        };
        let dd = match self.eta {
            None => [0, 1].map(|i| {
                let ddn = at_hit.dd[i].dot(n) + d.dot(dn[i]);
                at_hit.dd[i] - 2.0 * (d.dot(n) * dn[i] + ddn * n)
            }),
            Some(eta) => {
                let cos_i = -d.dot(n);
                let cos_t = -self.direction.dot(n);
                [0, 1].map(|i| {
                    let dcos_i = -(at_hit.dd[i].dot(n) + d.dot(dn[i]));
                    let dcos_t = eta * eta * cos_i * dcos_i / cos_t;
                    eta * at_hit.dd[i] + (eta * dcos_i - dcos_t) * n + (eta * cos_i - cos_t) * dn[i]
                })
            }
        };
        let out = RayDifferential { dp: at_hit.dp, dd };
        out.is_finite().then_some(out)
    }
}

/// What a specular surface does to an arriving ray.
#[derive(Clone, Copy, Debug)]
pub enum Scattering {
    /// A false interface (the surface of a solid inside a medium of higher priority): the ray
    /// goes straight on, with no bounce, having made this crossing.
    Pass { crossing: Crossing },
    /// A perfect mirror: one reflected branch.
    Mirror(Branch),
    /// A real dielectric boundary.
    Dielectric(Boundary),
}

/// The two branches at a real dielectric boundary.
#[derive(Clone, Copy, Debug)]
pub struct Boundary {
    /// Weight F (1 under total internal reflection).
    pub reflected: Branch,
    /// Weight 1 - F; None under total internal reflection.
    pub refracted: Option<Branch>,
    /// F: the probability with which a photon follows the reflection.
    pub fresnel: f32,
    /// The crossing into the far side, where the refracted branch travels (the reflected one
    /// stays in the media it came in).
    pub crossing: Crossing,
}

impl Boundary {
    /// The branch a photon follows, for `u` uniform in [0, 1): the reflection with probability
    /// F, so the photon keeps its power (the weight divided by the probability is one).
    pub fn choose(&self, u: f32) -> &Branch {
        match &self.refracted {
            Some(t) if u >= self.fresnel => t,
            _ => &self.reflected,
        }
    }

    /// The media a branch of this boundary travels in, for a path that arrived in `before`.
    pub fn media(&self, branch: &Branch, before: &MediumStack) -> MediumStack {
        if branch.eta.is_some() {
            before.crossed(&self.crossing)
        } else {
            *before
        }
    }

    /// [`Boundary::media`] in place: `media` becomes the media `branch` travels in.
    pub fn follow(&self, branch: &Branch, media: &mut MediumStack) {
        if branch.eta.is_some() {
            media.cross(&self.crossing);
        }
    }
}

/// The specular interaction at `hit` for a ray travelling along unit `d` in `media`; None
/// when the material is not specular (a receiver, or black).
pub fn scatter(material: &Material, hit: &Hit, d: Vec3, media: &MediumStack) -> Option<Scattering> {
    match *material {
        Material::Mirror { reflectance } => Some(Scattering::Mirror(mirror(reflectance, hit, d))),
        Material::Dielectric {
            ior,
            absorption,
            priority,
        } => {
            let medium = Medium {
                material: hit.material,
                ior,
                absorption,
                priority,
            };
            let (crossing, interface) = crossing(medium, hit, d, media);
            match interface {
                Interface::False => Some(Scattering::Pass { crossing }),
                Interface::True { eta_i, eta_t } => {
                    Some(dielectric(hit, d, eta_i, eta_t, crossing))
                }
            }
        }
        _ => None,
    }
}

/// The crossing of the surface of `medium`'s solid at `hit` by a ray along `d` in `media`, and
/// whether it is a real boundary there.
#[inline(always)]
pub fn crossing(medium: Medium, hit: &Hit, d: Vec3, media: &MediumStack) -> (Crossing, Interface) {
    // Outward geometric normals: travelling against one enters the solid.
    let entering = d.dot(hit.geometric_normal) < 0.0;
    let interface = media.interface(&medium, entering);
    let crossing = if entering {
        Crossing::Enter(medium)
    } else {
        Crossing::Exit(hit.material)
    };
    (crossing, interface)
}

/// A perfect mirror's reflection at `hit` of a ray along unit `d`: [`scatter`]'s for
/// [`Material::Mirror`], which a caller that meets only mirrors can have inline.
#[inline(always)]
pub fn mirror(reflectance: Vec3, hit: &Hit, d: Vec3) -> Branch {
    let (normal, shading) = facing_normal(hit, d);
    let mut r = reflect(d, normal);
    let ng = facing(hit.geometric_normal, -d);
    let (normal, shading) = if r.dot(ng) > 0.0 {
        (normal, shading)
    } else {
        r = reflect(d, ng);
        (ng, false)
    };
    Branch {
        direction: r,
        weight: reflectance,
        normal,
        shading,
        eta: None,
    }
}

/// Both branches at a real boundary from index `eta_i` into `eta_t`.
fn dielectric(hit: &Hit, d: Vec3, eta_i: f32, eta_t: f32, crossing: Crossing) -> Scattering {
    let Refraction {
        reflected,
        refracted,
        fresnel,
        normal,
        shading,
    } = refraction(hit, d, eta_i, eta_t);
    let branch = |direction, weight: f32, eta| Branch {
        direction,
        weight: Vec3::splat(weight),
        normal,
        shading,
        eta,
    };
    Scattering::Dielectric(Boundary {
        reflected: branch(reflected, fresnel, None),
        refracted: refracted.map(|t| branch(t, 1.0 - fresnel, Some(eta_i / eta_t))),
        fresnel,
        crossing,
    })
}

/// The directions and the Fresnel term of a real dielectric boundary: all a photon takes of
/// its [`Boundary`] (the photon tracer has it inline, without the branches' weights and
/// normals).
#[derive(Clone, Copy, Debug)]
pub struct Refraction {
    pub reflected: Vec3,
    /// None under total internal reflection.
    pub refracted: Option<Vec3>,
    /// F (1 under total internal reflection).
    pub fresnel: f32,
    /// The normal both were computed about (see the module), and whether it is the shading one.
    pub normal: Vec3,
    pub shading: bool,
}

/// [`Refraction`] at `hit` for a ray along unit `d` from index `eta_i` into `eta_t`.
#[inline(always)]
pub fn refraction(hit: &Hit, d: Vec3, eta_i: f32, eta_t: f32) -> Refraction {
    let eta = eta_i / eta_t;
    let ng = facing(hit.geometric_normal, -d);
    let about = |n: Vec3| {
        // One product for the reflection, the refraction and the cosine (`reflect` and
        // `refract` each formed it again: the same number).
        let dn = d.dot(n);
        (
            reflect_dot(d, n, dn),
            refract_dot(d, n, dn, eta),
            (-dn).clamp(0.0, 1.0),
        )
    };
    let (mut normal, mut shading) = facing_normal(hit, d);
    let (mut r, mut t, mut cos_i) = about(normal);
    if shading && (r.dot(ng) <= 0.0 || t.is_some_and(|t| t.dot(ng) >= 0.0)) {
        (normal, shading) = (ng, false);
        (r, t, cos_i) = about(ng);
    }
    let fresnel = if t.is_some() {
        fresnel(cos_i, eta_i, eta_t)
    } else {
        1.0
    };
    Refraction {
        reflected: r,
        refracted: t,
        fresnel,
        normal,
        shading,
    }
}

/// The shading normal turned to the side of the geometric surface the ray comes from, or the
/// geometric normal when the shading normal faces away from the ray; and which it is.
fn facing_normal(hit: &Hit, d: Vec3) -> (Vec3, bool) {
    let ng = facing(hit.geometric_normal, -d);
    let ns = facing(hit.shading_normal, ng);
    if -d.dot(ns) > 0.0 {
        (ns, true)
    } else {
        (ng, false)
    }
}

/// `v` flipped, if needed, to lie on the side of `towards`.
pub fn facing(v: Vec3, towards: Vec3) -> Vec3 {
    if v.dot(towards) < 0.0 { -v } else { v }
}

/// Beer's law: the fraction of power (per channel) left after `distance` in the medium a path
/// is in (one in air or a clear medium).
pub fn transmittance(media: &MediumStack, distance: f32) -> Vec3 {
    match media.current() {
        Some(m) if m.absorption != Vec3::ZERO => (-m.absorption * distance).exp(),
        _ => Vec3::ONE,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec2;

    fn hit(geometric: Vec3, shading: Vec3, material: u32) -> Hit {
        Hit {
            t: 1.0,
            position: Vec3::ZERO,
            geometric_normal: geometric,
            shading_normal: shading,
            barycentrics: Vec2::ZERO,
            primitive: 0,
            material,
            color: Vec3::ONE,
            error: 0.0,
            triangle: 0,
            convex: crate::convex::NOT_CONVEX,
        }
    }

    fn glass(ior: f32) -> Material {
        Material::Dielectric {
            ior,
            absorption: Vec3::ZERO,
            priority: 0,
        }
    }

    fn unit(x: f32, y: f32, z: f32) -> Vec3 {
        Vec3::new(x, y, z).normalize()
    }

    #[test]
    fn mirror_reflects_about_the_shading_normal_with_its_reflectance() {
        let m = Material::Mirror {
            reflectance: Vec3::new(0.9, 0.5, 0.1),
        };
        let n = unit(0.1, 1.0, 0.0);
        let d = unit(1.0, -1.0, 0.3);
        // Either orientation of the normals gives the same reflection.
        for s in [1.0, -1.0] {
            let h = hit(Vec3::Y * s, n * s, 0);
            let Some(Scattering::Mirror(b)) = scatter(&m, &h, d, &MediumStack::new()) else {
                panic!("not a mirror");
            };
            assert_eq!(b.direction, reflect(d, n));
            assert_eq!(b.weight, Vec3::new(0.9, 0.5, 0.1));
            assert!(b.shading && b.eta.is_none());
            assert!(b.normal.dot(-d) > 0.0);
        }
    }

    #[test]
    fn receivers_do_not_scatter_specularly() {
        let h = hit(Vec3::Y, Vec3::Y, 0);
        for m in [
            Material::Black,
            Material::Lambert { albedo: Vec3::ONE },
            Material::Schlick {
                color: Vec3::ONE,
                sigma: 0.1,
            },
        ] {
            assert!(scatter(&m, &h, -Vec3::Y, &MediumStack::new()).is_none());
        }
    }

    #[test]
    fn dielectric_weights_sum_to_one_and_refraction_obeys_snell() {
        let h = hit(Vec3::Y, Vec3::Y, 3);
        for theta in [0.0f32, 0.3, 0.9, 1.4, 1.55] {
            let d = Vec3::new(theta.sin(), -theta.cos(), 0.0);
            let air = MediumStack::new();
            let Some(Scattering::Dielectric(
                b @ Boundary {
                    reflected,
                    refracted: Some(t),
                    fresnel: f,
                    ..
                },
            )) = scatter(&glass(1.5), &h, d, &air)
            else {
                panic!("no refraction entering glass");
            };
            assert_eq!(reflected.weight.x + t.weight.x, 1.0);
            assert_eq!(reflected.weight.x, f);
            assert!((theta.sin() - 1.5 * t.direction.x).abs() < 1e-6);
            assert!(t.direction.y < 0.0 && reflected.direction.y > 0.0);
            // The refracted branch is inside the glass, the reflected one still in air.
            assert_eq!(b.media(&t, &air).current().map(|m| m.material), Some(3));
            assert!(b.media(&reflected, &air).current().is_none());
            assert_eq!(t.eta, Some(1.0 / 1.5));
        }
    }

    #[test]
    fn total_internal_reflection_has_one_branch_of_weight_one() {
        let inside = {
            let mut m = MediumStack::new();
            m.enter(Medium {
                material: 0,
                ior: 1.5,
                absorption: Vec3::ZERO,
                priority: 0,
            });
            m
        };
        // Leaving the glass through its top face (outward normal +y) at 60 degrees.
        let h = hit(Vec3::Y, Vec3::Y, 0);
        let d = Vec3::new(60f32.to_radians().sin(), 60f32.to_radians().cos(), 0.0);
        let s = scatter(&glass(1.5), &h, d, &inside).unwrap();
        let Scattering::Dielectric(b) = s else {
            panic!("expected a boundary: {s:?}");
        };
        let Boundary {
            reflected,
            refracted: None,
            fresnel,
            ..
        } = b
        else {
            panic!("expected total internal reflection: {b:?}");
        };
        assert_eq!(fresnel, 1.0);
        assert_eq!(reflected.weight, Vec3::ONE);
        assert!(reflected.direction.y < 0.0);
        // Whatever the random number, the photon is reflected.
        assert_eq!(b.choose(0.999).direction, reflected.direction);
    }

    #[test]
    fn a_false_interface_passes_straight_on() {
        let mut media = MediumStack::new();
        media.enter(Medium {
            material: 0,
            ior: 1.5,
            absorption: Vec3::ZERO,
            priority: 2,
        });
        let liquid = Material::Dielectric {
            ior: 1.36,
            absorption: Vec3::ONE,
            priority: 1,
        };
        let h = hit(Vec3::Y, Vec3::Y, 1);
        let Some(Scattering::Pass { crossing }) = scatter(&liquid, &h, -Vec3::Y, &media) else {
            panic!("expected a false interface");
        };
        let after = media.crossed(&crossing);
        assert!(after.contains(1) && after.contains(0));
        assert_eq!(after.current().map(|m| m.material), Some(0));
    }

    #[test]
    fn photons_follow_reflection_with_probability_fresnel() {
        let h = hit(Vec3::Y, Vec3::Y, 0);
        let d = unit(1.0, -1.0, 0.0);
        let Some(Scattering::Dielectric(b)) = scatter(&glass(1.5), &h, d, &MediumStack::new())
        else {
            panic!("not a boundary")
        };
        let n = 10_000;
        let reflected = (0..n)
            .filter(|&i| b.choose((i as f32 + 0.5) / n as f32).eta.is_none())
            .count();
        assert!((reflected as f32 / n as f32 - b.fresnel).abs() < 2.0 / n as f32);
    }

    #[test]
    fn at_a_silhouette_every_branch_leaves_on_its_side_and_the_weights_sum_to_one() {
        // Shading normals tilted as near a smooth sphere's silhouette, where the interpolated
        // normal differs from the facet's: sweep incidence angles and tilts, entering and
        // leaving, and check the one rule's promises.
        let mut fallbacks = 0;
        for tilt in [0.0f32, 0.05, 0.2, 0.5, 1.0] {
            let ns = Vec3::new(tilt.sin(), tilt.cos(), 0.0);
            for i in 0..200 {
                let theta = -1.56 + 3.12 * i as f32 / 199.0;
                for (entering, sign) in [(true, -1.0f32), (false, 1.0)] {
                    let d = Vec3::new(theta.sin(), sign * theta.cos(), 0.0);
                    let mut media = MediumStack::new();
                    if !entering {
                        media.enter(Medium {
                            material: 0,
                            ior: 1.5,
                            absorption: Vec3::ZERO,
                            priority: 0,
                        });
                    }
                    let h = hit(Vec3::Y, ns, 0);
                    let Some(Scattering::Dielectric(Boundary {
                        reflected,
                        refracted,
                        fresnel,
                        ..
                    })) = scatter(&glass(1.5), &h, d, &media)
                    else {
                        panic!("not a boundary");
                    };
                    let ng = facing(Vec3::Y, -d);
                    assert!(reflected.direction.dot(ng) > 0.0, "reflection through");
                    assert!((reflected.direction.length() - 1.0).abs() < 1e-5);
                    let w = reflected.weight.x + refracted.map_or(0.0, |t| t.weight.x);
                    assert!((w - 1.0).abs() < 1e-6, "weights {w}");
                    assert!((0.0..=1.0).contains(&fresnel));
                    if let Some(t) = refracted {
                        assert!(t.direction.dot(ng) < 0.0, "refraction does not cross");
                        assert!(t.direction.is_finite());
                    }
                    if !reflected.shading {
                        fallbacks += 1;
                    }
                }
            }
        }
        assert!(fallbacks > 0, "the sweep never met a silhouette");
    }

    #[test]
    fn beer_law_per_channel_and_none_in_air() {
        let mut media = MediumStack::new();
        assert_eq!(transmittance(&media, 3.0), Vec3::ONE);
        media.enter(Medium {
            material: 0,
            ior: 1.36,
            absorption: Vec3::new(0.0, 1.0, 2.0),
            priority: 0,
        });
        let t = transmittance(&media, 0.5);
        assert_eq!(t.x, 1.0);
        assert!((t.y - (-0.5f32).exp()).abs() < 1e-7 && (t.z - (-1.0f32).exp()).abs() < 1e-7);
    }
}

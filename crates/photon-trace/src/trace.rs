//! Following one photon from the light through mirrors and dielectrics to the first
//! non-specular surface (the caustic map holds L S+ D paths only).

use glam::Vec3;
use scene::{Interface, Material, Medium, MediumStack, Ray, Scene, dielectric, reflect};

use crate::rng::PhotonRng;

/// The bounce cap: a safety net for paths trapped between specular surfaces.
pub const MAX_BOUNCES: u32 = 64;

/// A caustic photon before quantisation into the 20-byte record.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Caustic {
    pub position: Vec3,
    /// Normalised as in [`crate::emitter`].
    pub power: Vec3,
    /// Unit vector pointing away from the surface, towards where the photon came from.
    pub incoming: Vec3,
}

/// What became of a photon.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Fate {
    Stored(Caustic),
    /// Russian roulette, a black surface, or no power to begin with.
    Absorbed,
    Escaped,
    /// Landed on a receiver without a specular bounce first (direct light).
    Direct,
    Capped,
}

/// Russian roulette on the throughput (power relative to the emitted power): survive with
/// probability min(1, max channel) and divide by it, so the expected power is kept and the
/// surviving photons keep about the emitted power (photons of a map have similar powers).
fn roulette(power: &mut Vec3, emitted_max: f32, rng: &mut PhotonRng) -> bool {
    let q = (power.max_element() / emitted_max).min(1.0);
    if !(q > 0.0) {
        return false;
    }
    if q < 1.0 {
        if rng.next_f32() >= q {
            return false;
        }
        *power /= q;
    }
    true
}

/// Follows a photon leaving `origin` along unit `direction` with `power`.
pub fn trace_photon(
    scene: &Scene,
    origin: Vec3,
    direction: Vec3,
    power: Vec3,
    rng: &mut PhotonRng,
) -> Fate {
    let emitted_max = power.max_element();
    if !(emitted_max > 0.0) || !emitted_max.is_finite() {
        return Fate::Absorbed;
    }
    let mut power = power;
    let mut ray = Ray::new(origin, direction);
    let mut media = MediumStack::new();
    let mut specular_bounces = 0u32;
    for _ in 0..MAX_BOUNCES {
        let Some(hit) = scene.intersect(&ray) else {
            return Fate::Escaped;
        };
        // Beer's law over the distance travelled inside the current medium, per channel.
        let sigma = media.current().map_or(Vec3::ZERO, |m| m.absorption);
        if sigma != Vec3::ZERO {
            power *= (-sigma * hit.t).exp();
        }
        let d = ray.direction;
        let next = match *scene.material(&hit) {
            Material::Black => return Fate::Absorbed,
            Material::Lambert { .. } | Material::Schlick { .. } => {
                if specular_bounces == 0 {
                    return Fate::Direct;
                }
                return Fate::Stored(Caustic {
                    position: hit.position,
                    power,
                    incoming: -d,
                });
            }
            Material::Mirror { reflectance } => {
                power *= reflectance;
                if !roulette(&mut power, emitted_max, rng) {
                    return Fate::Absorbed;
                }
                mirror_direction(d, hit.shading_normal, hit.geometric_normal)
            }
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
                // Outward geometric normals: travelling against one enters the solid.
                let entering = d.dot(hit.geometric_normal) < 0.0;
                let cross = |media: &mut MediumStack| {
                    if entering {
                        media.enter(medium)
                    } else {
                        media.exit(hit.material)
                    }
                };
                let (eta_i, eta_t) = match media.interface(&medium, entering) {
                    Interface::False => {
                        // Inside a medium of higher priority: not a boundary, go straight on.
                        cross(&mut media);
                        ray = Ray::new(hit.spawn(d), d);
                        continue;
                    }
                    Interface::True { eta_i, eta_t } => (eta_i, eta_t),
                };
                if !roulette(&mut power, emitted_max, rng) {
                    return Fate::Absorbed;
                }
                let n_s = if hit.shading_normal.dot(d) < 0.0 {
                    hit.shading_normal
                } else {
                    -hit.shading_normal
                };
                let cos_i = (-d.dot(n_s)).clamp(0.0, 1.0);
                let f = dielectric::fresnel(cos_i, eta_i, eta_t);
                let refracted = if rng.next_f32() < f {
                    None
                } else {
                    dielectric::refract(d, n_s, eta_i / eta_t)
                };
                match refracted {
                    // Refraction must cross the (geometric) surface.
                    Some(t) if t.dot(hit.geometric_normal) * d.dot(hit.geometric_normal) > 0.0 => {
                        cross(&mut media);
                        t
                    }
                    // Reflection by Fresnel's choice or total internal reflection.
                    _ => mirror_direction(d, hit.shading_normal, hit.geometric_normal),
                }
            }
        };
        specular_bounces += 1;
        ray = Ray::new(hit.spawn(next), next);
    }
    Fate::Capped
}

/// Mirror reflection about the shading normal, or about the geometric normal when the shading
/// normal would send the photon through the surface.
fn mirror_direction(d: Vec3, shading: Vec3, geometric: Vec3) -> Vec3 {
    let r = reflect(d, shading);
    if r.dot(geometric) * d.dot(geometric) < 0.0 {
        r
    } else {
        reflect(d, geometric)
    }
}

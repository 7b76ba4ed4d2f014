//! The eye-ray integrator, Whitted style as in the paper: at a receiver, direct light from every
//! point and spot light with a shadow ray plus the caustic radiance estimate; at mirrors and
//! dielectrics, both the reflected and the refracted branch (Fresnel weighted) up to a depth
//! limit, attenuated by Beer's law inside absorbing media, with nested dielectrics decided by
//! the scene's `MediumStack`.
//!
//! Glass is opaque to shadow rays: light through glass reaches a receiver only through the
//! caustic map, as in the paper. Refraction does not scale radiance by (eta_t/eta_i)^2: the
//! photons carry flux, and for eye paths that start and end in air the factors cancel.

use glam::Vec3;
use photon_map::{NearestPhotons, PhotonMap};
use scene::{Hit, Interface, Material, Medium, MediumStack, Ray, Scene};

use crate::estimate::{EstimateSettings, radiance_estimate};
use crate::film::Sample;
use crate::stats::Counters;

/// How deep specular trees go and when a branch is too faint to follow.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TraceSettings {
    /// Mirror and dielectric bounces followed along one eye path.
    pub max_depth: u32,
    /// A branch whose throughput (largest channel) falls below this is not followed (Hall and
    /// Greenberg's adaptive tree depth): it can change a pixel by at most this fraction of a
    /// receiver's radiance.
    pub min_throughput: f32,
}

impl Default for TraceSettings {
    fn default() -> Self {
        TraceSettings {
            max_depth: 12,
            min_throughput: 1e-4,
        }
    }
}

/// The caustic map as the integrator uses it: the map, where its photons can be found, and the
/// estimate's parameters.
pub struct CausticMap<'a> {
    pub map: &'a PhotonMap,
    /// The map's bounding box grown by the maximum radius: no search outside it.
    pub lo: Vec3,
    pub hi: Vec3,
    pub estimate: EstimateSettings,
    pub power_scale: f32,
}

impl<'a> CausticMap<'a> {
    /// None for an empty map: then there is no caustic pass at all.
    pub fn new(map: &'a PhotonMap, estimate: EstimateSettings) -> Option<CausticMap<'a>> {
        let (lo, hi) = map.bounds()?;
        if map.is_empty() {
            return None;
        }
        let grow = Vec3::splat(estimate.max_radius);
        Some(CausticMap {
            map,
            lo: lo - grow,
            hi: hi + grow,
            estimate,
            power_scale: map.power_scale(),
        })
    }

    fn may_have_photons_near(&self, x: Vec3) -> bool {
        x.cmpge(self.lo).all() && x.cmple(self.hi).all()
    }
}

/// Scratch space of one thread.
pub struct ThreadState {
    pub nearest: NearestPhotons,
    pub counters: Counters,
}

impl ThreadState {
    pub fn new(nearest: usize) -> ThreadState {
        ThreadState {
            nearest: NearestPhotons::new(nearest.max(1)),
            counters: Counters::default(),
        }
    }
}

/// The integrator over one scene and (optionally) one caustic map.
pub struct Whitted<'a> {
    pub scene: &'a Scene,
    pub caustics: Option<CausticMap<'a>>,
    pub settings: TraceSettings,
}

impl Whitted<'_> {
    /// The radiance of one eye ray, split by layer.
    pub fn radiance(&self, ray: &Ray, st: &mut ThreadState) -> Sample {
        st.counters.eye_rays += 1;
        let mut out = Sample::default();
        self.trace(ray, Vec3::ONE, 0, MediumStack::new(), st, &mut out);
        out
    }

    fn trace(
        &self,
        ray: &Ray,
        mut throughput: Vec3,
        depth: u32,
        media: MediumStack,
        st: &mut ThreadState,
        out: &mut Sample,
    ) {
        let Some(hit) = self.scene.intersect(ray) else {
            return;
        };
        // Beer's law over the segment just travelled.
        if let Some(m) = media.current()
            && m.absorption != Vec3::ZERO
        {
            throughput *= (-m.absorption * hit.t).exp();
        }
        let wo = -ray.direction;
        match *self.scene.material(&hit) {
            Material::Black => {}
            Material::Lambert { .. } | Material::Schlick { .. } => {
                let (direct, caustic) = self.receiver(&hit, wo, st);
                out.direct += throughput * direct;
                out.caustic += throughput * caustic;
                if depth > 0 {
                    out.specular += throughput * (direct + caustic);
                }
            }
            Material::Mirror { reflectance } => {
                let n = facing(hit.shading_normal, wo);
                let d = scene::reflect(ray.direction, n);
                self.branch(&hit, d, throughput * reflectance, depth, media, st, out);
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
                let entering = ray.direction.dot(hit.geometric_normal) < 0.0;
                let mut through = media;
                if entering {
                    through.enter(medium);
                } else {
                    through.exit(hit.material);
                }
                match media.interface(&medium, entering) {
                    Interface::False => {
                        // Inside a medium of higher priority: straight on, no bounce.
                        self.branch(&hit, ray.direction, throughput, depth, through, st, out);
                    }
                    Interface::True { eta_i, eta_t } => {
                        let n = facing(hit.shading_normal, wo);
                        let cos_i = wo.dot(n);
                        let refracted = scene::dielectric::refract(ray.direction, n, eta_i / eta_t);
                        let f = if refracted.is_some() {
                            scene::dielectric::fresnel(cos_i, eta_i, eta_t)
                        } else {
                            1.0
                        };
                        let r = scene::reflect(ray.direction, n);
                        self.branch(&hit, r, throughput * f, depth, media, st, out);
                        if let Some(t) = refracted {
                            self.branch(&hit, t, throughput * (1.0 - f), depth, through, st, out);
                        }
                    }
                }
            }
        }
    }

    /// Follows a specular branch, unless it is too deep or too faint.
    #[allow(clippy::too_many_arguments)]
    fn branch(
        &self,
        hit: &Hit,
        direction: Vec3,
        throughput: Vec3,
        depth: u32,
        media: MediumStack,
        st: &mut ThreadState,
        out: &mut Sample,
    ) {
        if throughput.max_element() < self.settings.min_throughput {
            return;
        }
        if depth >= self.settings.max_depth {
            st.counters.depth_limit_hits += 1;
            return;
        }
        st.counters.specular_rays += 1;
        let ray = Ray::new(hit.spawn(direction), direction);
        self.trace(&ray, throughput, depth + 1, media, st, out);
    }

    /// Direct and caustic radiance leaving a receiver towards `wo`.
    fn receiver(&self, hit: &Hit, wo: Vec3, st: &mut ThreadState) -> (Vec3, Vec3) {
        let material = self.scene.material(hit);
        // Two-sided receivers: work on the side the viewer is on.
        let ng = facing(hit.geometric_normal, wo);
        let n = facing(hit.shading_normal, ng);
        let x = hit.position;
        let mut direct = Vec3::ZERO;
        for light in &self.scene.lights {
            let to_light = light.position - x;
            let dist2 = to_light.length_squared();
            if dist2 <= 0.0 {
                continue;
            }
            let wi = to_light / dist2.sqrt();
            let cos = n.dot(wi);
            if cos <= 0.0 || ng.dot(wi) <= 0.0 {
                continue;
            }
            let intensity = light.radiant_intensity(-wi);
            if intensity == Vec3::ZERO {
                continue;
            }
            let origin = hit.spawn(wi);
            let seg = light.position - origin;
            let len = seg.length();
            st.counters.shadow_rays += 1;
            if self
                .scene
                .occluded(&Ray::segment(origin, seg / len, len * (1.0 - 1e-5)))
            {
                continue;
            }
            direct += material.brdf(n, wo, wi, hit.color) * intensity * (cos / dist2);
        }
        let mut caustic = Vec3::ZERO;
        if let Some(c) = &self.caustics
            && material.receives_caustics()
        {
            if c.may_have_photons_near(x) {
                let r = c.estimate.max_radius;
                c.map.locate(x, r * r, &mut st.nearest);
                let e =
                    radiance_estimate(x, n, st.nearest.found(), &c.estimate, c.power_scale, |wp| {
                        material.brdf(n, wo, wp, hit.color)
                    });
                st.counters.photon_lookups += 1;
                st.counters.photons_found += e.found as u64;
                st.counters.radius_sum += e.radius as f64;
                caustic = e.radiance;
            } else {
                st.counters.lookups_skipped += 1;
            }
        }
        (direct, caustic)
    }
}

/// `v` flipped, if needed, to lie on the side of `towards`.
fn facing(v: Vec3, towards: Vec3) -> Vec3 {
    if v.dot(towards) < 0.0 { -v } else { v }
}

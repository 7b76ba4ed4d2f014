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
        let path = Path {
            throughput: Vec3::ONE,
            depth: 0,
            bounced: false,
            media: MediumStack::new(),
        };
        self.trace(ray, path, st, &mut out);
        out
    }

    fn trace(&self, ray: &Ray, mut path: Path, st: &mut ThreadState, out: &mut Sample) {
        let Some(hit) = self.scene.intersect(ray) else {
            return;
        };
        // Beer's law over the segment just travelled.
        if let Some(m) = path.media.current()
            && m.absorption != Vec3::ZERO
        {
            path.throughput *= (-m.absorption * hit.t).exp();
        }
        let throughput = path.throughput;
        let wo = -ray.direction;
        match *self.scene.material(&hit) {
            Material::Black => {}
            Material::Lambert { .. } | Material::Schlick { .. } => {
                out.receiver |= path.depth == 0; // the eye ray's first hit (the `receiver` mask)
                let (direct, caustic) = self.receiver(&hit, wo, st);
                out.direct += throughput * direct;
                out.caustic += throughput * caustic;
                if path.bounced {
                    out.specular += throughput * (direct + caustic);
                }
            }
            Material::Mirror { reflectance } => {
                let d = mirror_direction(ray.direction, hit.shading_normal, hit.geometric_normal);
                self.branch(&hit, d, path.bounce(reflectance, path.media), st, out);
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
                let mut through = path.media;
                if entering {
                    through.enter(medium);
                } else {
                    through.exit(hit.material);
                }
                match path.media.interface(&medium, entering) {
                    Interface::False => {
                        // Inside a medium of higher priority: straight on, no bounce.
                        let straight = Path {
                            media: through,
                            depth: path.depth + 1,
                            ..path
                        };
                        self.branch(&hit, ray.direction, straight, st, out);
                    }
                    Interface::True { eta_i, eta_t } => {
                        let n = facing(hit.shading_normal, wo);
                        let cos_i = wo.dot(n);
                        let refracted = refract_direction(
                            ray.direction,
                            n,
                            hit.geometric_normal,
                            eta_i / eta_t,
                        );
                        let f = if refracted.is_some() {
                            scene::dielectric::fresnel(cos_i, eta_i, eta_t)
                        } else {
                            1.0
                        };
                        let r = mirror_direction(ray.direction, n, hit.geometric_normal);
                        self.branch(&hit, r, path.bounce(Vec3::splat(f), path.media), st, out);
                        if let Some(t) = refracted {
                            let next = path.bounce(Vec3::splat(1.0 - f), through);
                            self.branch(&hit, t, next, st, out);
                        }
                    }
                }
            }
        }
    }

    /// Follows a specular branch (`path` already describes it after the hit), unless it is
    /// too deep or too faint.
    fn branch(
        &self,
        hit: &Hit,
        direction: Vec3,
        path: Path,
        st: &mut ThreadState,
        out: &mut Sample,
    ) {
        if path.throughput.max_element() < self.settings.min_throughput {
            return;
        }
        if path.depth > self.settings.max_depth {
            st.counters.depth_limit_hits += 1;
            return;
        }
        st.counters.specular_rays += 1;
        let ray = Ray::new(hit.spawn(direction), direction);
        self.trace(&ray, path, st, out);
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
                let constant = match material {
                    // A Lambertian f_r does not depend on w_p: evaluate it once.
                    Material::Lambert { .. } => Some(material.brdf(n, wo, n, hit.color)),
                    _ => None,
                };
                let e = radiance_estimate(
                    n,
                    st.nearest.found(),
                    st.nearest.distances2(),
                    &c.estimate,
                    c.power_scale,
                    |wp| constant.unwrap_or_else(|| material.brdf(n, wo, wp, hit.color)),
                );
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

/// Reflection about the shading normal, or about the geometric one where the shading normal
/// would send the ray through the surface (as the photon tracer does).
fn mirror_direction(d: Vec3, shading: Vec3, geometric: Vec3) -> Vec3 {
    let r = scene::reflect(d, shading);
    if r.dot(geometric) * d.dot(geometric) < 0.0 {
        r
    } else {
        scene::reflect(d, geometric)
    }
}

/// Refraction about the shading normal, or about the geometric one where the shading normal
/// would keep the ray on the side it came from.
fn refract_direction(d: Vec3, shading: Vec3, geometric: Vec3, eta: f32) -> Option<Vec3> {
    let t = scene::dielectric::refract(d, shading, eta)?;
    if t.dot(geometric) * d.dot(geometric) > 0.0 {
        Some(t)
    } else {
        scene::dielectric::refract(d, geometric, eta)
    }
}

/// The state of an eye path at the start of a segment.
#[derive(Clone, Copy)]
struct Path {
    throughput: Vec3,
    /// Specular interactions so far (false interfaces included, so the depth limit holds).
    depth: u32,
    /// Whether a mirror or a real dielectric interface was met (the `specular` layer).
    bounced: bool,
    media: MediumStack,
}

impl Path {
    /// The path after a mirror or dielectric bounce of weight `weight`, in `media`.
    fn bounce(&self, weight: Vec3, media: MediumStack) -> Path {
        Path {
            throughput: self.throughput * weight,
            depth: self.depth + 1,
            bounced: true,
            media,
        }
    }
}

/// `v` flipped, if needed, to lie on the side of `towards`.
fn facing(v: Vec3, towards: Vec3) -> Vec3 {
    if v.dot(towards) < 0.0 { -v } else { v }
}

#[cfg(test)]
mod tests {
    use super::*;
    use scene::{Light, LightKind, TriangleDesc};
    use std::f32::consts::PI;

    fn tri(p: [Vec3; 3], material: u32, object: u32) -> TriangleDesc {
        TriangleDesc {
            positions: p,
            normals: None,
            colors: None,
            material,
            object,
        }
    }

    /// A closed axis-aligned box, counter-clockwise seen from outside (outward normals).
    fn cuboid(lo: Vec3, hi: Vec3, material: u32, object: u32) -> Vec<TriangleDesc> {
        let c = |x: usize, y: usize, z: usize| {
            Vec3::new([lo.x, hi.x][x], [lo.y, hi.y][y], [lo.z, hi.z][z])
        };
        let quads = [
            [c(0, 0, 0), c(0, 0, 1), c(0, 1, 1), c(0, 1, 0)], // -x
            [c(1, 0, 0), c(1, 1, 0), c(1, 1, 1), c(1, 0, 1)], // +x
            [c(0, 0, 0), c(1, 0, 0), c(1, 0, 1), c(0, 0, 1)], // -y
            [c(0, 1, 0), c(0, 1, 1), c(1, 1, 1), c(1, 1, 0)], // +y
            [c(0, 0, 0), c(0, 1, 0), c(1, 1, 0), c(1, 0, 0)], // -z
            [c(0, 0, 1), c(1, 0, 1), c(1, 1, 1), c(0, 1, 1)], // +z
        ];
        quads
            .iter()
            .flat_map(|q| {
                [
                    tri([q[0], q[1], q[2]], material, object),
                    tri([q[0], q[2], q[3]], material, object),
                ]
            })
            .collect()
    }

    fn floor(material: u32) -> Vec<TriangleDesc> {
        let (a, b, c, d) = (
            Vec3::new(-3.0, 0.0, -3.0),
            Vec3::new(-3.0, 0.0, 3.0),
            Vec3::new(3.0, 0.0, 3.0),
            Vec3::new(3.0, 0.0, -3.0),
        );
        vec![tri([a, b, c], material, 0), tri([a, c, d], material, 0)]
    }

    fn point(position: Vec3, i: f32) -> Light {
        Light {
            name: "l".into(),
            position,
            intensity: Vec3::splat(i),
            kind: LightKind::Point,
        }
    }

    fn scene(tris: Vec<TriangleDesc>, materials: Vec<Material>, lights: Vec<Light>) -> Scene {
        Scene::from_triangles(
            std::path::Path::new("test"),
            tris,
            materials,
            lights,
            vec![],
        )
        .unwrap()
    }

    fn radiance(scene: &Scene, origin: Vec3, dir: Vec3) -> Sample {
        let w = Whitted {
            scene,
            caustics: None,
            settings: TraceSettings::default(),
        };
        let mut st = ThreadState::new(10);
        w.radiance(&Ray::new(origin, dir.normalize()), &mut st)
    }

    #[test]
    fn direct_light_on_a_lambertian_floor() {
        let light = Vec3::new(0.7, 1.3, -0.4);
        let s = scene(
            floor(0),
            vec![Material::Lambert {
                albedo: Vec3::new(0.5, 0.25, 1.0),
            }],
            vec![point(light, 2.0)],
        );
        let p = Vec3::new(0.2, 0.0, 0.3);
        let eye = Vec3::new(-1.0, 2.0, 2.0);
        let l = radiance(&s, eye, p - eye);
        let d = light - p;
        let e = 2.0 * d.y / d.length().powi(3);
        let expect = Vec3::new(0.5, 0.25, 1.0) / PI * e;
        assert!((l.direct - expect).abs().max_element() < 1e-5 * expect.max_element());
        assert_eq!(l.caustic, Vec3::ZERO);
        assert_eq!(l.specular, Vec3::ZERO, "seen directly");
        // From below, the two-sided floor is lit only on the light's side.
        let under = radiance(&s, Vec3::new(0.2, -1.0, 0.3), Vec3::Y);
        assert_eq!(under.beauty(), Vec3::ZERO);
    }

    #[test]
    fn glass_casts_a_dark_shadow_in_the_direct_term() {
        let mut tris = floor(0);
        tris.extend(cuboid(
            Vec3::new(-0.3, 0.5, -0.3),
            Vec3::new(0.3, 0.6, 0.3),
            1,
            1,
        ));
        let s = scene(
            tris,
            vec![
                Material::Lambert { albedo: Vec3::ONE },
                Material::Dielectric {
                    ior: 1.5,
                    absorption: Vec3::ZERO,
                    priority: 0,
                },
            ],
            vec![point(Vec3::new(0.0, 2.0, 0.0), 1.0)],
        );
        // Looked at from the side (not through the glass): the point under the slab is dark.
        let eye = Vec3::new(2.0, 0.2, 0.0);
        let l = radiance(&s, eye, Vec3::ZERO - eye);
        assert_eq!(l.direct, Vec3::ZERO);
        let lit = radiance(&s, eye, Vec3::new(-1.0, 0.0, 0.0) - eye);
        assert!(lit.direct.x > 0.0);
    }

    /// Looking straight down through an absorbing glass slab at a floor point lit from the side:
    /// L = L_floor (1-F)^2 T / (1 - F^2 T^2), T = exp(-sigma d), F = ((n-1)/(n+1))^2, the sum of
    /// the transmitted branch and its internal reflections.
    #[test]
    fn fresnel_and_beer_through_a_slab() {
        let sigma = Vec3::new(0.0, 1.0, 4.0);
        let thickness = 0.2;
        let mut tris = floor(0);
        tris.extend(cuboid(
            Vec3::new(-0.3, 0.5, -0.3),
            Vec3::new(0.3, 0.5 + thickness, 0.3),
            1,
            1,
        ));
        let light = Vec3::new(2.0, 0.3, 0.0);
        let materials = vec![
            Material::Lambert {
                albedo: Vec3::splat(0.8),
            },
            Material::Dielectric {
                ior: 1.5,
                absorption: sigma,
                priority: 0,
            },
        ];
        let s = scene(tris, materials, vec![point(light, 3.0)]);
        // Off the quads' diagonals: the scene's ray casting can miss a ray through a shared edge.
        let p = Vec3::new(0.1, 0.0, -0.05);
        let eye = p + Vec3::new(0.0, 2.0, 0.0);
        let l = radiance(&s, eye, -Vec3::Y);
        let d = light - p;
        let floor_l = 0.8 / PI * 3.0 * d.y / d.length().powi(3);
        let f = 0.04f32;
        for c in 0..3 {
            let t = (-sigma[c] * thickness).exp();
            let expect = floor_l * (1.0 - f).powi(2) * t / (1.0 - f * f * t * t);
            assert!(
                (l.direct[c] - expect).abs() < 1e-4 * floor_l,
                "channel {c}: {} vs {expect}",
                l.direct[c]
            );
        }
        assert_eq!(l.specular, l.beauty(), "all of it came through the glass");
    }

    #[test]
    fn mirror_reflects_with_its_reflectance() {
        let mut tris = floor(0);
        // A vertical mirror at x = -1 facing +x.
        let (a, b, c, d) = (
            Vec3::new(-1.0, 0.0, -1.0),
            Vec3::new(-1.0, 0.0, 1.0),
            Vec3::new(-1.0, 2.0, 1.0),
            Vec3::new(-1.0, 2.0, -1.0),
        );
        tris.push(tri([a, b, c], 1, 1));
        tris.push(tri([a, c, d], 1, 1));
        let materials = vec![
            Material::Lambert { albedo: Vec3::ONE },
            Material::Mirror {
                reflectance: Vec3::new(0.9, 0.5, 0.1),
            },
        ];
        let s = scene(tris, materials, vec![point(Vec3::new(0.0, 1.0, 0.0), 1.0)]);
        // Eye at (0.5, 1, 0) looking at the mirror point (-1, 0.5, 0): the reflected ray goes on
        // to the floor point mirrored: the image of the eye is (-2.5, 1, 0), the line from it
        // through (-1, 0.5, 0) meets y = 0 at x = 0.5.
        let eye = Vec3::new(0.5, 1.0, 0.0);
        let l = radiance(&s, eye, Vec3::new(-1.0, 0.5, 0.0) - eye);
        // The floor is Lambertian: p seen from straight above has the radiance the mirror shows.
        let direct = radiance(&s, Vec3::new(0.5, 0.3, 0.0), -Vec3::Y);
        let expect = direct.direct * Vec3::new(0.9, 0.5, 0.1);
        assert!(
            (l.direct - expect).abs().max_element() < 1e-5,
            "{} {}",
            l.direct,
            expect
        );
        assert_eq!(l.specular, l.beauty());
    }

    #[test]
    fn no_search_where_the_map_has_no_photon_within_r() {
        let s = scene(
            floor(0),
            vec![Material::Lambert { albedo: Vec3::ONE }],
            vec![point(Vec3::new(0.0, 1.0, 0.0), 1.0)],
        );
        // Photons only around (1, 0, 1).
        let photons: Vec<photon_map::Photon> = (0..50)
            .map(|i| {
                let a = i as f32 * 0.7;
                photon_map::Photon::new(
                    Vec3::new(1.0 + 0.05 * a.cos(), 0.0, 1.0 + 0.05 * a.sin()),
                    Vec3::ONE,
                    Vec3::Y,
                )
            })
            .collect();
        let map = PhotonMap::balanced_in_memory(photons, 1000);
        let estimate = EstimateSettings {
            nearest: 10,
            max_radius: 0.2,
            filter: crate::estimate::Filter::None,
        };
        let w = Whitted {
            scene: &s,
            caustics: CausticMap::new(&map, estimate),
            settings: TraceSettings::default(),
        };
        let mut st = ThreadState::new(10);
        let down = |x: f32, z: f32| Ray::new(Vec3::new(x, 1.0, z), -Vec3::Y);
        let near = w.radiance(&down(1.0, 1.0), &mut st);
        assert!(near.caustic.x > 0.0);
        assert_eq!(
            (st.counters.photon_lookups, st.counters.lookups_skipped),
            (1, 0)
        );
        // Inside the box grown by R but at its corner, farther than R from every photon: searched,
        // nothing found; beyond the box: skipped.
        let edge = w.radiance(&down(1.0 + 0.05 + 0.19, 1.0 + 0.05 + 0.19), &mut st);
        assert_eq!(edge.caustic, Vec3::ZERO);
        assert_eq!(
            (st.counters.photon_lookups, st.counters.lookups_skipped),
            (2, 0)
        );
        let far = w.radiance(&down(-1.0, -1.0), &mut st);
        assert_eq!(far.caustic, Vec3::ZERO);
        assert!(far.direct.x > 0.0);
        assert_eq!(
            (st.counters.photon_lookups, st.counters.lookups_skipped),
            (2, 1)
        );
        // An empty map: no caustic pass at all.
        let empty = PhotonMap::balanced_in_memory(Vec::new(), 1000);
        assert!(CausticMap::new(&empty, estimate).is_none());
    }
}

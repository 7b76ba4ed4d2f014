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
use scene::specular::{self, facing};
use scene::{
    Branch, Footprint, Hit, Material, MediumStack, Ray, RayDifferential, Scattering, Scene,
};

pub use crate::caustic::CausticMap;
use crate::caustic::{Brdf, CausticScratch};
use crate::estimate::EstimateSettings;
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

/// Scratch space of one thread.
pub struct ThreadState {
    pub caustic: CausticScratch,
    pub counters: Counters,
    /// The eye path's specular branches still to follow.
    pending: Vec<(Ray, Path)>,
}

impl ThreadState {
    pub fn new(estimate: &EstimateSettings) -> ThreadState {
        ThreadState {
            caustic: CausticScratch::new(estimate),
            counters: Counters::default(),
            pending: Vec::new(),
        }
    }
}

/// What an eye path gathers at the receivers it reaches.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Terms {
    pub direct: bool,
    pub caustic: bool,
}

impl Terms {
    pub const ALL: Terms = Terms {
        direct: true,
        caustic: true,
    };
}

/// The integrator over one scene and (optionally) one caustic map.
pub struct Whitted<'a> {
    pub scene: &'a Scene,
    pub caustics: Option<CausticMap<'a>>,
    pub settings: TraceSettings,
}

impl Whitted<'_> {
    /// The radiance of one eye ray, split by layer (every term).
    pub fn radiance(&self, ray: &Ray, st: &mut ThreadState) -> Sample {
        self.radiance_of(ray, None, Terms::ALL, st)
    }

    /// The `terms` of the radiance of one eye ray with its differential `diff` (which gives
    /// the footprint estimate its kernel at each receiver reached). The specular tree (both
    /// Fresnel branches at glass) is followed depth first, reflection before refraction, from
    /// a stack in `st`, not by recursion: a deep `max_depth` cannot overflow the machine's
    /// stack. Each branch carries its own differential through the same reflection and
    /// refraction as its ray.
    pub fn radiance_of(
        &self,
        ray: &Ray,
        diff: Option<RayDifferential>,
        terms: Terms,
        st: &mut ThreadState,
    ) -> Sample {
        if terms.direct {
            st.counters.eye_rays += 1;
        } else {
            st.counters.caustic_paths += 1;
        }
        let mut out = Sample::default();
        let path = Path {
            throughput: Vec3::ONE,
            depth: 0,
            bounced: false,
            media: MediumStack::new(),
            diff,
        };
        let mut pending = std::mem::take(&mut st.pending);
        pending.clear();
        pending.push((*ray, path));
        while let Some((ray, path)) = pending.pop() {
            self.segment(&ray, path, terms, st, &mut out, &mut pending);
        }
        st.pending = pending;
        out
    }

    /// One segment of an eye path: what it sees, and the specular branches it goes on along
    /// (pushed refraction first, so the reflection is followed first).
    fn segment(
        &self,
        ray: &Ray,
        mut path: Path,
        terms: Terms,
        st: &mut ThreadState,
        out: &mut Sample,
        pending: &mut Vec<(Ray, Path)>,
    ) {
        let Some(hit) = self.scene.intersect(ray) else {
            return;
        };
        // Beer's law over the segment just travelled.
        path.throughput *= specular::transmittance(&path.media, hit.t);
        let at_hit = path
            .diff
            .and_then(|d| d.at_hit(ray.direction, hit.t, hit.geometric_normal));
        let material = self.scene.material(&hit);
        let Some(scattering) = specular::scatter(material, &hit, ray.direction, &path.media) else {
            if material.receives_caustics() {
                let footprint = at_hit.and_then(|d| Footprint::new(hit.position, &d));
                let (direct, caustic, photons) =
                    self.receiver(&hit, -ray.direction, footprint.as_ref(), terms, st);
                out.photons += photons as u32;
                // The eye ray's first hit (the `receiver` mask).
                out.receiver |= path.depth == 0;
                out.direct += path.throughput * direct;
                out.caustic += path.throughput * caustic;
                if path.bounced {
                    out.specular += path.throughput * (direct + caustic);
                }
            }
            return;
        };
        let dn = match at_hit {
            Some(d) => self.scene.shading_normal_derivatives(&hit, d.dp),
            None => [Vec3::ZERO; 2],
        };
        let mut follow = |direction: Vec3, next: Path| {
            if next.throughput.max_element() < self.settings.min_throughput {
                return;
            }
            if next.depth > self.settings.max_depth {
                st.counters.depth_limit_hits += 1;
                return;
            }
            st.counters.specular_rays += 1;
            pending.push((hit.spawn_ray(direction), next));
        };
        let along = |b: &Branch| at_hit.and_then(|d| b.differential(ray.direction, &d, &hit, dn));
        match scattering {
            Scattering::Pass { crossing } => {
                // Inside a medium of higher priority: straight on, no bounce.
                let straight = Path {
                    media: path.media.crossed(&crossing),
                    depth: path.depth + 1,
                    diff: at_hit,
                    ..path
                };
                follow(ray.direction, straight);
            }
            Scattering::Mirror(b) => follow(b.direction, path.bounce(&b, path.media, along(&b))),
            Scattering::Dielectric(boundary) => {
                if let Some(t) = &boundary.refracted {
                    follow(
                        t.direction,
                        path.bounce(t, boundary.media(t, &path.media), along(t)),
                    );
                }
                let r = &boundary.reflected;
                follow(r.direction, path.bounce(r, path.media, along(r)));
            }
        }
    }

    /// Direct and caustic radiance leaving a receiver towards `wo` (the terms asked for), and
    /// the photons the caustic estimate used.
    fn receiver(
        &self,
        hit: &Hit,
        wo: Vec3,
        footprint: Option<&Footprint>,
        terms: Terms,
        st: &mut ThreadState,
    ) -> (Vec3, Vec3, usize) {
        let material = self.scene.material(hit);
        // Two-sided receivers: work on the side the viewer is on.
        let ng = facing(hit.geometric_normal, wo);
        let n = facing(hit.shading_normal, ng);
        let x = hit.position;
        let mut direct = Vec3::ZERO;
        if terms.direct {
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
        }
        let mut caustic = Vec3::ZERO;
        let mut photons = 0;
        if terms.caustic
            && let Some(c) = &self.caustics
            && material.receives_caustics()
        {
            let f = |wp: Vec3| material.brdf(n, wo, wp, hit.color);
            let brdf = Brdf {
                // A Lambertian f_r does not depend on w_p: evaluate it once.
                constant: match material {
                    Material::Lambert { .. } => Some(material.brdf(n, wo, n, hit.color)),
                    _ => None,
                },
                f: &f,
            };
            (caustic, photons) =
                c.radiance(x, n, footprint, &brdf, &mut st.caustic, &mut st.counters);
        }
        (direct, caustic, photons)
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
    /// The segment's ray differential, when the footprint is wanted and still defined.
    diff: Option<RayDifferential>,
}

impl Path {
    /// The path along a mirror or dielectric branch, in `media`, with its differential.
    fn bounce(&self, branch: &Branch, media: MediumStack, diff: Option<RayDifferential>) -> Path {
        Path {
            throughput: self.throughput * branch.weight,
            depth: self.depth + 1,
            bounced: true,
            media,
            diff,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use photon_map::PhotonMap;
    use scene::{Light, TriangleDesc};
    use std::f32::consts::PI;
    use test_kit::scenes::{cuboid, point_light as point, quad};

    fn floor(material: u32) -> Vec<TriangleDesc> {
        test_kit::scenes::floor(3.0, 0.0, material).to_vec()
    }

    fn scene(tris: Vec<TriangleDesc>, materials: Vec<Material>, lights: Vec<Light>) -> Scene {
        test_kit::scenes::scene(tris, materials, lights, vec![])
    }

    fn radiance(scene: &Scene, origin: Vec3, dir: Vec3) -> Sample {
        let w = Whitted {
            scene,
            caustics: None,
            settings: TraceSettings::default(),
        };
        let mut st = ThreadState::new(&EstimateSettings::knn(10, 0.1));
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
        tris.extend(quad(
            [
                Vec3::new(-1.0, 0.0, -1.0),
                Vec3::new(-1.0, 0.0, 1.0),
                Vec3::new(-1.0, 2.0, 1.0),
                Vec3::new(-1.0, 2.0, -1.0),
            ],
            Vec3::X,
            1,
            1,
        ));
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
    fn a_deep_specular_path_between_facing_mirrors_does_not_exhaust_the_stack() {
        // Two parallel perfect mirrors and an eye ray bouncing between them at normal
        // incidence until the depth limit: followed from an explicit stack, not recursion.
        let mut tris = test_kit::scenes::floor(1.0, 0.0, 0).to_vec();
        tris.extend(test_kit::scenes::floor(1.0, 1.0, 0));
        let s = scene(
            tris,
            vec![Material::Mirror {
                reflectance: Vec3::ONE,
            }],
            vec![point(Vec3::new(0.0, 0.5, 0.0), 1.0)],
        );
        let w = Whitted {
            scene: &s,
            caustics: None,
            settings: TraceSettings {
                max_depth: 200_000,
                min_throughput: 1e-4,
            },
        };
        let mut st = ThreadState::new(&EstimateSettings::knn(1, 0.1));
        let l = w.radiance(&Ray::new(Vec3::new(0.1, 0.5, 0.2), Vec3::Y), &mut st);
        assert_eq!(l.beauty(), Vec3::ZERO);
        assert_eq!(st.counters.depth_limit_hits, 1);
        assert_eq!(st.counters.specular_rays, 200_000);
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
        let estimate = EstimateSettings::knn(10, 0.2);
        let w = Whitted {
            scene: &s,
            caustics: CausticMap::new(&map, estimate),
            settings: TraceSettings::default(),
        };
        let mut st = ThreadState::new(&estimate);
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

//! The photons of a run: which light emits photon `k`, in which direction, with which power.
//!
//! Which light: the lights take contiguous ranges of the photon numbers in proportion to their
//! power ([`crate::shard::split`]), so each light's share is exact, not drawn. The direction
//! inside the light's [`Aim`]: from the two numbers of the run's [`Sequence`] (a
//! low-discrepancy sequence by default), or from the photon's random numbers.
//!
//! Power normalisation (shared with the renderer): a photon's stored power is what it would carry
//! if the whole run had emitted ONE photon: `I(w) / pdf(w) * P / n_light` for photon direction `w`
//! drawn with density `pdf` over the light's aimed region, `P` photons in the run and `n_light`
//! of them for this light. The renderer multiplies by `1 / photons_emitted`, which for a run,
//! a set of shards or several merged runs is `1 / P` summed correctly.

use std::ops::Range;

use glam::Vec3;
use scene::{Light, LightBuffer, LightKind, Ray, Scene};

use crate::aim::Aim;
use crate::cone::{Bounds, Cone};
use crate::projection::ProjectionMap;
use crate::rng::PhotonRng;
use crate::sequence::{R2, Sequence};
use crate::shard::split;

/// One light's share of the run.
#[derive(Clone, Debug)]
pub struct LightPlan {
    pub light: usize,
    pub name: String,
    /// Its photons' global numbers.
    pub range: Range<u64>,
    pub aim: Aim,
    position: Vec3,
    /// `P / n_light`.
    scale: f64,
    /// The first hits of its photons (None when it emits none).
    buffer: Option<LightBuffer>,
}

/// The whole run's emission plan (identical in every shard).
#[derive(Clone, Debug)]
pub struct Emitter {
    pub total: u64,
    pub lights: Vec<LightPlan>,
    pub sequence: Sequence,
}

/// One emitted photon: its light, origin, unit direction, power (normalised as above).
#[derive(Clone, Copy, Debug)]
pub struct EmittedPhoton {
    /// Index of the light in `Scene::lights`.
    pub light: usize,
    pub origin: Vec3,
    pub direction: Vec3,
    pub power: Vec3,
}

/// Where photons are emitted.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Aiming {
    /// Over the whole sphere of directions (the unbiasedness reference).
    Uniform,
    /// Inside the bounding cones of the specular objects.
    Cones,
    /// Mostly through the cells of a projection map, mixed with the cones.
    #[default]
    Projected,
}

/// A cone (axis, cosine of the half-angle) holding all of `cones` (cosine -1: every
/// direction, for which no buffer is built); None without cones.
fn bounding_cone(cones: &[Cone]) -> Option<(Vec3, f64)> {
    if cones.is_empty() {
        return None;
    }
    let axis = cones
        .iter()
        .fold(glam::DVec3::ZERO, |a, c| a + c.axis())
        .normalize_or(glam::DVec3::Z);
    let half = cones
        .iter()
        .map(|c| axis.dot(c.axis()).clamp(-1.0, 1.0).acos() + c.cos_max().clamp(-1.0, 1.0).acos())
        .fold(0.0f64, f64::max);
    Some((axis.as_vec3(), half.min(std::f64::consts::PI).cos()))
}

/// A light's first hits go through a light buffer only when it emits at least this many
/// photons, and [`BUFFER_PHOTONS_PER_TRIANGLE`] a triangle of the scene, in a scene traced in
/// coherent order ([`crate::run::COHERENT_TRIANGLES`]). In photon order the cells are read at
/// random: on `ring` (its cone 85.8 degrees wide: five faces of a cube) the buffer ran 7.6%
/// fewer instructions a photon but took 1.07x to 1.21x the CPU time (paired runs), with 6
/// more L1 data misses a photon; with each photon's cell and first triangles prefetched up to
/// three photons ahead, 0.985x to 1.008x. In coherent order, 0.90x the time of photon order
/// without a buffer (3397 instructions a photon against 3366, 11.0 mispredicted branches
/// against 19.3). The buffer's set-up is paid back (in instructions, against the BVH) after
/// about 210k photons on `sphere` (+201M of set-up, 964 fewer a photon) and 300k on `cognac`
/// (+472M, 1571): it grows with the cells the triangles cover more than with their number.
const BUFFER_MIN_PHOTONS: u64 = 250_000;

/// See [`BUFFER_MIN_PHOTONS`]: a bound for scenes far larger than the canonical ones.
const BUFFER_PHOTONS_PER_TRIANGLE: u64 = 2;

/// Projection map resolution (rows x 2 rows equal-area cells, about 0.5 degrees).
pub const MAP_ROWS: u32 = 256;

impl Emitter {
    /// Split `total` photons between the scene's lights in proportion to their power, each
    /// aimed at the scene's specular objects as `aiming` says, directions from `sequence`.
    pub fn new(scene: &Scene, total: u64, aiming: Aiming, sequence: Sequence) -> Emitter {
        let objects: Vec<Bounds> = scene
            .specular_objects()
            .iter()
            .map(|o| Bounds {
                center: o.center,
                radius: o.radius,
                min: o.min,
                max: o.max,
            })
            .collect();
        let powers: Vec<f64> = scene.lights.iter().map(|l| l.power() as f64).collect();
        let ranges = split(total, &powers);
        let lights = scene
            .lights
            .iter()
            .zip(ranges)
            .enumerate()
            .map(|(i, (light, range)): (usize, (&Light, Range<u64>))| {
                let n = range.end - range.start;
                let mut aim = if aiming == Aiming::Uniform {
                    Aim::uniform()
                } else {
                    let towards = Aim::towards(light.position, &objects);
                    match light.kind {
                        // A spot emits nothing outside its outer cone: when that cone is the
                        // narrower region, emit in it (directions that miss the objects then
                        // land as direct light, which is not stored).
                        LightKind::Spot {
                            direction,
                            cos_outer,
                            ..
                        } => {
                            let spot = Cone::around(direction, cos_outer);
                            if spot.solid_angle() < towards.total_solid_angle() {
                                Aim::cone(spot)
                            } else {
                                towards
                            }
                        }
                        LightKind::Point => towards,
                    }
                };
                let triangles = scene.triangle_count();
                let worth = n >= BUFFER_MIN_PHOTONS
                    && n >= BUFFER_PHOTONS_PER_TRIANGLE * triangles as u64
                    && triangles >= crate::run::COHERENT_TRIANGLES;
                let bound = bounding_cone(aim.cones());
                let buffer = bound
                    .filter(|_| worth)
                    .and_then(|(axis, cos)| scene.light_buffer(light.position, axis, cos));
                if aiming == Aiming::Projected && n > 0 {
                    // The map's probes leave the light too: through its buffer, the same hits;
                    // none where no cone reaches.
                    let map = ProjectionMap::build_within(MAP_ROWS, 2 * MAP_ROWS, bound, |d| {
                        aim.contains(d)
                            && light.radiant_intensity(d).max_element() > 0.0
                            && scene
                                .sees_specular_from(buffer.as_ref(), &Ray::new(light.position, d))
                    });
                    aim.with_map(map);
                }
                LightPlan {
                    light: i,
                    name: light.name.clone(),
                    range,
                    aim,
                    position: light.position,
                    scale: if n == 0 { 0.0 } else { total as f64 / n as f64 },
                    buffer,
                }
            })
            .collect();
        Emitter {
            total,
            lights,
            sequence,
        }
    }

    /// The light buffer of light `light` (its index in `Scene::lights`), where it emits.
    pub fn light_buffer(&self, light: usize) -> Option<&LightBuffer> {
        // One plan a light, in the scene's order: asked once a photon, so no search.
        debug_assert!(self.lights.get(light).is_none_or(|p| p.light == light));
        self.lights.get(light).and_then(|p| p.buffer.as_ref())
    }

    /// The emission of the run of `seed`: what depends on the seed alone, computed once.
    pub fn seeded(&self, seed: u64) -> Emission<'_> {
        Emission {
            emitter: self,
            sequences: self
                .lights
                .iter()
                .map(|p| R2::new(seed, p.light as u64))
                .collect(),
            ahead: self.sequence == Sequence::R2
                && self.lights.iter().any(|p| p.aim.map().is_some()),
        }
    }

    /// Photon `k` of the run of `seed`: [`Emission::emit`] of [`Emitter::seeded`] (which
    /// is cheaper for many photons).
    pub fn emit(
        &self,
        scene: &Scene,
        seed: u64,
        k: u64,
        rng: &mut PhotonRng,
    ) -> Option<EmittedPhoton> {
        self.seeded(seed).emit(scene, k, rng)
    }
}

/// The photons of one run (one seed) of an [`Emitter`].
#[derive(Clone, Debug)]
pub struct Emission<'a> {
    emitter: &'a Emitter,
    /// Each light's low-discrepancy sequence (the seed's shift).
    sequences: Vec<R2>,
    /// Whether the emission reads memory at random that can be asked for ahead (a projection
    /// map sampled by the low-discrepancy sequence).
    ahead: bool,
}

impl Emission<'_> {
    /// Asks for the memory the emission of later photons reads at random, in two steps (see
    /// [`ProjectionMap::prefetch`]): photon `row_of`'s row lookup, and photon `cell_of`'s
    /// cell, whose row lookup was asked for a photon or more before. Only the low-discrepancy
    /// sequence is known ahead; a photon beyond the run asks for nothing.
    #[inline]
    pub fn prefetch(&self, row_of: u64, cell_of: u64) {
        if !self.ahead {
            return;
        }
        let e = self.emitter;
        for (k, cell) in [(row_of, false), (cell_of, true)] {
            if let Some(i) = e.lights.iter().position(|p| p.range.contains(&k)) {
                e.lights[i].aim.prefetch(self.sequences[i].bits(k), cell);
            }
        }
    }

    /// Photon `k`'s light plan (its index in [`Emitter::lights`]) and, with the R2 sequence,
    /// its point of the unit square in 64-bit fixed point (what [`Emission::emit`] maps to a
    /// direction), without emitting it; None for a photon beyond the run, or with the random
    /// sequence (whose point comes from the photon's generator).
    #[inline]
    pub fn point(&self, k: u64) -> Option<(usize, [u64; 2])> {
        if self.emitter.sequence != Sequence::R2 {
            return None;
        }
        let i = self
            .emitter
            .lights
            .iter()
            .position(|p| p.range.contains(&k))?;
        Some((i, self.sequences[i].bits(k)))
    }

    /// Photon `k` (None when its light has nothing to aim at). With the random sequence,
    /// consumes the first draws of `rng` (photon `k`'s generator).
    #[inline]
    pub fn emit(&self, scene: &Scene, k: u64, rng: &mut PhotonRng) -> Option<EmittedPhoton> {
        let e = self.emitter;
        let i = e.lights.iter().position(|p| p.range.contains(&k))?;
        let plan = &e.lights[i];
        let (direction, inv_pdf) = match e.sequence {
            Sequence::Random => plan.aim.sample(rng)?,
            Sequence::R2 => {
                let [u, v] = self.sequences[i].at(k);
                plan.aim.sample_at(u, v)?
            }
        };
        let intensity = scene.lights[plan.light].radiant_intensity(direction);
        let power = (intensity.as_dvec3() * (inv_pdf * plan.scale)).as_vec3();
        Some(EmittedPhoton {
            light: plan.light,
            origin: plan.position,
            direction,
            power,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use scene::{Material, TriangleDesc};
    use std::path::Path;

    /// A glass tetrahedron-ish triangle pair around the origin and the given lights.
    fn scene_with(lights: Vec<Light>) -> Scene {
        let t = |p: [Vec3; 3]| TriangleDesc {
            positions: p,
            normals: None,
            colors: None,
            material: 0,
            object: 0,
        };
        let tris = vec![
            t([
                Vec3::new(-0.5, 0.0, 0.0),
                Vec3::new(0.5, 0.0, 0.0),
                Vec3::new(0.0, 0.5, 0.0),
            ]),
            t([
                Vec3::new(-0.5, 0.0, 0.0),
                Vec3::new(0.0, 0.5, 0.0),
                Vec3::new(0.0, 0.0, 0.5),
            ]),
        ];
        let glass = Material::Dielectric {
            ior: 1.5,
            absorption: Vec3::ZERO,
            priority: 0,
        };
        Scene::from_triangles(Path::new("test"), tris, vec![glass], lights, vec![]).unwrap()
    }

    fn point(name: &str, position: Vec3, i: f32) -> Light {
        Light {
            name: name.into(),
            position,
            intensity: Vec3::splat(i),
            kind: LightKind::Point,
        }
    }

    #[test]
    fn photons_split_by_power_and_carry_the_cone_power_normalised_to_one_photon() {
        let lights = vec![
            point("a", Vec3::new(0.0, 5.0, 0.0), 1.0),
            point("b", Vec3::new(4.0, 0.0, 3.0), 3.0),
        ];
        let s = scene_with(lights);
        let total = 10_000;
        for sequence in [Sequence::Random, Sequence::R2] {
            one_photon_normalisation(&s, total, sequence);
        }
    }

    fn one_photon_normalisation(s: &Scene, total: u64, sequence: Sequence) {
        let e = Emitter::new(s, total, Aiming::Cones, sequence);
        assert_eq!(e.lights[0].range, 0..2500);
        assert_eq!(e.lights[1].range, 2500..10_000);
        let obj = s.specular_objects()[0];
        let mut sum = glam::DVec3::ZERO;
        for k in 0..total {
            let em = e.emit(s, 3, k, &mut PhotonRng::new(3, k)).unwrap();
            let plan = &e.lights[if k < 2500 { 0 } else { 1 }];
            assert_eq!(em.origin, plan.position);
            // Inside the aimed cone (and so towards the object's bounds).
            assert!(plan.aim.cones()[0].contains(em.direction.as_dvec3()));
            let _ = obj;
            sum += em.power.as_dvec3();
        }
        // sum / P estimates the power the lights send into their cones: exactly, since one
        // cone per light gives every photon the same weight.
        let expected: f64 = e
            .lights
            .iter()
            .map(|l| s.lights[l.light].intensity.x as f64 * l.aim.total_solid_angle())
            .sum();
        let got = sum.x / total as f64;
        assert!((got / expected - 1.0).abs() < 1e-5, "{got} vs {expected}");
    }

    #[test]
    fn spot_emission_stays_in_the_narrower_region_and_keeps_the_power() {
        let spot = |direction: Vec3, inner: f32, outer: f32| Light {
            name: "s".into(),
            position: Vec3::new(0.0, 10.0, 0.0),
            intensity: Vec3::ONE,
            kind: LightKind::Spot {
                direction,
                cos_inner: inner.to_radians().cos(),
                cos_outer: outer.to_radians().cos(),
            },
        };
        // A 1 degree spot is narrower than the object's cone (about 3.4 degrees): emission
        // stays inside the spot, and the photons carry exactly the spot's power.
        // The falloff is smooth, so the low-discrepancy emission's error is far smaller.
        for (sequence, tolerance) in [(Sequence::Random, 0.01), (Sequence::R2, 0.001)] {
            for direction in [Vec3::NEG_Y, Vec3::Y] {
                let s = scene_with(vec![spot(direction, 0.5, 1.0)]);
                let n = 200_000;
                let e = Emitter::new(&s, n, Aiming::Cones, sequence);
                let cos_outer = 1.0f32.to_radians().cos();
                let mut total = 0.0f64;
                for k in 0..n {
                    let em = e.emit(&s, 5, k, &mut PhotonRng::new(5, k)).unwrap();
                    assert!(em.direction.dot(direction) >= cos_outer - 1e-6);
                    total += em.power.x as f64;
                }
                let exact = s.lights[0].solid_angle() as f64;
                let rel = total / n as f64 / exact - 1.0;
                assert!(rel.abs() < tolerance, "{sequence}: {total} vs {exact}");
            }
        }
        // A wide spot aimed at the object: emission towards the object, full intensity there;
        // aimed away: towards the object, but with no power.
        let towards = scene_with(vec![spot(Vec3::NEG_Y, 30.0, 40.0)]);
        let e = Emitter::new(&towards, 1000, Aiming::Cones, Sequence::R2);
        let omega = e.lights[0].aim.total_solid_angle();
        assert!(omega < 0.05, "aimed at the object: {omega} sr");
        for k in 0..1000 {
            let em = e.emit(&towards, 0, k, &mut PhotonRng::new(0, k)).unwrap();
            assert!((em.power.x as f64 - omega).abs() < 1e-5 * omega);
        }
        let away = scene_with(vec![spot(Vec3::Y, 30.0, 40.0)]);
        let e = Emitter::new(&away, 1000, Aiming::Cones, Sequence::R2);
        for k in 0..1000 {
            let em = e.emit(&away, 0, k, &mut PhotonRng::new(0, k)).unwrap();
            assert_eq!(em.power, Vec3::ZERO);
        }
    }
}

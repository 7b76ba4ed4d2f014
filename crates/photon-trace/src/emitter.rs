//! The photons of a run: which light emits photon `k`, in which direction, with which power.
//!
//! Power normalisation (shared with the renderer): a photon's stored power is what it would carry
//! if the whole run had emitted ONE photon: `I(w) / pdf(w) * P / n_light` for photon direction `w`
//! drawn with density `pdf` over the light's aimed region, `P` photons in the run and `n_light`
//! of them for this light. The renderer multiplies by `1 / photons_emitted`, which for a run,
//! a set of shards or several merged runs is `1 / P` summed correctly.

use std::ops::Range;

use glam::Vec3;
use scene::{Light, Scene};

use crate::emission::Aim;
use crate::rng::PhotonRng;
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
}

/// The whole run's emission plan (identical in every shard).
#[derive(Clone, Debug)]
pub struct Emitter {
    pub total: u64,
    pub lights: Vec<LightPlan>,
}

/// One emitted photon: origin, unit direction, power (normalised as above).
#[derive(Clone, Copy, Debug)]
pub struct Emission {
    pub origin: Vec3,
    pub direction: Vec3,
    pub power: Vec3,
}

impl Emitter {
    /// Split `total` photons between the scene's lights in proportion to their power, each
    /// aimed at the scene's specular objects (or over the whole sphere when `uniform`).
    pub fn new(scene: &Scene, total: u64, uniform: bool) -> Emitter {
        let spheres: Vec<(Vec3, f32)> = scene
            .specular_objects()
            .iter()
            .map(|o| (o.center, o.radius))
            .collect();
        let powers: Vec<f64> = scene.lights.iter().map(|l| l.power() as f64).collect();
        let ranges = split(total, &powers);
        let lights = scene
            .lights
            .iter()
            .zip(ranges)
            .enumerate()
            .map(|(i, (light, range)): (usize, (&Light, Range<u64>))| {
                let aim = if uniform {
                    Aim::uniform()
                } else {
                    Aim::towards(light.position, &spheres)
                };
                let n = range.end - range.start;
                LightPlan {
                    light: i,
                    name: light.name.clone(),
                    range,
                    aim,
                    position: light.position,
                    scale: if n == 0 { 0.0 } else { total as f64 / n as f64 },
                }
            })
            .collect();
        Emitter { total, lights }
    }

    /// Photon `k` of the run (None when its light has nothing to aim at). Consumes the first
    /// draws of `rng`.
    pub fn emit(&self, scene: &Scene, k: u64, rng: &mut PhotonRng) -> Option<Emission> {
        let plan = self.lights.iter().find(|p| p.range.contains(&k))?;
        let (direction, inv_pdf) = plan.aim.sample(rng)?;
        let intensity = scene.lights[plan.light].radiant_intensity(direction);
        let power = (intensity.as_dvec3() * (inv_pdf * plan.scale)).as_vec3();
        Some(Emission {
            origin: plan.position,
            direction,
            power,
        })
    }
}

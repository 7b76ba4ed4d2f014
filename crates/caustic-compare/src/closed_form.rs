//! The closed form of `mirror` (docs/scenes.md), the renderer's independent answer: the caustic
//! on the floor is the light of the image source l' (the light mirrored in the plane of the
//! mirror). At a floor point p whose segment to l' crosses the mirror rectangle,
//! `E(p) = I (l'-p).y / |l'-p|^3` and the caustic radiance is `L = f_r(w_o, w_i) E(p)` with
//! `w_i = (l'-p)/|l'-p|`.
//!
//! Also here: the scene's caustic photons generated analytically (no photon tracer involved),
//! with the power normalisation of the pipeline contract, and the closed form as a reference
//! image over the floor pixels a few pixels inside the caustic's edges.

use std::path::Path;

use glam::Vec3;
use photon_map::Photon;
use scene::{Camera, Scene};

use crate::CompareError;
use crate::compare::{Comparison, channel_mean, compare};

/// The geometry of the mirror scene: a point light, a mirror rectangle in a plane x = const
/// facing +x, and a square floor y = 0.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MirrorSetup {
    pub light: Vec3,
    /// Radiant intensity, W/sr per channel.
    pub intensity: Vec3,
    pub mirror_x: f32,
    pub mirror_y: (f32, f32),
    pub mirror_z: (f32, f32),
    pub reflectance: f32,
    /// The floor spans x, z in [-floor_half, floor_half].
    pub floor_half: f32,
}

impl MirrorSetup {
    /// The scene of docs/scenes.md.
    pub fn canonical() -> MirrorSetup {
        MirrorSetup {
            light: Vec3::new(-0.5, 0.5, 0.0),
            intensity: Vec3::ONE,
            mirror_x: -1.0,
            mirror_y: (0.0, 1.0),
            mirror_z: (-1.0, 1.0),
            reflectance: 1.0,
            floor_half: 2.0,
        }
    }

    /// The setup of a loaded `mirror` or `mirror-schlick` scene: the geometry of SCENES.md
    /// (checked against the scene's bounds) with the light's position and intensity read from
    /// the scene.
    pub fn from_scene(scene: &Scene, path: &Path) -> Result<MirrorSetup, CompareError> {
        let fail = |message: String| CompareError::Scene {
            path: path.to_path_buf(),
            message,
        };
        let canonical = MirrorSetup::canonical();
        let (lo, hi) = scene.bounds();
        let want = (Vec3::new(-2.0, 0.0, -2.0), Vec3::new(2.0, 1.0, 2.0));
        if (lo - want.0).abs().max_element() > 1e-4 || (hi - want.1).abs().max_element() > 1e-4 {
            return Err(fail(format!(
                "not the mirror scene of the closed form (its bounds are {lo} to {hi}, not {} to {})",
                want.0, want.1
            )));
        }
        let [light] = &scene.lights[..] else {
            return Err(fail(format!(
                "the closed form has one point light, the scene has {}",
                scene.lights.len()
            )));
        };
        Ok(MirrorSetup {
            light: light.position,
            intensity: light.intensity,
            ..canonical
        })
    }

    /// l': the light mirrored in the mirror's plane.
    pub fn image_source(&self) -> Vec3 {
        Vec3::new(
            2.0 * self.mirror_x - self.light.x,
            self.light.y,
            self.light.z,
        )
    }

    /// Where the segment from the floor point `p` to l' crosses the mirror's plane, if it does
    /// so inside the rectangle.
    fn mirror_crossing(&self, p: Vec3) -> Option<Vec3> {
        let ls = self.image_source();
        if p.x <= self.mirror_x || p.abs().max_element() > self.floor_half + 1e-6 {
            return None;
        }
        let t = (p.x - self.mirror_x) / (p.x - ls.x);
        let m = p + (ls - p) * t;
        let inside = m.y >= self.mirror_y.0
            && m.y <= self.mirror_y.1
            && m.z >= self.mirror_z.0
            && m.z <= self.mirror_z.1;
        inside.then_some(m)
    }

    /// Whether the floor point `p` is lit through the mirror.
    pub fn in_caustic(&self, p: Vec3) -> bool {
        self.mirror_crossing(p).is_some()
    }

    /// Distance from the floor point `p` to the nearest edge of the caustic (negative outside):
    /// the mirror's base line, the floor traces of the planes through l' and the mirror's side
    /// edges (and its top edge when it lies below l'), and the floor's own edges.
    pub fn edge_distance(&self, p: Vec3) -> f32 {
        let ls = self.image_source();
        let flat = |v: Vec3| glam::Vec2::new(v.x, v.z);
        let q = flat(p);
        let mut d = f32::INFINITY;
        if self.mirror_y.0 <= 0.0 {
            d = d.min(p.x - self.mirror_x);
        }
        // Side edges z = z_i: the trace is the line through (mirror_x, z_i) and l' (in x, z),
        // with the caustic on the side of the mirror's centre.
        let inside_ref = flat(Vec3::new(
            self.mirror_x + 0.5,
            0.0,
            0.5 * (self.mirror_z.0 + self.mirror_z.1),
        ));
        for z in [self.mirror_z.0, self.mirror_z.1] {
            let a = glam::Vec2::new(self.mirror_x, z);
            let b = flat(ls);
            let n = (b - a).perp().normalize();
            let s = (inside_ref - a).dot(n).signum();
            d = d.min(s * (q - a).dot(n));
        }
        if self.mirror_y.1 < ls.y {
            let x_far = ls.x + (self.mirror_x - ls.x) * ls.y / (ls.y - self.mirror_y.1);
            d = d.min(x_far - p.x);
        }
        d.min(self.floor_half - p.x.abs())
            .min(self.floor_half - p.z.abs())
    }

    /// E(p): irradiance through the mirror at the floor point `p` (zero outside the caustic).
    pub fn irradiance(&self, p: Vec3) -> Vec3 {
        if !self.in_caustic(p) {
            return Vec3::ZERO;
        }
        self.image_irradiance(p)
    }

    /// The irradiance the image source l' would give at the floor point `p` were the mirror
    /// unbounded: `I (l'-p).y / |l'-p|^3` (for quadratures over the caustic's exact region).
    pub fn image_irradiance(&self, p: Vec3) -> Vec3 {
        let d = self.image_source() - p;
        self.intensity * self.reflectance * (d.y / d.length().powi(3))
    }

    /// The caustic photons of a run emitting `emitted` photons uniformly over the hemisphere
    /// x < light.x (the side the mirror is on), stored where they land on the floor after the
    /// mirror. Power normalisation of the contract: stored power = Phi * (fraction of the
    /// emission aimed at, 1/2) * P / n_light (= 1 here) * throughput, so that the renderer's
    /// `power_scale` = 1/emitted gives watts. `uniform` gives the random numbers, uniform in
    /// [0, 1) (three a photon), so the caller chooses the generator.
    pub fn photons(&self, emitted: u64, mut uniform: impl FnMut() -> f32) -> Vec<Photon> {
        let phi = self.intensity * (4.0 * std::f32::consts::PI);
        let power = phi * 0.5 * self.reflectance;
        let mut out = Vec::new();
        for _ in 0..emitted {
            // Uniform direction on the hemisphere d.x < 0.
            let u = uniform();
            let v = uniform();
            let cos = 1.0 - u; // (0, 1]
            let sin = (1.0 - cos * cos).max(0.0).sqrt();
            let a = 2.0 * std::f32::consts::PI * v;
            let d = Vec3::new(-cos, sin * a.cos(), sin * a.sin());
            let t = (self.mirror_x - self.light.x) / d.x;
            let m = self.light + d * t;
            if !(m.y >= self.mirror_y.0
                && m.y <= self.mirror_y.1
                && m.z >= self.mirror_z.0
                && m.z <= self.mirror_z.1)
            {
                continue;
            }
            let r = Vec3::new(-d.x, d.y, d.z);
            if r.y >= 0.0 {
                continue;
            }
            let p = m + r * (m.y / -r.y);
            let p = Vec3::new(p.x, 0.0, p.z);
            if p.x.abs() > self.floor_half || p.z.abs() > self.floor_half {
                continue;
            }
            // Dithered RGBE, as photon-trace stores them: every photon here has the same power,
            // so plain rounding would bias the whole caustic by up to 1/256.
            out.push(Photon::new_dithered(p, power, -r, uniform()));
        }
        out
    }
}

/// The closed form as a reference image: the exact caustic radiance at each pixel's centre
/// (zero where `mask` is false).
#[derive(Clone, Debug, PartialEq)]
pub struct ClosedFormReference {
    pub values: Vec<f32>,
    pub mask: Vec<bool>,
}

/// The closed form seen by `camera` (its width and height give the image), over the floor
/// pixels at least `margin` pixels inside the caustic's edges (every pixel within `margin`,
/// Chebyshev distance, must also see the lit floor at its centre) and at least `margin_m`
/// metres from them on the floor (the estimate blurs an edge over its radius). The exact value
/// is taken at each pixel's centre with the floor's BRDF.
pub fn reference(
    scene: &Scene,
    camera: &Camera,
    setup: &MirrorSetup,
    margin: u32,
    margin_m: f32,
) -> ClosedFormReference {
    let (w, h) = (camera.width as usize, camera.height as usize);
    // Per pixel centre: the exact caustic radiance when it sees the lit floor directly.
    let exact: Vec<Option<f32>> = (0..w * h)
        .map(|i| {
            let (x, y) = (i % w, i / w);
            let ray = camera.ray(x as f32 + 0.5, y as f32 + 0.5);
            let hit = scene.intersect(&ray)?;
            let material = scene.material(&hit);
            if !material.receives_caustics() || hit.position.y.abs() > 1e-4 {
                return None;
            }
            let p = hit.position;
            if !setup.in_caustic(p) || setup.edge_distance(p) < margin_m {
                return None;
            }
            let wo = -ray.direction;
            let wi = (setup.image_source() - p).normalize();
            let f = material.brdf(Vec3::Y, wo, wi, hit.color);
            Some(channel_mean((f * setup.irradiance(p)).to_array()))
        })
        .collect();
    let m = margin as i64;
    let mut values = vec![0.0; w * h];
    let mut mask = vec![false; w * h];
    for y in 0..h as i64 {
        for x in 0..w as i64 {
            let i = y as usize * w + x as usize;
            let Some(e) = exact[i] else {
                continue;
            };
            let interior = (-m..=m).all(|dy| {
                (-m..=m).all(|dx| {
                    let (nx, ny) = (x + dx, y + dy);
                    nx >= 0
                        && ny >= 0
                        && nx < w as i64
                        && ny < h as i64
                        && exact[ny as usize * w + nx as usize].is_some()
                })
            });
            if interior && e > 0.0 {
                values[i] = e;
                mask[i] = true;
            }
        }
    }
    ClosedFormReference { values, mask }
}

/// The caustic layer `caustic` of a view (row-major, `camera.width` wide) against the closed
/// form of [`reference`], with the metric of [`crate::compare`].
pub fn caustic_error(
    scene: &Scene,
    camera: &Camera,
    caustic: &[Vec3],
    setup: &MirrorSetup,
    margin: u32,
    margin_m: f32,
) -> Result<Comparison, CompareError> {
    assert_eq!(
        caustic.len(),
        camera.width as usize * camera.height as usize
    );
    let r = reference(scene, camera, setup, margin, margin_m);
    let l: Vec<f32> = caustic.iter().map(|c| channel_mean(c.to_array())).collect();
    compare(
        &l,
        &r.values,
        &r.mask,
        camera.width as usize,
        "the closed form",
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn image_source_and_region() {
        let s = MirrorSetup::canonical();
        assert_eq!(s.image_source(), Vec3::new(-1.5, 0.5, 0.0));
        assert!(s.in_caustic(Vec3::new(0.0, 0.0, 0.0)));
        // |z| <= 2 (x + 1.5) bounds the caustic.
        assert!(s.in_caustic(Vec3::new(-0.9, 0.0, 1.1)));
        assert!(!s.in_caustic(Vec3::new(-0.9, 0.0, 1.3)));
        assert!(!s.in_caustic(Vec3::new(-1.2, 0.0, 0.0))); // behind the mirror
        // Edge distances: base line, side line |z| = 2 (x + 1.5), floor edge.
        assert!((s.edge_distance(Vec3::new(-0.9, 0.0, 0.0)) - 0.1).abs() < 1e-5);
        let d = s.edge_distance(Vec3::new(0.5, 0.0, 1.9));
        assert!((d - 0.1).abs() < 1e-5, "{d}"); // floor edge z = 2
        let d = s.edge_distance(Vec3::new(-0.5, 0.0, 1.5));
        assert!((d - 0.5 / 5f32.sqrt()).abs() < 1e-5, "{d}"); // side line
        assert!(s.edge_distance(Vec3::new(-0.5, 0.0, 2.1)) < 0.0);
        for (x, z) in [(-0.9, 0.5), (0.0, 1.0), (1.5, -1.7), (-0.99, -0.99)] {
            let p = Vec3::new(x, 0.0, z);
            assert_eq!(s.in_caustic(p), s.edge_distance(p) > 0.0, "{p}");
        }
        // p = (-0.5, 0, 0): l' - p = (-1, 0.5, 0), E = 0.5 / 1.25^1.5.
        let e = s.irradiance(Vec3::new(-0.5, 0.0, 0.0));
        assert!((e.x - 0.5 / 1.25f32.powf(1.5)).abs() < 1e-5);
    }

    /// The photons' density on the floor, counted in a small square, matches E(p): this checks
    /// the generator and its power normalisation without any kd-tree or renderer.
    #[test]
    fn photon_density_matches_irradiance() {
        let s = MirrorSetup::canonical();
        let emitted = 2_000_000u64;
        let mut rng = caustic_render::sampling::Rng::new(1, 0x6d69_7272_6f72);
        let ps = s.photons(emitted, || rng.next_f32());
        for c in [Vec3::new(-0.6, 0.0, 0.0), Vec3::new(0.2, 0.0, 0.5)] {
            let half = 0.1;
            let inside: Vec<&Photon> = ps
                .iter()
                .filter(|p| {
                    let d = p.position() - c;
                    d.x.abs() < half && d.z.abs() < half
                })
                .collect();
            let power: f32 = inside.iter().map(|p| p.power().x).sum();
            let measured = power / emitted as f32 / (4.0 * half * half);
            // E averaged over the square (midpoint rule on a fine grid).
            let k = 20;
            let mut exact = 0.0;
            for i in 0..k {
                for j in 0..k {
                    let q = c + Vec3::new(
                        -half + (i as f32 + 0.5) * 2.0 * half / k as f32,
                        0.0,
                        -half + (j as f32 + 0.5) * 2.0 * half / k as f32,
                    );
                    exact += s.irradiance(q).x;
                }
            }
            exact /= (k * k) as f32;
            // Equal-power photons: the count is Poisson, relative error 1/sqrt(count); 4 sigma.
            let bound = 4.0 / (inside.len() as f32).sqrt();
            assert!(
                (measured / exact - 1.0).abs() < bound,
                "at {c}: {measured} vs {exact} ({} photons)",
                inside.len()
            );
        }
    }
}

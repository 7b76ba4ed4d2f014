//! Following one photon from the light through mirrors and dielectrics to the first
//! non-specular surface (the caustic map holds L S+ D paths only).

use glam::Vec3;
use scene::{Interface, LightBuffer, Material, Medium, MediumStack, Ray, Scene, specular};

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
    /// Uniform in [0, 1): the dither of the power's RGBE encoding (unbiased quantisation).
    pub dither: f32,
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
    // NaN or zero throughput ends the path.
    if q.is_nan() || q <= 0.0 {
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
    traced::<false>(scene, None, origin, direction, power, rng, &mut |_| {})
}

/// [`trace_photon`] for a photon of the light `buffer` was built for: its first hit is found
/// through the buffer (the same hit, without the BVH).
pub fn trace_photon_from(
    scene: &Scene,
    buffer: Option<&LightBuffer>,
    origin: Vec3,
    direction: Vec3,
    power: Vec3,
    rng: &mut PhotonRng,
) -> Fate {
    traced::<false>(scene, buffer, origin, direction, power, rng, &mut |_| {})
}

/// [`trace_photon_from`] for a scene whose specular surfaces are all mirrors
/// ([`Scene::mirrors_only`]): the same fate, without Beer's law and the dielectric's arm. (When
/// it was made, the general tracer went through `specular::scatter`'s 120-byte result, and this
/// copy with the reflection in place took `mirror` 0.91x to 0.93x the time, `mirror-schlick`
/// 0.92x.)
pub fn trace_photon_among_mirrors(
    scene: &Scene,
    buffer: Option<&LightBuffer>,
    origin: Vec3,
    direction: Vec3,
    power: Vec3,
    rng: &mut PhotonRng,
) -> Fate {
    debug_assert!(scene.mirrors_only());
    traced::<true>(scene, buffer, origin, direction, power, rng, &mut |_| {})
}

/// [`trace_photon`], telling `on_ray` every ray it casts (the benchmark replays them).
pub fn trace_photon_observed(
    scene: &Scene,
    origin: Vec3,
    direction: Vec3,
    power: Vec3,
    rng: &mut PhotonRng,
    on_ray: &mut impl FnMut(&Ray),
) -> Fate {
    traced::<false>(scene, None, origin, direction, power, rng, on_ray)
}

/// The tracer; `MIRRORS`: the scene's specular surfaces are all mirrors. The specular
/// interactions are those of `specular::scatter` (mirror, crossing, refraction: the same
/// functions), inline, taking only what a photon follows: through `scatter`'s `Scattering`,
/// whose 120 bytes went through memory, `sphere` took 1.12x the CPU time (one thread, paired
/// runs) and ran 4.1% more instructions.
#[inline(always)]
fn traced<const MIRRORS: bool>(
    scene: &Scene,
    mut buffer: Option<&LightBuffer>,
    origin: Vec3,
    direction: Vec3,
    power: Vec3,
    rng: &mut PhotonRng,
    on_ray: &mut impl FnMut(&Ray),
) -> Fate {
    let emitted_max = power.max_element();
    if !emitted_max.is_finite() || emitted_max <= 0.0 {
        return Fate::Absorbed;
    }
    let mut power = power;
    let mut ray = Ray::new(origin, direction);
    let mut media = MediumStack::new();
    let mut specular_bounces = 0u32;
    for _ in 0..MAX_BOUNCES {
        on_ray(&ray);
        let Some(hit) = scene.intersect_from(buffer.take(), &ray) else {
            return Fate::Escaped;
        };
        // Beer's law over the distance travelled inside the current medium, per channel
        // (among mirrors alone no medium is ever entered).
        if !MIRRORS {
            power *= specular::transmittance(&media, hit.t);
        }
        let d = ray.direction;
        let material = scene.material(&hit);
        let direction = match *material {
            Material::Mirror { reflectance } => {
                // Reflected here, not through a `Scattering`: the enum went through the stack
                // and was read back with wider loads than wrote it (a stalled store forward,
                // 6% of this function's samples on `ring`).
                let b = specular::mirror(reflectance, &hit, d);
                power *= b.weight;
                if !roulette(&mut power, emitted_max, rng) {
                    return Fate::Absorbed;
                }
                b.direction
            }
            // Among mirrors alone no dielectric is met.
            Material::Dielectric {
                ior,
                absorption,
                priority,
            } if !MIRRORS => {
                let medium = Medium {
                    material: hit.material,
                    ior,
                    absorption,
                    priority,
                };
                let (crossing, interface) = specular::crossing(medium, &hit, d, &media);
                let Interface::True { eta_i, eta_t } = interface else {
                    // Inside a medium of higher priority: not a boundary, go straight on.
                    media.cross(&crossing);
                    ray = hit.spawn_ray(d);
                    continue;
                };
                // `specular::scatter`'s boundary, of which a photon takes the directions and F
                // (the whole `Boundary`, 120 bytes, went through memory).
                if !roulette(&mut power, emitted_max, rng) {
                    return Fate::Absorbed;
                }
                let r = specular::refraction(&hit, d, eta_i, eta_t);
                // The reflection with probability F, so the photon keeps its power.
                let u = rng.next_f32();
                match r.refracted {
                    Some(t) if u >= r.fresnel => {
                        media.cross(&crossing);
                        t
                    }
                    _ => r.reflected,
                }
            }
            _ => {
                if !material.receives_caustics() {
                    return Fate::Absorbed;
                }
                if specular_bounces == 0 {
                    return Fate::Direct;
                }
                return Fate::Stored(Caustic {
                    position: hit.position,
                    power,
                    incoming: -d,
                    dither: rng.next_f32(),
                });
            }
        };
        specular_bounces += 1;
        ray = hit.spawn_ray(direction);
    }
    Fate::Capped
}

#[cfg(test)]
mod tests {
    use super::*;
    use scene::Scattering;
    use scene::TriangleDesc;
    use test_kit::scenes::{cuboid, point_light, quad, smooth_sphere};

    fn floor(material: u32) -> [TriangleDesc; 2] {
        test_kit::scenes::floor(2.0, 0.0, material)
    }

    /// A scene with one white 1 W/sr light at (0, 2, 0).
    fn scene(tris: Vec<TriangleDesc>, materials: Vec<Material>) -> Scene {
        let light = point_light(Vec3::new(0.0, 2.0, 0.0), 1.0);
        test_kit::scenes::scene(tris, materials, vec![light], vec![])
    }

    /// Mean stored power and its standard error over `n` photons sent straight down from
    /// (x, 2, 0), with the stored photons checked to be finite and to face up.
    fn straight_down(scene: &Scene, n: u64, x: f32) -> (Vec3, Vec3, u64) {
        let (mut s, mut s2, mut stored) = (glam::DVec3::ZERO, glam::DVec3::ZERO, 0);
        for k in 0..n {
            let mut rng = PhotonRng::new(1, k);
            let o = Vec3::new(x, 2.0, 0.0);
            if let Fate::Stored(c) = trace_photon(scene, o, Vec3::NEG_Y, Vec3::ONE, &mut rng) {
                assert!(c.power.is_finite() && c.position.is_finite());
                assert!(c.incoming.y > 0.999, "incoming {}", c.incoming);
                let p = c.power.as_dvec3();
                s += p;
                s2 += p * p;
                stored += 1;
            }
        }
        let m = s / n as f64;
        let e = ((s2 / n as f64 - m * m) / n as f64).map(f64::sqrt);
        (m.as_vec3(), e.as_vec3(), stored)
    }

    #[test]
    fn slab_of_absorbing_glass_transmits_fresnel_and_beer() {
        // A 0.5 m glass slab above a Lambertian floor, light at normal incidence: the power
        // reaching the floor is (1-F)^2 e^{-sigma d} / (1 - F^2 e^{-2 sigma d}) (all the
        // internal reflections, summed), with F = ((n-1)/(n+1))^2.
        let sigma = Vec3::new(1.0, 2.0, 4.0);
        let glass = Material::Dielectric {
            ior: 1.5,
            absorption: sigma,
            priority: 0,
        };
        let mut tris = floor(0).to_vec();
        tris.extend(cuboid(
            Vec3::new(-1.0, 0.5, -1.0),
            Vec3::new(1.0, 1.0, 1.0),
            1,
            1,
        ));
        let s = scene(
            tris,
            vec![
                Material::Lambert {
                    albedo: Vec3::splat(0.5),
                },
                glass,
            ],
        );
        let n = 200_000;
        let (mean, err, stored) = straight_down(&s, n, 0.1);
        assert!(stored > 0);
        let f = (0.5f32 / 2.5).powi(2);
        for ch in 0..3 {
            let a = (-sigma[ch] * 0.5).exp();
            let t = (1.0 - f).powi(2) * a / (1.0 - f * f * a * a);
            assert!(
                (mean[ch] - t).abs() < 4.0 * err[ch] + 1e-6,
                "channel {ch}: {} +- {} vs {t}",
                mean[ch],
                err[ch]
            );
        }
    }

    #[test]
    fn the_mirrors_only_tracer_gives_the_general_tracers_fates() {
        // A tilted coloured mirror, a smooth-shaded mirror ball, a black box and a Lambertian
        // floor: photons in every direction from between them, each traced by both tracers
        // with the same numbers, meet the mirrors, the black box, the floor directly and the
        // sky.
        let mut tris = floor(0).to_vec();
        tris.extend(quad(
            [
                Vec3::new(-1.0, 1.0, -1.0),
                Vec3::new(1.0, 1.2, -1.0),
                Vec3::new(1.0, 1.2, 1.0),
                Vec3::new(-1.0, 1.0, 1.0),
            ],
            -Vec3::Y,
            1,
            1,
        ));
        tris.extend(smooth_sphere(Vec3::new(0.6, 0.4, 0.3), 0.2, 6, 12, 2, 2));
        tris.extend(cuboid(
            Vec3::new(-0.8, 0.0, -0.8),
            Vec3::new(-0.5, 0.3, -0.5),
            3,
            3,
        ));
        let s = scene(
            tris,
            vec![
                Material::Lambert {
                    albedo: Vec3::splat(0.5),
                },
                Material::Mirror {
                    reflectance: Vec3::new(0.9, 0.5, 0.2),
                },
                Material::Mirror {
                    reflectance: Vec3::ONE,
                },
                Material::Black,
            ],
        );
        assert!(s.mirrors_only());
        let mut kinds = [0u32; 5];
        for k in 0..20_000u64 {
            let mut r = PhotonRng::new(11, k);
            let z = 1.0 - 2.0 * r.next_f32();
            let phi = std::f32::consts::TAU * r.next_f32();
            let q = (1.0 - z * z).max(0.0).sqrt();
            let d = Vec3::new(q * phi.cos(), z, q * phi.sin());
            let o = Vec3::new(0.1, 0.6, -0.2);
            let (mut a, mut b) = (PhotonRng::new(12, k), PhotonRng::new(12, k));
            let general = trace_photon(&s, o, d, Vec3::ONE, &mut a);
            let mirrors = trace_photon_among_mirrors(&s, None, o, d, Vec3::ONE, &mut b);
            assert_eq!(general, mirrors, "photon {k}");
            kinds[match general {
                Fate::Stored(_) => 0,
                Fate::Absorbed => 1,
                Fate::Escaped => 2,
                Fate::Direct => 3,
                Fate::Capped => 4,
            }] += 1;
        }
        assert!(kinds[..4].iter().all(|&n| n > 100), "fates {kinds:?}");
        // A scene with glass is not one of mirrors only.
        let glass = Material::Dielectric {
            ior: 1.5,
            absorption: Vec3::ZERO,
            priority: 0,
        };
        assert!(!scene(floor(0).to_vec(), vec![glass]).mirrors_only());
    }

    #[test]
    fn mirror_reflectance_is_kept_in_expectation() {
        // A horizontal mirror at y = 1 facing down reflects photons shot upwards onto the floor
        // with expected power = reflectance (per channel, Russian roulette on the throughput).
        let r = Vec3::new(0.9, 0.5, 0.2);
        let mut tris = floor(0).to_vec();
        tris.extend(quad(
            [
                Vec3::new(-1.0, 1.0, -1.0),
                Vec3::new(1.0, 1.0, -1.0),
                Vec3::new(1.0, 1.0, 1.0),
                Vec3::new(-1.0, 1.0, 1.0),
            ],
            -Vec3::Y,
            1,
            1,
        ));
        let s = scene(
            tris,
            vec![
                Material::Lambert {
                    albedo: Vec3::splat(0.5),
                },
                Material::Mirror { reflectance: r },
            ],
        );
        let n = 100_000u64;
        let (mut sum, mut sum2) = (glam::DVec3::ZERO, glam::DVec3::ZERO);
        for k in 0..n {
            let mut rng = PhotonRng::new(2, k);
            let fate = trace_photon(&s, Vec3::new(0.0, 0.5, 0.0), Vec3::Y, Vec3::ONE, &mut rng);
            match fate {
                Fate::Stored(c) => {
                    assert!(c.position.y.abs() < 1e-5 && c.incoming.y > 0.999);
                    // Survivors carry the throughput renormalised to the emitted maximum.
                    assert!((c.power.max_element() - 1.0).abs() < 1e-5);
                    sum += c.power.as_dvec3();
                    sum2 += (c.power * c.power).as_dvec3();
                }
                Fate::Absorbed => {}
                other => panic!("unexpected fate {other:?}"),
            }
        }
        let m = sum / n as f64;
        let e = ((sum2 / n as f64 - m * m) / n as f64).map(f64::sqrt);
        for ch in 0..3 {
            assert!(
                (m[ch] - r[ch] as f64).abs() < 4.0 * e[ch] + 1e-9,
                "channel {ch}: {} +- {} vs {}",
                m[ch],
                e[ch],
                r[ch]
            );
        }
    }

    #[test]
    fn black_absorbs_and_direct_light_is_not_stored() {
        let s = scene(floor(0).to_vec(), vec![Material::Black]);
        let mut rng = PhotonRng::new(0, 0);
        let o = Vec3::new(0.1, 1.0, 0.3);
        // -Vec3::Y has negative zeros (once missed by the BVH traversal).
        assert_eq!(
            trace_photon(&s, o, -Vec3::Y, Vec3::ONE, &mut rng),
            Fate::Absorbed
        );
        assert_eq!(
            trace_photon(&s, o, Vec3::Y, Vec3::ONE, &mut rng),
            Fate::Escaped
        );
        let s = scene(
            floor(0).to_vec(),
            vec![Material::Lambert { albedo: Vec3::ONE }],
        );
        assert_eq!(
            trace_photon(&s, o, Vec3::NEG_Y, Vec3::ONE, &mut rng),
            Fate::Direct
        );
        assert_eq!(
            trace_photon(&s, o, -Vec3::Y, Vec3::ZERO, &mut rng),
            Fate::Absorbed
        );
    }

    #[test]
    fn at_a_smooth_spheres_silhouette_photons_take_the_branches_eye_rays_do() {
        // Rays grazing a coarse smooth glass sphere meet facets whose shading normal would
        // send a branch to the wrong side: there the shared specular module falls back to the
        // geometric normal. Photons must follow exactly the branches it gives the eye tracer,
        // the reflection with probability F.
        let mut tris = floor(0).to_vec();
        tris.extend(smooth_sphere(Vec3::new(0.0, 1.0, 0.0), 0.5, 6, 12, 1, 1));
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
        );
        let mut checked = 0;
        for i in 0..400 {
            let x = 0.40 + 0.1 * i as f32 / 400.0;
            let ray = Ray::new(Vec3::new(x, 1.03, -3.0), Vec3::Z);
            let Some(hit) = s.intersect(&ray) else {
                continue;
            };
            let scattering =
                specular::scatter(s.material(&hit), &hit, ray.direction, &MediumStack::new());
            let Some(Scattering::Dielectric(b)) = scattering else {
                continue;
            };
            if b.reflected.shading || checked == 8 {
                continue;
            }
            checked += 1;
            let n = 4000u64;
            let mut reflected = 0;
            for k in 0..n {
                let mut rays = Vec::new();
                let mut rng = PhotonRng::new(9, k);
                trace_photon_observed(
                    &s,
                    ray.origin,
                    ray.direction,
                    Vec3::ONE,
                    &mut rng,
                    &mut |r| rays.push(r.direction),
                );
                let second = rays[1];
                if second == b.reflected.direction {
                    reflected += 1;
                } else {
                    assert_eq!(Some(second), b.refracted.map(|t| t.direction));
                }
            }
            let f = b.fresnel as f64;
            let sd = (f * (1.0 - f) / n as f64).sqrt();
            let got = reflected as f64 / n as f64;
            assert!((got - f).abs() <= 4.0 * sd + 1e-9, "{got} vs F = {f}");
        }
        assert!(checked > 0, "no ray met a silhouette facet");
    }

    #[test]
    fn photons_trapped_between_mirrors_hit_the_cap() {
        // Two parallel perfect mirrors and a photon bouncing between them at normal incidence.
        let mut tris = quad(
            [
                Vec3::new(-1.0, 0.0, -1.0),
                Vec3::new(-1.0, 0.0, 1.0),
                Vec3::new(1.0, 0.0, 1.0),
                Vec3::new(1.0, 0.0, -1.0),
            ],
            Vec3::Y,
            0,
            0,
        )
        .to_vec();
        tris.extend(quad(
            [
                Vec3::new(-1.0, 1.0, -1.0),
                Vec3::new(1.0, 1.0, -1.0),
                Vec3::new(1.0, 1.0, 1.0),
                Vec3::new(-1.0, 1.0, 1.0),
            ],
            -Vec3::Y,
            0,
            1,
        ));
        let s = scene(
            tris,
            vec![Material::Mirror {
                reflectance: Vec3::ONE,
            }],
        );
        let mut rng = PhotonRng::new(0, 0);
        let fate = trace_photon(&s, Vec3::new(0.0, 0.5, 0.0), Vec3::Y, Vec3::ONE, &mut rng);
        assert_eq!(fate, Fate::Capped);
    }

    #[test]
    fn total_internal_reflection_in_a_right_angle_prism() {
        // A 45-45-90 glass prism (right angle at (0, 1), extruded along z): light entering the
        // top face at normal incidence meets the hypotenuse at 45 degrees, beyond the critical
        // angle (41.8), is totally reflected and leaves through the left face towards a
        // Lambertian wall at x = -1. The power reaching the wall is (1-F)^2 / (1-F^2): only
        // Fresnel losses at the two normal-incidence faces (counting the light reflected back
        // and forth inside), none at the hypotenuse.
        let t = |p: [Vec3; 3], n: Vec3| TriangleDesc {
            positions: p,
            normals: Some([n; 3]),
            colors: None,
            material: 1,
            object: 1,
        };
        let v = |x: f32, y: f32, z: f32| Vec3::new(x, y, z);
        let mut tris = vec![
            t(
                [v(0.0, 1.0, -1.0), v(1.0, 1.0, -1.0), v(0.0, 0.0, -1.0)],
                -Vec3::Z,
            ),
            t(
                [v(0.0, 1.0, 1.0), v(0.0, 0.0, 1.0), v(1.0, 1.0, 1.0)],
                Vec3::Z,
            ),
        ];
        tris.extend(quad(
            [
                v(0.0, 1.0, -1.0),
                v(0.0, 1.0, 1.0),
                v(1.0, 1.0, 1.0),
                v(1.0, 1.0, -1.0),
            ],
            Vec3::Y,
            1,
            1,
        ));
        tris.extend(quad(
            [
                v(0.0, 0.0, -1.0),
                v(0.0, 0.0, 1.0),
                v(0.0, 1.0, 1.0),
                v(0.0, 1.0, -1.0),
            ],
            -Vec3::X,
            1,
            1,
        ));
        tris.extend(quad(
            [
                v(0.0, 0.0, -1.0),
                v(1.0, 1.0, -1.0),
                v(1.0, 1.0, 1.0),
                v(0.0, 0.0, 1.0),
            ],
            Vec3::new(1.0, -1.0, 0.0).normalize(),
            1,
            1,
        ));
        tris.extend(quad(
            [
                v(-1.0, -1.0, -2.0),
                v(-1.0, 2.0, -2.0),
                v(-1.0, 2.0, 2.0),
                v(-1.0, -1.0, 2.0),
            ],
            Vec3::X,
            0,
            0,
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
        );
        let n = 100_000u64;
        let (mut sum, mut sum2) = (0.0f64, 0.0f64);
        for k in 0..n {
            let mut rng = PhotonRng::new(4, k);
            let o = Vec3::new(0.6, 3.0, 0.1);
            match trace_photon(&s, o, Vec3::NEG_Y, Vec3::ONE, &mut rng) {
                Fate::Stored(c) => {
                    assert!(
                        (c.position.x + 1.0).abs() < 1e-4,
                        "stored at {}",
                        c.position
                    );
                    assert!(
                        (c.position.y - 0.6).abs() < 1e-3,
                        "stored at {}",
                        c.position
                    );
                    assert!(c.incoming.x > 0.999, "incoming {}", c.incoming);
                    sum += c.power.x as f64;
                    sum2 += (c.power.x as f64).powi(2);
                }
                Fate::Escaped => {}
                other => panic!("unexpected fate {other:?}"),
            }
        }
        let m = sum / n as f64;
        let e = ((sum2 / n as f64 - m * m) / n as f64).sqrt();
        let f = 0.04f64;
        let expected = (1.0 - f).powi(2) / (1.0 - f * f);
        assert!((m - expected).abs() < 4.0 * e, "{m} +- {e} vs {expected}");
    }

    #[test]
    fn liquid_in_glass_refracts_once_between_them_and_absorbs_in_the_liquid_only() {
        // A glass slab (priority 2) over a liquid slab (priority 1) whose top overlaps the
        // glass by 5 cm, as a liquid in a glass is modelled. At normal incidence the photon
        // meets three real interfaces, air/glass, glass/liquid (1.5/1.36) and liquid/air, skips
        // the liquid's top (a false interface inside the glass) and is absorbed over 0.3 m of
        // liquid, not 0.35. Incoherent stacking of the interfaces (R, T per interface, a the
        // one-way attenuation of a layer) gives the transmitted power in closed form.
        let sigma = 3.0f32;
        let mut tris = floor(0).to_vec();
        tris.extend(cuboid(
            Vec3::new(-1.0, 0.8, -1.0),
            Vec3::new(1.0, 1.0, 1.0),
            1,
            1,
        ));
        tris.extend(cuboid(
            Vec3::new(-0.9, 0.5, -0.9),
            Vec3::new(0.9, 0.85, 0.9),
            2,
            2,
        ));
        let s = scene(
            tris,
            vec![
                Material::Lambert { albedo: Vec3::ONE },
                Material::Dielectric {
                    ior: 1.5,
                    absorption: Vec3::ZERO,
                    priority: 2,
                },
                Material::Dielectric {
                    ior: 1.36,
                    absorption: Vec3::splat(sigma),
                    priority: 1,
                },
            ],
        );
        let r = |a: f64, b: f64| ((a - b) / (a + b)).powi(2);
        let (ra, rb, rc) = (r(1.0, 1.5), r(1.5, 1.36), r(1.36, 1.0));
        // Air/glass then glass/liquid, no absorption in the glass.
        let t1 = (1.0 - ra) * (1.0 - rb) / (1.0 - ra * rb);
        let r1_below = rb + (1.0 - rb).powi(2) * ra / (1.0 - ra * rb);
        let a = (-(sigma as f64) * 0.3).exp();
        let expected = t1 * a * (1.0 - rc) / (1.0 - r1_below * a * a * rc);
        let (mean, err, stored) = straight_down(&s, 200_000, 0.1);
        assert!(stored > 0);
        let (m, e) = (mean.x as f64, err.x as f64);
        assert!((m - expected).abs() < 4.0 * e, "{m} +- {e} vs {expected}");
        // Absorbing over the overlap too would give about e^{-0.15} = 0.86 of it: resolved.
        assert!(e < 0.02 * expected);
    }
}

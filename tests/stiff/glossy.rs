//! Near-specular Schlick receivers: sigma 1e-2, 1e-4 and 1e-6 on the ring's floor. The lobe's
//! peak grows like 1/sigma and is 1/sigma wide in t; the caustic estimate evaluates it for each
//! photon's own direction.

use glam::{DVec3, Vec3};
use photon_map::NearestPhotons;
use scene::Material;

use crate::harness::*;

/// The paper's Schlick f_r / c in f64 on the same (f32) inputs.
fn schlick_f64(sigma: f64, n: Vec3, wo: Vec3, wi: Vec3) -> f64 {
    let (n, wo, wi) = (n.as_dvec3().normalize(), wo.as_dvec3(), wi.as_dvec3());
    let (v, vp) = (n.dot(wo), n.dot(wi));
    if v <= 0.0 || vp <= 0.0 {
        return 0.0;
    }
    let (v, vp) = (v.min(1.0), vp.min(1.0));
    let t = n.dot((wo + wi).normalize()).clamp(0.0, 1.0);
    let g = |u: f64| u / (sigma - sigma * u + u);
    let gg = g(v) * g(vp);
    let d = 1.0 + sigma * t * t - t * t;
    (1.0 - gg) / std::f64::consts::PI + gg / (4.0 * std::f64::consts::PI * v * vp) * sigma / (d * d)
}

/// Bound: at floor points across the cardioid, the rendered caustic estimate (the library's
/// f32 pipeline) is within 1e-3 of the same estimate with f_r evaluated in f64, for sigma down
/// to 1e-6; every photon and pixel finite; stored power at most the mirror's 0.9 of what the
/// light sends towards it.
#[test]
fn schlick_sigma_1e_minus_2_4_6_on_a_ring_floor_matches_f64_within_1e_minus_3() {
    for sigma in [1e-2f32, 1e-4, 1e-6] {
        let spec = scene_gen::canonical::ring("ring-glossy", Some(sigma), false);
        let scene = build(&spec, Placement::CANONICAL, 64, 48);
        let traced = trace(&scene, 100_000, 1);
        assert!(
            traced.stats.photons_stored > 10_000,
            "{:?}",
            traced.stats.summary()
        );
        assert_energy_not_created(&scene, &traced, 0.9);
        let estimate = settings(100, 0.1);
        let (layers, _) = render(&scene, Some(&traced.map), estimate, 1);
        assert!(mean(&layers.caustic).x > 0.0);

        let eye = scene.cameras[0].position;
        let mut nearest = NearestPhotons::new(estimate.nearest);
        let (mut worst, mut points) = (0.0f64, 0);
        for i in 0..40 {
            for j in 0..40 {
                let x = Vec3::new(
                    -0.95 + 1.9 * i as f32 / 39.0,
                    0.0,
                    -0.95 + 1.9 * j as f32 / 39.0,
                );
                if x.length() > 0.97 {
                    continue;
                }
                traced.map.locate(x, 0.01, &mut nearest);
                if nearest.is_empty() {
                    continue;
                }
                // Seen from the camera, and from the mirror direction of the first photon
                // found (that photon then sits on the lobe's peak, t = 1 to rounding).
                let wp0 = nearest.found()[0].incoming();
                let mirror = Vec3::new(-wp0.x, wp0.y, -wp0.z);
                for wo in [(eye - x).normalize(), mirror] {
                    let e = caustic_render::radiance_estimate(
                        Vec3::Y,
                        nearest.found(),
                        nearest.distances2(),
                        &estimate,
                        traced.map.power_scale(),
                        |wp| {
                            Material::Schlick {
                                color: Vec3::splat(0.8),
                                sigma,
                            }
                            .brdf(Vec3::Y, wo, wp, Vec3::ONE)
                        },
                    );
                    // The same sum in f64.
                    let r2 = if nearest.len() >= estimate.nearest {
                        nearest.distances2().iter().copied().fold(0.0f32, f32::max)
                    } else {
                        0.01
                    } as f64;
                    let mut sum = DVec3::ZERO;
                    for p in nearest.found() {
                        let wp = p.incoming();
                        if wp.y > 0.0 {
                            let f = 0.8 * schlick_f64(sigma as f64, Vec3::Y, wo, wp);
                            sum += p.power().as_dvec3() * f;
                        }
                    }
                    let reference =
                        sum * traced.map.power_scale() as f64 / (std::f64::consts::PI * r2);
                    assert!(e.radiance.is_finite());
                    if reference.x > 0.0 {
                        worst = worst.max(rel(e.radiance.x as f64, reference.x));
                        points += 1;
                    }
                }
            }
        }
        eprintln!(
            "sigma {sigma:e}: {points} floor points, worst relative error against f64 {worst:e}"
        );
        assert!(points > 500);
        assert!(worst < 1e-3, "sigma {sigma:e}: {worst:e}");
    }
}

//! Dielectrics at the ends of their range: ior 1.0001 and 3.0, absorption from none to
//! underflowing, and paths trapped by total internal reflection until the bounce cap.

use caustic_render::stats::Counters;
use caustic_render::whitted::ThreadState;
use glam::{DVec3, Vec3};
use photon_trace::{Fate, MAX_BOUNCES};
use scene::{Material, Ray};

use crate::harness::*;

const FLOOR: Material = Material::Lambert {
    albedo: Vec3::splat(0.8),
};

fn glass(ior: f32, sigma: f32) -> Material {
    Material::Dielectric {
        ior,
        absorption: Vec3::splat(sigma),
        priority: 0,
    }
}

/// A slab y in [0.5, 0.7] over a floor, lit from the side below the slab.
fn slab(ior: f32, sigma: f32) -> scene::Scene {
    let mut tris = floor_at(0.0, 3.0, 0, 0).to_vec();
    tris.extend(cuboid(
        Vec3::new(-1.0, 0.5, -1.0),
        Vec3::new(1.0, 0.7, 1.0),
        1,
        1,
    ));
    scene_of(
        tris,
        vec![FLOOR, glass(ior, sigma)],
        vec![point_light(Vec3::new(2.0, 0.3, 0.0), 3.0)],
        vec![],
    )
}

/// Transmittance of the slab at normal incidence, all internal reflections summed
/// incoherently: (1 - F)^2 a / (1 - F^2 a^2), a = exp(-sigma d).
fn transmittance(ior: f64, sigma: f64) -> f64 {
    let f = ((ior - 1.0) / (ior + 1.0)).powi(2);
    let a = (-sigma * 0.2).exp();
    (1.0 - f).powi(2) * a / (1.0 - f * f * a * a)
}

/// Bound: for ior 1.0001 and 3.0 and absorption sigma = 0, 1, 100 and 1e4 per metre over
/// 0.2 m (transmitting down to e^-2000, which underflows to 0 in f32): photons at normal
/// incidence deliver the closed-form transmittance within 4 standard errors (plus one
/// photon's share, 1/n, where almost none survive); an eye ray looking down through the slab
/// sees the floor's radiance times it within 1e-4 of the floor's radiance (the eye tracer
/// drops branches below a throughput of 1e-4); photons at 60 degrees land where Snell's law
/// in f64 puts them (after k = 0, 1, 2... internal round trips) within 2e-6 m plus
/// (2k + 2) e tan(60 deg), e = 1.53e-5 m the self-intersection offset of each hit (5.5e-5 m for k = 0,
/// below the 1.4e-4 m by which ior 1.0001 moves them). No photon carries more than its
/// emitted power.
#[test]
fn dielectrics_of_ior_1_0001_and_3_with_absorption_from_none_to_underflow() {
    for ior in [1.0001f32, 3.0] {
        for sigma in [0.0f32, 1.0, 100.0, 1e4] {
            let scene = slab(ior, sigma);
            let t = transmittance(ior as f64, sigma as f64);
            let n = 20_000;
            let (m, e, _, _) = shoot(&scene, Vec3::new(0.1, 2.0, -0.05), Vec3::NEG_Y, n, 7);
            assert!(
                (m.x - t).abs() <= 4.0 * e.x + 1.0 / n as f64,
                "ior {ior} sigma {sigma}: photons {} +- {} vs {t}",
                m.x,
                e.x
            );
            // Eye: straight down through the slab at a floor point lit from the side.
            let w = tracer(&scene, None, settings(1, 0.1));
            let p = Vec3::new(0.1, 0.0, -0.05);
            let s = radiance(&w, p + Vec3::new(0.0, 2.0, 0.0), Vec3::NEG_Y);
            let d = (scene.lights[0].position - p).as_dvec3();
            let floor = 0.8 / std::f64::consts::PI * 3.0 * d.y / d.length().powi(3);
            let eye_err = (s.direct.x as f64 - floor * t).abs() / floor;
            eprintln!(
                "ior {ior} sigma {sigma}: transmittance {t:.6e}, photons {:.6e} +- {:.1e}, eye error {eye_err:.1e} of the floor",
                m.x, e.x
            );
            assert!(eye_err < 1e-4, "ior {ior} sigma {sigma}: eye {eye_err:e}");
        }
        // Oblique incidence: where Snell's law puts the photons, in f64.
        let scene = slab(ior, 0.0);
        let theta = 60f64.to_radians();
        let dir = DVec3::new(theta.sin(), -theta.cos(), 0.0);
        let o = DVec3::new(-2.5, 2.0, -0.05);
        let entry = o + dir * ((o.y - 0.7) / theta.cos());
        let sin_t = theta.sin() / ior as f64;
        let shift = 0.2 * sin_t / (1.0 - sin_t * sin_t).sqrt();
        let (_, _, stored, _) = shoot(&scene, o.as_vec3(), dir.as_vec3(), 20_000, 8);
        assert!(stored.len() > 10_000);
        // Each hit moves the next ray's origin off the surface by its error bound e (128
        // ulps of the slab's largest coordinate, 1.0: 1.53e-5 m), which displaces the path
        // by at most e tan(theta) <= e tan(60 deg) along the slab.
        let e = 128.0 * f32::EPSILON as f64;
        let (mut worst, mut worst_allowed) = (0.0f64, 0.0f64);
        for c in &stored {
            let x = c.position.x as f64;
            let land = |k: f64| entry.x + (2.0 * k + 1.0) * shift + 0.5 * theta.tan();
            let k = ((x - land(0.0)) / (2.0 * shift)).round().max(0.0);
            assert!(k <= 10.0, "{c:?}");
            let allowed = (2.0 * k + 2.0) * e * theta.tan() + 2e-6;
            let err = DVec3::new(x - land(k), c.position.y as f64, c.position.z as f64 - o.z);
            assert!(
                err.length() <= allowed,
                "ior {ior}: {c:?} off by {err} (k = {k})"
            );
            if err.length() > worst {
                (worst, worst_allowed) = (err.length(), allowed);
            }
        }
        eprintln!(
            "ior {ior}: oblique photons within {worst:.2e} m of Snell's law in f64 (allowed {worst_allowed:.2e})"
        );
    }
}

/// Bound: inside glass cubes of ior 1.5 and 3.0, every photon whose direction meets each face
/// beyond the critical angle (here at 54.7 degrees) reflects totally until the cap: its fate
/// is Capped after exactly MAX_BOUNCES rays, every ray finite; a path aimed exactly at a corner ends finite, Capped, Escaped or Stored on the floor with no power gained. An eye ray trapped the same way
/// stops at the depth limit with zero radiance (counted). A light inside the cube: the
/// photons that escape are stored finite, those trapped are counted as capped, no energy
/// created.
#[test]
fn paths_trapped_by_total_internal_reflection_end_at_the_bounce_cap() {
    for ior in [1.5f32, 3.0] {
        let mut tris = floor_at(0.0, 3.0, 0, 0).to_vec();
        tris.extend(cuboid(
            Vec3::new(-0.5, 0.5, -0.5),
            Vec3::new(0.5, 1.5, 0.5),
            1,
            1,
        ));
        let scene = scene_of(
            tris,
            vec![FLOOR, glass(ior, 0.0)],
            vec![point_light(Vec3::new(0.05, 1.02, -0.03), 1.0)],
            vec![],
        );
        for (origin, d) in [
            (Vec3::new(0.1, 0.95, -0.2), Vec3::new(1.0, 1.0, 1.0)),
            (Vec3::new(-0.3, 1.2, 0.1), Vec3::new(-1.0, 1.0, -1.0)),
            (Vec3::new(0.2, 1.1, 0.3), Vec3::new(1.0, -1.0, 1.0)),
        ] {
            let d = d.normalize();
            let mut rays = 0;
            let mut rng = photon_trace::rng::PhotonRng::new(1, 0);
            let fate = photon_trace::trace_photon_observed(
                &scene,
                origin,
                d,
                Vec3::ONE,
                &mut rng,
                &mut |r: &Ray| {
                    assert!(r.origin.is_finite() && r.direction.is_finite());
                    rays += 1;
                },
            );
            assert_eq!(fate, Fate::Capped, "ior {ior} from {origin} along {d}");
            assert_eq!(rays, MAX_BOUNCES);
            // The eye tracer: the depth limit, zero radiance.
            let w = tracer(&scene, None, settings(1, 0.1));
            let mut st = ThreadState::new(&settings(1, 0.1));
            st.counters = Counters::default();
            let s = w.radiance(&Ray::new(origin, d), &mut st);
            assert!(s.is_finite());
            assert_eq!(s.beauty(), Vec3::ZERO);
            assert_eq!(st.counters.depth_limit_hits, 1, "ior {ior} from {origin}");
        }
        // Aimed exactly at a corner of the cube (the three faces meet there, hit at exactly the
        // same distance; the lowest triangle index takes the tie): the photon may leave
        // through the vertex, upwards (Escaped, its energy lost) or down to the floor (Stored,
        // no more power than it set out with), or stay trapped.
        let mut rng = photon_trace::rng::PhotonRng::new(1, 0);
        let corner = Vec3::ONE.normalize();
        let fate = photon_trace::trace_photon(&scene, Vec3::Y, corner, Vec3::ONE, &mut rng);
        match fate {
            Fate::Capped | Fate::Escaped => {}
            Fate::Stored(c) => assert!(
                c.power.is_finite() && c.power.max_element() <= 1.0 && c.position.y == 0.0,
                "{fate:?}"
            ),
            _ => panic!("{fate:?}"),
        }
        let w = tracer(&scene, None, settings(1, 0.1));
        assert!(radiance(&w, Vec3::Y, corner).is_finite());
        let traced = trace(&scene, 20_000, 3);
        assert!(traced.stats.photons_capped > 0 && traced.stats.photons_stored > 0);
        assert_energy_not_created(&scene, &traced, 1.0);
        eprintln!(
            "light inside the ior {ior} cube: {}",
            traced.stats.summary()
        );
    }
}

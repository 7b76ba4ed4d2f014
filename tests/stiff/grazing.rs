//! Grazing light and grazing views: a light 1e-3 above the floor and 1e-3 above the ring's
//! rim, and eye rays meeting the floor at angles down to 5e-5 rad.

use caustic_compare::closed_form::MirrorSetup;
use glam::{DVec3, Vec3};
use photon_map::PhotonMap;
use scene::{Material, Ray};
use scene_gen::MaterialSpec;

use crate::harness::*;

/// f_r of the floor in f64 (Lambert, or the paper's Schlick) for unit n = +y.
fn floor_brdf(m: &Material, wo: DVec3, wi: DVec3) -> f64 {
    match *m {
        Material::Lambert { albedo } => albedo.x as f64 / std::f64::consts::PI,
        Material::Schlick { color, sigma } => {
            let s = sigma as f64;
            let (v, vp) = (wo.y, wi.y);
            if v <= 0.0 || vp <= 0.0 {
                return 0.0;
            }
            let t = (wo + wi).normalize().y;
            let g = |u: f64| u / (s - s * u + u);
            let gg = g(v) * g(vp);
            let d = 1.0 + s * t * t - t * t;
            color.x as f64
                * ((1.0 - gg) / std::f64::consts::PI
                    + gg / (4.0 * std::f64::consts::PI * v * vp) * s / (d * d))
        }
        _ => 0.0,
    }
}

/// Direct radiance at the floor point `p` seen from `eye`, in f64: f_r I cos / d^2.
fn direct_f64(m: &Material, light: Vec3, intensity: f32, eye: Vec3, p: Vec3) -> f64 {
    let (l, e, p) = (light.as_dvec3(), eye.as_dvec3(), p.as_dvec3());
    let d = l - p;
    let wi = d.normalize();
    floor_brdf(m, (e - p).normalize(), wi) * intensity as f64 * wi.y / d.length_squared()
}

/// Bound: with the ring's light 1e-3 above the floor (incidence cosines down to 5e-4) or 1e-3
/// above the rim (rays skimming the black top annulus), the direct light at floor points is
/// within 1e-3 of f_r I cos / d^2 in f64 (no shadow ray lost to self-intersection), photons
/// and pixels finite, stored power at most 0.9 of what the light sends towards the mirror.
#[test]
fn light_grazing_the_floor_and_the_rim_lights_the_floor_within_1e_minus_3() {
    for height in [1e-3f32, 0.4 + 1e-3] {
        let mut spec = scene_gen::canonical::ring("ring-grazing", None, false);
        spec.light_position = Vec3::new(-0.9, height, 0.0);
        let scene = build(&spec, Placement::CANONICAL, 48, 36);
        let traced = trace(&scene, 50_000, 2);
        // 1e-3 above the floor, most photons reach the wall going up and escape over it.
        assert!(
            traced.stats.photons_stored > 100,
            "{}",
            traced.stats.summary()
        );
        assert_energy_not_created(&scene, &traced, 0.9);
        render(&scene, Some(&traced.map), settings(50, 0.1), 1);

        let w = tracer(&scene, None, settings(1, 0.1));
        let light = scene.lights[0].position;
        let floor = scene.materials[0];
        let mut worst = 0.0f64;
        for i in 0..25 {
            for j in 0..25 {
                let p = Vec3::new(-0.96 + 0.08 * i as f32, 0.0, -0.96 + 0.08 * j as f32);
                if p.length() > 0.97 || (p - Vec3::new(light.x, 0.0, light.z)).length() < 0.02 {
                    continue;
                }
                // Seen from above and towards the axis, so the view misses the wall.
                let eye = p + Vec3::new(-0.05 * p.x, 0.3, -0.05 * p.z);
                let s = radiance(&w, eye, p - eye);
                let hit = scene
                    .intersect(&Ray::new(eye, (p - eye).normalize()))
                    .unwrap();
                assert!(hit.material == 0 && hit.position.y == 0.0, "{hit:?}");
                let exact = direct_f64(&floor, light, 5.0, eye, hit.position);
                worst = worst.max(rel(s.direct.x as f64, exact));
            }
        }
        eprintln!("light at height {height}: worst relative error of the direct light {worst:e}");
        assert!(worst < 1e-3, "light at {height}: {worst:e}");
    }
}

/// Bound: eye rays meeting the mirror scene's floor at angles from 1e-2 down to 5e-5 rad (eye
/// 1e-4 above the floor, 2 m away) hit within 1e-5 m of the exact f64 intersection (the hit
/// is recomputed from barycentrics, so its error does not grow like 1/sin of the angle);
/// their direct light is within 1e-3 of f_r I cos / d^2 in f64 (Lambert and Schlick sigma
/// 0.2 floors); the Lambertian caustic estimate seen at grazing equals the one seen from
/// above at the same point within 1e-5 (it does not depend on the view); every pixel of a
/// view from 1e-3 above the floor is finite; traced photons carry no more than the light
/// sends towards the mirror.
#[test]
fn views_at_grazing_angles_hit_and_shade_the_floor_as_in_f64() {
    // The caustic photons of the closed form (analytic, independent of the tracer).
    let setup = MirrorSetup::canonical();
    let mut rng = caustic_render::sampling::Rng::new(4, 0x6d69_7272_6f72);
    let photons = setup.photons(200_000, || rng.next_f32());
    let map = PhotonMap::balanced_in_memory(photons, 200_000);
    for floor in [
        MaterialSpec::Lambert {
            name: "Floor".into(),
            color: 0.5,
        },
        MaterialSpec::Schlick {
            name: "Floor".into(),
            color: 0.5,
            sigma: 0.2,
        },
    ] {
        let lambert = matches!(floor, MaterialSpec::Lambert { .. });
        let mut spec = scene_gen::canonical::mirror("mirror-grazing", floor);
        // A camera 1e-3 above the floor looking along it, into the caustic.
        spec.cameras[0].eye = Vec3::new(1.9, 1e-3, 1.2);
        spec.cameras[0].look_at = Vec3::new(-0.5, 0.0, -0.3);
        let scene = build(&spec, Placement::CANONICAL, 64, 48);
        let traced = trace(&scene, 20_000, 1);
        assert_energy_not_created(&scene, &traced, 1.0);
        let (layers, _) = render(&scene, Some(&map), settings(100, 0.1), 1);
        assert!(mean(&layers.beauty).x > 0.0);

        let w = tracer(&scene, Some(&map), settings(100, 0.1));
        let m = scene.materials[0];
        let light = scene.lights[0].position;
        let (mut worst_hit, mut worst_direct, mut worst_caustic) = (0.0f64, 0.0f64, 0.0f64);
        for height in [2e-2f32, 1e-2, 1e-3, 1e-4] {
            for k in 0..40 {
                // Targets across the caustic, 2 m from the eye horizontally.
                let target = Vec3::new(-0.6 + 0.04 * k as f32, 0.0, -0.7 + 0.03 * k as f32);
                let dir = Vec3::new(1.0, 0.0, 0.4 - 0.02 * k as f32).normalize();
                let eye = target + dir * 2.0 + Vec3::new(0.0, height, 0.0);
                let ray = Ray::new(eye, (target - eye).normalize());
                let hit = scene.intersect(&ray).expect("the floor");
                // The exact intersection with y = 0, in f64.
                let (o, d) = (ray.origin.as_dvec3(), ray.direction.as_dvec3());
                let exact = o + d * (-o.y / d.y);
                worst_hit = worst_hit.max((hit.position.as_dvec3() - exact).length());
                let s = radiance(&w, eye, target - eye);
                let want = direct_f64(&m, light, 1.0, eye, hit.position);
                worst_direct = worst_direct.max(rel(s.direct.x as f64, want));
                if lambert {
                    let above = radiance(&w, hit.position + Vec3::Y, -Vec3::Y);
                    if above.caustic.x > 0.0 || s.caustic.x > 0.0 {
                        worst_caustic =
                            worst_caustic.max(rel(s.caustic.x as f64, above.caustic.x as f64));
                    }
                }
            }
        }
        eprintln!(
            "grazing views ({}): hit error {worst_hit:e} m, direct {worst_direct:e}, caustic vs from above {worst_caustic:e}",
            if lambert { "Lambert" } else { "Schlick 0.2" }
        );
        assert!(worst_hit < 1e-5, "{worst_hit:e}");
        assert!(worst_direct < 1e-3, "{worst_direct:e}");
        assert!(worst_caustic < 1e-5, "{worst_caustic:e}");
    }
}

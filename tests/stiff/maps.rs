//! Tiny maps and extreme search parameters: maps of 0, 1 and 2 photons, N = 1 and N larger
//! than the map, a tiny maximum radius.

use glam::{DVec3, Vec3};
use photon_map::{Photon, PhotonMap};
use scene::Material;

use crate::harness::*;

const ALBEDO: f32 = 0.5;

fn floor_scene() -> scene::Scene {
    let camera = look_at(Vec3::new(0.5, 1.5, 1.5), Vec3::ZERO, 45.0, 48, 36);
    scene_of(
        floor_at(0.0, 2.0, 0, 0).to_vec(),
        vec![Material::Lambert {
            albedo: Vec3::splat(ALBEDO),
        }],
        vec![point_light(Vec3::new(0.0, 1.0, 0.0), 1.0)],
        vec![camera],
    )
}

/// The same map in the three layouts.
fn layouts(photons: &[Photon], emitted: u64) -> Vec<PhotonMap> {
    vec![
        PhotonMap::balanced_in_memory(photons.to_vec(), emitted),
        PhotonMap::bucketed_in_memory(photons.to_vec(), emitted),
        PhotonMap::unbalanced_in_memory(photons.to_vec(), emitted),
    ]
}

/// The estimate at floor point x in f64 from the photon list itself: the N nearest within R
/// (r the N-th one's distance, or R when fewer), those arriving from above counted.
fn brute_force(photons: &[Photon], emitted: u64, x: Vec3, nearest: usize, r_max: f32) -> f64 {
    let mut near: Vec<(f64, &Photon)> = photons
        .iter()
        .map(|p| ((p.position() - x).as_dvec3().length_squared(), p))
        .filter(|(d2, _)| *d2 <= (r_max * r_max) as f64)
        .collect();
    near.sort_by(|a, b| a.0.total_cmp(&b.0));
    near.truncate(nearest);
    let r2 = if near.len() >= nearest {
        near.last().map_or(0.0, |n| n.0)
    } else {
        (r_max * r_max) as f64
    };
    let sum: DVec3 = near
        .iter()
        .filter(|(_, p)| p.incoming().y > 0.0)
        .map(|(_, p)| p.power().as_dvec3())
        .sum();
    ALBEDO as f64 / std::f64::consts::PI * sum.x / emitted as f64 / (std::f64::consts::PI * r2)
}

/// The caustic radiance an eye ray straight down sees at floor point x, and the point it hit
/// (x to rounding: recomputed from barycentrics).
fn caustic_at(
    scene: &scene::Scene,
    map: &PhotonMap,
    nearest: usize,
    r: f32,
    x: Vec3,
) -> (f64, Vec3) {
    let w = tracer(scene, Some(map), settings(nearest, r));
    let ray = scene::Ray::new(x + Vec3::Y, Vec3::NEG_Y);
    let hit = scene.intersect(&ray).expect("the floor").position;
    (
        radiance(&w, ray.origin, ray.direction).caustic.x as f64,
        hit,
    )
}

fn photon(x: f32, z: f32, power: f32, from_above: bool) -> Photon {
    let w = if from_above {
        Vec3::new(0.3, 1.0, -0.2).normalize()
    } else {
        Vec3::new(0.3, -1.0, 0.1).normalize()
    };
    Photon::new(Vec3::new(x, 0.0, z), Vec3::splat(power), w)
}

/// Bound: a map of 0 photons gives no caustic at all (exactly 0); maps of 1 and 2 photons (one
/// of them arriving from below the floor, so ignored) give, at points on, near and beyond
/// R from them, the fixed-radius estimate computed in f64 from the photon list within 1e-6,
/// in the three layouts; rendered views finite.
#[test]
fn maps_of_0_1_and_2_photons_give_the_exact_fixed_radius_estimate() {
    let scene = floor_scene();
    let empty = PhotonMap::balanced_in_memory(Vec::new(), 1000);
    let (layers, _) = render(&scene, Some(&empty), settings(100, 0.1), 1);
    assert!(layers.caustic.iter().all(|c| *c == Vec3::ZERO));
    let one = vec![photon(0.1, -0.2, 3.0, true)];
    let two = vec![
        photon(0.1, -0.2, 3.0, true),
        photon(0.12, -0.15, 5.0, false),
    ];
    let mut worst = 0.0f64;
    for photons in [&one, &two] {
        for map in layouts(photons, 1000) {
            render(&scene, Some(&map), settings(100, 0.1), 1);
            for x in [
                Vec3::new(0.1, 0.0, -0.2),
                Vec3::new(0.15, 0.0, -0.2),
                Vec3::new(0.1, 0.0, -0.11),
                Vec3::new(0.2, 0.0, -0.1),
                Vec3::new(0.5, 0.0, 0.5),
            ] {
                let (got, x) = caustic_at(&scene, &map, 100, 0.1, x);
                let want = brute_force(photons, 1000, x, 100, 0.1);
                worst = worst.max(rel(got, want));
                assert!(
                    rel(got, want) < 1e-6,
                    "{:?} at {x}: {got} vs {want}",
                    map.layout()
                );
            }
        }
    }
    eprintln!("maps of 1 and 2 photons: worst relative error {worst:e}");
}

/// Bound: with N = 1 (r the distance to the nearest photon) and with N = 1000 over a map of 50
/// photons (a fixed-radius search), the estimate at 400 floor points (none on a photon) equals
/// the f64 estimate from the photon list within 1e-5, in the three layouts.
#[test]
fn n_of_1_and_n_larger_than_the_map_give_the_exact_estimate() {
    let scene = floor_scene();
    let photons: Vec<Photon> = (0..50)
        .map(|i| {
            let a = i as f32 * 2.4;
            let r = 0.02 * (i as f32).sqrt();
            photon(r * a.cos(), r * a.sin(), 1.0 + (i % 7) as f32, i % 5 != 0)
        })
        .collect();
    let mut worst = 0.0f64;
    for map in layouts(&photons, 10_000) {
        for (nearest, r) in [(1usize, 0.5f32), (1000, 0.1)] {
            for i in 0..20 {
                for j in 0..20 {
                    let x = Vec3::new(-0.2 + 0.0213 * i as f32, 0.0, -0.2 + 0.0207 * j as f32);
                    let (got, x) = caustic_at(&scene, &map, nearest, r, x);
                    let want = brute_force(&photons, 10_000, x, nearest, r);
                    worst = worst.max(rel(got, want));
                    assert!(
                        rel(got, want) < 1e-5,
                        "N {nearest} {:?} at {x}: {got} vs {want}",
                        map.layout()
                    );
                }
            }
        }
    }
    eprintln!("N = 1 and N = 1000 over 50 photons: worst relative error {worst:e}");
}

/// Bound: maximum radii from 1e-4 m down to 1e-20 m (R^2 = 1e-40, subnormal in f32) give the
/// f64 estimate within 1e-5 at points on photons (found alone: divided by pi R^2, radiances
/// up to 1e36 W/(m^2 sr) here) and next to them (nothing found: 0); 1e-30 m (R^2 = 0 in f32)
/// finds the photon at distance 0 but estimates 0 (nothing to divide by). Never NaN or Inf,
/// views finite.
#[test]
fn a_tiny_maximum_radius_gives_the_exact_estimate_or_zero_never_inf() {
    let scene = floor_scene();
    // Photons exactly where eye rays straight down hit the floor (the hit is recomputed from
    // barycentrics, a few ulps from the aimed point).
    let hit = |x: f32, z: f32| {
        let ray = scene::Ray::new(Vec3::new(x, 1.0, z), Vec3::NEG_Y);
        scene.intersect(&ray).expect("the floor").position
    };
    let photons: Vec<Photon> = (0..200)
        .map(|i| {
            let p = hit(-0.5 + 0.005 * i as f32, 0.1);
            Photon::new(p, Vec3::splat(3.0), Vec3::new(0.3, 1.0, -0.2).normalize())
        })
        .collect();
    let (mut on, mut off) = (0, 0);
    for map in layouts(&photons, 1000) {
        for r in [1e-4f32, 1e-7, 1e-10, 1e-15, 1e-19, 1e-20, 1e-30] {
            render(&scene, Some(&map), settings(100, r), 1);
            for x in [
                Vec3::new(-0.45, 0.0, 0.1),
                Vec3::new(-0.45 + 1e-5, 0.0, 0.1),
                Vec3::new(0.2, 0.0, 0.1),
            ] {
                let (got, x) = caustic_at(&scene, &map, 100, r, x);
                assert!(got.is_finite(), "R {r:e} at {x}: {got}");
                if r * r > 0.0 {
                    let want = brute_force(&photons, 1000, x, 100, r);
                    assert!(rel(got, want) < 1e-5, "R {r:e} at {x}: {got:e} vs {want:e}");
                    if want > 0.0 { on += 1 } else { off += 1 }
                } else {
                    assert_eq!(got, 0.0);
                }
            }
        }
    }
    assert!(on >= 3 * 6 * 2 && off > 0, "{on} {off}");
}

/// Bound: a photon of 1e-3 W (per emitted photon, one
/// emitted) found alone within R = 1e-20 m has a radiance of f_r 1e-3 / (pi R^2) = 5.1e35
/// W/(m^2 sr), well inside f32's range, and the estimate should return it within 1e-5.
#[test]
fn a_tiny_radius_with_a_small_map_gives_a_finite_radiance() {
    let scene = floor_scene();
    let x = scene
        .intersect(&scene::Ray::new(Vec3::new(0.1, 1.0, 0.1), Vec3::NEG_Y))
        .unwrap()
        .position;
    let photons = vec![Photon::new(x, Vec3::splat(1e-3), Vec3::Y)];
    let map = PhotonMap::balanced_in_memory(photons.clone(), 1);
    let (got, at) = caustic_at(&scene, &map, 100, 1e-20, x);
    assert_eq!(at, x);
    let want = brute_force(&photons, 1, x, 100, 1e-20);
    assert!(want.is_finite() && want < 1e38, "{want:e}");
    assert!(rel(got, want) < 1e-5, "{got:e} vs {want:e}");
}

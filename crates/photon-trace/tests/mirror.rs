//! The mirror scene's closed form (SCENES.md, caustic_compare::closed_form): the caustic on
//! the floor is the light of the image source l' = (-1.5, 0.5, 0), E(p) = I (l' - p).y /
//! |l' - p|^3 wherever the segment p -> l' crosses the mirror rectangle. The power stored on the
//! floor must match the integral of E over that region within the Monte Carlo error, and every
//! stored photon must point at l'.

use std::path::PathBuf;

use caustic_compare::closed_form::MirrorSetup;
use glam::{DVec3, Vec3};
use photon_map::Photon;
use photon_trace::{Aiming, Emitter, Shard, trace_batch};
use scene::Scene;

fn scene_path(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(format!("../../scenes/{name}.gltf"))
}

fn floor_point(x: f64, z: f64) -> Vec3 {
    Vec3::new(x as f32, 0.0, z as f32)
}

/// Whether the segment from floor point (x, 0, z) to l' crosses the mirror.
fn lit_by_mirror(x: f64, z: f64) -> bool {
    MirrorSetup::canonical().in_caustic(floor_point(x, z))
}

/// E of the image source (the caller keeps to the lit region), one channel.
fn irradiance(x: f64, z: f64) -> f64 {
    MirrorSetup::canonical()
        .image_irradiance(floor_point(x, z))
        .y as f64
}

/// Composite Simpson on [a, b] with n (even) intervals.
fn simpson(a: f64, b: f64, n: usize, f: impl Fn(f64) -> f64) -> f64 {
    let h = (b - a) / n as f64;
    let mut s = f(a) + f(b);
    for i in 1..n {
        s += f(a + i as f64 * h) * if i % 2 == 1 { 4.0 } else { 2.0 };
    }
    s * h / 3.0
}

/// The caustic power on the floor: E integrated over the lit region by 2-D Simpson quadrature
/// with the region's exact bounds (|z| <= min(2, 3 + 2x) for x in (-1, 2]: where the segment
/// to l' meets the mirror's edge z = +-1), split at the kink x = -1/2.
fn analytic_floor_power() -> f64 {
    let z_max = |x: f64| (3.0 + 2.0 * x).min(2.0);
    let inner = |x: f64| {
        let zm = z_max(x);
        simpson(-zm, zm, 400, |z| irradiance(x, z))
    };
    simpson(-1.0, -0.5, 400, inner) + simpson(-0.5, 2.0, 2000, inner)
}

#[test]
fn quadrature_region_agrees_with_the_geometric_test() {
    // The bounds used by the quadrature describe exactly the points lit through the mirror.
    for i in 0..200 {
        for j in 0..200 {
            let x = -2.0 + 4.0 * (i as f64 + 0.5) / 200.0;
            let z = -2.0 + 4.0 * (j as f64 + 0.5) / 200.0;
            let in_bounds = x > -1.0 && z.abs() <= (3.0 + 2.0 * x).min(2.0);
            assert_eq!(in_bounds, lit_by_mirror(x, z), "at ({x}, {z})");
        }
    }
    // And a brute-force midpoint sum over the floor agrees with the quadrature to 0.5 %.
    let n = 1000;
    let h = 4.0 / n as f64;
    let mut brute = 0.0;
    for i in 0..n {
        for j in 0..n {
            let (x, z) = (-2.0 + (i as f64 + 0.5) * h, -2.0 + (j as f64 + 0.5) * h);
            if lit_by_mirror(x, z) {
                brute += irradiance(x, z) * h * h;
            }
        }
    }
    let q = analytic_floor_power();
    assert!(
        (brute / q - 1.0).abs() < 5e-3,
        "midpoint {brute} vs Simpson {q}"
    );
}

fn mirror_scene() -> Scene {
    let path = scene_path("mirror");
    assert!(
        path.exists(),
        "{} is missing: run scene-gen",
        path.display()
    );
    Scene::load(&path).expect("loading the mirror scene")
}

#[test]
fn floor_caustic_power_matches_the_closed_form() {
    let scene = mirror_scene();
    for aiming in [Aiming::Projected, Aiming::Cones] {
        closed_form_check(&scene, aiming);
    }
}

fn closed_form_check(scene: &Scene, aiming: Aiming) {
    let photons = 400_000u64;
    let emitter = Emitter::new(scene, photons, aiming);
    let (caustics, counts) = trace_batch(scene, &emitter, 17, Shard::WHOLE, 0..photons);
    assert_eq!(counts.emitted, photons);
    assert_eq!(counts.stored as usize, caustics.len());
    assert!(
        counts.stored > photons / 20,
        "too few caustic photons: {counts:?}"
    );
    // Estimate of the floor's caustic power and its standard error, per channel.
    let n = photons as f64;
    let mut sum = DVec3::ZERO;
    let mut sum2 = DVec3::ZERO;
    for c in &caustics {
        let p = c.power.as_dvec3();
        sum += p;
        sum2 += p * p;
        assert!(
            c.position.y.abs() < 1e-4,
            "photon off the floor at {}",
            c.position
        );
        let (x, z) = (c.position.x as f64, c.position.z as f64);
        assert!(x.abs() <= 2.0 + 1e-4 && z.abs() <= 2.0 + 1e-4);
        // Points on the region's boundary may fall either side by rounding.
        let near = |dx: f64, dz: f64| lit_by_mirror(x + dx, z + dz);
        assert!(
            near(0.0, 0.0) || near(1e-4, 0.0) || near(0.0, 1e-4) || near(0.0, -1e-4),
            "caustic photon at ({x}, {z}) outside the region lit through the mirror"
        );
    }
    let mean = sum / n;
    let err = ((sum2 / n - mean * mean) / n).map(f64::sqrt);
    let expected = analytic_floor_power();
    eprintln!(
        "{aiming:?}: floor caustic power traced {} +- {} W ({} of {photons} photons stored), closed form {expected} W",
        mean.y, err.y, counts.stored
    );
    for ch in 0..3 {
        let (m, e) = (mean[ch], err[ch]);
        assert!(
            (m - expected).abs() < 4.0 * e,
            "{aiming:?} channel {ch}: traced {m} +- {e} W, closed form {expected} W"
        );
        // The bound must be meaningful: a few per cent at most.
        assert!(e < 0.02 * expected, "error bar {e} too wide for {expected}");
    }
}

#[test]
fn stored_directions_point_at_the_image_source() {
    let scene = mirror_scene();
    let photons = 50_000u64;
    let emitter = Emitter::new(&scene, photons, Aiming::Projected);
    let (caustics, _) = trace_batch(&scene, &emitter, 3, Shard::WHOLE, 0..photons);
    assert!(!caustics.is_empty());
    // The 20-byte record's direction quantisation: at most 0.8 degrees (photon-map's bound).
    let bound = 0.8f64.to_radians() + 1e-4;
    for c in &caustics {
        let to_image = (MirrorSetup::canonical().image_source().as_dvec3() - c.position.as_dvec3())
            .normalize();
        // Exact (before quantisation) ...
        let exact = c.incoming.as_dvec3().angle_between(to_image);
        assert!(exact < 1e-3, "incoming {} vs {to_image}", c.incoming);
        // ... and as stored.
        let record = Photon::new(c.position, c.power, c.incoming);
        let stored = record.incoming().as_dvec3().angle_between(to_image);
        assert!(
            stored < bound,
            "stored direction off by {} degrees",
            stored.to_degrees()
        );
        assert!(
            record.incoming().y > 0.0,
            "incoming direction must leave the floor"
        );
    }
}

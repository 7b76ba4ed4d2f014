//! The mirror scene's closed form (docs/scenes.md, caustic_compare::closed_form): the caustic
//! on the floor is the light of the image source l' = (-1.5, 0.5, 0), E(p) = I (l' - p).y /
//! |l' - p|^3 wherever the segment p -> l' crosses the mirror rectangle. The power stored on the
//! floor must match the integral of E over that region within the Monte Carlo error, and every
//! stored photon must point at l'. Both emissions (independent random numbers and the
//! low-discrepancy sequence) are checked, the latter also over independent seeds, where its
//! spread is measured against the random's.

use std::path::PathBuf;

use caustic_compare::closed_form::MirrorSetup;
use glam::{DVec3, Vec3};
use photon_map::Photon;
use photon_trace::{Aiming, Emitter, Sequence, Shard, trace_batch};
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
    for sequence in [Sequence::Random, Sequence::R2] {
        for aiming in [Aiming::Projected, Aiming::Cones] {
            closed_form_check(&scene, aiming, sequence);
        }
    }
}

/// The photons' own standard error (exact for independent photons, an overestimate for the
/// low-discrepancy sequence's, whose errors are smaller than independent ones').
fn closed_form_check(scene: &Scene, aiming: Aiming, sequence: Sequence) {
    let photons = 400_000u64;
    let emitter = Emitter::new(scene, photons, aiming, sequence);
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
        "{aiming:?}, {sequence}: floor caustic power traced {} +- {} W ({} of {photons} photons stored), closed form {expected} W",
        mean.y, err.y, counts.stored
    );
    for ch in 0..3 {
        let (m, e) = (mean[ch], err[ch]);
        assert!(
            (m - expected).abs() < 4.0 * e,
            "{aiming:?}, {sequence}, channel {ch}: traced {m} +- {e} W, closed form {expected} W"
        );
        // The bound must be meaningful: a few per cent at most.
        assert!(e < 0.02 * expected, "error bar {e} too wide for {expected}");
    }
}

#[test]
fn stored_directions_point_at_the_image_source() {
    let scene = mirror_scene();
    let photons = 50_000u64;
    let emitter = Emitter::new(&scene, photons, Aiming::Projected, Sequence::R2);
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

/// The cells of the floor compared one by one: 0.5 m squares over x in [-0.5, 2], z in [-2, 2],
/// all inside the region lit through the mirror (so the closed form integrates smoothly).
const CELLS_X: usize = 5;
const CELLS_Z: usize = 8;

fn cell_of(x: f64, z: f64) -> Option<usize> {
    let (i, j) = (((x + 0.5) / 0.5).floor(), ((z + 2.0) / 0.5).floor());
    ((0.0..CELLS_X as f64).contains(&i) && (0.0..CELLS_Z as f64).contains(&j))
        .then(|| i as usize * CELLS_Z + j as usize)
}

fn cell_power(cell: usize) -> f64 {
    let (x0, z0) = (
        -0.5 + 0.5 * (cell / CELLS_Z) as f64,
        -2.0 + 0.5 * (cell % CELLS_Z) as f64,
    );
    simpson(x0, x0 + 0.5, 40, |x| {
        simpson(z0, z0 + 0.5, 40, |z| irradiance(x, z))
    })
}

/// One run's floor power (green channel, per emitted photon): in total and per cell, each
/// with its sum of squares over the photons.
struct FloorPower {
    total: (f64, f64),
    cells: Vec<(f64, f64)>,
    photons: f64,
}

fn floor_power(scene: &Scene, photons: u64, seed: u64, sequence: Sequence) -> FloorPower {
    let emitter = Emitter::new(scene, photons, Aiming::Projected, sequence);
    let (caustics, _) = trace_batch(scene, &emitter, seed, Shard::WHOLE, 0..photons);
    let mut f = FloorPower {
        total: (0.0, 0.0),
        cells: vec![(0.0, 0.0); CELLS_X * CELLS_Z],
        photons: photons as f64,
    };
    for c in &caustics {
        let p = c.power.y as f64;
        f.total.0 += p;
        f.total.1 += p * p;
        if let Some(i) = cell_of(c.position.x as f64, c.position.z as f64) {
            f.cells[i].0 += p;
            f.cells[i].1 += p * p;
        }
    }
    f
}

/// Mean and standard error over independent replicates.
fn over_replicates(values: &[f64]) -> (f64, f64) {
    let m = values.len() as f64;
    let mean = values.iter().sum::<f64>() / m;
    let var = values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (m - 1.0);
    (mean, (var / m).sqrt())
}

/// Unbiased, cell by cell, and less spread: over 16 independent seeds, the low-discrepancy
/// emission's floor power (in total and in each of 40 cells) agrees with the closed form within
/// the replicates' own standard error, and with the random emission's within the two runs'
/// combined Monte Carlo error; and its seed-to-seed spread of the total is several times
/// smaller than the random emission's at the same photon count.
#[test]
fn low_discrepancy_emission_is_unbiased_and_spreads_less() {
    let scene = mirror_scene();
    let (seeds, photons) = (16u64, 25_000u64);
    let runs = |sequence| -> Vec<FloorPower> {
        (0..seeds)
            .map(|s| floor_power(&scene, photons, 100 + s, sequence))
            .collect()
    };
    let (r2, random) = (runs(Sequence::R2), runs(Sequence::Random));
    let expected = analytic_floor_power();
    let totals =
        |rs: &[FloorPower]| -> Vec<f64> { rs.iter().map(|r| r.total.0 / r.photons).collect() };
    let (m_r2, e_r2) = over_replicates(&totals(&r2));
    let (m_rand, e_rand) = over_replicates(&totals(&random));
    eprintln!(
        "floor power over {seeds} seeds of {photons} photons: r2 {m_r2} +- {e_r2}, random {m_rand} +- {e_rand}, closed form {expected}"
    );
    for (what, m, e) in [("r2", m_r2, e_r2), ("random", m_rand, e_rand)] {
        assert!(
            (m - expected).abs() < 4.0 * e,
            "{what}: {m} +- {e} W, closed form {expected} W"
        );
    }
    // Measured: about 1/9 of the random emission's spread.
    assert!(e_r2 < e_rand / 4.0, "spread {e_r2} vs random {e_rand}");

    // Cell by cell: the pooled runs against each other and against the closed form. The
    // error of a pooled run is its photons' standard error (for r2 an overestimate).
    let pooled = |rs: &[FloorPower], i: usize| {
        let n: f64 = rs.iter().map(|r| r.photons).sum();
        let (s, s2) = rs
            .iter()
            .fold((0.0, 0.0), |(a, b), r| (a + r.cells[i].0, b + r.cells[i].1));
        let m = s / n;
        (m, ((s2 / n - m * m) / n).sqrt())
    };
    for i in 0..CELLS_X * CELLS_Z {
        let exact = cell_power(i);
        let (a, ea) = pooled(&r2, i);
        let (b, eb) = pooled(&random, i);
        let combined = (ea * ea + eb * eb).sqrt();
        assert!(
            (a - b).abs() < 4.0 * combined,
            "cell {i}: r2 {a} +- {ea}, random {b} +- {eb}"
        );
        for (what, m, e) in [("r2", a, ea), ("random", b, eb)] {
            assert!(
                (m - exact).abs() < 4.0 * e,
                "cell {i}: {what} {m} +- {e}, closed form {exact}"
            );
        }
        // The seeds' spread for the cell, for r2 (its real error), well inside the bound.
        let (m, e) = over_replicates(
            &r2.iter()
                .map(|r| r.cells[i].0 / r.photons)
                .collect::<Vec<_>>(),
        );
        assert!(
            (m - exact).abs() < 4.5 * e.max(1e-3 * exact),
            "cell {i}: r2 over seeds {m} +- {e}, closed form {exact}"
        );
    }
}

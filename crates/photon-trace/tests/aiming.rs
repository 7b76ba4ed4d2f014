//! Aiming at the specular objects must not bias: the caustic power reaching the floor with
//! aimed emission equals the power with uniform emission over the whole sphere, within the
//! Monte Carlo error (4 combined standard errors), with either emission sequence (the random
//! reference is the independent random emission; the photons' own standard error is an
//! overestimate for the low-discrepancy one).

use std::path::PathBuf;

use glam::DVec3;
use photon_trace::{Aiming, Emitter, Sequence, Shard, trace_batch};
use scene::Scene;

fn load(name: &str) -> Scene {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(format!("../../scenes/{name}.gltf"));
    Scene::load(&path).unwrap_or_else(|e| panic!("{e} (run scene-gen)"))
}

/// Caustic power stored (per channel: mean over emitted photons) and its standard error.
fn caustic_power(
    scene: &Scene,
    photons: u64,
    seed: u64,
    aiming: Aiming,
    sequence: Sequence,
) -> (DVec3, DVec3) {
    let emitter = Emitter::new(scene, photons, aiming, sequence);
    let (caustics, counts) = trace_batch(scene, &emitter, seed, Shard::WHOLE, 0..photons);
    assert_eq!(counts.emitted, photons);
    let n = photons as f64;
    let (mut s, mut s2) = (DVec3::ZERO, DVec3::ZERO);
    for c in &caustics {
        let p = c.power.as_dvec3();
        s += p;
        s2 += p * p;
    }
    let m = s / n;
    (m, ((s2 / n - m * m) / n).map(f64::sqrt))
}

fn check(name: &str, aimed_photons: u64, uniform_photons: u64) {
    let scene = load(name);
    let (u, eu) = caustic_power(
        &scene,
        uniform_photons,
        2,
        Aiming::Uniform,
        Sequence::Random,
    );
    for sequence in [Sequence::Random, Sequence::R2] {
        for aiming in [Aiming::Projected, Aiming::Cones] {
            let (a, ea) = caustic_power(&scene, aimed_photons, 1, aiming, sequence);
            eprintln!(
                "{name}: {aiming:?}, {sequence} {} +- {}, uniform {} +- {}",
                a.x, ea.x, u.x, eu.x
            );
            compare(name, aiming, (a, ea), (u, eu));
        }
    }
}

fn compare(name: &str, aiming: Aiming, (a, ea): (DVec3, DVec3), (u, eu): (DVec3, DVec3)) {
    for ch in 0..3 {
        let sigma = (ea[ch] * ea[ch] + eu[ch] * eu[ch]).sqrt();
        assert!(a[ch] > 0.0);
        assert!(
            (a[ch] - u[ch]).abs() < 4.0 * sigma,
            "{name} channel {ch}: {aiming:?} {} +- {}, uniform {} +- {}",
            a[ch],
            ea[ch],
            u[ch],
            eu[ch]
        );
        // Meaningful: the comparison resolves a few per cent.
        assert!(sigma < 0.03 * a[ch], "{name}: error bar {sigma} too wide");
    }
}

#[test]
fn mirror_aimed_equals_uniform() {
    check("mirror", 200_000, 800_000);
}

#[test]
fn ring_aimed_equals_uniform() {
    check("ring", 200_000, 600_000);
}

#[test]
fn sphere_aimed_equals_uniform() {
    // The sphere covers 1 % of the light's sphere of directions: uniform emission needs many
    // photons, but most of them cost one ray.
    check("sphere", 100_000, 3_000_000);
}

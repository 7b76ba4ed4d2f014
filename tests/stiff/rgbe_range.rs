//! Photon powers near the ends of the RGBE range: lights of 1e-25 and 1e25 W/sr.

use scene_gen::MaterialSpec;

use crate::harness::*;

fn mirror(intensity: f64) -> scene::Scene {
    let spec = scene_gen::canonical::mirror(
        "mirror-rgbe",
        MaterialSpec::Lambert {
            name: "Floor".into(),
            color: 0.5,
        },
    );
    let at = Placement {
        intensity,
        ..Placement::CANONICAL
    };
    build(&spec, at, 48, 36)
}

/// Bound: with lights of 2^-83 (1.03e-25) and 2^83 (9.7e24) W/sr, every stored photon is the
/// 1 W/sr photon with its RGBE exponent moved by exactly -83 or +83 (same position, direction
/// and mantissas: nothing clips, nothing flushes), and the rendered layers are the 1 W/sr
/// layers times 2^-83 or 2^83 bit for bit. With lights of exactly 1e-25 and 1e25 W/sr (not
/// powers of two, so the dithered mantissas differ), every photon is within 1/85 of the
/// 1 W/sr photon's power times the intensity, the direct layer is within 1e-6 of it pixel by
/// pixel, and the caustic layer's mean within 1e-3. No energy created at any intensity.
#[test]
fn lights_of_1e_minus_25_and_1e25_w_per_sr_scale_the_images_exactly_without_clipping() {
    let base_scene = mirror(1.0);
    let base = trace(&base_scene, 100_000, 5);
    assert!(base.photons.len() > 10_000);
    assert_energy_not_created(&base_scene, &base, 1.0);
    let estimate = settings(50, 0.1);
    let (base_layers, _) = render(&base_scene, Some(&base.map), estimate, 1);
    let base_caustic = mean(&base_layers.caustic).x;
    assert!(base_caustic > 0.0);

    for k in [-83i32, 83] {
        let scale = 2f64.powi(k);
        let scene = mirror(scale);
        let traced = trace(&scene, 100_000, 5);
        assert_energy_not_created(&scene, &traced, 1.0);
        assert_eq!(traced.photons.len(), base.photons.len());
        for (p, q) in traced.photons.iter().zip(&base.photons) {
            assert_eq!((p.position, p.theta, p.phi), (q.position, q.theta, q.phi));
            assert_eq!(p.energy[..3], q.energy[..3], "mantissas");
            assert_eq!(p.energy[3] as i32, q.energy[3] as i32 + k, "exponent");
        }
        let (layers, _) = render(&scene, Some(&traced.map), estimate, 1);
        let s = scale as f32;
        for (name, a, b) in [
            ("direct", &layers.direct, &base_layers.direct),
            ("caustic", &layers.caustic, &base_layers.caustic),
        ] {
            for (x, y) in a.iter().zip(b.iter()) {
                assert_eq!(*x, *y * s, "{name} layer at 2^{k} W/sr");
            }
        }
    }

    for scale in [1e-25f64, 1e25] {
        let scene = mirror(scale);
        let traced = trace(&scene, 100_000, 5);
        assert_energy_not_created(&scene, &traced, 1.0);
        // Russian roulette compares ratios of powers: the same photons survive.
        assert_eq!(traced.photons.len(), base.photons.len());
        let mut worst = 0.0f64;
        for (p, q) in traced.photons.iter().zip(&base.photons) {
            assert_eq!(p.position, q.position);
            let (a, b) = (p.power().x as f64, q.power().x as f64 * scale);
            assert!(a > 0.0 && a < 1e38, "clipped: {a:e}");
            worst = worst.max((a - b).abs() / b);
        }
        assert!(
            worst <= 1.0 / 85.0,
            "{scale:e}: photon power off by {worst:e}"
        );
        let (layers, _) = render(&scene, Some(&traced.map), estimate, 1);
        let s = scale as f32;
        for (x, y) in layers.direct.iter().zip(&base_layers.direct) {
            let want = *y * s;
            assert!(
                (*x - want).abs().max_element() <= 1e-6 * want.max_element(),
                "{scale:e}: direct {x} vs {want}"
            );
        }
        let m = mean(&layers.caustic).x;
        let r = rel(m, base_caustic * scale);
        eprintln!(
            "{scale:e} W/sr: photons within {worst:e} of the scaled ones, caustic mean within {r:e}"
        );
        assert!(
            r < 1e-3,
            "{scale:e}: caustic mean {m:e} vs {:e}",
            base_caustic * scale
        );
    }
}

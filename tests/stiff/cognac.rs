//! The cognac scene (glass of priority 2 holding a liquid of priority 1 with amber Beer's
//! law, on 131k triangles of sand): the richest light paths of the canonical set.

use glam::DVec3;

use crate::harness::*;

/// Bound: photons and pixels finite, no energy created (the glass and the liquid only lose
/// power), with both kernels; scaled by 2^10 (the liquid's attenuation distance with it) the
/// photons and both images are the canonical scale's bit for bit.
#[test]
fn cognac_nested_media_stay_finite_lose_energy_and_scale_exactly() {
    let photons = 20_000;
    let run = |scale: f64| {
        // Beer's law is per metre: a scene scaled by s keeps its colours with its attenuation
        // distances scaled by s too.
        let mut spec = scene_gen::canonical::cognac("cognac-stiff", 64);
        for o in &mut spec.objects {
            if let scene_gen::MaterialSpec::Glass {
                volume: Some(v), ..
            } = &mut o.material
            {
                v.attenuation_distance *= scale as f32;
            }
        }
        let p = Placement {
            scale,
            offset: DVec3::ZERO,
            intensity: scale * scale,
        };
        let scene = build(&spec, p, 48, 36);
        let traced = trace(&scene, photons, 3);
        assert_photons_finite(&traced.photons);
        assert_energy_not_created(&scene, &traced, 1.0);
        let knn = settings(50, 0.05 * scale as f32);
        let (a, _) = render(&scene, Some(&traced.map), knn, 1);
        let auto = caustic_render::estimate::EstimateSettings {
            kernel: caustic_render::estimate::Kernel::Auto,
            ..knn
        };
        let (b, _) = render(&scene, Some(&traced.map), auto, 1);
        (traced, a, b)
    };
    let (t1, a1, b1) = run(1.0);
    assert!(!t1.photons.is_empty(), "the glass casts a caustic");
    assert!(mean(&a1.caustic).x > 0.0 || mean(&b1.caustic).x > 0.0);
    let s = 1024.0;
    let (t2, a2, b2) = run(s);
    assert_eq!(t1.photons.len(), t2.photons.len());
    for (p, q) in t1.photons.iter().zip(&t2.photons) {
        assert_eq!(p.position() * s as f32, q.position());
        assert_eq!(p.power() * (s * s) as f32, q.power());
    }
    assert_eq!(a1, a2, "paper's estimate at scale 2^10");
    assert_eq!(b1, b2, "default kernel at scale 2^10");
}

//! The caustic layer of the mirror scene against its closed form (docs/scenes.md), with photons
//! generated analytically (independent of the photon tracer). The full-size target (1e6
//! photons, N = 500: bias within 1%, RMS within 6%) is measured by scripts/mirror-error; here a
//! smaller image and N = 200, with bounds loosened accordingly: the bias allows N/(N-1) - 1 =
//! 0.5%, RGBE's 0.2% and the blur of a convex E over the disc; the RMS weighted by L (the
//! issue's measure) is about 1.5/sqrt(N) on this view because L varies fifty-fold over it.

mod common;

use caustic_compare::closed_form::{MirrorSetup, caustic_error};
use caustic_render::estimate::{EstimateSettings, Kernel};
use glam::Vec3;
use photon_map::PhotonMap;
use scene::Material;

fn check(floor: Material, emitted: u64, nearest: usize, bias_max: f64, rms_max: f64) {
    let scene = common::mirror_scene(floor, 160, 120);
    let setup = MirrorSetup::canonical();
    let mut rng = caustic_render::sampling::Rng::new(11, 0x6d69_7272_6f72);
    let photons = setup.photons(emitted, || rng.next_f32());
    assert!(photons.len() as u64 > emitted / 10);
    let map = PhotonMap::balanced_in_memory(photons, emitted);
    let t = std::time::Instant::now();
    let layers = common::render(&scene, &map, nearest, 0.25, 1);
    eprintln!("render {:.2} s", t.elapsed().as_secs_f64());
    let err = caustic_error(&scene, &scene.cameras[0], &layers.caustic, &setup, 3, 0.1).unwrap();
    eprintln!("{floor:?}: {err:?}");
    assert!(err.pixels > 2000, "{err:?}");
    assert!(err.bias.abs() < bias_max, "{err:?}");
    assert!(err.rel_rmse < rms_max, "{err:?}");
    // A kNN estimate's own relative noise is about 1/sqrt(N) per pixel.
    assert!(err.pixel_rel_rms < 1.3 / (nearest as f64).sqrt(), "{err:?}");
    // Beauty is exactly direct + caustic.
    for i in 0..layers.beauty.len() {
        assert_eq!(layers.beauty[i], layers.direct[i] + layers.caustic[i]);
    }
}

#[test]
fn lambertian_floor_matches_the_closed_form() {
    check(
        Material::Lambert {
            albedo: Vec3::splat(0.5),
        },
        1_000_000,
        200,
        0.025,
        2.2 / 200f64.sqrt(),
    );
}

#[test]
fn schlick_floor_matches_the_closed_form() {
    check(
        Material::Schlick {
            color: Vec3::splat(0.5),
            sigma: 0.2,
        },
        1_000_000,
        200,
        0.025,
        2.2 / 200f64.sqrt(),
    );
}

/// The footprint kernels against the closed form: no disc blur, so the bias is only RGBE's and
/// the box filter's (second order in the pixel's size), and what error remains is noise: the
/// mean of two renders from independent photons has about 1/sqrt(2) of one render's error
/// (a systematic error would not shrink).
fn check_footprint(floor: Material, kernel: Kernel) {
    let scene = common::mirror_scene(floor, 80, 60);
    let setup = MirrorSetup::canonical();
    let emitted = 2_000_000;
    let estimate = EstimateSettings {
        kernel,
        ..EstimateSettings::knn(100, 0.25)
    };
    let render = |seed| {
        let mut rng = caustic_render::sampling::Rng::new(seed, 0x6d69_7272_6f72);
        let map = PhotonMap::balanced_in_memory(setup.photons(emitted, || rng.next_f32()), emitted);
        common::render_counted(&scene, &map, estimate, 1)
    };
    let (a, counters) = render(11);
    let (b, _) = render(12);
    let error = |caustic: &[Vec3]| {
        caustic_error(&scene, &scene.cameras[0], caustic, &setup, 3, 0.1).unwrap()
    };
    let ea = error(&a.caustic);
    let mean: Vec<Vec3> = a
        .caustic
        .iter()
        .zip(&b.caustic)
        .map(|(x, y)| 0.5 * (x + y))
        .collect();
    let em = error(&mean);
    let per_footprint = counters.mean_photons_found();
    eprintln!(
        "{floor:?} {kernel:?}: {ea:?}, mean of two {em:?}, {per_footprint:.1} photons a footprint"
    );
    assert!(ea.pixels > 1000, "{ea:?}");
    assert!(per_footprint > 100.0, "{per_footprint}");
    if kernel == Kernel::Footprint {
        assert_eq!(counters.disc_estimates, 0);
    }
    assert!(ea.bias.abs() < 0.005, "{ea:?}");
    assert!(em.bias.abs() < 0.005, "{em:?}");
    assert!(em.rel_rmse < 0.8 * ea.rel_rmse, "{ea:?} {em:?}");
    assert!(em.pixel_rel_rms < 0.8 * ea.pixel_rel_rms, "{ea:?} {em:?}");
}

#[test]
fn footprint_estimate_matches_the_closed_form() {
    let lambert = Material::Lambert {
        albedo: Vec3::splat(0.5),
    };
    check_footprint(lambert, Kernel::Footprint);
    check_footprint(lambert, Kernel::Auto);
    check_footprint(
        Material::Schlick {
            color: Vec3::splat(0.5),
            sigma: 0.2,
        },
        Kernel::Auto,
    );
}

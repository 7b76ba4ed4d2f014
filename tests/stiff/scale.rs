//! Scale and position: the canonical scenes a million times larger and smaller, and 1e5 m
//! from the origin.

use caustic_render::film::Layers;
use glam::{DVec3, Vec3};
use scene::Ray;
use scene_gen::{MaterialSpec, SceneSpec};

use crate::harness::*;

fn at(scale: f64, offset: DVec3) -> Placement {
    Placement {
        scale,
        offset,
        // Irradiance at corresponding points unchanged: I s^2 / (d s)^2.
        intensity: scale * scale,
    }
}

fn ring() -> SceneSpec {
    scene_gen::canonical::ring("ring-placed", None, false)
}

fn sphere() -> SceneSpec {
    let mut spec = scene_gen::canonical::sphere("sphere-placed", None);
    // A coarser sphere than the canonical one (64 x 128 facets) keeps the suite fast.
    spec.objects[1].mesh = scene_gen::shapes::uv_sphere(DVec3::new(0.0, 0.55, 0.0), 0.5, 64, 128);
    spec
}

fn mirror() -> SceneSpec {
    scene_gen::canonical::mirror(
        "mirror-placed",
        MaterialSpec::Lambert {
            name: "Floor".into(),
            color: 0.5,
        },
    )
}

/// Traces and renders `spec` placed `p`, the estimate's radius scaled with it: the paper's
/// estimate, then the default kernel (the footprint of ray differentials) into `auto`.
fn view(spec: &SceneSpec, p: Placement, photons: u64) -> (Layers, Traced) {
    view_both(spec, p, photons).0
}

fn view_both(spec: &SceneSpec, p: Placement, photons: u64) -> ((Layers, Traced), Layers) {
    let scene = build(spec, p, 64, 48);
    let traced = trace(&scene, photons, 9);
    assert_energy_not_created(&scene, &traced, 1.0);
    let knn = settings(100, 0.1 * p.scale as f32);
    let (layers, _) = render(&scene, Some(&traced.map), knn, 1);
    let auto = caustic_render::estimate::EstimateSettings {
        kernel: caustic_render::estimate::Kernel::Auto,
        ..knn
    };
    let (footprint, _) = render(&scene, Some(&traced.map), auto, 1);
    ((layers, traced), footprint)
}

/// Bound: scaled by 2^20 and 2^-20 (about 1e6 and 1e-6, exact in binary), the ring and the
/// sphere give the canonical scale's photons (positions times the scale, powers times its
/// square) and images bit for bit. Scaled by exactly 1e6 and 1e-6, the vertices move by
/// rounding (6e-8 of the coordinates), which can tip a discrete choice of the emitter (the
/// iterated axis of the aiming cone lands on the mirror image of its canonical axis at 1e-6),
/// so the photons are another realisation of the same emission: the direct layer (no photons)
/// is the canonical one within 1e-5 (mean, and all but 1% of the pixels), the stored power
/// per emitted photon within 4 combined standard errors, and the caustic layer's mean within
/// 4 sqrt(2) relative standard errors of the stored power. Photons and pixels finite, no
/// energy created.
#[test]
fn a_scene_a_million_times_larger_or_smaller_renders_the_same_image() {
    let photons = 50_000;
    let (ring_view, ring_footprint) = view_both(&ring(), Placement::CANONICAL, photons);
    let (sphere_view, sphere_footprint) = view_both(&sphere(), Placement::CANONICAL, photons);
    let canonical = [ring_view, sphere_view];
    let footprints = [ring_footprint, sphere_footprint];
    for k in [20i32, -20] {
        let s = 2f64.powi(k);
        for ((spec, (a, ta)), fa) in [ring(), sphere()].iter().zip(&canonical).zip(&footprints) {
            let ((b, tb), fb) = view_both(spec, at(s, DVec3::ZERO), photons);
            // The footprints scale exactly with the scene too.
            assert_eq!(*fa, fb, "{} at scale 2^{k}, default kernel", spec.name);
            assert_eq!(ta.photons.len(), tb.photons.len());
            for (p, q) in ta.photons.iter().zip(&tb.photons) {
                assert_eq!(p.position() * s as f32, q.position());
                assert_eq!((p.theta, p.phi), (q.theta, q.phi));
                assert_eq!(p.power() * (s * s) as f32, q.power());
            }
            assert_eq!(*a, b, "{} at scale 2^{k}", spec.name);
        }
    }
    for s in [1e6f64, 1e-6] {
        for (spec, (a, ta)) in [ring(), sphere()].iter().zip(&canonical) {
            let (b, tb) = view(spec, at(s, DVec3::ZERO), photons);
            let name = &spec.name;
            let (ma, mb) = (mean(&a.direct).x, mean(&b.direct).x);
            let off = a
                .direct
                .iter()
                .zip(&b.direct)
                .filter(|(p, q)| (p.x - q.x).abs() as f64 > 1e-5 * p.x.abs() as f64 + 1e-9 * ma)
                .count();
            assert!(
                rel(ma, mb) < 1e-5,
                "{name} at {s:e}: direct mean {mb} vs {ma}"
            );
            assert!(
                off * 100 <= a.direct.len(),
                "{name} at {s:e}: {off} direct pixels differ"
            );
            let ((pa, ea), (pb, eb)) = (stored_power(ta), stored_power(&tb));
            let pb = pb / (s * s);
            let eb = eb / (s * s);
            let combined = (ea.x * ea.x + eb.x * eb.x).sqrt();
            assert!(
                (pa.x - pb.x).abs() < 4.0 * combined,
                "{name} at {s:e}: stored {} vs {} +- {combined}",
                pb.x,
                pa.x
            );
            let (ca, cb) = (mean(&a.caustic).x, mean(&b.caustic).x);
            let allowed = 4.0 * 2f64.sqrt() * ea.x / pa.x;
            eprintln!(
                "{name} at scale {s:e}: direct mean within {:.1e} ({off} pixels beyond 1e-5), stored power within {:.1e} (sigma {:.1e}), caustic mean within {:.1e} (allowed {allowed:.1e})",
                rel(ma, mb),
                rel(pa.x, pb.x),
                combined / pa.x,
                rel(ca, cb)
            );
            assert!(
                rel(ca, cb) < allowed,
                "{name} at {s:e}: caustic mean {cb} vs {ca}"
            );
        }
    }
}

/// Where the scenes go: 1e5 m from the origin along the diagonal, so that every coordinate is
/// about 57735 m, where f32's spacing is 2^-8 m = 3.9 mm.
const FAR: DVec3 = DVec3::splat(57_735.026_918_962_58);

/// Bound: 1e5 m from the origin (every coordinate about 57735 m: f32 spacing 2^-8 m), the
/// placed vertices, light and camera are within half a spacing (1.95 mm) of their exact f64
/// positions, and that is all the precision lost: photons stored exactly on the floor's
/// plane (as rounded), the direct light at floor points in front of the mirror within 1e-5 of
/// f_r I cos / d^2 in f64 on the same f32 positions (differences of nearby coordinates are
/// exact in f32). Photons and pixels finite, no energy created (mirror and ring scenes).
#[test]
fn a_scene_1e5_m_from_the_origin_loses_only_the_rounding_of_its_coordinates() {
    let spec = mirror();
    let p = at(1.0, FAR);
    let scene = build(&spec, p, 48, 36);
    let half_spacing = 2f64.powi(-9);
    for t in triangles(&spec, p)
        .iter()
        .zip(triangles(&spec, Placement::CANONICAL))
    {
        for (v, c) in t.0.positions.iter().zip(t.1.positions) {
            let exact = FAR + c.as_dvec3();
            assert!((v.as_dvec3() - exact).abs().max_element() <= half_spacing);
        }
    }
    let light = scene.lights[0].position;
    assert!(
        (light.as_dvec3() - (FAR + spec.light_position.as_dvec3()))
            .abs()
            .max_element()
            <= half_spacing
    );
    let traced = trace(&scene, 50_000, 9);
    assert!(traced.photons.len() > 5_000);
    assert_energy_not_created(&scene, &traced, 1.0);
    let floor_y = p.apply(Vec3::ZERO).y;
    for ph in &traced.photons {
        assert_eq!(
            ph.position().y,
            floor_y,
            "photon off the floor at {}",
            ph.position()
        );
    }
    render(&scene, Some(&traced.map), settings(100, 0.1), 1);
    let w = tracer(&scene, None, settings(1, 0.1));
    let mut worst = 0.0f64;
    for i in 0..20 {
        for j in 0..20 {
            let local = Vec3::new(-0.8 + 0.13 * i as f32, 0.0, -1.8 + 0.19 * j as f32);
            let above = p.apply(local + Vec3::new(0.0, 0.7, 0.0));
            let ray = Ray::new(above, Vec3::NEG_Y);
            let hit = scene.intersect(&ray).expect("the floor");
            let s = radiance(&w, ray.origin, ray.direction);
            let d = light.as_dvec3() - hit.position.as_dvec3();
            let want = 0.5 / std::f64::consts::PI * d.y / d.length().powi(3);
            worst = worst.max(rel(s.direct.x as f64, want));
        }
    }
    eprintln!("1e5 m from the origin: direct light within {worst:.1e} of f64 on the f32 positions");
    assert!(worst < 1e-5, "{worst:e}");
    // The ring (2 cm thick walls) too: finite, no energy created.
    let ring_scene = build(&ring(), p, 32, 24);
    let t = trace(&ring_scene, 10_000, 9);
    assert_energy_not_created(&ring_scene, &t, 1.0);
    render(&ring_scene, Some(&t.map), settings(50, 0.1), 1);
}

/// Bound (not met: see the ignore reason): 1e5 m from the origin, the mirror scene's direct
/// and caustic layers have the canonical scene's means within 2%: what f32's 3.9 mm spacing
/// allows for a scene whose features are 0.5 m and more, with secondary rays leaving a few
/// ulps (1 to 2 cm) off their surfaces.
#[test]
#[ignore = "scene offset.rs: the self-intersection offset is 128 ulps of a triangle's largest coordinate, 0.88 m at 57735 m, so secondary rays start 0.88 m off their surfaces: direct -19%, caustic +30% here (0.0% and +0.9% measured with a 2-ulp offset); reported, not changed here"]
fn a_scene_1e5_m_from_the_origin_renders_the_canonical_image_within_2_percent() {
    let (a, _) = view(&mirror(), Placement::CANONICAL, 50_000);
    let (b, _) = view(&mirror(), at(1.0, FAR), 50_000);
    for (layer, la, lb) in [
        ("direct", &a.direct, &b.direct),
        ("caustic", &a.caustic, &b.caustic),
    ] {
        let (ma, mb) = (mean(la).x, mean(lb).x);
        assert!(
            rel(ma, mb) < 0.02,
            "{layer} mean {mb} vs {ma} ({:.1e})",
            rel(ma, mb)
        );
    }
}

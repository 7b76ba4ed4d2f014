//! The committed scenes/ are exactly what the generator writes.

use std::path::Path;

#[test]
fn generator_reproduces_the_committed_scenes_byte_for_byte() {
    let committed = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes");
    let tmp = tempfile::tempdir().unwrap();
    let status = std::process::Command::new(env!("CARGO_BIN_EXE_scene-gen"))
        .arg(tmp.path())
        .output()
        .unwrap();
    assert!(
        status.status.success(),
        "{}",
        String::from_utf8_lossy(&status.stderr)
    );
    let specs = scene_gen::canonical();
    assert_eq!(specs.len(), 13);
    for spec in specs {
        for ext in ["gltf", "bin"] {
            let name = format!("{}.{ext}", spec.name);
            let fresh = std::fs::read(tmp.path().join(&name)).unwrap();
            let old = std::fs::read(committed.join(&name)).unwrap_or_else(|e| {
                panic!("scenes/{name}: {e}; run `cargo run --release -p scene-gen -- scenes/`")
            });
            assert!(
                fresh == old,
                "scenes/{name} differs from the generator's output; regenerate it"
            );
        }
    }
}

#[test]
fn every_scene_loads_with_the_scene_library_and_means_what_scenes_md_says() {
    let tmp = tempfile::tempdir().unwrap();
    for spec in scene_gen::canonical() {
        let w = scene_gen::write(&spec, tmp.path()).unwrap();
        let s = scene::Scene::load(&w.gltf).unwrap();
        assert!(s.warnings().is_empty(), "{}: {:?}", spec.name, s.warnings());
        assert_eq!(s.triangle_count(), w.triangles, "{}", spec.name);
        assert_eq!(s.degenerate_triangles(), 0);
        assert_eq!(s.lights.len(), 1);
        let l = &s.lights[0];
        assert!(
            (l.intensity - glam::Vec3::splat(spec.light_w_per_sr))
                .abs()
                .max_element()
                < 1e-6
        );
        assert!((l.position - spec.light_position).length() < 1e-6);
        assert_eq!(s.cameras.len(), spec.cameras.len(), "{}", spec.name);
        for (c, cs) in s.cameras.iter().zip(&spec.cameras) {
            assert_eq!(c.name, cs.name);
            assert_eq!((c.width, c.height), (cs.width, cs.height));
            assert!((c.position - cs.eye).length() < 1e-6);
            // The camera looks at the look-at point.
            let towards = (cs.look_at - cs.eye).normalize();
            assert!(c.forward().dot(towards) > 1.0 - 1e-6, "{}", spec.name);
            assert!((c.yfov - cs.yfov_degrees.to_radians()).abs() < 1e-6);
        }
        // Every scene but cognac has one specular object; cognac has the glass and the liquid.
        let specular = if spec.name == "cognac" { 2 } else { 1 };
        assert_eq!(s.specular_objects().len(), specular, "{}", spec.name);
    }
}

#[test]
fn the_ring_keeps_its_first_camera_and_has_eight_views_of_the_floor_inside_it() {
    let specs = scene_gen::canonical();
    let ring = specs.iter().find(|s| s.name == "ring").unwrap();
    assert_eq!(ring.cameras.len(), 8);
    let first = &ring.cameras[0];
    assert_eq!(first.name, "Camera");
    assert_eq!(first.eye, glam::Vec3::new(0.0, 2.4, 1.8));
    assert_eq!(first.look_at, glam::Vec3::new(0.0, 0.0, 0.1));
    assert_eq!((first.width, first.height), (640, 480));
    // Each view's central ray reaches the floor inside the ring, and so does a good part of
    // the view (a fifth or more; the first camera of docs/scenes.md: 29%).
    let tmp = tempfile::tempdir().unwrap();
    let w = scene_gen::write(ring, tmp.path()).unwrap();
    let s = scene::Scene::load(&w.gltf).unwrap();
    let inside = |c: &scene::Camera, px: f32, py: f32| {
        let ray = c.ray(px * c.width as f32, py * c.height as f32);
        s.intersect(&ray)
            .is_some_and(|h| h.position.y.abs() < 1e-6 && h.position.x.hypot(h.position.z) < 1.0)
    };
    for c in &s.cameras {
        assert!(inside(c, 0.5, 0.5), "{}", c.name);
        let (nx, ny) = (32, 24);
        let seen = (0..nx * ny)
            .filter(|k| {
                let (i, j) = (k % nx, k / nx);
                inside(
                    c,
                    (i as f32 + 0.5) / nx as f32,
                    (j as f32 + 0.5) / ny as f32,
                )
            })
            .count();
        assert!(seen * 5 > nx * ny, "{}: {seen} of {}", c.name, nx * ny);
    }
}

#[test]
fn only_and_detail_choose_what_is_written() {
    let tmp = tempfile::tempdir().unwrap();
    let run = |args: &[&str]| {
        std::process::Command::new(env!("CARGO_BIN_EXE_scene-gen"))
            .arg(tmp.path())
            .args(args)
            .output()
            .unwrap()
    };
    assert!(run(&["--only", "mirror"]).status.success());
    assert!(tmp.path().join("mirror.gltf").exists());
    assert!(!tmp.path().join("ring.gltf").exists());
    let o = run(&["--detail", "20"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let s = scene::Scene::load(&tmp.path().join("cognac-detail20.gltf")).unwrap();
    let committed =
        scene::Scene::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/cognac.gltf"))
            .unwrap();
    // The same glass and liquid over 2 x 20^2 sand triangles.
    assert_eq!(
        s.triangle_count(),
        committed.triangle_count() - 2 * 256 * 256 + 2 * 20 * 20
    );
    assert!(!tmp.path().join("cognac.gltf").exists());
    let bad = run(&["--detail", "0"]);
    assert!(!bad.status.success());
    assert!(String::from_utf8_lossy(&bad.stderr).contains("--detail"));
}

#[test]
fn an_unwritable_destination_is_a_clear_error() {
    let tmp = tempfile::tempdir().unwrap();
    let file = tmp.path().join("a-file");
    std::fs::write(&file, "").unwrap();
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_scene-gen"))
        .arg(file.join("scenes"))
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("a-file") && !err.contains("panicked"), "{err}");
}

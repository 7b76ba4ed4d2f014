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
    assert_eq!(specs.len(), 12);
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
        let c = &s.cameras[0];
        assert_eq!((c.width, c.height), (spec.width, spec.height));
        assert!((c.position - spec.eye).length() < 1e-6);
        // The camera looks at the look-at point.
        let towards = (spec.look_at - spec.eye).normalize();
        assert!(c.forward().dot(towards) > 1.0 - 1e-6, "{}", spec.name);
        assert!((c.yfov - 45f32.to_radians()).abs() < 1e-6);
        assert_eq!(s.specular_objects().len(), 1, "{}", spec.name);
    }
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

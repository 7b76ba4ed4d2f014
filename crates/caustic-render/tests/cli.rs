//! The caustic-render binary end to end on the canonical scenes.

mod common;

use std::path::Path;
use std::process::{Command, Output};

use caustic_compare::closed_form::{MirrorSetup, caustic_error};
use caustic_render::output::read_exr;

fn render(args: &[&dyn AsRef<std::ffi::OsStr>]) -> Output {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_caustic-render"));
    for a in args {
        cmd.arg(a);
    }
    cmd.output().expect("running caustic-render")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn all_finite(l: &caustic_render::Layers) -> bool {
    [&l.beauty, &l.direct, &l.caustic, &l.specular]
        .iter()
        .all(|img| img.iter().all(|v| v.is_finite()))
}

#[test]
fn mirror_scene_end_to_end() {
    let dir = tempfile::tempdir().unwrap();
    let scene = common::root().join("scenes/mirror.gltf");
    let map = common::mirror_map(dir.path(), "m", &scene, 200_000, false);
    let exr = dir.path().join("out/m.exr");
    let stats = dir.path().join("s.json");
    // A missing output directory is refused before rendering, as the other tools do.
    let o = render(&[&scene, &"--map", &map, &"-o", &exr]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("does not exist"), "{}", stderr(&o));
    std::fs::create_dir(dir.path().join("out")).unwrap();
    let o = render(&[
        &scene,
        &"--map",
        &map,
        &"--resolution",
        &"160x120",
        &"--spp",
        &"1",
        &"-o",
        &exr,
        &"--stats",
        &stats,
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("seconds") || stderr(&o).contains("render"));
    let layers = read_exr(&exr).unwrap();
    assert_eq!((layers.width, layers.height), (160, 120));
    assert!(all_finite(&layers));
    let png = image::open(exr.with_extension("png")).unwrap();
    assert_eq!((png.width(), png.height()), (160, 120));
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&stats).unwrap()).unwrap();
    let view = &json["views"][0];
    assert!(view["seconds_render"].as_f64().unwrap() > 0.0);
    assert_eq!(view["non_finite_samples"], 0);
    assert_eq!(view["eye_rays"], 160 * 120);
    assert!(view["photon_lookups"].as_u64().unwrap() > 0);
    // The glTF loader's units (683 lm/W) and camera agree with the closed form.
    let s = scene::Scene::load(&scene).unwrap();
    let cam = s.cameras[0].with_resolution(160, 120);
    let err = caustic_error(&s, &cam, &layers.caustic, &MirrorSetup::canonical(), 3, 0.1).unwrap();
    assert!(err.pixels > 2000, "{err:?}");
    assert!(err.bias.abs() < 0.04, "{err:?}");
    // Beauty is direct + caustic; specular is the part through the mirror, within beauty.
    for i in 0..layers.beauty.len() {
        assert_eq!(layers.beauty[i], layers.direct[i] + layers.caustic[i]);
        assert!(
            layers.specular[i]
                .cmple(layers.beauty[i] * 1.0001 + 1e-9)
                .all()
        );
    }
    assert!(
        layers.specular.iter().any(|v| v.x > 0.0),
        "the mirror shows the floor"
    );
}

#[test]
fn a_map_from_another_scene_is_refused_unless_forced() {
    let dir = tempfile::tempdir().unwrap();
    let scene = common::root().join("scenes/mirror.gltf");
    let other = common::root().join("scenes/ring.gltf");
    let map = common::mirror_map(dir.path(), "other", &other, 20_000, false);
    let exr = dir.path().join("x.exr");
    let o = render(&[
        &scene,
        &"--map",
        &map,
        &"--resolution",
        &"32x24",
        &"-o",
        &exr,
    ]);
    assert!(!o.status.success());
    let e = stderr(&o);
    assert_eq!(e.trim().lines().count(), 1, "{e}");
    assert!(e.contains("another scene") && e.contains("other.pm"), "{e}");
    assert!(!exr.exists());
    let o = render(&[
        &scene,
        &"--map",
        &map,
        &"--resolution",
        &"32x24",
        &"-o",
        &exr,
        &"--force",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(exr.exists());
}

#[test]
fn unbalanced_map_gives_the_same_image() {
    let dir = tempfile::tempdir().unwrap();
    let scene = common::root().join("scenes/mirror-schlick.gltf");
    let bal = common::mirror_map(dir.path(), "b", &scene, 50_000, false);
    let unb = common::mirror_map(dir.path(), "u", &scene, 50_000, true);
    let mut images = Vec::new();
    for (map, name) in [(&bal, "b.exr"), (&unb, "u.exr")] {
        let exr = dir.path().join(name);
        let stats = dir.path().join(format!("{name}.json"));
        let o = render(&[
            &scene,
            &"--map",
            map,
            &"--resolution",
            &"96x72",
            &"--nearest",
            &"40",
            &"-o",
            &exr,
            &"--stats",
            &stats,
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
        let json: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&stats).unwrap()).unwrap();
        images.push((
            read_exr(&exr).unwrap(),
            json["map_balanced"].as_bool().unwrap(),
        ));
    }
    assert!(images[0].1 && !images[1].1, "one balanced, one not");
    let (a, b) = (&images[0].0, &images[1].0);
    let mut nonzero = 0;
    for (x, y) in a.caustic.iter().zip(&b.caustic) {
        // Same photons found, summed in another order.
        assert!(
            (*x - *y).abs().max_element() <= 1e-5 * x.max_element() + 1e-12,
            "{x} {y}"
        );
        nonzero += (x.x > 0.0) as usize;
    }
    assert!(nonzero > 500);
    assert_eq!(a.direct, b.direct);
}

#[test]
fn glass_sphere_pixels_stay_finite_and_caustic_shows() {
    let dir = tempfile::tempdir().unwrap();
    let scene = common::root().join("scenes/sphere.gltf");
    let map = dir.path().join("s.pm");
    let trace = Command::new(common::workspace_bin("photon-trace"))
        .arg(&scene)
        .args(["--photons", "30000", "-o"])
        .arg(dir.path().join("s.stream"))
        .output()
        .unwrap();
    assert!(trace.status.success(), "{}", stderr(&trace));
    let bal = Command::new(common::workspace_bin("photon-balance"))
        .arg(dir.path().join("s.stream"))
        .arg("-o")
        .arg(&map)
        .output()
        .unwrap();
    assert!(bal.status.success(), "{}", stderr(&bal));
    let exr = dir.path().join("s.exr");
    let stats = dir.path().join("s.json");
    let o = render(&[
        &scene,
        &"--map",
        &map,
        &"--resolution",
        &"96x72",
        &"--nearest",
        &"30",
        &"--adaptive",
        &"-o",
        &exr,
        &"--stats",
        &stats,
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let l = read_exr(&exr).unwrap();
    assert!(all_finite(&l));
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&stats).unwrap()).unwrap();
    assert_eq!(json["views"][0]["non_finite_samples"], 0);
    assert!(json["views"][0]["pixels_refined"].as_u64().unwrap() > 0);
    assert!(json["views"][0]["specular_rays"].as_u64().unwrap() > 0);
    // The sphere focuses light: somewhere the caustic outshines the direct light.
    assert!(
        l.caustic
            .iter()
            .zip(&l.direct)
            .any(|(c, d)| c.x > d.x && c.x > 0.0)
    );
    // Seen through the glass, the floor shows in the specular layer.
    assert!(l.specular.iter().any(|v| v.x > 0.0));
}

#[test]
fn every_camera_with_a_name_pattern_and_an_empty_map() {
    let dir = tempfile::tempdir().unwrap();
    let scene = common::root().join("scenes/ring.gltf");
    let map = common::mirror_map(dir.path(), "empty", &scene, 0, false);
    let o = render(&[
        &scene,
        &"--map",
        &map,
        &"--camera",
        &"all",
        &"--resolution",
        &"40x30",
        &"-o",
        &dir.path().join("v-{camera}.exr"),
        &"--no-png",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("no caustic pass"), "{}", stderr(&o));
    let s = scene::Scene::load(&scene).unwrap();
    let views: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "exr"))
        .collect();
    assert_eq!(views.len(), s.cameras.len(), "{views:?}");
    for c in &s.cameras {
        assert!(dir.path().join(format!("v-{}.exr", c.name)).exists());
    }
    for v in &views {
        let l = read_exr(v).unwrap();
        assert!(l.caustic.iter().all(|v| *v == glam::Vec3::ZERO));
        assert!(l.direct.iter().any(|v| v.x > 0.0));
    }
    assert!(
        !dir.path()
            .join(format!("v-{}.png", s.cameras[0].name))
            .exists()
    );
}

#[test]
fn bad_input_is_one_clear_line() {
    let dir = tempfile::tempdir().unwrap();
    let scene = common::root().join("scenes/mirror.gltf");
    let missing = dir.path().join("nope.pm");
    let o = render(&[&scene, &"--map", &missing]);
    assert!(!o.status.success());
    let e = stderr(&o);
    assert_eq!(e.trim().lines().count(), 1, "{e}");
    assert!(e.contains("nope.pm"), "{e}");
    let map = common::mirror_map(dir.path(), "m", &scene, 1000, false);
    let o = render(&[&scene, &"--map", &map, &"--camera", &"no-such-camera"]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("no-such-camera"), "{}", stderr(&o));
    let o = render(&[&Path::new("missing.gltf"), &"--map", &map]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("missing.gltf"), "{}", stderr(&o));
    let o = render(&[&scene, &"--map", &map, &"--spp", &"0"]);
    assert!(!o.status.success());
}

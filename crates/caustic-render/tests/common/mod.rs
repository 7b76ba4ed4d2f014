//! The mirror scene of docs/scenes.md built in memory (no glTF loader, no photon tracer), and a way
//! to render it with the library.

#![allow(dead_code)]

use caustic_render::estimate::EstimateSettings;
use caustic_render::film::Layers;
use caustic_render::stats::Counters;
use caustic_render::view::{ViewSettings, render_view};
use caustic_render::whitted::{CausticMap, TraceSettings, Whitted};
use glam::Vec3;
use photon_map::PhotonMap;
use scene::{Light, LightKind, Material, Scene};

#[allow(unused_imports)]
pub use test_kit::bins::{bin as workspace_bin, root};
pub use test_kit::scenes::look_at;
use test_kit::scenes::quad;

/// The mirror scene with the given floor material, rendered at `w` x `h`.
pub fn mirror_scene(floor: Material, w: u32, h: u32) -> Scene {
    let mut tris = Vec::new();
    tris.extend(quad(
        [
            Vec3::new(-2.0, 0.0, -2.0),
            Vec3::new(-2.0, 0.0, 2.0),
            Vec3::new(2.0, 0.0, 2.0),
            Vec3::new(2.0, 0.0, -2.0),
        ],
        Vec3::Y,
        0,
        0,
    ));
    tris.extend(quad(
        [
            Vec3::new(-1.0, 0.0, -1.0),
            Vec3::new(-1.0, 1.0, -1.0),
            Vec3::new(-1.0, 1.0, 1.0),
            Vec3::new(-1.0, 0.0, 1.0),
        ],
        Vec3::X,
        1,
        1,
    ));
    let materials = vec![
        floor,
        Material::Mirror {
            reflectance: Vec3::ONE,
        },
    ];
    let lights = vec![Light {
        name: "light".into(),
        position: Vec3::new(-0.5, 0.5, 0.0),
        intensity: Vec3::ONE,
        kind: LightKind::Point,
    }];
    let cameras = vec![look_at(
        "camera",
        Vec3::new(1.8, 1.6, 1.6),
        Vec3::new(-0.3, 0.0, 0.0),
        45.0,
        w,
        h,
    )];
    Scene::from_triangles(
        std::path::Path::new("mirror (in memory)"),
        tris,
        materials,
        lights,
        cameras,
    )
    .expect("mirror scene")
}

/// The paper's estimate: N nearest within R.
pub fn render(
    scene: &Scene,
    map: &PhotonMap,
    nearest: usize,
    max_radius: f32,
    spp: usize,
) -> Layers {
    render_with(scene, map, EstimateSettings::knn(nearest, max_radius), spp)
}

pub fn render_with(
    scene: &Scene,
    map: &PhotonMap,
    estimate: EstimateSettings,
    spp: usize,
) -> Layers {
    render_counted(scene, map, estimate, spp).0
}

/// The layers and the render's counters.
pub fn render_counted(
    scene: &Scene,
    map: &PhotonMap,
    estimate: EstimateSettings,
    spp: usize,
) -> (Layers, Counters) {
    let tracer = Whitted {
        scene,
        caustics: CausticMap::new(map, estimate),
        settings: TraceSettings::default(),
    };
    let view = render_view(
        &tracer,
        &scene.cameras[0],
        &ViewSettings {
            spp,
            adaptive: None,
            seed: 3,
            terms: caustic_render::whitted::Terms::ALL,
        },
        &(),
    );
    assert_eq!(view.counters.non_finite_samples, 0);
    (view.layers, view.counters)
}

/// Writes the analytic caustic photons of the mirror scene as a stream tagged with the scene
/// hash of `hash_of`, and balances it with photon-balance (`--unbalanced` when asked).
pub fn mirror_map(
    dir: &std::path::Path,
    name: &str,
    hash_of: &std::path::Path,
    emitted: u64,
    unbalanced: bool,
) -> std::path::PathBuf {
    use caustic_compare::closed_form::MirrorSetup;
    let mut rng = caustic_render::sampling::Rng::new(5, 0x6d69_7272_6f72);
    let photons = MirrorSetup::canonical().photons(emitted, || rng.next_f32());
    let stream = dir.join(format!("{name}.stream"));
    let info = photon_map::StreamInfo {
        scene_hash: scene::scene_hash(hash_of).expect("scene hash"),
        seed: 5,
        shard: (0, 1),
        tool: "test".into(),
    };
    let f = std::fs::File::create(&stream).unwrap();
    let mut w = photon_map::StreamWriter::new(std::io::BufWriter::new(f), info).unwrap();
    w.push_all(&photons).unwrap();
    w.finish(emitted).unwrap();
    let map = dir.join(format!("{name}.pm"));
    let mut cmd = std::process::Command::new(workspace_bin("photon-balance"));
    cmd.arg(&stream).arg("-o").arg(&map);
    if unbalanced {
        cmd.arg("--unbalanced");
    }
    let out = cmd.output().unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    map
}

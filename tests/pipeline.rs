//! End-to-end: the three binaries as a user runs them, through real pipes, with bad input
//! passed between the stages, and the scale invariance of the whole pipeline.

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};

fn run(cmd: &mut Command) -> Output {
    cmd.output().expect("starting a workspace binary")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// A failure a user can act on: non-zero exit, no panic, one line on stderr naming `what`.
fn assert_clear_failure(o: &Output, what: &str) {
    let err = stderr(o);
    assert!(
        !o.status.success(),
        "expected a failure, got success: {err}"
    );
    assert!(!err.contains("panicked"), "panicked: {err}");
    assert_eq!(err.trim().lines().count(), 1, "expected one line: {err}");
    assert!(err.contains(what), "error should name {what}: {err}");
}

fn files_in(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    names
}

/// `photon-trace SCENE | photon-balance -o MAP` through a real pipe.
fn trace_and_balance(scene: &Path, photons: u64, map: &Path) {
    let mut trace = Command::new(common::bin("photon-trace"))
        .arg(scene)
        .args(["--photons", &photons.to_string(), "--seed", "7"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let balance = Command::new(common::bin("photon-balance"))
        .arg("-o")
        .arg(map)
        .stdin(trace.stdout.take().unwrap())
        .output()
        .unwrap();
    let traced = trace.wait_with_output().unwrap();
    assert!(traced.status.success(), "photon-trace: {}", stderr(&traced));
    assert!(
        balance.status.success(),
        "photon-balance: {}",
        stderr(&balance)
    );
}

fn render(scene: &Path, map: &Path, exr: &Path, extra: &[&str]) -> Output {
    run(Command::new(common::bin("caustic-render"))
        .arg(scene)
        .arg("--map")
        .arg(map)
        .arg("-o")
        .arg(exr)
        .args(["--resolution", "64x48", "--spp", "1", "--no-png"])
        .args(extra))
}

#[test]
fn the_pipeline_through_pipes_writes_every_output_and_nothing_else() {
    let dir = tempfile::tempdir().unwrap();
    let scene = common::root().join("scenes/mirror.gltf");
    let map = dir.path().join("mirror.pm");
    trace_and_balance(&scene, 50_000, &map);

    let exr = dir.path().join("mirror.exr");
    let stats = dir.path().join("render.json");
    let out = render(&scene, &map, &exr, &["--stats", stats.to_str().unwrap()]);
    assert!(out.status.success(), "caustic-render: {}", stderr(&out));
    let layers = caustic_render::output::read_exr(&exr).unwrap();
    assert!(layers.caustic.iter().any(|c| c.x > 0.0), "no caustic seen");
    assert!(layers.beauty.iter().all(|c| c.is_finite()));
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&stats).unwrap()).unwrap();
    assert!(json.to_string().contains("seconds_render"), "{json}");
    // Atomic writes leave no temporary files behind.
    assert_eq!(
        files_in(dir.path()),
        ["mirror.exr", "mirror.pm", "render.json"]
    );
}

#[test]
fn bad_input_between_the_stages_is_one_clear_line_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let scene = common::root().join("scenes/mirror.gltf");
    let map = dir.path().join("mirror.pm");
    trace_and_balance(&scene, 20_000, &map);
    let bytes = std::fs::read(&map).unwrap();

    // A truncated map, a foreign file given as a map, a glTF given as a map.
    let truncated = dir.path().join("truncated.pm");
    std::fs::write(&truncated, &bytes[..bytes.len() / 2]).unwrap();
    let foreign = dir.path().join("foreign.pm");
    std::fs::write(&foreign, b"\x89PNG\r\n\x1a\n not a photon map at all").unwrap();
    for bad in [&truncated, &foreign, &scene] {
        let exr = dir.path().join("never.exr");
        let out = render(&scene, bad, &exr, &[]);
        assert_clear_failure(&out, &bad.file_name().unwrap().to_string_lossy());
        assert!(!exr.exists());
    }

    // photon-balance on a truncated stream and on a foreign file.
    let stream = dir.path().join("mirror.stream");
    let traced = run(Command::new(common::bin("photon-trace"))
        .arg(&scene)
        .args(["--photons", "20000", "-o"])
        .arg(&stream));
    assert!(traced.status.success(), "{}", stderr(&traced));
    let stream_bytes = std::fs::read(&stream).unwrap();
    let cut = dir.path().join("cut.stream");
    std::fs::write(&cut, &stream_bytes[..stream_bytes.len() - 7]).unwrap();
    for bad in [&cut, &foreign] {
        let out_map = dir.path().join("never.pm");
        let out = run(Command::new(common::bin("photon-balance"))
            .arg(bad)
            .arg("-o")
            .arg(&out_map));
        assert_clear_failure(&out, &bad.file_name().unwrap().to_string_lossy());
        assert!(!out_map.exists());
    }

    // A broken scene, for the tracer and the renderer alike.
    let broken = dir.path().join("broken.gltf");
    std::fs::write(
        &broken,
        b"{\"asset\": {\"version\": \"2.0\"}, \"nodes\": [{\"mesh\": 3}]",
    )
    .unwrap();
    let out = run(Command::new(common::bin("photon-trace"))
        .arg(&broken)
        .arg("-o")
        .arg(dir.path().join("never.stream")));
    assert_clear_failure(&out, "broken.gltf");
    let out = render(&broken, &map, &dir.path().join("never.exr"), &[]);
    assert_clear_failure(&out, "broken.gltf");

    // Nonsense flags are refused by each stage.
    for (bin, args) in [
        ("photon-trace", vec!["--photons", "many"]),
        ("photon-trace", vec!["--shard", "3/2"]),
        ("caustic-render", vec!["--resolution", "0x0"]),
        ("caustic-render", vec!["--nearest", "0"]),
        ("caustic-render", vec!["--spp", "0"]),
    ] {
        let mut cmd = Command::new(common::bin(bin));
        cmd.arg(&scene).args(&args).current_dir(dir.path());
        if bin == "caustic-render" {
            cmd.arg("--map").arg(&map);
        } else {
            cmd.arg("-o").arg("never.stream");
        }
        let out = run(&mut cmd);
        let err = stderr(&out);
        assert!(!out.status.success(), "{bin} {args:?} accepted");
        assert!(!err.contains("panicked"), "{bin} {args:?}: {err}");
    }
    let mut left = files_in(dir.path());
    left.retain(|f| f.starts_with("never"));
    assert!(left.is_empty(), "half-written outputs: {left:?}");
}

/// The mirror scene with every length multiplied by `s` (a root node with that scale) and the
/// light's intensity by s^2, so the irradiance at corresponding points is unchanged.
fn scaled_mirror(dir: &Path, s: f64) -> PathBuf {
    let root = common::root().join("scenes");
    let mut gltf: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(root.join("mirror.gltf")).unwrap()).unwrap();
    let roots = gltf["scenes"][0]["nodes"].clone();
    let nodes = gltf["nodes"].as_array_mut().unwrap();
    nodes.push(serde_json::json!({ "name": "Scale", "scale": [s, s, s], "children": roots }));
    let top = nodes.len() - 1;
    gltf["scenes"][0]["nodes"] = serde_json::json!([top]);
    for light in gltf["extensions"]["KHR_lights_punctual"]["lights"]
        .as_array_mut()
        .unwrap()
    {
        let i = light["intensity"].as_f64().unwrap();
        light["intensity"] = serde_json::json!(i * s * s);
    }
    let sub = dir.join(format!("scale-{s:e}"));
    std::fs::create_dir_all(&sub).unwrap();
    std::fs::copy(root.join("mirror.bin"), sub.join("mirror.bin")).unwrap();
    let path = sub.join("mirror.gltf");
    std::fs::write(&path, serde_json::to_string(&gltf).unwrap()).unwrap();
    path
}

#[test]
fn scaling_the_scene_by_1e3_or_1e_minus_3_gives_the_same_image() {
    // The same photons at every scale (to rounding), so the same image: the layers' means
    // within 1e-3, and pixel by pixel all but a few on a shadow or kernel edge within 1e-3.
    // "A few": with the paper's disc, under 1% of the pixels (3 to 6 of 3072 measured); with
    // the default kernel, whose choice between footprint and disc tips when one photon crosses
    // a footprint's edge, under 2% (27 to 32 measured), the whole image's difference still
    // under 2e-3 of its mean (4.7e-4 measured).
    let dir = tempfile::tempdir().unwrap();
    let mut images = Vec::new();
    for s in [1.0, 1e-3, 1e3] {
        let scene = scaled_mirror(dir.path(), s);
        let map = scene.with_extension("pm");
        trace_and_balance(&scene, 100_000, &map);
        let mut layers = Vec::new();
        for estimate in ["knn", "auto"] {
            let exr = scene.with_extension(format!("{estimate}.exr"));
            let out = render(&scene, &map, &exr, &["--estimate", estimate]);
            assert!(out.status.success(), "scale {s}: {}", stderr(&out));
            layers.push(caustic_render::output::read_exr(&exr).unwrap());
        }
        images.push(layers);
    }
    let mean = |v: &[glam::Vec3]| v.iter().map(|c| c.x as f64).sum::<f64>() / v.len() as f64;
    for (k, (estimate, share)) in [("knn", 0.01), ("auto", 0.02)].into_iter().enumerate() {
        let reference = &images[0][k];
        for (image, s) in images[1..].iter().map(|l| &l[k]).zip([1e-3, 1e3]) {
            for (name, a, b) in [
                ("direct", &reference.direct, &image.direct),
                ("caustic", &reference.caustic, &image.caustic),
            ] {
                let (ma, mb) = (mean(a), mean(b));
                assert!(ma > 0.0, "{name} layer empty");
                let rel = (ma - mb).abs() / ma;
                assert!(
                    rel < 1e-3,
                    "{estimate}, scale {s}: {name} mean {mb} vs {ma} ({rel:e})"
                );
                let off = a
                    .iter()
                    .zip(b.iter())
                    .filter(|(p, q)| (p.x - q.x).abs() > 1e-3 * (p.x.abs() + 1e-3 * ma as f32))
                    .count();
                assert!(
                    off as f64 <= share * a.len() as f64,
                    "{estimate}, scale {s}: {name}: {off} of {} pixels differ",
                    a.len()
                );
                let rms = (a
                    .iter()
                    .zip(b.iter())
                    .map(|(p, q)| ((p.x - q.x) as f64).powi(2))
                    .sum::<f64>()
                    / a.len() as f64)
                    .sqrt();
                assert!(
                    rms < 2e-3 * ma,
                    "{estimate}, scale {s}: {name}: rms {rms} vs mean {ma}"
                );
            }
        }
    }
}

/// Progressive maps: the shards of one trace, each balanced on its own and rendered in turn,
/// accumulate to the image of the merged map (the footprint kernel sums the same photons over
/// the same footprints), up to float rounding; the images are rewritten after every map, and a
/// `--maps` list is read as the render goes.
#[test]
fn progressive_shards_render_the_merged_maps_image() {
    let dir = tempfile::tempdir().unwrap();
    let scene = common::root().join("scenes/ring.gltf");
    let mut shards = Vec::new();
    let mut maps = Vec::new();
    for i in 0..3 {
        let stream = dir.path().join(format!("s{i}.pms"));
        let o = run(Command::new(common::bin("photon-trace"))
            .arg(&scene)
            .args([
                "--photons",
                "300000",
                "--seed",
                "5",
                "--shard",
                &format!("{i}/3"),
            ])
            .arg("-o")
            .arg(&stream));
        assert!(o.status.success(), "{}", stderr(&o));
        let map = dir.path().join(format!("s{i}.pm"));
        let o = run(Command::new(common::bin("photon-balance"))
            .arg(&stream)
            .arg("-o")
            .arg(&map));
        assert!(o.status.success(), "{}", stderr(&o));
        shards.push(stream);
        maps.push(map);
    }
    let merged = dir.path().join("all.pm");
    let o = run(Command::new(common::bin("photon-balance"))
        .args(&shards)
        .arg("-o")
        .arg(&merged));
    assert!(o.status.success(), "{}", stderr(&o));
    let flags = ["--estimate", "footprint"];
    let one = dir.path().join("one.exr");
    let o = render(&scene, &merged, &one, &flags);
    assert!(o.status.success(), "{}", stderr(&o));
    let list = dir.path().join("maps.txt");
    std::fs::write(
        &list,
        format!(
            "{}\n\n# a comment\n{}\n",
            maps[1].display(),
            maps[2].display()
        ),
    )
    .unwrap();
    let progressive = dir.path().join("progressive.exr");
    let o = render(
        &scene,
        &maps[0],
        &progressive,
        &[&flags[..], &["--maps", list.to_str().unwrap()]].concat(),
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("after 3 map(s)"), "{}", stderr(&o));
    let a = caustic_render::output::read_exr(&one).unwrap();
    let b = caustic_render::output::read_exr(&progressive).unwrap();
    let (mut d2, mut sum) = (0f64, 0f64);
    for (x, y) in a.caustic.iter().zip(&b.caustic) {
        d2 += (*x - *y).length_squared() as f64;
        sum += x.length() as f64;
    }
    let n = a.caustic.len() as f64;
    assert!(sum > 0.0);
    assert!(
        (d2 / n).sqrt() < 1e-4 * sum / n,
        "progressive differs: rms {} vs mean {}",
        (d2 / n).sqrt(),
        sum / n
    );
    assert_eq!(a.direct, b.direct);

    // The auto kernel's disc holds N_min of all the photons so far (32, then 32/2, 32/3 of
    // three equal maps); the paper's disc shrinks as Knaus and Zwicker's (100, 100 x 2^(-1/3),
    // 100 x 3^(-1/3)).
    let stats = dir.path().join("auto.json");
    let o = render(
        &scene,
        &maps[0],
        &dir.path().join("auto.exr"),
        &[
            "--estimate",
            "auto",
            "--min-photons",
            "32",
            "--nearest",
            "100",
            "--maps",
            list.to_str().unwrap(),
            "--stats",
            stats.to_str().unwrap(),
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&stats).unwrap()).unwrap();
    let per_map = |key: &str| -> Vec<u64> {
        json["maps"]
            .as_array()
            .unwrap()
            .iter()
            .map(|m| m[key].as_u64().unwrap())
            .collect()
    };
    assert_eq!(per_map("min_photons"), [32, 16, 11], "{json}");
    assert_eq!(per_map("nearest"), [100, 79, 69], "{json}");
}

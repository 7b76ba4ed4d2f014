//! The caustic-compare binary on hand-made EXRs (known answers, bad input) and on a mirror
//! render against the closed-form figures of scripts/mirror-error.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use caustic_compare::exr_file::Channels;

fn compare(args: &[&dyn AsRef<std::ffi::OsStr>]) -> Output {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_caustic-compare"));
    for a in args {
        cmd.arg(a);
    }
    cmd.output().expect("running caustic-compare")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// An EXR with a caustic layer whose three channels hold `value(i)` (pixel i) and a receiver
/// mask.
fn exr(path: &Path, w: usize, h: usize, value: impl Fn(usize) -> f32, receiver: &[f32]) {
    let plane: Vec<f32> = (0..w * h).map(value).collect();
    let mut names: Vec<String> = ["caustic.R", "caustic.G", "caustic.B"]
        .map(String::from)
        .to_vec();
    let mut planes = vec![plane.clone(), plane.clone(), plane];
    if !receiver.is_empty() {
        names.push("receiver.Y".into());
        planes.push(receiver.to_vec());
    }
    Channels {
        width: w,
        height: h,
        names,
        planes,
    }
    .write(path, false)
    .unwrap();
}

fn json(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

#[test]
fn a_known_offset_gives_the_known_bias_and_rel_rmse() {
    let dir = tempfile::tempdir().unwrap();
    let (w, h) = (8, 6);
    // The reference ramps from 1 to 48; the render adds 2.05 to the first 40 pixels, whose
    // reference mean is 20.5: bias = rel_rmse = 0.1. The last row is outside the render's
    // mask, with a wrong value there that must not count.
    let mut mask = vec![1.0; w * h];
    mask[w * (h - 1)..].fill(0.5);
    let reference = dir.path().join("ref.exr");
    let render = dir.path().join("render.exr");
    exr(&reference, w, h, |i| 1.0 + i as f32, &[]);
    exr(
        &render,
        w,
        h,
        |i| {
            if i < w * (h - 1) {
                1.0 + i as f32 + 2.05
            } else {
                1e3
            }
        },
        &mask,
    );
    let out = dir.path().join("c.json");
    let diff = dir.path().join("d.png");
    let o = compare(&[
        &render,
        &"--reference",
        &reference,
        &"--json",
        &out,
        &"--diff",
        &diff,
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let line = String::from_utf8_lossy(&o.stdout);
    assert_eq!(line.lines().count(), 1, "{line}");
    assert!(
        line.contains("rel_rmse 0.1000") && line.contains("bias +0.1000"),
        "{line}"
    );
    let j = json(&out);
    let want = 0.1;
    assert_eq!(j["pixels"], 40);
    assert!((j["rel_rmse"].as_f64().unwrap() - want).abs() < 1e-6, "{j}");
    assert!((j["bias"].as_f64().unwrap() - want).abs() < 1e-6, "{j}");
    assert_eq!(j["non_finite"], 0);
    assert_eq!(j["layer"], "caustic");
    let img = image::open(&diff).unwrap().to_rgb8();
    assert_eq!(img.dimensions(), (w as u32, h as u32));
    assert_eq!(img.get_pixel(0, 0).0[2], 0, "render brighter: no blue");
    assert!(img.get_pixel(0, 0).0[0] > 0);
    assert_eq!(
        img.get_pixel(0, h as u32 - 1).0,
        [40, 40, 40],
        "outside the mask"
    );
    // --mask all counts the last row too.
    let o = compare(&[
        &render,
        &"--reference",
        &reference,
        &"--mask",
        &"all",
        &"--json",
        &out,
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(json(&out)["pixels"], 48);
}

#[test]
fn non_finite_render_pixels_are_counted_and_left_out() {
    let dir = tempfile::tempdir().unwrap();
    let reference = dir.path().join("ref.exr");
    let render = dir.path().join("render.exr");
    exr(&reference, 4, 1, |_| 2.0, &[]);
    exr(
        &render,
        4,
        1,
        |i| [1.0, f32::NAN, 3.0, f32::INFINITY][i],
        &[1.0; 4],
    );
    let out = dir.path().join("c.json");
    let o = compare(&[&render, &"--reference", &reference, &"--json", &out]);
    assert!(o.status.success(), "{}", stderr(&o));
    let j = json(&out);
    assert_eq!(
        (j["pixels"].as_u64(), j["non_finite"].as_u64()),
        (Some(2), Some(2))
    );
    assert!(j["bias"].as_f64().unwrap().abs() < 1e-9);
    assert!((j["rel_rmse"].as_f64().unwrap() - 0.5).abs() < 1e-9);
}

/// Bad input: one line on stderr naming the problem, a non-zero exit, no output file.
#[test]
fn bad_input_is_one_clear_line() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let good = d.join("good.exr");
    exr(&good, 4, 3, |i| i as f32 + 1.0, &[1.0; 12]);
    let small = d.join("small.exr");
    exr(&small, 3, 3, |_| 1.0, &[1.0; 9]);
    let nan = d.join("nan.exr");
    exr(&nan, 4, 3, |i| if i == 5 { f32::NAN } else { 1.0 }, &[]);
    let no_mask = d.join("nomask.exr");
    exr(&no_mask, 4, 3, |_| 1.0, &[]);
    let text = d.join("text.exr");
    std::fs::write(&text, "not an exr").unwrap();
    let out = d.join("o.json");
    let cases: [(&[&dyn AsRef<std::ffi::OsStr>], &str); 6] = [
        (&[&good, &"--reference", &small], "sizes differ"),
        (
            &[&good, &"--reference", &good, &"--layer", &"direct"],
            "no layer \"direct\"",
        ),
        (
            &[&good, &"--reference", &nan],
            "non-finite values in the reference",
        ),
        (
            &[&text, &"--reference", &good],
            "text.exr: not a readable OpenEXR file",
        ),
        (&[&no_mask, &"--reference", &good], "no receiver.Y channel"),
        (
            &[&good, &"--reference", &d.join("missing.exr")],
            "missing.exr",
        ),
    ];
    for (args, want) in cases {
        let mut a: Vec<&dyn AsRef<std::ffi::OsStr>> = args.to_vec();
        a.extend([&"--json" as &dyn AsRef<std::ffi::OsStr>, &out]);
        let o = compare(&a);
        let e = stderr(&o);
        assert!(!o.status.success(), "{want}: {e}");
        assert_eq!(e.trim().lines().count(), 1, "{e}");
        assert!(e.contains(want), "want {want:?} in {e}");
        assert!(!out.exists());
    }
    // A black reference: no relative error.
    let black = d.join("black.exr");
    exr(&black, 4, 3, |_| 0.0, &[]);
    let o = compare(&[&good, &"--reference", &black]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("positive"), "{}", stderr(&o));
}

/// Another workspace binary in this test's profile directory, built when absent.
fn workspace_bin(name: &str) -> PathBuf {
    let exe = std::env::current_exe().unwrap();
    let dir = exe.parent().and_then(|d| d.parent()).unwrap().to_path_buf();
    let path = dir.join(format!("{name}{}", std::env::consts::EXE_SUFFIX));
    if !path.exists() {
        let mut cargo = Command::new(env!("CARGO"));
        cargo.args(["build", "-q", "-p", name, "--bin", name]);
        if dir.file_name().is_some_and(|p| p == "release") {
            cargo.arg("--release");
        }
        assert!(cargo.status().unwrap().success(), "building {name}");
    }
    path
}

fn run(cmd: &mut Command) {
    let o = cmd.output().unwrap();
    assert!(o.status.success(), "{:?}: {}", cmd, stderr(&o));
}

/// The mirror scene through the real pipeline (as scripts/mirror-error runs it), then its
/// figures computed the way scripts/mirror-error computes them (the EXR read back, the
/// scene's camera at the EXR's size, 3 pixels and 0.1 m inside the caustic) and by
/// caustic-compare --closed-form: they must agree to 2 significant digits. Also checks the
/// receiver mask: the floor is a receiver, the mirror is not.
#[test]
fn closed_form_figures_agree_with_the_mirror_error_script() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    for name in ["mirror", "mirror-schlick"] {
        let scene = root.join(format!("scenes/{name}.gltf"));
        let stream = d.join("s.pms");
        let map = d.join("m.pm");
        let render = d.join(format!("{name}.exr"));
        run(Command::new(workspace_bin("photon-trace"))
            .arg(&scene)
            .args(["--photons", "200000", "-o"])
            .arg(&stream));
        run(Command::new(workspace_bin("photon-balance"))
            .arg(&stream)
            .arg("-o")
            .arg(&map));
        run(Command::new(workspace_bin("caustic-render"))
            .arg(&scene)
            .arg("--map")
            .arg(&map)
            .args([
                "--nearest",
                "100",
                "--spp",
                "1",
                "--resolution",
                "256x192",
                "--no-png",
                "-o",
            ])
            .arg(&render));
        // scripts/mirror-error's figures (its `mirror_error compare`).
        let s = scene::Scene::load(&scene).unwrap();
        let layers = caustic_render::output::read_exr(&render).unwrap();
        let cam = s.cameras[0].with_resolution(layers.width, layers.height);
        let setup = caustic_compare::closed_form::MirrorSetup::from_scene(&s, &scene).unwrap();
        let script =
            caustic_compare::closed_form::caustic_error(&s, &cam, &layers.caustic, &setup, 3, 0.1)
                .unwrap();
        let out = d.join("c.json");
        let o = compare(&[&render, &"--closed-form", &scene, &"--json", &out]);
        assert!(o.status.success(), "{}", stderr(&o));
        let j = json(&out);
        let two_digits = |a: f64, b: f64| {
            let unit = 10f64.powf(a.abs().log10().floor() - 1.0);
            (a - b).abs() < 0.5 * unit
        };
        let (rel, bias) = (j["rel_rmse"].as_f64().unwrap(), j["bias"].as_f64().unwrap());
        eprintln!("{name}: tool rel_rmse {rel} bias {bias}; script {script:?}");
        assert!(script.pixels > 2000, "{script:?}");
        assert!(two_digits(script.rel_rmse, rel), "{rel} vs {script:?}");
        assert!(two_digits(script.bias, bias), "{bias} vs {script:?}");
        // The error is a real one: the kNN estimate at N = 100 is not exact.
        assert!(rel > 0.02 && rel < 0.5, "{rel}");
        // Receiver mask: every floor pixel counted, the mirror's pixels are not receivers.
        assert_eq!(j["pixels"].as_u64().unwrap() as usize, script.pixels);
        let mirror_pixel = {
            let ray_hits_mirror = |x: u32, y: u32| {
                let ray = cam.ray(x as f32 + 0.5, y as f32 + 0.5);
                s.intersect(&ray)
                    .is_some_and(|h| !s.material(&h).receives_caustics())
            };
            (0..cam.height)
                .flat_map(|y| (0..cam.width).map(move |x| (x, y)))
                .find(|&(x, y)| ray_hits_mirror(x, y))
                .expect("the mirror is in view")
        };
        let c = Channels::read(&render).unwrap();
        let mask = c.get("receiver.Y").unwrap();
        assert_eq!(
            mask[(mirror_pixel.1 * cam.width + mirror_pixel.0) as usize],
            0.0
        );
        let floor_fraction = mask.iter().filter(|&&m| m == 1.0).count() as f64 / mask.len() as f64;
        assert!(floor_fraction > 0.5, "{floor_fraction}");
    }
}

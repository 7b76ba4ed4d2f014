//! The study end to end on small inputs: the many-views path on a mirror scene given a second
//! camera (built in a temporary directory), the references of a scene and its Schlick variant
//! (sharing photons), a sweep against them, the plot and the paper's table.

use std::path::{Path, PathBuf};
use std::process::Command;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// The stage binaries must sit beside caustic-study: build them into this profile's directory.
fn study() -> Command {
    let exe = PathBuf::from(env!("CARGO_BIN_EXE_caustic-study"));
    let dir = exe.parent().unwrap();
    for name in ["photon-trace", "photon-balance", "caustic-render"] {
        if !dir.join(name).exists() {
            let mut cargo = Command::new(env!("CARGO"));
            cargo.args(["build", "-q", "-p", name, "--bin", name]);
            if dir.file_name().is_some_and(|p| p == "release") {
                cargo.arg("--release");
            }
            assert!(cargo.status().unwrap().success(), "building {name}");
        }
    }
    Command::new(exe)
}

fn run(cmd: &mut Command) -> String {
    let o = cmd.output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert!(o.status.success(), "{cmd:?}: {err}");
    err
}

/// Copies scenes (glTF and buffer) into `dir/scenes`.
fn copy_scenes(dir: &Path, names: &[&str]) {
    std::fs::create_dir_all(dir.join("scenes")).unwrap();
    for n in names {
        for ext in ["gltf", "bin"] {
            std::fs::copy(
                root().join(format!("scenes/{n}.{ext}")),
                dir.join(format!("scenes/{n}.{ext}")),
            )
            .unwrap();
        }
    }
}

fn csv(path: &Path) -> Vec<Vec<String>> {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .map(|l| l.split(',').map(String::from).collect())
        .collect()
}

fn column(rows: &[Vec<String>], name: &str) -> usize {
    rows[0].iter().position(|c| c == name).unwrap()
}

#[test]
fn many_views_from_one_map() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    copy_scenes(d, &["mirror"]);
    // A second camera, looking at the caustic from the other side.
    let path = d.join("scenes/mirror.gltf");
    let mut g: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    let nodes = g["nodes"].as_array_mut().unwrap();
    nodes.push(serde_json::json!({
        "camera": 0, "name": "Other",
        "rotation": [-0.2588190, 0.0, 0.0, 0.9659258], "translation": [0.3, 1.5, 2.8]
    }));
    let n = nodes.len() - 1;
    g["scenes"][0]["nodes"]
        .as_array_mut()
        .unwrap()
        .push(n.into());
    std::fs::write(&path, serde_json::to_string(&g).unwrap()).unwrap();
    let out = d.join("out");
    let err = run(study()
        .current_dir(d)
        .args([
            "sweep",
            "--quick",
            "out",
            "--scenes",
            "mirror",
            "--photons",
            "2e4",
        ])
        .args([
            "--settings",
            "knn-50",
            "--views-scene",
            "mirror",
            "--resolution",
            "96x72",
        ]));
    // One single-view run, then the many-views study's two settings (the paper's and the
    // default), each over both cameras from one map.
    assert!(err.contains("[1/3] mirror knn-50 2e4 photons"), "{err}");
    assert!(err.contains("2 views"), "{err}");
    let rows = csv(&out.join("error-vs-time.csv"));
    assert_eq!(rows.len(), 4, "{rows:?}");
    let views = column(&rows, "views");
    let v: Vec<&str> = rows[1..].iter().map(|r| r[views].as_str()).collect();
    assert_eq!(v, ["1", "2", "2"]);
    let (tr, re, to) = (
        column(&rows, "seconds_trace"),
        column(&rows, "seconds_render"),
        column(&rows, "seconds_total"),
    );
    for r in &rows[1..] {
        let f = |i: usize| r[i].parse::<f64>().unwrap();
        assert!(
            f(tr) > 0.0 && f(re) > 0.0 && f(to) >= f(tr) + f(re),
            "{r:?}"
        );
        let rel = r[column(&rows, "rel_rmse")].parse::<f64>().unwrap();
        assert!(rel > 0.0 && rel < 2.0, "{r:?}");
        assert_eq!(r[column(&rows, "reference")], "closed-form");
    }
    // The second view's pixels are in the many-views row: more pixels than one view.
    let px = column(&rows, "pixels");
    assert!(rows[2][px].parse::<u64>().unwrap() > rows[1][px].parse::<u64>().unwrap());
    assert!(image::open(out.join("error-vs-time.png")).is_ok());
    // No work files left behind.
    let left: Vec<_> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(left.len(), 2, "{left:?}");
}

#[test]
fn references_with_their_own_error_and_a_sweep_against_them() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    copy_scenes(d, &["ring", "ring-s0.3"]);
    let refs = d.join("refs");
    let out = run(study().current_dir(d).args([
        "references",
        "--photons",
        "2e5",
        "--map-photons",
        "1e5",
        "--resolution",
        "80x60",
        "--dir",
        "refs",
        "ring",
        "ring-s0.3",
    ]));
    assert!(out.contains("map 2/2"), "{out}");
    for scene in ["ring", "ring-s0.3"] {
        let info: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(refs.join(format!("{scene}.json"))).unwrap(),
        )
        .unwrap();
        // The variant's photons are the base scene's (the floor's BRDF plays no part).
        assert_eq!(info["traced_from"], "ring", "{info}");
        assert_eq!(info["maps_per_seed"], 2);
        let cam = &info["cameras"][0];
        let own = cam["own_rel_rmse"].as_f64().unwrap();
        let seeds = cam["seeds_rel_rmse"].as_f64().unwrap();
        // rmse(A - B) / 2 against the mean of F, and rmse(A - B) against the mean of B.
        assert!(own > 0.01 && own < 1.0, "{info}");
        assert!((seeds / own - 2.0).abs() < 0.2, "{info}");
        assert!(refs.join(cam["file"].as_str().unwrap()).exists());
    }
    run(study().current_dir(d).args([
        "sweep",
        "out",
        "--references",
        "refs",
        "--scenes",
        "ring,ring-s0.3",
        "--photons",
        "1e4",
        "--settings",
        "knn-50",
        "--views-scene",
        "none",
        "--resolution",
        "80x60",
    ]));
    let rows = csv(&d.join("out/error-vs-time.csv"));
    assert_eq!(rows.len(), 3);
    let own = column(&rows, "reference_rel_rmse");
    assert!(rows[1][own].parse::<f64>().unwrap() > 0.01, "{rows:?}");
    // Another resolution has no reference: one clear error.
    let o = study()
        .current_dir(d)
        .args([
            "sweep",
            "out2",
            "--references",
            "refs",
            "--scenes",
            "sphere",
            "--views-scene",
            "none",
        ])
        .output()
        .unwrap();
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("no such scene"));
}

#[test]
fn paper_table_rows() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    copy_scenes(d, &["ring"]);
    let out = String::from_utf8(
        study()
            .current_dir(d)
            .args([
                "paper-table",
                "t",
                "--photons",
                "1e4",
                "--factor",
                "3",
                "--",
            ])
            .args(["--resolution", "64x48"])
            .output()
            .unwrap()
            .stdout,
    )
    .unwrap();
    assert!(out.starts_with("| scene |"), "{out}");
    let rows = csv(&d.join("t/paper-table.csv"));
    assert_eq!(rows.len(), 3, "{rows:?}");
    assert_eq!(
        (rows[1][0].as_str(), rows[2][0].as_str()),
        ("ring", "ring-x3")
    );
    assert_eq!(rows[2][1], "30000");
    assert!(rows[1][2].parse::<u64>().unwrap() > 1000);
    assert!(d.join("t/ring.png").exists() && d.join("t/ring-x3.png").exists());
}

//! End-to-end checks of the photon-trace binary: determinism across thread counts, shards,
//! atomic output, statistics, a closed pipe, bad input and a scene without specular objects.

use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

use photon_map::read_stream;

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_photon-trace"))
}

fn scene(name: &str) -> PathBuf {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(format!("../../scenes/{name}.gltf"));
    assert!(p.exists(), "{} is missing: run scene-gen", p.display());
    p
}

fn trace(scene: &Path, args: &[&str], threads: usize) -> Vec<u8> {
    let out = bin()
        .arg(scene)
        .args(args)
        .env("RAYON_NUM_THREADS", threads.to_string())
        .stderr(Stdio::piped())
        .output()
        .expect("running photon-trace");
    assert!(
        out.status.success(),
        "photon-trace failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    out.stdout
}

#[test]
fn same_seed_gives_identical_bytes_with_one_and_two_threads() {
    // More than one batch (65536 photons) so the batch seams are covered.
    for (name, sequence) in [("ring", "r2"), ("sphere", "r2"), ("ring", "random")] {
        let s = scene(name);
        let args = ["--photons", "150000", "--seed", "5", "--sequence", sequence];
        let one = trace(&s, &args, 1);
        let two = trace(&s, &args, 2);
        assert!(
            one == two,
            "{name}, {sequence}: output differs between 1 and 2 threads"
        );
        let (header, photons) = read_stream(&one[..], name).unwrap();
        assert_eq!(header.photons_emitted, 150_000);
        assert!(!photons.is_empty());
        // A different seed gives different photons.
        let other = trace(
            &s,
            &["--photons", "150000", "--seed", "6", "--sequence", sequence],
            2,
        );
        assert!(other != one);
    }
}

/// A photon record as bytes, for comparing sets of photons.
fn record(p: &photon_map::Photon) -> [u8; 20] {
    let mut b = [0u8; 20];
    for (i, v) in p.position.iter().enumerate() {
        b[4 * i..4 * i + 4].copy_from_slice(&v.to_le_bytes());
    }
    b[12..16].copy_from_slice(&p.energy);
    b[16] = p.theta;
    b[17] = p.phi;
    b[18..20].copy_from_slice(&p.flags.to_le_bytes());
    b
}

/// Total stored power per emitted photon (the caustic power the map stands for).
fn normalised_power(photons: &[photon_map::Photon], emitted: u64) -> f64 {
    photons.iter().map(|p| p.power().x as f64).sum::<f64>() / emitted as f64
}

#[test]
fn shards_hold_exactly_the_single_runs_photons() {
    // Four shards: a power of two, where the photons of one shard would all fall in one
    // quarter of a Sobol' sequence's first dimension (the R2 sequence spreads them evenly).
    for sequence in ["r2", "random"] {
        shards_of(sequence, 4);
    }
}

fn shards_of(sequence: &str, n: u32) {
    let s = scene("sphere");
    let base = ["--photons", "100000", "--sequence", sequence];
    let (whole_header, whole) = read_stream(&trace(&s, &base, 2)[..], "whole").unwrap();
    let mut parts = Vec::new();
    let mut emitted = 0;
    let whole_power = normalised_power(&whole, whole_header.photons_emitted);
    for i in 0..n {
        let shard = format!("{i}/{n}");
        let mut args = base.to_vec();
        args.extend(["--shard", &shard]);
        let bytes = trace(&s, &args, 2);
        let (h, p) = read_stream(&bytes[..], &shard).unwrap();
        assert_eq!(h.shard, (i, n));
        emitted += h.photons_emitted;
        // Interleaved shards: each one alone is a fair, correctly normalised sample (a few
        // per cent of Monte Carlo noise at 25k photons).
        let power = normalised_power(&p, h.photons_emitted);
        assert!(
            (power / whole_power - 1.0).abs() < 0.03,
            "{sequence}, shard {shard}: {power} vs {whole_power}"
        );
        parts.extend(p);
    }
    assert_eq!(emitted, whole_header.photons_emitted);
    // Same photons, as a set.
    assert_eq!(parts.len(), whole.len());
    let mut a: Vec<[u8; 20]> = parts.iter().map(record).collect();
    let mut b: Vec<[u8; 20]> = whole.iter().map(record).collect();
    a.sort_unstable();
    b.sort_unstable();
    assert!(
        a == b,
        "{sequence}: the shards' photons differ from the single run's"
    );
}

#[test]
fn output_file_and_stats() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("ring.pms");
    let stats = dir.path().join("stats.json");
    let status = bin()
        .arg(scene("ring"))
        .args(["--photons", "20000", "-o"])
        .arg(&out)
        .arg("--stats")
        .arg(&stats)
        .stderr(Stdio::piped())
        .output()
        .unwrap();
    assert!(status.status.success());
    assert!(status.stdout.is_empty());
    let stderr = String::from_utf8_lossy(&status.stderr);
    assert!(stderr.contains("20000 emitted"), "stderr: {stderr}");
    let bytes = std::fs::read(&out).unwrap();
    let (header, photons) = read_stream(&bytes[..], "ring").unwrap();
    let json: serde_json::Value = serde_json::from_slice(&std::fs::read(&stats).unwrap()).unwrap();
    assert_eq!(json["photons_emitted"], 20000);
    assert_eq!(json["sequence"], "r2");
    assert_eq!(json["photons_stored"], photons.len() as u64);
    assert_eq!(header.photons_stored, photons.len() as u64);
    assert!(json["seconds"].as_f64().unwrap() > 0.0);
    let sum: u64 = [
        "photons_stored",
        "photons_absorbed",
        "photons_escaped",
        "photons_direct",
        "photons_capped",
    ]
    .iter()
    .map(|k| json[k].as_u64().unwrap())
    .sum();
    assert_eq!(sum, 20000);
    // Only the two outputs are left in the directory (no temporary files).
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 2);
}

#[test]
fn a_closed_pipe_ends_quietly() {
    let mut child = bin()
        .arg(scene("ring"))
        .args(["--photons", "100000000"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut head = [0u8; 100];
    child
        .stdout
        .as_mut()
        .unwrap()
        .read_exact(&mut head)
        .unwrap();
    drop(child.stdout.take());
    let out = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "exit {:?}: {stderr}", out.status);
    assert!(!stderr.contains("panicked"), "stderr: {stderr}");
    assert!(!stderr.contains("Broken pipe"), "stderr: {stderr}");
}

#[test]
fn bad_input_is_one_clear_line() {
    let dir = tempfile::tempdir().unwrap();
    let missing = dir.path().join("nowhere.gltf");
    let out = bin()
        .arg(&missing)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .output()
        .unwrap();
    assert!(!out.status.success());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(stderr.trim().lines().count(), 1, "stderr: {stderr}");
    assert!(stderr.contains("nowhere.gltf"), "stderr: {stderr}");
    assert!(!stderr.contains("panicked"));

    let bad = dir.path().join("bad.gltf");
    std::fs::write(&bad, b"{ not json").unwrap();
    let out = bin().arg(&bad).stdout(Stdio::piped()).output().unwrap();
    assert!(!out.status.success());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("bad.gltf") && !stderr.contains("panicked"),
        "{stderr}"
    );

    let out = bin()
        .arg(scene("ring"))
        .arg("-o")
        .arg(dir.path().join("missing/out.pms"))
        .stderr(Stdio::piped())
        .output()
        .unwrap();
    assert!(!out.status.success());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("out.pms") && !stderr.contains("panicked"),
        "{stderr}"
    );
    assert_eq!(stderr.trim().lines().count(), 1, "stderr: {stderr}");

    let out = bin()
        .arg(scene("ring"))
        .args(["--shard", "3/3"])
        .stdout(Stdio::piped())
        .output()
        .unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("shard"));
}

/// A floor and a light, nothing specular: an empty map, a note on stderr, exit 0.
#[test]
fn no_specular_object_gives_an_empty_map_quickly() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("floor.gltf");
    std::fs::write(&path, floor_only_gltf()).unwrap();
    let t = std::time::Instant::now();
    let out = bin()
        .arg(&path)
        .args(["--photons", "1000000000"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    assert!(stderr.contains("no specular object"), "{stderr}");
    // A billion photons would take minutes to trace; nothing is traced.
    assert!(t.elapsed().as_secs() < 30);
    let (header, photons) = read_stream(&out.stdout[..], "floor").unwrap();
    assert!(photons.is_empty());
    assert_eq!(header.photons_stored, 0);
}

/// A 4 x 4 m Lambertian quad at y = 0 and a point light above it, buffers inline.
fn floor_only_gltf() -> String {
    let positions: [[f32; 3]; 4] = [
        [-2.0, 0.0, -2.0],
        [2.0, 0.0, -2.0],
        [2.0, 0.0, 2.0],
        [-2.0, 0.0, 2.0],
    ];
    let normals = [[0.0f32, 1.0, 0.0]; 4];
    let indices: [u16; 6] = [0, 2, 1, 0, 3, 2];
    let mut bytes = Vec::new();
    for p in positions.iter().chain(normals.iter()) {
        for v in p {
            bytes.extend_from_slice(&v.to_le_bytes());
        }
    }
    for i in indices {
        bytes.extend_from_slice(&i.to_le_bytes());
    }
    let b64 = base64(&bytes);
    format!(
        r#"{{
  "asset": {{"version": "2.0"}},
  "extensionsUsed": ["KHR_lights_punctual"],
  "extensions": {{"KHR_lights_punctual": {{"lights": [{{"type": "point", "intensity": 683}}]}}}},
  "scene": 0,
  "scenes": [{{"nodes": [0, 1]}}],
  "nodes": [{{"mesh": 0}}, {{"translation": [0, 1, 0], "extensions": {{"KHR_lights_punctual": {{"light": 0}}}}}}],
  "materials": [{{"pbrMetallicRoughness": {{"baseColorFactor": [0.5, 0.5, 0.5, 1], "metallicFactor": 0, "roughnessFactor": 1}}}}],
  "meshes": [{{"primitives": [{{"attributes": {{"POSITION": 0, "NORMAL": 1}}, "indices": 2, "material": 0}}]}}],
  "buffers": [{{"byteLength": {len}, "uri": "data:application/octet-stream;base64,{b64}"}}],
  "bufferViews": [
    {{"buffer": 0, "byteOffset": 0, "byteLength": 48}},
    {{"buffer": 0, "byteOffset": 48, "byteLength": 48}},
    {{"buffer": 0, "byteOffset": 96, "byteLength": 12}}
  ],
  "accessors": [
    {{"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3", "min": [-2, 0, -2], "max": [2, 0, 2]}},
    {{"bufferView": 1, "componentType": 5126, "count": 4, "type": "VEC3"}},
    {{"bufferView": 2, "componentType": 5123, "count": 6, "type": "SCALAR"}}
  ]
}}"#,
        len = bytes.len()
    )
}

fn base64(data: &[u8]) -> String {
    const A: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut s = String::new();
    for c in data.chunks(3) {
        let n = (c[0] as u32) << 16
            | (*c.get(1).unwrap_or(&0) as u32) << 8
            | *c.get(2).unwrap_or(&0) as u32;
        for i in 0..4 {
            if i <= c.len() {
                s.push(A[(n >> (18 - 6 * i)) as usize & 63] as char);
            } else {
                s.push('=');
            }
        }
    }
    s
}

/// Streaming: the peak memory of a run does not grow with the number of photons (5x more
/// photons, a few MB of batches, the same peak within 4 MB). Both runs have more batches than
/// the pipeline holds at once (one written, one traced, one emitted), so both fill it.
#[test]
fn peak_memory_does_not_grow_with_the_photon_count() {
    let dir = tempfile::tempdir().unwrap();
    let peak = |photons: &str| {
        let stats = dir.path().join(format!("{photons}.json"));
        let out = bin()
            .arg(scene("ring"))
            .args(["--photons", photons, "--emission", "cones", "-o"])
            .arg(dir.path().join(format!("{photons}.pms")))
            .arg("--stats")
            .arg(&stats)
            .stderr(Stdio::piped())
            .output()
            .unwrap();
        assert!(out.status.success());
        let json: serde_json::Value =
            serde_json::from_slice(&std::fs::read(&stats).unwrap()).unwrap();
        json["peak_rss_bytes"].as_u64()
    };
    let (Some(small), Some(large)) = (peak("400000"), peak("2000000")) else {
        eprintln!("no VmHWM on this system: peak memory not checked");
        return;
    };
    assert!(
        large < small + (4 << 20),
        "peak RSS grew from {small} to {large} bytes"
    );
}

/// stdout on a terminal: refused with one line, nothing traced (run under `script`, which
/// gives the command a pseudo-terminal; skipped where util-linux's script is missing).
#[test]
fn refuses_to_write_binary_to_a_terminal() {
    let cmd = format!(
        "{} {} --photons 10",
        env!("CARGO_BIN_EXE_photon-trace"),
        scene("ring").display()
    );
    let Ok(out) = Command::new("script")
        .args(["-qec", &cmd, "/dev/null"])
        .stdin(Stdio::null())
        .output()
    else {
        eprintln!("no `script` command: terminal refusal not checked");
        return;
    };
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(!out.status.success(), "{text}");
    assert!(text.contains("refusing to write"), "{text}");
    assert!(!text.contains("PHOTMAP"), "binary written to the terminal");
}

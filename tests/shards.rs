//! Shards: tracing `--shard i/n` for every i and merging with photon-balance gives exactly the
//! photons of the single run (as a set) with the same normalisation; scripts/trace-shards does
//! that with GNU parallel.

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

use photon_map::{Photon, PhotonMap};

const PHOTONS: &str = "60000";

fn ring() -> PathBuf {
    common::root().join("scenes/ring.gltf")
}

fn run(cmd: &mut Command) {
    let out = cmd
        .stderr(Stdio::piped())
        .output()
        .expect("running a command");
    assert!(
        out.status.success(),
        "{cmd:?} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
}

fn trace(out: &Path, extra: &[&str]) {
    run(Command::new(common::bin("photon-trace"))
        .arg(ring())
        .args(["--photons", PHOTONS, "--seed", "11", "-o"])
        .arg(out)
        .args(extra));
}

fn balance(inputs: &[PathBuf], out: &Path) {
    run(Command::new(common::bin("photon-balance"))
        .args(inputs)
        .arg("-o")
        .arg(out));
}

/// The map's photons as a sorted list of records with the kd-tree axis bits cleared (the
/// balancing sets them; the set of photons is what must agree).
fn photon_set(map: &PhotonMap) -> Vec<[u8; 20]> {
    let mut v: Vec<[u8; 20]> = map
        .photons()
        .iter()
        .map(|p| {
            let mut p: Photon = *p;
            p.flags &= !photon_map::AXIS_MASK;
            bytemuck_bytes(&p)
        })
        .collect();
    v.sort_unstable();
    v
}

fn bytemuck_bytes(p: &Photon) -> [u8; 20] {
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

fn single_run_map(dir: &Path) -> PhotonMap {
    let stream = dir.join("whole.pms");
    trace(&stream, &[]);
    let map = dir.join("whole.pm");
    balance(&[stream], &map);
    PhotonMap::open(&map).expect("opening the single run's map")
}

fn assert_same_map(whole: &PhotonMap, merged: &PhotonMap) {
    assert!(
        !whole.is_empty(),
        "the ring scene must store caustic photons"
    );
    assert_eq!(
        merged.header().photons_emitted,
        whole.header().photons_emitted
    );
    assert_eq!(
        merged.header().photons_emitted,
        PHOTONS.parse::<u64>().unwrap()
    );
    assert_eq!(merged.len(), whole.len());
    assert_eq!(merged.power_scale(), whole.power_scale());
    assert!(
        photon_set(merged) == photon_set(whole),
        "the merged shards hold other photons than the single run"
    );
}

#[test]
fn shards_merged_by_photon_balance_equal_the_single_run() {
    let dir = tempfile::tempdir().unwrap();
    let whole = single_run_map(dir.path());
    let mut parts = Vec::new();
    for i in 0..3 {
        let p = dir.path().join(format!("shard-{i}.pms"));
        trace(&p, &["--shard", &format!("{i}/3")]);
        parts.push(p);
    }
    let merged = dir.path().join("merged.pm");
    balance(&parts, &merged);
    assert_same_map(&whole, &PhotonMap::open(&merged).unwrap());
}

#[test]
fn trace_shards_script_with_gnu_parallel() {
    let has_parallel = Command::new("parallel")
        .arg("--version")
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .status()
        .is_ok_and(|s| s.success());
    if !has_parallel {
        // CI installs it (.ci/run): there, a missing parallel is a failure, not a skip.
        assert!(
            std::env::var_os("CI").is_none(),
            "GNU parallel is not installed, and CI must test scripts/trace-shards"
        );
        eprintln!("GNU parallel is not installed: scripts/trace-shards not tested");
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let whole = single_run_map(dir.path());
    let merged = dir.path().join("out/ring.pm");
    run(Command::new(common::root().join("scripts/trace-shards"))
        .arg(ring())
        .args(["4", PHOTONS])
        .arg(&merged)
        .args(["--seed", "11"])
        .env("PHOTON_TRACE", common::bin("photon-trace"))
        .env("PHOTON_BALANCE", common::bin("photon-balance")));
    assert_same_map(&whole, &PhotonMap::open(&merged).unwrap());
    // The script cleans up its shard files.
    assert_eq!(
        std::fs::read_dir(dir.path().join("out")).unwrap().count(),
        1
    );
}

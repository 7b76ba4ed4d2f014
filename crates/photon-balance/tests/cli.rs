//! `photon-balance` driven as a binary: pipes, merges, atomic output, refusals, stats.

use std::io::Write;
use std::path::Path;
use std::process::{Command, Output, Stdio};

use glam::Vec3;
use photon_map::{
    NearestPhotons, Photon, PhotonMap, StreamInfo, StreamWriter, TreeLayout, brute_force,
};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_photon-balance"))
}

fn stream(n: usize, scene_hash: u64, seed: u64, shard: (u32, u32), emitted: u64) -> Vec<u8> {
    let info = StreamInfo {
        scene_hash,
        seed,
        shard,
        tool: "test".into(),
    };
    let mut w = StreamWriter::new(Vec::new(), info).unwrap();
    for i in 0..n {
        let h = (i as u64 + seed * 1_000_003).wrapping_mul(0x9e37_79b9_7f4a_7c15);
        let x = (h >> 40) as f32 / (1u64 << 24) as f32 * 4.0 - 2.0;
        let z = ((h >> 16) & 0xff_ffff) as f32 / (1u64 << 24) as f32 * 4.0 - 2.0;
        w.push(&Photon::new(Vec3::new(x, 0.0, z), Vec3::ONE, Vec3::Y))
            .unwrap();
    }
    w.finish(emitted).unwrap()
}

fn run(args: &[&str], stdin: &[u8], dir: &Path) -> Output {
    let mut child = bin()
        .args(args)
        .current_dir(dir)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut input = child.stdin.take().unwrap();
    let data = stdin.to_vec();
    let feeder = std::thread::spawn(move || {
        let _ = input.write_all(&data);
    });
    let out = child.wait_with_output().unwrap();
    feeder.join().unwrap();
    out
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn assert_exact(map: &PhotonMap) {
    let mut np = NearestPhotons::new(30);
    for q in [[0.0, 0.0, 0.0], [1.5, 0.0, -1.0]] {
        map.locate(Vec3::from_array(q), 0.25, &mut np);
        let mut got = np.distances2().to_vec();
        got.sort_by(f32::total_cmp);
        let want: Vec<f32> = brute_force(map.photons(), q, 0.25, 30)
            .iter()
            .map(|w| w.0)
            .collect();
        assert_eq!(got, want);
    }
}

#[test]
fn stdin_to_stdout_balances() {
    let dir = tempfile::tempdir().unwrap();
    let out = run(&[], &stream(20_000, 7, 1, (0, 1), 50_000), dir.path());
    assert!(out.status.success(), "{}", stderr(&out));
    let err = stderr(&out);
    assert!(
        err.contains("20000 photons") && err.contains("peak RSS"),
        "{err}"
    );
    let map = PhotonMap::from_bytes(&out.stdout, "stdout").unwrap();
    assert_eq!(map.layout(), TreeLayout::Bucketed);
    assert_eq!(map.header().bucket, photon_map::DEFAULT_BUCKET);
    assert_eq!(map.len(), 20_000);
    assert_eq!(map.header().photons_emitted, 50_000);
    assert_eq!(map.header().scene_hash, 7);
    assert_exact(&map);
}

#[test]
fn shards_merge_and_counts_add_up() {
    let dir = tempfile::tempdir().unwrap();
    for k in 0..3u32 {
        let s = stream(1000 + k as usize, 9, 5, (k, 3), 4000);
        std::fs::write(dir.path().join(format!("s{k}.pms")), s).unwrap();
    }
    let out = run(
        &[
            "s0.pms", "s1.pms", "s2.pms", "-o", "m.pm", "--stats", "m.json",
        ],
        &[],
        dir.path(),
    );
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(out.stdout.is_empty());
    let map = PhotonMap::open(&dir.path().join("m.pm")).unwrap();
    assert_eq!(map.len(), 3003);
    assert_eq!(map.header().photons_emitted, 12_000);
    assert_eq!(map.header().inputs, 3);
    assert_exact(&map);
    let stats: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.path().join("m.json")).unwrap()).unwrap();
    assert_eq!(stats["photons"], 3003);
    assert_eq!(stats["photons_emitted"], 12_000);
    assert!(stats["seconds"].as_f64().unwrap() >= 0.0);
    assert!(stats["peak_rss_bytes"].as_u64().unwrap() > 0);
    // No temporary files left behind.
    let names: Vec<String> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert!(names.iter().all(|n| !n.contains(".tmp")), "{names:?}");
}

#[test]
fn unbalanced_flag_writes_the_arrival_order_tree() {
    let dir = tempfile::tempdir().unwrap();
    let out = run(
        &["--unbalanced", "-o", "u.pm"],
        &stream(3000, 1, 1, (0, 1), 3000),
        dir.path(),
    );
    assert!(out.status.success(), "{}", stderr(&out));
    let map = PhotonMap::open(&dir.path().join("u.pm")).unwrap();
    assert_eq!(map.layout(), TreeLayout::ArrivalOrder);
    assert_eq!(map.len(), 3000);
    assert_exact(&map);
}

#[test]
fn heap_flag_writes_the_papers_layout() {
    let dir = tempfile::tempdir().unwrap();
    let s = stream(3000, 1, 1, (0, 1), 3000);
    let out = run(&["--heap", "-o", "h.pm"], &s, dir.path());
    assert!(out.status.success(), "{}", stderr(&out));
    let map = PhotonMap::open(&dir.path().join("h.pm")).unwrap();
    assert_eq!(map.layout(), TreeLayout::Heap);
    assert_exact(&map);
    let out = run(&["--bucket", "4", "-o", "b.pm"], &s, dir.path());
    assert!(out.status.success(), "{}", stderr(&out));
    let map = PhotonMap::open(&dir.path().join("b.pm")).unwrap();
    assert_eq!(map.header().bucket, 4);
    assert_exact(&map);
    let out = run(&["--heap", "--unbalanced", "-o", "x.pm"], &s, dir.path());
    assert!(!out.status.success());
}

#[test]
fn different_scenes_refuse_to_merge() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("a.pms"), stream(10, 1, 1, (0, 1), 10)).unwrap();
    std::fs::write(dir.path().join("b.pms"), stream(10, 2, 2, (0, 1), 10)).unwrap();
    let out = run(&["a.pms", "b.pms", "-o", "m.pm"], &[], dir.path());
    assert!(!out.status.success());
    let err = stderr(&out);
    assert!(
        err.contains("b.pms") && err.contains("another scene"),
        "{err}"
    );
    assert!(!dir.path().join("m.pm").exists());
}

#[test]
fn bad_input_is_one_clear_error_and_no_output() {
    let dir = tempfile::tempdir().unwrap();
    let good = stream(5000, 1, 1, (0, 1), 5000);
    std::fs::write(dir.path().join("cut.pms"), &good[..good.len() / 2]).unwrap();
    let out = run(&["cut.pms", "-o", "m.pm"], &[], dir.path());
    assert!(!out.status.success());
    let err = stderr(&out);
    assert!(
        err.contains("cut.pms") && err.contains("truncated"),
        "{err}"
    );
    assert!(!err.contains("panicked"), "{err}");
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(!dir.path().join("m.pm").exists());

    let out = run(&["-o", "m.pm"], b"not a photon stream at all", dir.path());
    assert!(!out.status.success());
    assert!(stderr(&out).contains("stdin") && stderr(&out).contains("wrong magic"));

    let out = run(&["missing.pms", "-o", "m.pm"], &[], dir.path());
    assert!(!out.status.success());
    assert!(stderr(&out).contains("missing.pms"));
}

#[test]
fn a_balanced_map_can_be_rebalanced_and_duplicate_shards_warn() {
    let dir = tempfile::tempdir().unwrap();
    let s = stream(500, 3, 4, (0, 1), 600);
    std::fs::write(dir.path().join("a.pms"), &s).unwrap();
    std::fs::write(dir.path().join("b.pms"), &s).unwrap();
    let out = run(&["a.pms", "b.pms", "-o", "m.pm"], &[], dir.path());
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(stderr(&out).contains("same seed"), "{}", stderr(&out));
    let out = run(&["m.pm", "-o", "m2.pm"], &[], dir.path());
    assert!(out.status.success(), "{}", stderr(&out));
    let map = PhotonMap::open(&dir.path().join("m2.pm")).unwrap();
    assert_eq!(map.len(), 1000);
    assert_eq!(map.header().photons_emitted, 1200);
}

/// Runs the binary with stdout on a pseudo-terminal, through util-linux `script`.
#[test]
fn refuses_to_write_binary_to_a_terminal() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("a.pms"), stream(10, 1, 1, (0, 1), 10)).unwrap();
    let cmd = format!("{} a.pms", env!("CARGO_BIN_EXE_photon-balance"));
    let out = match Command::new("script")
        .args(["-qec", &cmd, "/dev/null"])
        .current_dir(dir.path())
        .stdin(Stdio::null())
        .output()
    {
        Ok(o) => o,
        // Without util-linux's `script` there is no pseudo-terminal to test with.
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            eprintln!("skipped: `script` not installed");
            return;
        }
        Err(e) => panic!("{e}"),
    };
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(!out.status.success(), "{text}");
    assert!(
        text.contains("refusing to write a binary photon map to a terminal"),
        "{text}"
    );
}

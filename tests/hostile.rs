//! Hostile input: the three tools attacked as a hostile but realistic user would (README,
//! "Reliability"), one test per class of what once broke the contract: flags without bounds,
//! outputs that are not regular files, planted temporary names, signals mid-write, the umask,
//! colliding outputs, degenerate scenes, unbounded reads, and the smaller ones. Every case
//! drives the real binaries in a temporary directory.

mod common;

use std::fs;
use std::io::Write;
use std::os::unix::fs::{FileTypeExt, PermissionsExt};
use std::os::unix::process::ExitStatusExt;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

use serde_json::{Value, json};

fn tool(name: &str) -> Command {
    Command::new(common::bin(name))
}

fn run(cmd: &mut Command) -> Output {
    cmd.output().expect("starting a workspace binary")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// The tool's last stderr line (its error, after any progress lines) when it failed as the
/// contract says: exit status 1 (not a signal, not a panic's 101), no panic, and the error one
/// line naming everything in `says`.
fn assert_refused(o: &Output, says: &[&str]) -> String {
    let err = stderr(o);
    assert_eq!(
        o.status.code(),
        Some(1),
        "expected exit 1, got {:?}: {err}",
        o.status
    );
    assert!(!err.contains("panicked"), "panicked: {err}");
    let last = err.trim_end().lines().last().unwrap_or("").to_string();
    // Every other line is an ordinary progress or warning line of the same tool.
    for line in err.trim_end().lines() {
        assert!(
            line.starts_with("photon-") || line.starts_with("caustic-render:"),
            "a stray line: {line:?} in {err}"
        );
    }
    for s in says {
        assert!(last.contains(s), "the error should say {s:?}: {last}");
    }
    last
}

fn assert_ok(o: &Output) {
    assert!(o.status.success(), "failed: {}", stderr(o));
}

fn files_in(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    names
}

/// Temporary files of this project's outputs (`.NAME.HEX.tmp`) left in `dir`.
fn temporaries(dir: &Path) -> Vec<String> {
    files_in(dir)
        .into_iter()
        .filter(|n| n.starts_with('.') && n.ends_with(".tmp"))
        .collect()
}

fn mode(p: &Path) -> u32 {
    fs::metadata(p).unwrap().permissions().mode() & 0o777
}

/// `mknod` of a character device node in a test directory (never the system's); None when it
/// is not allowed (it needs root, which CI has).
fn char_device(path: &Path, major: u32, minor: u32) -> Option<()> {
    let made = Command::new("mknod")
        .arg(path)
        .args(["c", &major.to_string(), &minor.to_string()])
        .stderr(Stdio::null())
        .status()
        .is_ok_and(|s| s.success());
    if !made {
        assert!(
            std::env::var_os("CI").is_none(),
            "mknod failed under CI (root expected)"
        );
        eprintln!("skipped the character device cases: mknod needs root");
        return None;
    }
    Some(())
}

fn mkfifo(path: &Path) {
    let ok = Command::new("mkfifo").arg(path).status().unwrap().success();
    assert!(ok, "mkfifo {}", path.display());
}

/// Waits for `child`, killing it and failing the test after `limit` (a tool that should end
/// at once but blocks or reads forever).
fn wait_within(mut child: Child, limit: Duration, what: &str) -> Output {
    let start = Instant::now();
    while child.try_wait().unwrap().is_none() {
        if start.elapsed() > limit {
            let _ = child.kill();
            let _ = child.wait();
            panic!("{what} did not end within {limit:?}");
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    child.wait_with_output().unwrap()
}

fn output_within(cmd: &mut Command, limit: Duration, what: &str) -> Output {
    let child = cmd
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    wait_within(child, limit, what)
}

/// A directory holding the mirror scene (`mirror.gltf` + `.bin`) and its map `mirror.pm`.
struct Fixture {
    dir: tempfile::TempDir,
}

impl Fixture {
    fn new() -> Fixture {
        let dir = tempfile::tempdir().unwrap();
        let scenes = common::root().join("scenes");
        for f in ["mirror.gltf", "mirror.bin"] {
            fs::copy(scenes.join(f), dir.path().join(f)).unwrap();
        }
        let f = Fixture { dir };
        assert_ok(&run(tool("photon-trace")
            .arg(f.scene())
            .args(["--photons", "20000", "-o"])
            .arg(f.path("mirror.pms"))));
        assert_ok(&run(tool("photon-balance")
            .arg(f.path("mirror.pms"))
            .arg("-o")
            .arg(f.map())));
        fs::remove_file(f.path("mirror.pms")).unwrap();
        f
    }

    fn path(&self, name: &str) -> PathBuf {
        self.dir.path().join(name)
    }

    fn scene(&self) -> PathBuf {
        self.path("mirror.gltf")
    }

    fn map(&self) -> PathBuf {
        self.path("mirror.pm")
    }

    /// caustic-render on the fixture's scene and map at a small size, run in its directory.
    fn render(&self) -> Command {
        self.render_scene(&self.scene())
    }

    /// [`Fixture::render`] of another scene.
    fn render_scene(&self, scene: &Path) -> Command {
        let mut c = tool("caustic-render");
        c.arg(scene)
            .arg("--map")
            .arg(self.map())
            .args(["--resolution", "16x12", "--spp", "1"])
            .current_dir(self.dir.path());
        c
    }

    /// The mirror scene's JSON changed by `edit`, written as `name` beside its buffer.
    fn variant(&self, name: &str, edit: impl FnOnce(&mut Value)) -> PathBuf {
        let mut json: Value = serde_json::from_slice(&fs::read(self.scene()).unwrap()).unwrap();
        edit(&mut json);
        let p = self.path(name);
        fs::write(&p, serde_json::to_vec(&json).unwrap()).unwrap();
        p
    }

    /// The mirror scene as one binary glTF.
    fn glb(&self) -> Vec<u8> {
        let mut json: Value = serde_json::from_slice(&fs::read(self.scene()).unwrap()).unwrap();
        json["buffers"][0].as_object_mut().unwrap().remove("uri");
        let mut text = serde_json::to_vec(&json).unwrap();
        while !text.len().is_multiple_of(4) {
            text.push(b' ');
        }
        let mut bin = fs::read(self.path("mirror.bin")).unwrap();
        while !bin.len().is_multiple_of(4) {
            bin.push(0);
        }
        let length = 12 + 8 + text.len() + 8 + bin.len();
        let mut glb = b"glTF".to_vec();
        glb.extend(2u32.to_le_bytes());
        glb.extend((length as u32).to_le_bytes());
        glb.extend((text.len() as u32).to_le_bytes());
        glb.extend(b"JSON");
        glb.extend(text);
        glb.extend((bin.len() as u32).to_le_bytes());
        glb.extend(b"BIN\0");
        glb.extend(bin);
        glb
    }
}

/// Two facing perfect mirrors 1 m apart, 20 km wide, and a narrow camera between them looking
/// at one: every eye ray bounces between them until the depth limit.
fn mirror_corridor(dir: &Path) -> PathBuf {
    let (w, z) = (1e4f32, 0.5f32);
    let mut positions = Vec::new();
    for s in [-1.0f32, 1.0] {
        for (x, y) in [(-w, -w), (w, -w), (w, w), (-w, w)] {
            positions.extend([x, y, s * z]);
        }
    }
    let indices: [u32; 12] = [0, 1, 2, 0, 2, 3, 4, 6, 5, 4, 7, 6];
    let mut bin: Vec<u8> = positions.iter().flat_map(|v| v.to_le_bytes()).collect();
    let index_offset = bin.len();
    bin.extend(indices.iter().flat_map(|i| i.to_le_bytes()));
    fs::write(dir.join("corridor.bin"), &bin).unwrap();
    let gltf = json!({
        "asset": {"version": "2.0"},
        "buffers": [{"uri": "corridor.bin", "byteLength": bin.len()}],
        "bufferViews": [
            {"buffer": 0, "byteOffset": 0, "byteLength": index_offset},
            {"buffer": 0, "byteOffset": index_offset, "byteLength": 48}
        ],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": 8, "type": "VEC3"},
            {"bufferView": 1, "componentType": 5125, "count": 12, "type": "SCALAR"}
        ],
        "materials": [{"name": "Mirror", "pbrMetallicRoughness": {
            "baseColorFactor": [1, 1, 1, 1], "metallicFactor": 1, "roughnessFactor": 0}}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1, "material": 0}]}],
        "cameras": [{"type": "perspective", "perspective": {"yfov": 0.01, "znear": 0.01}}],
        "extensionsUsed": ["KHR_lights_punctual"],
        "extensions": {"KHR_lights_punctual": {"lights": [
            {"type": "point", "color": [1, 1, 1], "intensity": 100}]}},
        "nodes": [
            {"mesh": 0},
            {"camera": 0, "name": "Camera"},
            {"translation": [0, 1, 0], "extensions": {"KHR_lights_punctual": {"light": 0}}}
        ],
        "scenes": [{"nodes": [0, 1, 2]}],
        "scene": 0
    });
    let p = dir.join("corridor.gltf");
    fs::write(&p, serde_json::to_vec(&gltf).unwrap()).unwrap();
    p
}

#[test]
fn class_1_flags_are_bounded_and_deep_eye_paths_do_not_overflow() {
    let f = Fixture::new();
    // Each once aborted on a huge allocation, panicked ("capacity overflow") or ran for ever.
    for (args, says) in [
        (
            &["--estimate", "knn", "--nearest", "1000000000"][..],
            "limit of 100000 photons",
        ),
        (&["--nearest", "4294967295"], "limit of 100000 photons"),
        (&["--nearest", "18446744073709551615"], "limit of 100000"),
        (&["--min-photons", "4294967295"], "--min-photons"),
        (&["--spp", "4294967295"], "limit of 65536 samples"),
        (
            &["--adaptive", "--adaptive-spp", "18446744073709551615"],
            "--adaptive-spp",
        ),
        (&["--resolution", "65536x65536"], "limit of 67108864"),
        (&["--max-depth", "4294967295"], "limit of 100000 bounces"),
        (&["--threads", "100000"], "between 1 and 1024"),
    ] {
        let mut c = tool("caustic-render");
        c.arg(f.scene())
            .arg("--map")
            .arg(f.map())
            .args(args)
            .current_dir(f.dir.path());
        let o = output_within(&mut c, Duration::from_secs(60), &format!("{args:?}"));
        assert_refused(&o, &[says]);
        assert_eq!(
            files_in(f.dir.path()),
            ["mirror.bin", "mirror.gltf", "mirror.pm"]
        );
    }

    // A search for more photons than the map holds is cut to what it can find: the same image
    // as asking for one more than the map holds, which never fills either.
    let stored = photon_map::PhotonMap::open(&f.map()).unwrap().len();
    let mut images = Vec::new();
    for n in [stored + 1, 100_000] {
        let exr = f.path(&format!("n{n}.exr"));
        assert_ok(&run(f
            .render()
            .args([
                "--estimate",
                "knn",
                "--no-png",
                "--nearest",
                &n.to_string(),
                "-o",
            ])
            .arg(&exr)));
        images.push(fs::read(&exr).unwrap());
    }
    assert!(
        images[0] == images[1],
        "--nearest above the map's size changed the image"
    );

    // 20000 bounces between two perfect mirrors once overflowed the stack (one recursion a
    // bounce); the eye path's explicit stack follows them all.
    let corridor = mirror_corridor(f.dir.path());
    let map = f.path("corridor.pm");
    assert_ok(&run(tool("photon-trace")
        .arg(&corridor)
        .args(["--photons", "1000", "-o"])
        .arg(f.path("corridor.pms"))));
    assert_ok(&run(tool("photon-balance")
        .arg(f.path("corridor.pms"))
        .arg("-o")
        .arg(&map)));
    let stats = f.path("corridor.json");
    let o = run(tool("caustic-render")
        .arg(&corridor)
        .arg("--map")
        .arg(&map)
        .args([
            "--resolution",
            "4x4",
            "--spp",
            "1",
            "--no-png",
            "--max-depth",
            "20000",
        ])
        .arg("-o")
        .arg(f.path("corridor.exr"))
        .arg("--stats")
        .arg(&stats));
    assert_ok(&o);
    let json: Value = serde_json::from_slice(&fs::read(&stats).unwrap()).unwrap();
    let view = &json["views"][0];
    assert!(view["depth_limit_hits"].as_u64().unwrap() >= 16, "{view}");
    assert!(
        view["specular_rays"].as_u64().unwrap() >= 16 * 20_000,
        "{view}"
    );
}

#[test]
fn class_2_devices_fifos_and_descriptors_are_written_into_never_replaced() {
    let f = Fixture::new();
    let trace = || {
        let mut c = tool("photon-trace");
        c.arg(f.scene()).args(["--photons", "2000"]);
        c
    };
    let balance = || {
        let mut c = tool("photon-balance");
        c.arg(f.map());
        c
    };

    // A full device (a node of /dev/full's kind made here): every output reports ENOSPC and the
    // node stays a device.
    let full = f.path("full");
    if char_device(&full, 1, 7).is_some() {
        let cases: Vec<(Command, &str)> = vec![
            (
                {
                    let mut c = trace();
                    c.arg("-o").arg(&full);
                    c
                },
                "photon-trace -o",
            ),
            (
                {
                    let mut c = trace();
                    c.arg("-o").arg(f.path("t.pms")).arg("--stats").arg(&full);
                    c
                },
                "photon-trace --stats",
            ),
            (
                {
                    let mut c = balance();
                    c.arg("-o").arg(&full);
                    c
                },
                "photon-balance -o",
            ),
            (
                {
                    let mut c = balance();
                    c.arg("-o").arg(f.path("b.pm")).arg("--stats").arg(&full);
                    c
                },
                "photon-balance --stats",
            ),
            (
                {
                    let mut c = f.render();
                    c.arg("-o").arg(&full).arg("--no-png");
                    c
                },
                "caustic-render -o",
            ),
            (
                {
                    let mut c = f.render();
                    c.arg("-o").arg(f.path("r.exr")).arg("--png").arg(&full);
                    c
                },
                "caustic-render --png",
            ),
            (
                {
                    let mut c = f.render();
                    c.arg("-o")
                        .arg(f.path("r.exr"))
                        .arg("--no-png")
                        .arg("--stats")
                        .arg(&full);
                    c
                },
                "caustic-render --stats",
            ),
        ];
        for (mut cmd, what) in cases {
            let o = run(&mut cmd);
            let err = assert_refused(&o, &["No space left on device"]);
            assert!(
                fs::metadata(&full).unwrap().file_type().is_char_device(),
                "{what}"
            );
            assert!(temporaries(f.dir.path()).is_empty(), "{what}: {err}");
        }
    }

    // /dev/stdout on a pipe: the bytes come through the pipe, the link stays.
    let reference = f.path("reference.pm");
    assert_ok(&run(balance().arg("-o").arg(&reference)));
    let link = |p: &str| fs::symlink_metadata(p).map(|m| m.file_type().is_symlink());
    let before = link("/dev/stdout");
    let o = run(balance().args(["-o", "/dev/stdout"]).stdout(Stdio::piped()));
    assert_ok(&o);
    assert!(o.stdout == fs::read(&reference).unwrap(), "-o /dev/stdout");
    assert_eq!(link("/dev/stdout").ok(), before.ok());

    // A FIFO: its reader gets the whole map, and it stays a FIFO.
    let fifo = f.path("map.fifo");
    mkfifo(&fifo);
    let reader = {
        let fifo = fifo.clone();
        std::thread::spawn(move || fs::read(fifo).unwrap())
    };
    assert_ok(&run(balance().arg("-o").arg(&fifo)));
    assert!(
        reader.join().unwrap() == fs::read(&reference).unwrap(),
        "-o FIFO"
    );
    assert!(fs::metadata(&fifo).unwrap().file_type().is_fifo());
    assert!(temporaries(f.dir.path()).is_empty());
}

/// Starts `tool args` from a shell that stops itself first, so the tool's pid (the shell's,
/// kept through `exec`) is known before it creates anything.
// The child is returned for the caller to wait on (or killed and waited on here).
#[allow(clippy::zombie_processes)]
fn spawn_stopped(dir: &Path, tool_name: &str, args: &[&str]) -> Child {
    let mut child = Command::new("sh")
        .arg("-c")
        .arg(r#"kill -STOP $$; exec "$0" "$@""#)
        .arg(common::bin(tool_name))
        .args(args)
        .current_dir(dir)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let stat = format!("/proc/{}/stat", child.id());
    let start = Instant::now();
    loop {
        let s = fs::read_to_string(&stat).unwrap_or_default();
        // The state follows the command name in parentheses.
        if s.rsplit(')')
            .next()
            .is_some_and(|r| r.trim_start().starts_with('T'))
        {
            return child;
        }
        if start.elapsed() > Duration::from_secs(30) {
            let _ = child.kill();
            let _ = child.wait();
            panic!("the shell never stopped");
        }
        std::thread::sleep(Duration::from_millis(5));
    }
}

#[test]
fn class_3_a_symbolic_link_planted_at_the_temporary_name_is_never_followed() {
    let f = Fixture::new();
    let victim = f.path("victim");
    fs::write(&victim, b"precious").unwrap();
    let stream = f.path("s.pms");
    assert_ok(&run(tool("photon-trace")
        .arg(f.scene())
        .args(["--photons", "2000", "-o"])
        .arg(&stream)));
    for (tool_name, args, out) in [
        ("photon-balance", vec!["s.pms", "-o", "out.pm"], "out.pm"),
        (
            "photon-trace",
            vec!["mirror.gltf", "--photons", "2000", "-o", "out.pms"],
            "out.pms",
        ),
    ] {
        let child = spawn_stopped(f.dir.path(), tool_name, &args);
        let pid = child.id();
        // The names a pid-based scheme would use, pointing at the victim.
        for name in [
            format!(".{out}.tmp.{pid}"),
            format!("{out}.tmp.{pid}"),
            format!(".{out}.tmp"),
        ] {
            std::os::unix::fs::symlink(&victim, f.path(&name)).unwrap();
        }
        let mut expected = files_in(f.dir.path());
        expected.push(out.to_string());
        expected.sort();
        kill("CONT", pid);
        let o = wait_within(child, Duration::from_secs(60), tool_name);
        assert_ok(&o);
        let kept = fs::read(&victim).unwrap() == b"precious";
        assert!(kept, "{tool_name} wrote through the planted link");
        assert!(
            fs::metadata(f.path(out)).unwrap().len() > 100,
            "{tool_name}: no output"
        );
        assert_eq!(
            files_in(f.dir.path()),
            expected,
            "{tool_name} left a file behind"
        );
    }
    let map = photon_map::PhotonMap::open(&f.path("out.pm")).unwrap();
    assert!(!map.is_empty());
}

/// Sends SIG`signal` to `pid` with the shell's `kill`.
fn kill(signal: &str, pid: u32) {
    let sent = Command::new("sh")
        .arg("-c")
        .arg(format!("kill -{signal} {pid}"))
        .status()
        .unwrap();
    assert!(sent.success(), "kill -{signal} {pid}");
}

/// Waits until a temporary file appears in `dir` (the tool is mid-write).
fn wait_for_temporary(dir: &Path, child: &mut Child) {
    let start = Instant::now();
    while temporaries(dir).is_empty() {
        assert!(
            child.try_wait().unwrap().is_none(),
            "the tool ended before writing"
        );
        assert!(
            start.elapsed() < Duration::from_secs(60),
            "no temporary file appeared"
        );
        std::thread::sleep(Duration::from_millis(5));
    }
}

#[test]
fn class_4_a_signal_mid_write_leaves_neither_a_temporary_nor_the_output() {
    let f = Fixture::new();
    let before = files_in(f.dir.path());
    // photon-trace streaming a billion photons into its output, interrupted.
    for (signal, number) in [("INT", 2), ("TERM", 15), ("HUP", 1)] {
        let mut child = tool("photon-trace")
            .arg(f.scene())
            .args(["--photons", "1000000000", "-o", "big.pms"])
            .current_dir(f.dir.path())
            .stderr(Stdio::null())
            .spawn()
            .unwrap();
        wait_for_temporary(f.dir.path(), &mut child);
        kill(signal, child.id());
        let status = wait_within(child, Duration::from_secs(30), "photon-trace").status;
        // It dies of the signal, as a shell expects.
        assert_eq!(status.signal(), Some(number), "SIG{signal}: {status:?}");
        assert_eq!(files_in(f.dir.path()), before, "after SIG{signal}");
    }
    // photon-balance holding its output open while it waits for its input.
    let mut child = tool("photon-balance")
        .args(["-o", "map.pm"])
        .current_dir(f.dir.path())
        .stdin(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let stdin = child.stdin.take().unwrap();
    wait_for_temporary(f.dir.path(), &mut child);
    kill("TERM", child.id());
    let status = wait_within(child, Duration::from_secs(30), "photon-balance").status;
    drop(stdin);
    assert_eq!(status.signal(), Some(15), "{status:?}");
    assert_eq!(files_in(f.dir.path()), before);
}

#[test]
fn class_5_every_output_is_0666_masked_by_the_umask() {
    let f = Fixture::new();
    for (umask, want) in [("077", 0o600), ("022", 0o644), ("002", 0o664)] {
        let sub = f.path(&format!("u{umask}"));
        fs::create_dir(&sub).unwrap();
        let script = format!(
            "umask {umask} && \"$0\" ../mirror.gltf --photons 2000 -o t.pms --stats t.json && \
             \"$1\" t.pms -o b.pm --stats b.json && \
             \"$2\" ../mirror.gltf --map ../mirror.pm --resolution 16x12 --spp 1 -o r.exr \
             --png r.png --stats r.json"
        );
        let o = run(Command::new("sh")
            .arg("-c")
            .arg(script)
            .arg(common::bin("photon-trace"))
            .arg(common::bin("photon-balance"))
            .arg(common::bin("caustic-render"))
            .current_dir(&sub));
        assert_ok(&o);
        let names = files_in(&sub);
        assert_eq!(
            names,
            [
                "b.json", "b.pm", "r.exr", "r.json", "r.png", "t.json", "t.pms"
            ]
        );
        for n in names {
            assert_eq!(mode(&sub.join(&n)), want, "umask {umask}: {n}");
        }
    }
}

#[test]
fn class_6_outputs_that_would_overwrite_each_other_are_refused_before_rendering() {
    let f = Fixture::new();
    fs::write(f.path("keep.png"), b"an old preview").unwrap();
    for (args, says) in [
        (&["-o", "out.png"][..], "must end in .exr"),
        (&["-o", "keep.png", "--no-png"], "must end in .exr"),
        (&["-o", "out.exr", "--png", "out.exr"], "must end in .png"),
        (
            &["-o", "out.exr", "--png", "x.png", "--stats", "./x.png"],
            "same file",
        ),
        (&["-o", "out.exr", "--png", "out.jpg"], "must end in .png"),
        (&["-o", "out.exr", "--stats", "out.png"], "same file"),
        (
            &["-o", "out.exr", "--no-png", "--stats", "out.exr"],
            "same file",
        ),
    ] {
        let o = run(f.render().args(args));
        let err = assert_refused(&o, &[says]);
        assert!(
            !stderr(&o).contains(" view "),
            "rendered before refusing: {err}"
        );
        assert_eq!(
            files_in(f.dir.path()),
            ["keep.png", "mirror.bin", "mirror.gltf", "mirror.pm"],
            "{args:?}"
        );
        assert_eq!(fs::read(f.path("keep.png")).unwrap(), b"an old preview");
    }
}

#[test]
fn class_7_degenerate_scenes_and_values_are_one_line_each() {
    let f = Fixture::new();
    type Edit = Box<dyn Fn(&mut Value)>;
    let volume = |distance: f64| -> Edit {
        Box::new(move |j: &mut Value| {
            j["materials"][1] = json!({"name": "Glass",
                "extensions": {"KHR_materials_transmission": {"transmissionFactor": 1},
                    "KHR_materials_volume": {"attenuationColor": [0.5, 0.5, 0.5],
                        "attenuationDistance": distance}}});
            j["extensionsUsed"] = json!([
                "KHR_lights_punctual",
                "KHR_materials_transmission",
                "KHR_materials_volume"
            ]);
        })
    };
    let spot = |inner: f64, outer: f64| -> Edit {
        Box::new(move |j: &mut Value| {
            j["extensions"]["KHR_lights_punctual"]["lights"][0] = json!({"type": "spot",
                "color": [1, 1, 1], "intensity": 683,
                "spot": {"innerConeAngle": inner, "outerConeAngle": outer}});
        })
    };
    let cases: Vec<(&str, Edit, &str)> = vec![
        (
            "zero-rotation",
            Box::new(|j| j["nodes"][2]["rotation"] = json!([0, 0, 0, 0])),
            "not a unit quaternion",
        ),
        (
            "huge-rotation",
            Box::new(|j| j["nodes"][2]["rotation"] = json!([1e20, 0, 0, 1])),
            "not a unit quaternion",
        ),
        (
            "zero-scale",
            Box::new(|j| j["nodes"][2]["scale"] = json!([0, 0, 0])),
            "degenerate",
        ),
        (
            "flat-scale",
            Box::new(|j| j["nodes"][2]["scale"] = json!([1, 0, 1])),
            "degenerate",
        ),
        (
            "parent-scaled-by-0",
            Box::new(|j| {
                let cam = j["nodes"][2].clone();
                j["nodes"][2] = json!({"scale": [0, 0, 0], "children": [4]});
                j["nodes"].as_array_mut().unwrap().push(cam);
            }),
            "degenerate",
        ),
        (
            "infinite-translation",
            Box::new(|j| j["nodes"][2]["translation"] = json!([1e39, 0, 0])),
            "not finite",
        ),
        (
            "infinite-matrix",
            Box::new(|j| {
                let n = j["nodes"][2].as_object_mut().unwrap();
                n.remove("rotation");
                n.remove("translation");
                n.insert(
                    "matrix".into(),
                    json!([1e39, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1]),
                );
            }),
            "NaN or infinite",
        ),
        (
            "zero-fov",
            Box::new(|j| j["cameras"][0]["perspective"]["yfov"] = json!(0)),
            "yfov",
        ),
        (
            "zero-attenuation-distance",
            volume(0.0),
            "attenuationDistance 0",
        ),
        (
            "negative-attenuation-distance",
            volume(-1.0),
            "attenuationDistance -1",
        ),
        ("negative-cone", spot(0.0, -0.3), "outerConeAngle -0.3"),
        ("inner-above-outer", spot(0.5, 0.2), "innerConeAngle 0.5"),
    ];
    for (name, edit, says) in cases {
        let scene = f.variant(&format!("{name}.gltf"), edit);
        let o = run(tool("photon-trace")
            .arg(&scene)
            .arg("-o")
            .arg(f.path("never.pms")));
        assert_refused(&o, &[says, &format!("{name}.gltf")]);
        let o = run(f.render_scene(&scene).args(["--force", "-o", "never.exr"]));
        assert_refused(&o, &[says, &format!("{name}.gltf")]);
    }
    let o = run(f.render().args([
        "--adaptive",
        "--adaptive-threshold",
        "NaN",
        "-o",
        "never.exr",
    ]));
    assert_refused(&o, &["--adaptive-threshold", "NaN"]);

    // A GLB whose length field is smaller than its chunks; the same file whole loads.
    let glb = f.glb();
    fs::write(f.path("whole.glb"), &glb).unwrap();
    assert_ok(&run(tool("photon-trace")
        .arg(f.path("whole.glb"))
        .args(["--photons", "1000", "-o"])
        .arg(f.path("whole.pms"))));
    fs::remove_file(f.path("whole.pms")).unwrap();
    let mut short = glb.clone();
    short[8..12].copy_from_slice(&((glb.len() - 200) as u32).to_le_bytes());
    fs::write(f.path("short.glb"), &short).unwrap();
    let o = run(tool("photon-trace")
        .arg(f.path("short.glb"))
        .arg("-o")
        .arg(f.path("never.pms")));
    assert_refused(&o, &["short.glb", "fewer than its chunks"]);
    let mut left = files_in(f.dir.path());
    left.retain(|n| n.starts_with("never") || n.starts_with('.'));
    assert!(left.is_empty(), "{left:?}");
}

#[test]
fn class_8_scene_reads_are_bounded_and_only_files_and_pipes_are_read() {
    let f = Fixture::new();
    let limit = Duration::from_secs(60);
    // Devices and directories are refused before a byte is read (/dev/zero once read 2.1 GB).
    for scene in [Path::new("/dev/zero"), f.dir.path()] {
        let o = output_within(
            tool("photon-trace")
                .arg(scene)
                .arg("-o")
                .arg(f.path("never.pms")),
            limit,
            "photon-trace",
        );
        assert_refused(&o, &["not a scene file"]);
        let o = output_within(
            tool("caustic-render")
                .arg(scene)
                .arg("--map")
                .arg(f.map())
                .current_dir(f.dir.path()),
            limit,
            "caustic-render",
        );
        assert_refused(&o, &["not a scene file"]);
    }
    // A file above the limit (sparse: no disk used) is refused by its size.
    let big = f.path("big.gltf");
    fs::File::create(&big)
        .unwrap()
        .set_len(scene::MAX_FILE_BYTES + 1)
        .unwrap();
    let o = run(tool("photon-trace")
        .arg(&big)
        .arg("-o")
        .arg(f.path("never.pms")));
    assert_refused(&o, &["more than the limit of 1024 MiB"]);
    fs::remove_file(&big).unwrap();
    // A pipe of endless zeros: refused at its first bytes.
    let fifo = f.path("zeros.gltf");
    mkfifo(&fifo);
    {
        let fifo = fifo.clone();
        // Ends when the reader goes away (the write fails with a broken pipe).
        std::thread::spawn(move || {
            if let Ok(mut w) = fs::OpenOptions::new().write(true).open(fifo) {
                let zeros = vec![0u8; 1 << 16];
                while w.write_all(&zeros).is_ok() {}
            }
        });
    }
    let o = output_within(
        tool("photon-trace")
            .arg(&fifo)
            .arg("-o")
            .arg(f.path("never.pms")),
        limit,
        "photon-trace on a pipe of zeros",
    );
    assert_refused(&o, &["not a glTF file"]);
    fs::remove_file(&fifo).unwrap();
    // External files: a device, a name that does not decode, a scheme.
    for (uri, says) in [
        ("file:///dev/zero", "a character device"),
        ("%ff.bin", "not a valid percent-encoded"),
        ("https://example.org/mirror.bin", "unsupported URI scheme"),
    ] {
        let scene = f.variant("uri.gltf", |j| j["buffers"][0]["uri"] = json!(uri));
        let o = output_within(
            tool("photon-trace")
                .arg(&scene)
                .arg("-o")
                .arg(f.path("never.pms")),
            limit,
            uri,
        );
        assert_refused(&o, &["buffer 0", says]);
    }

    // A pipe meant as input is read once: the same photons as from the file, and a map traced
    // from the file serves a render of the scene through a FIFO.
    let glb = f.glb();
    fs::write(f.path("m.glb"), &glb).unwrap();
    assert_ok(&run(tool("photon-trace")
        .arg(f.path("m.glb"))
        .args(["--photons", "3000", "-o", "file.pms"])
        .current_dir(f.dir.path())));
    let o = run(Command::new("sh")
        .arg("-c")
        .arg(r#"cat m.glb | "$0" /dev/stdin --photons 3000 -o pipe.pms"#)
        .arg(common::bin("photon-trace"))
        .current_dir(f.dir.path()));
    assert_ok(&o);
    assert!(fs::read(f.path("file.pms")).unwrap() == fs::read(f.path("pipe.pms")).unwrap());
    assert_ok(&run(tool("photon-balance")
        .args(["file.pms", "-o", "m.pm"])
        .current_dir(f.dir.path())));
    let fifo = f.path("fifo.glb");
    mkfifo(&fifo);
    let writer = {
        let fifo = fifo.clone();
        std::thread::spawn(move || fs::write(fifo, glb).unwrap())
    };
    let o = output_within(
        tool("caustic-render")
            .arg(&fifo)
            .args([
                "--map",
                "m.pm",
                "--resolution",
                "16x12",
                "--spp",
                "1",
                "-o",
                "fifo.exr",
                "--no-png",
            ])
            .current_dir(f.dir.path()),
        limit,
        "caustic-render on a FIFO",
    );
    assert_ok(&o);
    writer.join().unwrap();
    assert!(f.path("fifo.exr").exists());
    let mut left = files_in(f.dir.path());
    left.retain(|n| n.starts_with("never") || n.starts_with('.'));
    assert!(left.is_empty(), "{left:?}");
}

#[test]
fn class_9_maps_statistics_directories_and_a_million_nodes() {
    let f = Fixture::new();
    // --map on a directory or a FIFO (which once blocked, waiting for a writer) says so.
    let fifo = f.path("map.fifo");
    mkfifo(&fifo);
    for (map, says) in [
        (f.dir.path().to_path_buf(), "is a directory"),
        (fifo, "is a pipe"),
    ] {
        let o = output_within(
            tool("caustic-render")
                .arg(f.scene())
                .arg("--map")
                .arg(&map)
                .current_dir(f.dir.path()),
            Duration::from_secs(60),
            "caustic-render --map",
        );
        assert_refused(&o, &[says, "not a photon map file"]);
    }

    // Only --stats fails (its name is a directory): the message says the main output is in
    // place, and it is.
    let blocked = f.path("stats.json");
    fs::create_dir(&blocked).unwrap();
    let o = run(tool("photon-trace")
        .arg(f.scene())
        .args(["--photons", "2000", "-o", "t.pms", "--stats"])
        .arg(&blocked)
        .current_dir(f.dir.path()));
    assert_refused(&o, &["photons are written and in place", "stats.json"]);
    assert!(fs::metadata(f.path("t.pms")).unwrap().len() > 100);
    let o = run(tool("photon-balance")
        .args(["t.pms", "-o", "b.pm", "--stats"])
        .arg(&blocked)
        .current_dir(f.dir.path()));
    assert_refused(&o, &["map is written and in place", "stats.json"]);
    assert!(
        !photon_map::PhotonMap::open(&f.path("b.pm"))
            .unwrap()
            .is_empty()
    );
    let o = run(f.render().args(["-o", "r.exr", "--stats"]).arg(&blocked));
    assert_refused(&o, &["images are written and in place", "stats.json"]);
    let image = caustic_render::output::read_exr(&f.path("r.exr")).unwrap();
    assert_eq!(image.beauty.len(), 16 * 12);
    assert!(f.path("r.png").exists());

    // A missing output directory: the same refusal from all three, nothing created.
    let cases = [
        (
            "photon-trace",
            vec![
                f.scene().to_str().unwrap().to_string(),
                "-o".into(),
                "no/dir/t.pms".into(),
            ],
        ),
        (
            "photon-balance",
            vec!["t.pms".into(), "-o".into(), "no/dir/b.pm".into()],
        ),
        (
            "caustic-render",
            vec![
                f.scene().to_str().unwrap().to_string(),
                "--map".into(),
                f.map().to_str().unwrap().to_string(),
                "-o".into(),
                "no/dir/r.exr".into(),
            ],
        ),
    ];
    for (name, args) in cases {
        let o = run(tool(name).args(&args).current_dir(f.dir.path()));
        assert_refused(&o, &["no/dir", "does not exist"]);
        assert!(!f.path("no").exists(), "{name} created the directory");
    }

    // An index accessor claiming 2^26 + 1 triangles over a 216-byte buffer: refused by its
    // count, before anything is read or built.
    let claims = f.variant("claims.gltf", |j| {
        j["accessors"][5]["count"] = json!(3 * ((1u64 << 26) + 1));
    });
    let o = run(tool("photon-trace")
        .arg(&claims)
        .arg("-o")
        .arg(f.path("never.pms")));
    assert_refused(&o, &["claims.gltf", "more than the limit of 67108864"]);

    // A chain of a million nodes (22 MB of glTF) once peaked at 856 MB, most of it a second,
    // generic parse of the JSON to find the files to identify the scene by.
    let mut json: Value = serde_json::from_slice(&fs::read(f.scene()).unwrap()).unwrap();
    let mut nodes = serde_json::to_string(&json["nodes"]).unwrap();
    let first = json["nodes"].as_array().unwrap().len();
    json["scenes"][0]["nodes"]
        .as_array_mut()
        .unwrap()
        .push(json!(first));
    json["nodes"] = json!("NODES");
    nodes.pop();
    for i in 0..999_999 {
        nodes += &format!(r#",{{"children":[{}]}}"#, first + i + 1);
    }
    nodes += r#",{"mesh":1}]"#;
    let text = serde_json::to_string(&json)
        .unwrap()
        .replace(r#""NODES""#, &nodes);
    let chain = f.path("chain.gltf");
    fs::write(&chain, text).unwrap();
    let stats = f.path("chain.json");
    let o = run(tool("photon-trace")
        .arg(&chain)
        .args(["--photons", "1000", "-o"])
        .arg(f.path("chain.pms"))
        .arg("--stats")
        .arg(&stats));
    assert_ok(&o);
    let json: Value = serde_json::from_slice(&fs::read(&stats).unwrap()).unwrap();
    let peak = json["peak_rss_bytes"].as_u64().unwrap();
    assert!(peak < 450 << 20, "peak RSS {} MiB", peak >> 20);
}

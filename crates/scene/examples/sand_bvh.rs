//! The scale figures of the cognac scene's sand: time and memory to build the scene (BVH and
//! packed triangles) from the fBm heightfield of `scene-gen` at several sizes, and the closest
//! hit rate of rays cast down onto it.
//!
//! `cargo run --release -p scene --example sand_bvh -- [--rounds R] [TRIANGLES...]`
//! (default 1e5 1e6 4e6; the heightfield has the nearest 2 n^2 >= TRIANGLES). Each size runs in
//! its own process; the fastest of R rounds (default 3) is reported, one JSON line a size.
//! Memory: the heap bytes the built scene holds and the most the build held at once besides
//! its input (counted by this example's allocator, exact), and the process's peak resident
//! memory (Linux). CPU seconds beside the wall seconds, as the machine may be shared.

use std::alloc::{GlobalAlloc, Layout, System};
use std::path::Path;
use std::sync::atomic::{AtomicUsize, Ordering::Relaxed};
use std::time::Instant;

use glam::Vec3;
use rayon::prelude::*;
use scene::{Material, Ray, Scene, TriangleDesc};

/// The system allocator, counting the bytes allocated now and the most since the last reset.
struct Counting;

static NOW: AtomicUsize = AtomicUsize::new(0);
static PEAK: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        // SAFETY: forwarded unchanged to the system allocator.
        let p = unsafe { System.alloc(layout) };
        if !p.is_null() {
            let now = NOW.fetch_add(layout.size(), Relaxed) + layout.size();
            PEAK.fetch_max(now, Relaxed);
        }
        p
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        NOW.fetch_sub(layout.size(), Relaxed);
        // SAFETY: `ptr` came from `alloc` with this layout.
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static ALLOCATOR: Counting = Counting;

fn heap_now() -> usize {
    NOW.load(Relaxed)
}

/// VmRSS and VmHWM of this process, bytes.
fn memory() -> Option<(u64, u64)> {
    let s = std::fs::read_to_string("/proc/self/status").ok()?;
    let field = |name: &str| {
        s.lines()
            .find(|l| l.starts_with(name))?
            .split_whitespace()
            .nth(1)?
            .parse::<u64>()
            .ok()
            .map(|kb| kb * 1024)
    };
    Some((field("VmRSS:")?, field("VmHWM:")?))
}

/// Builds the sand of `cells` x `cells` quads and prints one JSON line.
fn measure(cells: u32) {
    let before = memory();
    let heap_before = heap_now();
    let t = Instant::now();
    let m = scene_gen::sand::mesh(cells);
    let tris: Vec<TriangleDesc> = m
        .indices
        .chunks(3)
        .map(|t| {
            let at = |v: &[Vec3]| [0, 1, 2].map(|k| v[t[k] as usize]);
            TriangleDesc {
                positions: at(&m.positions),
                normals: Some(at(&m.normals)),
                colors: Some(at(&m.colors)),
                material: 0,
                object: 0,
            }
        })
        .collect();
    drop(m);
    let seconds_generate = t.elapsed().as_secs_f64();
    let n = tris.len();
    let mats = vec![Material::Schlick {
        color: Vec3::ONE,
        sigma: 0.4,
    }];
    let heap_input = heap_now();
    PEAK.store(heap_input, Relaxed);
    let (t, cpu) = (Instant::now(), tool_support::cpu_seconds());
    let s = Scene::from_triangles(Path::new("sand"), tris, mats, vec![], vec![])
        .expect("the sand is a valid scene");
    let seconds_build = t.elapsed().as_secs_f64();
    let cpu_build = tool_support::cpu_seconds().zip(cpu).map(|(b, a)| b - a);
    let after = memory();
    let scene_bytes = heap_now() - heap_before;
    let build_extra = PEAK.load(Relaxed) - heap_input;
    // Rays from 1 m above the sand to points on it, one thread (a SplitMix sequence).
    let rays = 200_000u64;
    let mix = |k: u64| {
        let mut z = k.wrapping_mul(0x9E37_79B9_7F4A_7C15);
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 40) as f32 / (1u64 << 24) as f32
    };
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    let (t, cpu) = (Instant::now(), tool_support::cpu_seconds());
    let hits = pool.install(|| {
        (0..rays)
            .into_par_iter()
            .filter(|&k| {
                let o = Vec3::new(3.8 * mix(4 * k) - 1.9, 1.0, 3.8 * mix(4 * k + 1) - 1.9);
                let p = Vec3::new(3.8 * mix(4 * k + 2) - 1.9, 0.0, 3.8 * mix(4 * k + 3) - 1.9);
                s.intersect(&Ray::new(o, (p - o).normalize())).is_some()
            })
            .count()
    });
    let mrays = rays as f64 / t.elapsed().as_secs_f64() / 1e6;
    let cpu_rays = tool_support::cpu_seconds().zip(cpu).map(|(b, a)| b - a);
    let opt = |v: Option<f64>, digits: usize| v.map_or("null".into(), |v| format!("{v:.digits$}"));
    let mib = |b: u64| b as f64 / (1 << 20) as f64;
    let peak_rss = match (before, after) {
        (Some((r0, _)), Some((_, hwm))) => format!("{:.1}", mib(hwm.saturating_sub(r0))),
        _ => "null".into(),
    };
    println!(
        "{{\"triangles\": {n}, \"cells\": {cells}, \"seconds_generate\": {seconds_generate:.3}, \
         \"seconds_build\": {seconds_build:.3}, \"cpu_seconds_build\": {}, \"threads\": {}, \
         \"scene_mib\": {:.1}, \"bytes_per_triangle\": {:.0}, \"build_extra_mib\": {:.1}, \
         \"input_mib\": {:.1}, \"peak_rss_mib\": {peak_rss}, \"mrays_per_s_1_thread\": {mrays:.2}, \
         \"mrays_per_cpu_s\": {}, \"hits\": {hits}}}",
        opt(cpu_build, 2),
        rayon::current_num_threads(),
        mib(scene_bytes as u64),
        scene_bytes as f64 / n as f64,
        mib(build_extra as u64),
        mib((heap_input - heap_before) as u64),
        opt(cpu_rays.map(|c| rays as f64 / c / 1e6), 2),
    );
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if let [flag, cells] = &args[..]
        && flag == "--cells"
    {
        measure(cells.parse().expect("--cells N"));
        return;
    }
    let mut rounds = 3;
    let mut sizes = Vec::new();
    let mut it = args.iter();
    while let Some(a) = it.next() {
        if a == "--rounds" {
            rounds = it.next().and_then(|r| r.parse().ok()).expect("--rounds R");
        } else {
            let n: f64 = a.parse().expect("a triangle count such as 1e6");
            sizes.push(n);
        }
    }
    if sizes.is_empty() {
        sizes = vec![1e5, 1e6, 4e6];
    }
    let exe = std::env::current_exe().expect("the example's own path");
    for n in sizes {
        let cells = (n / 2.0).sqrt().ceil() as u32;
        let mut best: Option<(f64, String)> = None;
        for _ in 0..rounds {
            let out = std::process::Command::new(&exe)
                .args(["--cells", &cells.to_string()])
                .output()
                .expect("running a size");
            assert!(
                out.status.success(),
                "{}",
                String::from_utf8_lossy(&out.stderr)
            );
            let line = String::from_utf8_lossy(&out.stdout).trim().to_string();
            let v: serde_json::Value = serde_json::from_str(&line).expect("one JSON line");
            let secs = v["seconds_build"].as_f64().unwrap_or(f64::INFINITY);
            if best.as_ref().is_none_or(|(b, _)| secs < *b) {
                best = Some((secs, line));
            }
        }
        println!("{}", best.expect("at least one round").1);
    }
}

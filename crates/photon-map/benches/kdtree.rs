//! Build and query, side by side on the same points: the paper's balanced heap, the
//! arrival-order tree, and kiddo's `ImmutableKdTree`. Prints a markdown table.
//!
//! `cargo bench -p photon-map --bench kdtree` (all sizes up to 1e7; BENCH_MAX_N=1e6 for a
//! quick run, BENCH_QUERIES to change the number of queries, default 4000, each run 5 times per
//! structure in alternation, best time kept: the machine is shared).

use std::alloc::{GlobalAlloc, Layout, System};
use std::hint::black_box;
use std::num::NonZeroUsize;
use std::sync::atomic::{AtomicIsize, Ordering};
use std::time::Instant;

use glam::Vec3;
use kiddo::{ImmutableKdTree, SquaredEuclidean};
use photon_map::{NearestPhotons, Photon, PhotonMap, RangeSearch};
use rayon::prelude::*;

/// Counts live heap bytes, so each structure's memory is measured, not guessed.
struct Counting;
static LIVE: AtomicIsize = AtomicIsize::new(0);
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        LIVE.fetch_add(l.size() as isize, Ordering::Relaxed);
        unsafe { System.alloc(l) }
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        LIVE.fetch_sub(l.size() as isize, Ordering::Relaxed);
        unsafe { System.dealloc(p, l) }
    }
    unsafe fn realloc(&self, p: *mut u8, l: Layout, new: usize) -> *mut u8 {
        LIVE.fetch_add(new as isize - l.size() as isize, Ordering::Relaxed);
        unsafe { System.realloc(p, l, new) }
    }
}
#[global_allocator]
static GLOBAL: Counting = Counting;

fn live() -> isize {
    LIVE.load(Ordering::Relaxed)
}

/// SplitMix64: reproducible points without another dependency.
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f32 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        ((z ^ (z >> 31)) >> 40) as f32 / (1u64 << 24) as f32
    }
    fn gauss(&mut self) -> f32 {
        let (u, v) = (self.next().max(1e-7), self.next());
        (-2.0 * u.ln()).sqrt() * (std::f32::consts::TAU * v).cos()
    }
}

#[derive(Clone, Copy)]
enum Dist {
    Uniform,
    Caustic,
}

impl Dist {
    fn name(self) -> &'static str {
        match self {
            Dist::Uniform => "uniform floor",
            Dist::Caustic => "caustic-like",
        }
    }
    /// A point on the 4 x 4 m floor (y = 0): uniform, or 80 % along a cardioid (the ring
    /// caustic) with a 5 mm spread and 20 % uniform.
    fn sample(self, r: &mut Rng) -> Vec3 {
        let uniform = |r: &mut Rng| Vec3::new(r.next() * 4.0 - 2.0, 0.0, r.next() * 4.0 - 2.0);
        match self {
            Dist::Uniform => uniform(r),
            Dist::Caustic => {
                if r.next() < 0.2 {
                    uniform(r)
                } else {
                    let t = r.next() * std::f32::consts::TAU;
                    let rad = 0.5 * (1.0 - t.cos());
                    let (x, z) = (rad * t.cos() + 0.5, rad * t.sin());
                    Vec3::new(x + 0.005 * r.gauss(), 0.0, z + 0.005 * r.gauss())
                }
            }
        }
    }
}

fn env_f64(name: &str, default: f64) -> f64 {
    std::env::var(name)
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

const R2: f32 = 0.25; // maximum search radius 0.5 m

fn time<T>(f: impl FnOnce() -> T) -> (T, f64) {
    let t = Instant::now();
    let v = f();
    (v, t.elapsed().as_secs_f64())
}

/// One structure's query: finds the nearest photons to a point, returns how many.
type Query<'a> = dyn Fn(Vec3, &mut NearestPhotons) -> usize + Sync + 'a;

/// Runs the queries on `threads` threads; returns (seconds, total photons found).
fn run(pool: &rayon::ThreadPool, queries: &[Vec3], query: &Query<'_>, n: usize) -> (f64, usize) {
    time(|| {
        pool.install(|| {
            queries
                .par_chunks(256)
                .map_init(
                    || NearestPhotons::new(n),
                    |np, qs| qs.iter().map(|&q| query(q, np)).sum::<usize>(),
                )
                .sum::<usize>()
        })
    })
    .swap()
}

trait Swap<A, B> {
    fn swap(self) -> (B, A);
}
impl<A, B> Swap<A, B> for (A, B) {
    fn swap(self) -> (B, A) {
        (self.1, self.0)
    }
}

/// The machine is shared: run the structures in alternation, ROUNDS times over the same
/// queries, and keep each one's best time. Returns queries/s per structure.
const ROUNDS: usize = 5;
fn measure(threads: usize, queries: &[Vec3], n: usize, structures: &[&Query<'_>]) -> Vec<f64> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    let mut best = vec![f64::INFINITY; structures.len()];
    let mut found = vec![0usize; structures.len()];
    for _ in 0..ROUNDS {
        for (k, s) in structures.iter().enumerate() {
            let (t, f) = run(&pool, queries, *s, n);
            best[k] = best[k].min(t);
            found[k] = f;
        }
    }
    assert!(
        found.iter().all(|&f| f == found[0]),
        "the structures found different numbers of photons: {found:?}"
    );
    best.iter().map(|t| queries.len() as f64 / t).collect()
}

/// Range searches (every photon within r, the footprint estimate's query): bucketed and heap
/// layouts against kiddo's unsorted `within`, on the same points.
fn range_table(max_n: usize, n_queries: usize) {
    println!();
    println!(
        "| photons | points | radius | mean found | kq/s bucketed | kq/s heap | kq/s kiddo | bucketed / kiddo | heap / kiddo |"
    );
    println!("|---|---|---|---|---|---|---|---|---|");
    for n in [1_000_000usize, 10_000_000] {
        if n > max_n {
            continue;
        }
        for dist in [Dist::Uniform, Dist::Caustic] {
            let mut rng = Rng(n as u64 ^ dist as u64 ^ 0x55);
            let photons: Vec<Photon> = (0..n)
                .map(|_| Photon::new(dist.sample(&mut rng), Vec3::ONE, Vec3::Y))
                .collect();
            let queries: Vec<Vec3> = (0..n_queries).map(|_| dist.sample(&mut rng)).collect();
            let points: Vec<[f32; 3]> = photons.iter().map(|p| p.position).collect();
            let bucketed = PhotonMap::bucketed_in_memory(photons.clone(), n as u64);
            let heap = PhotonMap::balanced_in_memory(photons, n as u64);
            let kiddo = ImmutableKdTree::<f32, 3>::new_from_slice(&points).unwrap();
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(1)
                .build()
                .unwrap();
            for radius in [0.003f32, 0.01, 0.03] {
                let r2 = radius * radius;
                let ours = |map: &PhotonMap| {
                    let mut s = RangeSearch::new();
                    let mut found = 0usize;
                    for &q in &queries {
                        map.for_each_within(q, r2, &mut s, |_, _| found += 1);
                    }
                    black_box(found)
                };
                let theirs = || {
                    let mut found = 0usize;
                    for q in &queries {
                        found += kiddo
                            .query(&q.to_array())
                            .within::<SquaredEuclidean<f32>>(r2)
                            .unsorted()
                            .exclusive_boundaries()
                            .execute()
                            .len();
                    }
                    black_box(found)
                };
                let (mut tb, mut th, mut tk) = (f64::INFINITY, f64::INFINITY, f64::INFINITY);
                let mut counts = [0usize; 3];
                for _ in 0..ROUNDS {
                    let (c, t) = time(|| pool.install(|| ours(&bucketed)));
                    (tb, counts[0]) = (tb.min(t), c);
                    let (c, t) = time(|| pool.install(|| ours(&heap)));
                    (th, counts[1]) = (th.min(t), c);
                    let (c, t) = time(|| pool.install(theirs));
                    (tk, counts[2]) = (tk.min(t), c);
                }
                assert!(counts.iter().all(|&c| c == counts[0]), "{counts:?}");
                let q = queries.len() as f64;
                println!(
                    "| {n:.0e} | {} | {radius} | {:.1} | {:.1} | {:.1} | {:.1} | {:.2} | {:.2} |",
                    dist.name(),
                    counts[0] as f64 / q,
                    q / tb / 1e3,
                    q / th / 1e3,
                    q / tk / 1e3,
                    tk / tb,
                    tk / th,
                );
            }
        }
    }
}

fn main() {
    let max_n = env_f64("BENCH_MAX_N", 1e7) as usize;
    if std::env::var_os("BENCH_RANGE_ONLY").is_some() {
        range_table(max_n, env_f64("BENCH_QUERIES", 4_000.0) as usize);
        return;
    }
    let n_queries = env_f64("BENCH_QUERIES", 4_000.0) as usize;
    println!(
        "| photons | points | N | threads | build s: bucketed / heap / unbalanced / kiddo | bytes/photon: bucketed / heap / unbalanced / kiddo | kq/s bucketed | kq/s heap | kq/s unbalanced | kq/s kiddo | bucketed / kiddo | heap / kiddo | unbalanced / heap |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|---|---|---|");
    for n in [100_000usize, 1_000_000, 10_000_000] {
        if n > max_n {
            continue;
        }
        for dist in [Dist::Uniform, Dist::Caustic] {
            let mut rng = Rng(n as u64 ^ dist as u64);
            let photons: Vec<Photon> = (0..n)
                .map(|_| Photon::new(dist.sample(&mut rng), Vec3::ONE, Vec3::Y))
                .collect();
            let queries: Vec<Vec3> = (0..n_queries).map(|_| dist.sample(&mut rng)).collect();

            // Bytes per photon: the structure's own live heap bytes (for our maps the moved
            // photon array counts too), measured by the counting allocator.
            let base = 20.0 * n as f64;
            let copy = photons.clone();
            let l0 = live();
            let bucket = env_f64("BENCH_BUCKET", photon_map::DEFAULT_BUCKET as f64) as u32;
            let (bucketed, t_bkt) =
                time(|| PhotonMap::bucketed_in_memory_with(copy, n as u64, bucket));
            let b_bkt = ((live() - l0) as f64 + base) / n as f64;
            let copy = photons.clone();
            let l0 = live();
            let (balanced, t_bal) = time(|| PhotonMap::balanced_in_memory(copy, n as u64));
            let b_bal = ((live() - l0) as f64 + base) / n as f64;
            let copy = photons.clone();
            let l0 = live();
            let (unbalanced, t_unb) = time(|| PhotonMap::unbalanced_in_memory(copy, n as u64));
            let b_unb = ((live() - l0) as f64 + base) / n as f64;
            let points: Vec<[f32; 3]> = photons.iter().map(|p| p.position).collect();
            drop(photons);
            let l0 = live();
            let (kiddo, t_kid) =
                time(|| ImmutableKdTree::<f32, 3>::new_from_slice(&points).unwrap());
            let b_kid = (live() - l0) as f64 / n as f64;

            for k in [50usize, 100, 500] {
                let kq = NonZeroUsize::new(k).unwrap();
                for threads in [1usize, 2] {
                    let q_bkt = |q: Vec3, np: &mut NearestPhotons| {
                        bucketed.locate(q, R2, np);
                        black_box(np.len())
                    };
                    let q_bal = |q: Vec3, np: &mut NearestPhotons| {
                        balanced.locate(q, R2, np);
                        black_box(np.len())
                    };
                    let q_unb = |q: Vec3, np: &mut NearestPhotons| {
                        unbalanced.locate(q, R2, np);
                        black_box(np.len())
                    };
                    let q_kid = |q: Vec3, _: &mut NearestPhotons| {
                        let r = kiddo
                            .query(&q.to_array())
                            .nearest_n::<SquaredEuclidean<f32>>(kq)
                            .within(R2)
                            .unsorted()
                            .exclusive_boundaries()
                            .execute();
                        black_box(r.len())
                    };
                    let rates = measure(threads, &queries, k, &[&q_bkt, &q_bal, &q_unb, &q_kid]);
                    let (qt, qb, qu, qk) = (rates[0], rates[1], rates[2], rates[3]);
                    println!(
                        "| {n:.0e} | {} | {k} | {threads} | {t_bkt:.2} / {t_bal:.2} / {t_unb:.2} / {t_kid:.2} | {b_bkt:.1} / {b_bal:.1} / {b_unb:.1} / {b_kid:.1} | {:.1} | {:.1} | {:.1} | {:.1} | {:.2} | {:.2} | {:.2} |",
                        dist.name(),
                        qt / 1e3,
                        qb / 1e3,
                        qu / 1e3,
                        qk / 1e3,
                        qt / qk,
                        qb / qk,
                        qu / qb,
                    );
                }
            }
        }
    }
    range_table(max_n, n_queries);
}

//! A run: trace a shard's photons in batches in parallel and stream them out in order, in memory
//! bounded by three batches (one traced while the one before is written and the one after
//! emitted and sorted) whatever the photon count.

use std::io::Write;
use std::ops::Range;
use std::sync::atomic::{AtomicU32, Ordering};
use std::time::Instant;

use photon_map::{MapError, Photon, StreamInfo, StreamWriter};
use rayon::prelude::*;
use scene::Scene;

use crate::coherent;
use crate::emitter::{Aiming, Emission, EmittedPhoton, Emitter};
use crate::rng::PhotonRng;
use crate::sequence::Sequence;
use crate::shard::Shard;
use crate::stats::{Counts, LightStats, TraceStats};
use crate::trace::{Caustic, Fate, trace_photon, trace_photon_among_mirrors, trace_photon_from};

/// Photons per batch: traced in parallel, then written before the next batch starts.
pub const BATCH: u64 = 1 << 16;
// The coherent order's keys hold a photon's place in its block in 16 bits.
const _: () = assert!(BATCH <= 1 << 16);
/// Photons per parallel task within a batch: the loops are cut into tasks of exactly this
/// many (`with_max_len` too). Cut adaptively, rayon left a quarter of a block as one piece
/// that one thread ran to its end while the other, with nothing it could steal, slept: on
/// `ring` (1e6 photons, two threads) one core idled 1.5 to 4 ms of every block of about 20, and
/// the run kept 1.907 cores busy (median of 10 runs, `perf stat`), now 1.975, for the same CPU
/// time; wall time 0.967x (`sphere` 0.935x, 8 runs).
const TASK: u64 = 1 << 10;

/// What to trace.
#[derive(Clone, Debug)]
pub struct Options {
    /// Photons of the whole run (all shards).
    pub photons: u64,
    pub seed: u64,
    pub shard: Shard,
    /// Where photons are emitted (the default aims through a projection map; uniform is the
    /// unbiasedness reference, much slower to converge).
    pub aiming: Aiming,
    /// Where the emission's numbers come from (low-discrepancy by default).
    pub sequence: Sequence,
}

/// Traces the shard's photons `local` (its j-th photon is the run's `shard.global(j)`) and
/// appends the caustic photons in order, one photon after another (the order
/// [`trace_batch`] is tested against).
pub fn trace_range(
    scene: &Scene,
    emitter: &Emitter,
    seed: u64,
    shard: Shard,
    local: Range<u64>,
    out: &mut Vec<Caustic>,
) -> Counts {
    trace_range_keeping(scene, emitter, seed, shard, local, &|c| *c, out)
}

/// [`trace_range`], keeping `keep(c)` of each caustic photon `c`.
fn trace_range_keeping<T>(
    scene: &Scene,
    emitter: &Emitter,
    seed: u64,
    shard: Shard,
    local: Range<u64>,
    keep: &impl Fn(&Caustic) -> T,
    out: &mut Vec<T>,
) -> Counts {
    let mut counts = Counts::default();
    let emission = emitter.seeded(seed);
    let mirrors = scene.mirrors_only();
    for j in local {
        let k = shard.global(j);
        // Photons are traced one after another here: a photon's time is enough for either
        // step of the next ones' prefetch.
        emission.prefetch(shard.global(j + 2), shard.global(j + 1));
        counts.emitted += 1;
        let fate = emit_and_trace(scene, emitter, &emission, seed, k, mirrors);
        tally(&mut counts, fate, keep, out);
    }
    counts
}

/// Emits photon `k` of the run of `seed` and traces it; absorbed when its light has nothing
/// to aim at. `mirrors`: [`Scene::mirrors_only`].
#[inline]
fn emit_and_trace(
    scene: &Scene,
    emitter: &Emitter,
    emission: &Emission<'_>,
    seed: u64,
    k: u64,
    mirrors: bool,
) -> Fate {
    let mut rng = PhotonRng::new(seed, k);
    match emission.emit(scene, k, &mut rng) {
        Some(e) => trace_emitted(scene, emitter, &e, &mut rng, mirrors),
        None => Fate::Absorbed,
    }
}

/// Traces an emitted photon, its first hit through its light's buffer where it has one;
/// `mirrors`: [`Scene::mirrors_only`].
#[inline]
fn trace_emitted(
    scene: &Scene,
    emitter: &Emitter,
    e: &EmittedPhoton,
    rng: &mut PhotonRng,
    mirrors: bool,
) -> Fate {
    let (o, d, p) = (e.origin, e.direction, e.power);
    let buffer = emitter.light_buffer(e.light);
    if mirrors {
        return trace_photon_among_mirrors(scene, buffer, o, d, p, rng);
    }
    // Two copies of the general tracer: without a buffer, its first-hit branch folds away.
    match buffer {
        Some(b) => trace_photon_from(scene, Some(b), o, d, p, rng),
        None => trace_photon(scene, o, d, p, rng),
    }
}

/// Triangles from which a scene's photons are traced in [`coherent`] order: 64 KiB of
/// triangle records (64 bytes each), twice the core's L1 data cache. Below it the scene stays
/// in L1 whatever the order, and the blocks' buffers only cost: `mirror` in coherent order ran
/// 1720 instructions a photon against 1581, 11 more L1 misses, and took 1.02x the time.
pub const COHERENT_TRIANGLES: usize = 1 << 10;

/// [`trace_range_keeping`] in parallel tasks, concatenated in photon order.
fn in_photon_order<T: Send>(
    scene: &Scene,
    emitter: &Emitter,
    seed: u64,
    shard: Shard,
    range: Range<u64>,
    keep: &(impl Fn(&Caustic) -> T + Sync),
    out: &mut Vec<T>,
) -> Counts {
    let tasks = (range.end - range.start).div_ceil(TASK);
    let parts: Vec<(Vec<T>, Counts)> = (0..tasks)
        .into_par_iter()
        .map(|t| {
            let start = range.start + t * TASK;
            let end = (start + TASK).min(range.end);
            let mut part = Vec::with_capacity((end - start) as usize);
            let local = start..end;
            let counts = trace_range_keeping(scene, emitter, seed, shard, local, keep, &mut part);
            (part, counts)
        })
        .collect();
    let mut counts = Counts::default();
    for (part, c) in parts {
        out.extend(part);
        counts += c;
    }
    counts
}

/// Counts a photon's fate, keeping `keep` of it if it was stored.
#[inline(always)]
fn tally<T>(counts: &mut Counts, fate: Fate, keep: &impl Fn(&Caustic) -> T, out: &mut Vec<T>) {
    match fate {
        Fate::Stored(c) => {
            counts.stored += 1;
            out.push(keep(&c));
        }
        Fate::Absorbed => counts.absorbed += 1,
        Fate::Escaped => counts.escaped += 1,
        Fate::Direct => counts.direct += 1,
        Fate::Capped => counts.capped += 1,
    }
}

/// Traces the shard's photons `range` (as in [`trace_range`]) in parallel tasks, results in
/// photon order (independent of the thread count and of the order they are traced in).
pub fn trace_batch(
    scene: &Scene,
    emitter: &Emitter,
    seed: u64,
    shard: Shard,
    range: Range<u64>,
) -> (Vec<Caustic>, Counts) {
    let mut all = Vec::new();
    let mut counts = Counts::default();
    let mut blocks = Blocks::default();
    let mut at = range.start;
    while at < range.end {
        let end = (at + BATCH).min(range.end);
        let next = end..(end + BATCH).min(range.end);
        counts += blocks.trace(
            scene,
            emitter,
            seed,
            shard,
            at..end,
            next,
            &|c| *c,
            &mut all,
        );
        at = end;
    }
    (all, counts)
}

/// A photon as its light emits it, with its random stream after emission (None when its
/// light has nothing to aim at).
type Emitted = Option<(EmittedPhoton, PhotonRng)>;

/// Blocks of at most [`BATCH`] photons traced in [`coherent`] order (by light and point of
/// the square or direction, which keeps consecutive rays in the same part of the BVH), the
/// fates put back in photon order: keyed by their numbers and emitted as they are traced
/// ([`keyed_by_point`]), or emitted in photon order first and keyed by direction. The buffers
/// are kept from one block to the next.
///
/// Coherence pays where the triangles do not fit the core's L1 cache: 2 threads, 1e6 photons,
/// against photon order (`scripts/bench-baseline`, with the first coherent order, by a
/// 256 x 256 grid of directions): `sphere` (65026 triangles) 1.32x, `cognac` (131k) 1.33x,
/// but `ring` (3074) 0.93x. Ordered by the whole direction key, ring takes 0.964x the time of
/// photon order (interleaved pairs, one thread), for 3664 instructions a photon against 3366
/// (the blocks' buffers) and 14.9 mispredicted branches against 19.3; and its first hits can
/// then go through a light buffer, whose cells it reads in order (0.90x). Scenes of fewer than
/// [`COHERENT_TRIANGLES`] triangles are traced in photon order.
///
/// A block's sort and its fates' return to photon order are serial (0.18 s of 1.39 s on
/// `ring`, 4e6 photons, two threads), so the blocks are pipelined: the next block is keyed
/// (or emitted) and sorted while this one is traced, and a thread that finishes one stage's
/// tasks takes the other's. Wall time on two threads, alternating runs: `ring` 0.92x to
/// 0.98x (medians of 6 to 10 rounds), `sphere` 0.99x, for one more block's buffers (peak RSS
/// +5.5 MiB on `ring`). The main thread's writing had already filled part of the idle time.
/// The fates' return to photon order runs in parallel parts (see [`in_photon_order_of`]). A
/// `Blocks` serves one run (one scene, emitter, seed and shard): a prepared block is known by
/// its range alone.
pub(crate) struct Blocks<T> {
    /// The block to trace next, emitted and sorted.
    ready: Prepared,
    /// The one after it, being prepared.
    next: Prepared,
    /// The fates, in coherent order.
    traced: Vec<Fate>,
    /// Each photon's place in `traced` ([`NOT_TRACED`] for none), written as it is traced.
    slots: Vec<AtomicU32>,
    /// What is kept of the caustic photons of each [`TALLY`] photons, in photon order.
    parts: Vec<(Vec<T>, Counts)>,
}

impl<T> Default for Blocks<T> {
    fn default() -> Self {
        Blocks {
            ready: Prepared::default(),
            next: Prepared::default(),
            traced: Vec::new(),
            slots: Vec::new(),
            parts: Vec::new(),
        }
    }
}

/// The slot of a photon its light does not emit.
const NOT_TRACED: u32 = u32::MAX;

/// Photons a task puts back in photon order.
const TALLY: usize = 1 << 13;
/// How many photons ahead [`in_photon_order_of`] asks for a fate.
const FATES_AHEAD: usize = 16;

/// An empty vector for `n` items whose whole 2 MiB pages are backed by huge pages where the
/// kernel grants them (a hint): the blocks' buffers are megabytes each, touched first by the
/// first block, and with 4 KiB pages their page faults were 9% of a run of 3e5 photons on
/// `ring`; and the block's records are read at random.
fn on_huge_pages<T>(n: usize) -> Vec<T> {
    let mut v = Vec::with_capacity(n);
    photon_map::advise_huge_pages(&mut v);
    v
}

/// Triangles below which a scene whose lights aim through projection maps is traced in the
/// order of its photons' points of the square ([`coherent::point_key`]): 512 KiB of triangle
/// records, the core's L2 cache.
pub const POINT_ORDER_TRIANGLES: usize = 1 << 13;

/// Whether a block's photons are keyed by their points of the square and emitted when traced
/// (the R2 sequence), rather than emitted first and keyed by direction. A light that mixes a
/// projection map with its cones draws the same direction from two parts of the square, so
/// the point order parts photons that the direction order keeps together; that costs little
/// while the triangles stay in the L2 cache, and the emitted records cost more: against the
/// direction order, `ring` (3074 triangles, a map) 0.958x the CPU time (12 paired rounds),
/// `sphere` (65k, no map) 0.955x, but `cognac` (131k, a map) 1.067x.
pub fn keyed_by_point(scene: &Scene, emitter: &Emitter) -> bool {
    emitter.sequence == Sequence::R2
        && (scene.triangle_count() < POINT_ORDER_TRIANGLES
            || emitter.lights.iter().all(|l| l.aim.map().is_none()))
}

/// A block in coherent order.
#[derive(Default)]
struct Prepared {
    /// Its photons (None before the first block).
    range: Option<Range<u64>>,
    /// Keyed by point ([`keyed_by_point`]): emitted when traced.
    by_point: bool,
    /// What each photon's light emits, and its random stream after emission (empty when
    /// keyed by point).
    emitted: Vec<Emitted>,
    /// The photons' [`coherent::point_key`]s (or the emitted photons' [`coherent::key`]s),
    /// sorted, and the sort's scratch.
    order: Vec<u64>,
    spare: Vec<u64>,
}

impl Prepared {
    fn with_capacity(photons: usize) -> Prepared {
        Prepared {
            range: None,
            by_point: false,
            emitted: on_huge_pages(photons),
            order: Vec::with_capacity(photons),
            spare: Vec::with_capacity(photons),
        }
    }

    /// Keys (or emits) the shard's photons `range` and sorts them into coherent order.
    fn prepare(
        &mut self,
        scene: &Scene,
        emitter: &Emitter,
        seed: u64,
        shard: Shard,
        range: Range<u64>,
    ) {
        let photons = (range.end - range.start) as usize;
        let emission = emitter.seeded(seed);
        if keyed_by_point(scene, emitter) {
            // Keyed by their points of the square alone, and emitted when traced.
            self.by_point = true;
            self.emitted.clear();
            self.order.clear();
            let keys = (0..photons)
                .into_par_iter()
                .with_min_len(TASK as usize)
                .with_max_len(TASK as usize)
                .map(|i| {
                    let k = shard.global(range.start + i as u64);
                    // Every photon of the run has a light: the fallback is never taken.
                    let (light, point) = emission.point(k).unwrap_or((usize::MAX, [0; 2]));
                    coherent::point_key(light, point, i)
                });
            self.order.par_extend(keys);
            coherent::sort(&mut self.order, &mut self.spare);
            self.range = Some(range);
            return;
        }
        self.by_point = false;
        // Each photon's key is made as it is emitted, in parallel: made afterwards, in one
        // pass over the block's records, it was a serial millisecond a block on `ring`.
        (0..photons)
            .into_par_iter()
            .with_min_len(TASK as usize)
            .with_max_len(TASK as usize)
            .map(|i| {
                let k = shard.global(range.start + i as u64);
                // Emission alone is about as quick as a cache miss: ask further ahead.
                let ahead = |n| shard.global(range.start + i as u64 + n);
                emission.prefetch(ahead(8), ahead(4));
                let mut rng = PhotonRng::new(seed, k);
                match emission.emit(scene, k, &mut rng) {
                    Some(e) => (Some((e, rng)), coherent::key(e.light, e.direction, i)),
                    None => (None, coherent::NO_KEY),
                }
            })
            .unzip_into_vecs(&mut self.emitted, &mut self.order);
        self.order.retain(|&key| key != coherent::NO_KEY);
        coherent::sort(&mut self.order, &mut self.spare);
        self.range = Some(range);
    }
}

impl<T: Copy + Send> Blocks<T> {
    /// Buffers for blocks of up to `photons` photons.
    pub(crate) fn with_capacity(photons: usize) -> Blocks<T> {
        Blocks {
            ready: Prepared::with_capacity(photons),
            next: Prepared::with_capacity(photons),
            traced: on_huge_pages(photons),
            slots: Vec::with_capacity(photons),
            parts: Vec::new(),
        }
    }

    /// Traces the shard's photons `range` (at most [`BATCH`]) and appends `keep` of each
    /// caustic photon in photon order; meanwhile emits and sorts `next` (empty: none), the
    /// block the next call will trace.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn trace(
        &mut self,
        scene: &Scene,
        emitter: &Emitter,
        seed: u64,
        shard: Shard,
        range: Range<u64>,
        next: Range<u64>,
        keep: &(impl Fn(&Caustic) -> T + Sync),
        out: &mut Vec<T>,
    ) -> Counts {
        let photons = (range.end - range.start) as usize;
        assert!(photons <= BATCH as usize, "a block of {photons} photons");
        assert!(next.end - next.start <= BATCH, "a next block of {:?}", next);
        if scene.triangle_count() < COHERENT_TRIANGLES {
            return in_photon_order(scene, emitter, seed, shard, range, keep, out);
        }
        if self.ready.range.as_ref() != Some(&range) {
            self.ready
                .prepare(scene, emitter, seed, shard, range.clone());
        }
        let (ready, upcoming) = (&self.ready, &mut self.next);
        let (traced, slots, parts) = (&mut self.traced, &mut self.slots, &mut self.parts);
        let (counts, ()) = rayon::join(
            || {
                trace_prepared(
                    scene, emitter, seed, shard, ready, photons, traced, slots, keep, parts, out,
                )
            },
            || {
                upcoming.range = None;
                if next.start < next.end {
                    upcoming.prepare(scene, emitter, seed, shard, next);
                }
            },
        );
        std::mem::swap(&mut self.ready, &mut self.next);
        counts
    }
}

/// Traces a prepared block of `photons` photons in its coherent order and appends `keep` of
/// each caustic photon in photon order.
#[allow(clippy::too_many_arguments)]
fn trace_prepared<T: Copy + Send>(
    scene: &Scene,
    emitter: &Emitter,
    seed: u64,
    shard: Shard,
    block: &Prepared,
    photons: usize,
    traced: &mut Vec<Fate>,
    slots: &mut Vec<AtomicU32>,
    keep: &(impl Fn(&Caustic) -> T + Sync),
    parts: &mut Vec<(Vec<T>, Counts)>,
    out: &mut Vec<T>,
) -> Counts {
    let (emitted, order) = (&block.emitted, &block.order);
    let mirrors = scene.mirrors_only();
    slots.clear();
    slots.resize_with(photons, || AtomicU32::new(NOT_TRACED));
    let places: &[AtomicU32] = slots;
    if block.by_point {
        // Keyed by point: each photon emitted here, in the order it is traced, in which the
        // emission's tables are read in order too (no prefetch needed).
        let emission = emitter.seeded(seed);
        let start = block.range.as_ref().map_or(0, |r| r.start);
        order
            .par_iter()
            .enumerate()
            .with_min_len(TASK as usize)
            .with_max_len(TASK as usize)
            .map(|(j, &key)| {
                let i = coherent::place(key);
                places[i].store(j as u32, Ordering::Relaxed);
                let k = shard.global(start + i as u64);
                emit_and_trace(scene, emitter, &emission, seed, k, mirrors)
            })
            .collect_into_vec(traced);
        return in_photon_order_of(traced, places, keep, parts, out);
    }
    order
        .par_iter()
        .enumerate()
        .with_min_len(TASK as usize)
        .with_max_len(TASK as usize)
        .map(|(j, &key)| {
            // The block's photons (4.7 MB) outgrow the core's cache and are read here in
            // sorted order, i.e. at random: ask for the next one's record in advance (an
            // L3 miss per photon was 4% of the time on `sphere`).
            if let Some(&next) = order.get(j + 1) {
                let p = (&emitted[coherent::place(next)] as *const Emitted).cast::<u8>();
                photon_map::prefetch(p);
                photon_map::prefetch(p.wrapping_add(std::mem::size_of::<Emitted>() - 1));
            }
            let i = coherent::place(key);
            let Some((e, rng)) = &emitted[i] else {
                unreachable!("only emitted photons are ordered")
            };
            let mut rng = rng.clone();
            // Each photon has its own slot (keys are distinct): the inverse of the order,
            // made here rather than in a serial pass afterwards (a third of a millisecond a
            // block on `ring`).
            places[i].store(j as u32, Ordering::Relaxed);
            trace_emitted(scene, emitter, e, &mut rng, mirrors)
        })
        .collect_into_vec(traced);
    in_photon_order_of(traced, places, keep, parts, out)
}

/// Appends `keep` of the caustic photons of `traced` (the fates of a block in coherent order;
/// `slots`: each photon's place in it, in photon order) in photon order, and counts the fates.
/// Quantised here (`keep`, in [`run`]), the photons are copied once, as records of 20 bytes
/// rather than of 40, and need no pass of their own.
///
/// In parallel parts, each reading its photons' fates through their slots: done in one
/// pass on one thread, this came last in the block, with the other thread idle (on `ring`,
/// 0.1 s of a 1.45 s run of 4e6 photons on two threads).
fn in_photon_order_of<T: Copy + Send>(
    traced: &[Fate],
    slots: &[AtomicU32],
    keep: &(impl Fn(&Caustic) -> T + Sync),
    parts: &mut Vec<(Vec<T>, Counts)>,
    out: &mut Vec<T>,
) -> Counts {
    let photons = slots.len();
    parts.resize_with(photons.div_ceil(TALLY), Default::default);
    slots
        .par_chunks(TALLY)
        .zip(parts.par_iter_mut())
        .with_max_len(1)
        .for_each(|(slots, (part, counts))| {
            part.clear();
            *counts = Counts::default();
            for (n, j) in slots.iter().enumerate() {
                // The fates (2.9 MB a block) are read here at random: ask ahead for them
                // (the missed loads were half of this loop's samples on `ring`).
                if let Some(ahead) = slots.get(n + FATES_AHEAD) {
                    let p = traced
                        .as_ptr()
                        .wrapping_add(ahead.load(Ordering::Relaxed) as usize);
                    photon_map::prefetch(p.cast::<u8>());
                    photon_map::prefetch(p.cast::<u8>().wrapping_add(size_of::<Fate>() - 1));
                }
                match traced.get(j.load(Ordering::Relaxed) as usize) {
                    Some(&fate) => tally(counts, fate, keep, part),
                    // Photons their light does not emit (no aimed region) count as absorbed.
                    None => counts.absorbed += 1,
                }
            }
        });
    let mut counts = Counts {
        emitted: photons as u64,
        ..Counts::default()
    };
    for (part, c) in parts.iter().take(photons.div_ceil(TALLY)) {
        out.extend_from_slice(part);
        counts += *c;
    }
    counts
}

/// A caustic photon's record (RGBE power, direction angles) as it is written.
fn record(c: &Caustic) -> Photon {
    Photon::new_dithered(c.position, c.power, c.incoming, c.dither)
}

/// Traces the shard and writes its photon stream to `w`; `progress` is told the number of
/// photons done after each batch. Returns the statistics (and the writer).
pub fn run<W: Write>(
    scene: &Scene,
    scene_name: &str,
    scene_hash: u64,
    opts: &Options,
    w: W,
    progress: &mut dyn FnMut(u64),
) -> Result<(W, TraceStats), MapError> {
    let start = Instant::now();
    let emitter = Emitter::new(scene, opts.photons, opts.aiming, opts.sequence);
    let range = 0..opts.shard.len(opts.photons);
    let info = StreamInfo {
        scene_hash,
        seed: opts.seed,
        shard: (opts.shard.index, opts.shard.count),
        tool: format!("photon-trace {}", env!("CARGO_PKG_VERSION")),
    };
    let mut writer = StreamWriter::new(w, info)?;
    let mut counts = Counts::default();
    // No specular object (or no light): no caustic is possible; the shard's photons are
    // accounted for as emitted so that merged maps still normalise by the whole run.
    let possible = scene.has_specular() && emitter.lights.iter().any(|l| !l.aim.is_empty());
    if possible {
        // Batch i + 1 is traced (by the pool) while this thread writes batch i's records, so
        // that the pool is not idle while a batch is written. The buffers are allocated here
        // at full size: grown on a pool thread, they came from that thread's malloc arena, and
        // the peak RSS grew by 14 MiB on `sphere`.
        let batch = BATCH as usize;
        let mut blocks = Blocks::with_capacity(batch);
        let (mut tracing, mut writing) = (on_huge_pages(batch), on_huge_pages(batch));
        // The end of the batch in `writing`, when there is one.
        let mut pending: Option<u64> = None;
        let mut at = range.start;
        while at < range.end || pending.is_some() {
            let end = (at + BATCH).min(range.end);
            tracing.clear();
            let mut traced = None;
            let wrote = rayon::in_place_scope(|s| {
                if at < end {
                    s.spawn(|_| {
                        let next = end..(end + BATCH).min(range.end);
                        let c = blocks.trace(
                            scene,
                            &emitter,
                            opts.seed,
                            opts.shard,
                            at..end,
                            next,
                            &record,
                            &mut tracing,
                        );
                        traced = Some(c);
                    });
                }
                writer.push_all(&writing)
            });
            wrote?;
            if let Some(done) = pending.take() {
                progress(done - range.start);
            }
            if let Some(c) = traced {
                counts += c;
                std::mem::swap(&mut tracing, &mut writing);
                pending = Some(end);
                at = end;
            }
        }
    } else {
        counts.emitted = range.end - range.start;
        counts.absorbed = counts.emitted;
    }
    let w = writer.finish(counts.emitted)?;
    let seconds = start.elapsed().as_secs_f64();
    let stats = TraceStats {
        scene: scene_name.to_string(),
        seed: opts.seed,
        shard: opts.shard.to_string(),
        sequence: opts.sequence.to_string(),
        photons_total: opts.photons,
        photons_emitted: counts.emitted,
        photons_stored: counts.stored,
        photons_absorbed: counts.absorbed,
        photons_escaped: counts.escaped,
        photons_direct: counts.direct,
        photons_capped: counts.capped,
        seconds,
        photons_per_second: if seconds > 0.0 {
            counts.emitted as f64 / seconds
        } else {
            0.0
        },
        threads: rayon::current_num_threads(),
        peak_rss_bytes: None,
        lights: emitter
            .lights
            .iter()
            .map(|l| LightStats {
                name: l.name.clone(),
                power: scene.lights[l.light].power() as f64,
                photons: l.range.end - l.range.start,
                cone_solid_angle: l.aim.total_solid_angle(),
                map_solid_angle: l.aim.map().map(|m| m.solid_angle()),
            })
            .collect(),
    };
    Ok((w, stats))
}

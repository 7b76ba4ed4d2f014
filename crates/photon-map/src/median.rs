//! The balancing's median split: puts the photon of rank k on one axis at index k, those
//! below it before and those above after, and returns the exact boxes of the two sides, so
//! that neither child scans its photons again to find its axis of largest extent.
//!
//! A large segment is split in the way of Floyd and Rivest's selection: the keys of an evenly
//! spaced sample of the segment give two pivots that bracket rank k with high probability;
//! one branchless pass sends the photons above the upper pivot right, a second one (over the
//! rest, about half) sends those below the lower pivot left, and the few in between (a few
//! percent) are split the same way, recursively. Each pass adds the photons it places for good
//! to that side's box. So a split reads the segment about 1.5 times, where a quickselect
//! (`select_nth_unstable`) reads it two to three times and the box then takes one more. A
//! segment the caches cannot hold is read once: the first pass compacts each block it finishes
//! on the left while the block is in the cache ([`three_ways`]). When the pivots miss rank k
//! (an unlucky sample, many equal keys) the segment is selected by the standard library and
//! its sides scanned: slower, as correct. The root's split is shared by two tasks
//! ([`split_shared`]).
//!
//! Everything depends only on the segment's contents, so the bytes are the same whatever
//! thread runs it.

use rayon::prelude::*;

use crate::photon::Photon;

/// A box of photon positions: the smallest and largest coordinate per axis (the fourth lane
/// is ignored). Empty: +inf and -inf.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Extent {
    pub lo: [f32; 4],
    pub hi: [f32; 4],
}

impl Extent {
    pub const EMPTY: Extent = Extent {
        lo: [f32::INFINITY; 4],
        hi: [f32::NEG_INFINITY; 4],
    };

    /// The box of both (exact: min and max, so any grouping gives the same extents).
    pub fn union(self, o: Extent) -> Extent {
        Extent {
            lo: std::array::from_fn(|k| {
                if self.lo[k] < o.lo[k] {
                    self.lo[k]
                } else {
                    o.lo[k]
                }
            }),
            hi: std::array::from_fn(|k| {
                if self.hi[k] > o.hi[k] {
                    self.hi[k]
                } else {
                    o.hi[k]
                }
            }),
        }
    }

    /// Takes in a point (its four lanes). Written as "keep the bound unless the point is
    /// beyond it" (the operand order of SSE's minps and maxps), so each bound is updated in
    /// its register, with no copy; for finite coordinates this is min and max (of equal
    /// values, only the sign of a zero can differ, which no extent sees).
    #[inline(always)]
    fn add(&mut self, v: [f32; 4]) {
        for (k, &x) in v.iter().enumerate() {
            self.lo[k] = if self.lo[k] < x { self.lo[k] } else { x };
            self.hi[k] = if self.hi[k] > x { self.hi[k] } else { x };
        }
    }

    /// The axis of largest extent (ties to the lower axis), the paper's split axis.
    pub fn largest_axis(&self) -> usize {
        let ext = [
            self.hi[0] - self.lo[0],
            self.hi[1] - self.lo[1],
            self.hi[2] - self.lo[2],
        ];
        if ext[0] >= ext[1] && ext[0] >= ext[2] {
            0
        } else if ext[1] >= ext[2] {
            1
        } else {
            2
        }
    }
}

/// The record's first 16 bytes in one load: the position and, in the fourth lane, the power's
/// bits (ignored; a NaN there fails every comparison and changes nothing).
#[inline(always)]
fn lanes(p: &Photon) -> [f32; 4] {
    bytemuck::pod_read_unaligned(&bytemuck::bytes_of(p)[..16])
}

/// Above this many photons, a box is computed in parallel parts.
const PARALLEL_EXTENT: usize = 1 << 18;

/// The box of `ps`. Compared with `<`, which compiles to packed min and max: positions are
/// finite, so no NaN handling is needed.
pub(crate) fn extent(ps: &[Photon]) -> Extent {
    if ps.len() >= PARALLEL_EXTENT {
        return ps
            .par_chunks(PARALLEL_EXTENT / 4)
            .map(extent)
            .reduce(|| Extent::EMPTY, Extent::union);
    }
    // Four independent accumulators, so the loop is not one chain of dependent min/max.
    let mut acc = [Extent::EMPTY; 4];
    let mut quads = ps.chunks_exact(4);
    for q in &mut quads {
        for (a, p) in q.iter().enumerate() {
            acc[a].add(lanes(p));
        }
    }
    for p in quads.remainder() {
        acc[0].add(lanes(p));
    }
    acc[0].union(acc[1]).union(acc[2].union(acc[3]))
}

/// Segments smaller than this are split by the standard library's selection.
const SAMPLED_MIN: usize = 2048;

/// Rearranges `ps` so that `ps[k]` is the photon of rank `k` by `position[axis]`, those before
/// it have keys `<=` its key and those after `>=`; returns the boxes of `ps[..k]` and
/// `ps[k + 1..]`. `k < ps.len()`; positions finite.
pub(crate) fn split(ps: &mut [Photon], k: usize, axis: usize) -> (Extent, Extent) {
    match axis {
        0 => split_on::<0>(ps, k),
        1 => split_on::<1>(ps, k),
        _ => split_on::<2>(ps, k),
    }
}

fn split_on<const A: usize>(ps: &mut [Photon], k: usize) -> (Extent, Extent) {
    let n = ps.len();
    debug_assert!(k < n);
    if n < SAMPLED_MIN {
        return select_and_scan::<A>(ps, k);
    }
    let (lower, upper) = pivots::<A>(ps, k);
    let (below, above, left, right) = three_ways::<A>(ps, lower, upper);
    if k < below || k >= above {
        return select_and_scan::<A>(ps, k);
    }
    let middle = &mut ps[below..above];
    let (ml, mr) = if middle.len() > n / 2 {
        // The pivots did not narrow the segment (many equal keys): no recursion on it.
        select_and_scan::<A>(middle, k - below)
    } else {
        split_on::<A>(middle, k - below)
    };
    (left.union(ml), right.union(mr))
}

/// Segments at least this long are split by [`split_shared`] when asked (the root).
pub(crate) const SHARED_MIN: usize = 1 << 20;

/// As [`split`], with the work shared by two tasks, for the root's split (no other work can
/// overlap it): each half of the segment is split three ways (below, between and above the
/// pivots) on its own, then three exchanges of adjacent runs bring the classes together, and
/// the few between the pivots are split as in [`split`]. The halves are fixed (n / 2), so the
/// arrangement is the same on any number of threads; it is not [`split`]'s. Segments shorter
/// than [`SHARED_MIN`] go to [`split`].
pub(crate) fn split_shared(ps: &mut [Photon], k: usize, axis: usize) -> (Extent, Extent) {
    if ps.len() < SHARED_MIN {
        return split(ps, k, axis);
    }
    match axis {
        0 => split_shared_on::<0>(ps, k),
        1 => split_shared_on::<1>(ps, k),
        _ => split_shared_on::<2>(ps, k),
    }
}

fn split_shared_on<const A: usize>(ps: &mut [Photon], k: usize) -> (Extent, Extent) {
    let n = ps.len();
    let h = n / 2;
    let (lower, upper) = pivots::<A>(ps, k);
    // Each half ends as [below | between | above] (A, M, B): `three_ways` gives where M and
    // B start, and the boxes of A and B.
    let (first, second) = ps.split_at_mut(h);
    let ((a1, b1_start, below1, above1), (a2, b2_start, below2, above2)) = rayon::join(
        || three_ways::<A>(first, lower, upper),
        || three_ways::<A>(second, lower, upper),
    );
    let (m1, m2) = (b1_start - a1, b2_start - a2);
    let b1 = h - a1 - m1;
    // [A1 M1 B1 A2 M2 B2] -> [A1 M1 A2 B1 M2 B2] -> [A1 A2 M1 B1 M2 B2] -> [A1 A2 M1 M2 B1 B2].
    exchange(ps, a1 + m1, b1, a2);
    exchange(ps, a1, m1, a2);
    exchange(ps, a1 + a2 + m1, b1, m2);
    let (below, above) = (a1 + a2, a1 + a2 + m1 + m2);
    if k < below || k >= above {
        return select_and_scan::<A>(ps, k);
    }
    let middle = &mut ps[below..above];
    let (ml, mr) = if middle.len() > h {
        select_and_scan::<A>(middle, k - below)
    } else {
        split_on::<A>(middle, k - below)
    };
    (
        below1.union(below2).union(ml),
        above1.union(above2).union(mr),
    )
}

/// Puts the run of `y` photons at `p + x` before the run of `x` photons at `p` (the order
/// within each run is not kept): the shorter run is swapped with the far end of the longer,
/// in parallel parts.
fn exchange(ps: &mut [Photon], p: usize, x: usize, y: usize) {
    let t = x.min(y);
    let (front, back) = ps.split_at_mut(p + x + y - t);
    front[p..p + t]
        .par_chunks_mut(1 << 16)
        .zip(back[..t].par_chunks_mut(1 << 16))
        .for_each(|(a, b)| a.swap_with_slice(b));
}

/// As [`split`] (the same arrangement), without scanning for the boxes when the segment is
/// short: for a split whose halves are leaves, which need no box.
pub(crate) fn select(ps: &mut [Photon], k: usize, axis: usize) {
    if ps.len() < SAMPLED_MIN {
        match axis {
            0 => select_std::<0>(ps, k),
            1 => select_std::<1>(ps, k),
            _ => select_std::<2>(ps, k),
        }
    } else {
        split(ps, k, axis);
    }
}

/// The standard library's selection, then both sides scanned.
fn select_and_scan<const A: usize>(ps: &mut [Photon], k: usize) -> (Extent, Extent) {
    select_std::<A>(ps, k);
    (extent(&ps[..k]), extent(&ps[k + 1..]))
}

/// The standard library's selection on axis `A`. Positions are finite, so `<` orders them
/// (cheaper than `total_cmp`'s integer transform per comparison).
#[inline(always)]
fn select_std<const A: usize>(ps: &mut [Photon], k: usize) {
    ps.select_nth_unstable_by(k, |a, b| {
        a.position[A]
            .partial_cmp(&b.position[A])
            .unwrap_or(std::cmp::Ordering::Equal)
    });
}

/// Floyd and Rivest's sample size, n^(2/3) / 2, from 64 to 2^15 keys (n >= SAMPLED_MIN).
fn sample_size(n: usize) -> usize {
    ((n as f64).powf(2.0 / 3.0) * 0.5).clamp(64.0, 32768.0) as usize
}

/// Two keys from an evenly spaced sample that bracket rank `k` of `ps` with high probability:
/// the sample's ranks k s / n -+ 1.5 sqrt(s) (three standard deviations of where rank k falls
/// in a sample of s). Past the sample's ends, -inf or +inf (that side's pass keeps all).
fn pivots<const A: usize>(ps: &[Photon], k: usize) -> (f32, f32) {
    let n = ps.len();
    let s = sample_size(n);
    let stride = n / s;
    let mut keys: Vec<f32> = (0..s)
        .map(|j| ps[j * stride + stride / 2].position[A])
        .collect();
    let at = (k as f64 * s as f64 / n as f64) as usize;
    let delta = (1.5 * (s as f64).sqrt()).ceil() as usize;
    // Two selections in the sample, not a sort: the sort's comparisons of random keys are
    // mispredicted branches, and at the lower levels of the tree they add up.
    let lower = match at.checked_sub(delta) {
        Some(i) => *keys.select_nth_unstable_by(i, f32::total_cmp).1,
        None => f32::NEG_INFINITY,
    };
    let from = at.saturating_sub(delta);
    let upper = if at + delta < s {
        *keys[from..]
            .select_nth_unstable_by(at + delta - from, f32::total_cmp)
            .1
    } else {
        f32::INFINITY
    };
    (lower, upper)
}

/// Segments at least this long (beyond the caches) are split three ways in one pass
/// ([`three_ways`]).
const COMPACT_MIN: usize = 1 << 21;

/// Splits `ps` three ways by key: those below `lower`, those from `lower` to `upper`, those
/// above `upper`; returns where the second and third groups start and the boxes of the first
/// and third.
///
/// Two block partitions: keys above `upper` to the right, then, of the rest, keys below
/// `lower` to the left. A segment of [`COMPACT_MIN`] photons or more, which the caches do not
/// hold, is done in one pass instead: each block the first partition finishes on the left is
/// compacted at once, while in the cache, its keys below `lower` moved down to the end of the
/// first group and the others (a few percent) set aside, to be put back after it. If the set
/// aside outgrows a sixteenth of the segment (many keys between the pivots), they are put
/// back and the second partition runs as usual.
fn three_ways<const A: usize>(
    ps: &mut [Photon],
    lower: f32,
    upper: f32,
) -> (usize, usize, Extent, Extent) {
    let mut right = Extent::EMPTY;
    let mut compact = (ps.len() >= COMPACT_MIN).then(|| Compact::<A>::new(lower, ps.len() / 16));
    let above = partition::<A>(
        ps,
        |key| key <= upper,
        |ps, block| {
            if let Some(c) = compact.as_mut() {
                c.block(ps, block);
            }
        },
        |others| right = right.union(extent(others)),
    );
    if let Some((below, left)) = compact.and_then(|c| c.finish(ps)) {
        return (below, above, left, right);
    }
    let mut left = Extent::EMPTY;
    let below = partition::<A>(
        &mut ps[..above],
        |key| key < lower,
        |ps, block| left = left.union(extent(&ps[block])),
        |_| {},
    );
    (below, above, left, right)
}

/// The one-pass compaction of [`three_ways`]: `ps[..low]` holds the keys below `lower` seen
/// so far, `set_aside` the others kept, and `ps[low..]` up to the block being finished is free.
struct Compact<const A: usize> {
    lower: f32,
    low: usize,
    low_box: Extent,
    set_aside: Vec<Photon>,
    /// The most set aside (not `set_aside.capacity()`, which the allocator may round up: the
    /// arrangement must depend on the segment only).
    cap: usize,
    gave_up: bool,
}

impl<const A: usize> Compact<A> {
    fn new(lower: f32, cap: usize) -> Self {
        Compact {
            lower,
            low: 0,
            low_box: Extent::EMPTY,
            set_aside: Vec::with_capacity(cap),
            cap,
            gave_up: false,
        }
    }

    /// Takes in a finished block of kept photons (`ps[block]`, which starts where the free
    /// part ends).
    fn block(&mut self, ps: &mut [Photon], block: std::ops::Range<usize>) {
        if self.gave_up {
            return;
        }
        debug_assert_eq!(self.low + self.set_aside.len(), block.start);
        if self.set_aside.len() + block.len() > self.cap {
            // Too many between the pivots: put them back, leave the rest to a second pass.
            let back = self.low..block.start;
            ps[back].copy_from_slice(&self.set_aside);
            self.gave_up = true;
            return;
        }
        let start = self.low;
        for j in block {
            let p = ps[j];
            // Rare (a few percent of the keys): a well predicted branch.
            if p.position[A] < self.lower {
                ps[self.low] = p;
                self.low += 1;
            } else {
                self.set_aside.push(p);
            }
        }
        self.low_box = self.low_box.union(extent(&ps[start..self.low]));
    }

    /// Puts the set-aside photons back after the low ones: the first group's end and box, or
    /// None if it gave up (then `ps` holds what the partition alone leaves).
    fn finish(self, ps: &mut [Photon]) -> Option<(usize, Extent)> {
        if self.gave_up {
            return None;
        }
        ps[self.low..self.low + self.set_aside.len()].copy_from_slice(&self.set_aside);
        Some((self.low, self.low_box))
    }
}

/// Photons classified per block by [`partition`].
const BLOCK: usize = 128;

/// Branchless block partition (Edelkamp and Weiss's BlockQuicksort, a Hoare partition): the
/// photons whose key passes `keep` end up first (in some order), the others after them.
/// Returns how many were kept. A block of photons at each end is classified without branches,
/// recording the offsets of those on the wrong side, and the two lists are swapped pairwise.
/// Every photon is read once and only the misplaced are written, half the memory traffic of a
/// Lomuto partition. Each block, once done (all its photons on one side), is handed over while
/// it is still in the cache: `kept_done(ps, range)` for the kept side (blocks in order from
/// the start, the last range ending where the kept photons end), `others_done(photons)` for
/// the other. That is where boxes are taken: boxing while classifying would take a choice
/// between two floats per photon, which the compiler makes a branch that random keys
/// mispredict.
#[inline(always)]
fn partition<const A: usize>(
    ps: &mut [Photon],
    keep: impl Fn(f32) -> bool,
    mut kept_done: impl FnMut(&mut [Photon], std::ops::Range<usize>),
    mut others_done: impl FnMut(&[Photon]),
) -> usize {
    let (mut l, mut r) = (0, ps.len());
    let mut wrong_l = [0u8; BLOCK];
    let mut wrong_r = [0u8; BLOCK];
    let (mut start_l, mut num_l, mut start_r, mut num_r) = (0, 0, 0, 0);
    // Invariant: ps[..l] all kept, ps[r..] all not kept; the blocks ps[l..l + BLOCK] and
    // ps[r - BLOCK..r] are disjoint (r - l >= 2 BLOCK).
    while r - l >= 2 * BLOCK {
        if num_l == 0 {
            start_l = 0;
            for (j, p) in ps[l..l + BLOCK].iter().enumerate() {
                // num_l <= j < BLOCK: the mask only spares the bounds check.
                wrong_l[num_l & (BLOCK - 1)] = j as u8;
                num_l += !keep(p.position[A]) as usize;
            }
        }
        if num_r == 0 {
            start_r = 0;
            for (j, p) in ps[r - BLOCK..r].iter().rev().enumerate() {
                wrong_r[num_r & (BLOCK - 1)] = j as u8;
                num_r += keep(p.position[A]) as usize;
            }
        }
        let num = num_l.min(num_r);
        for (&a, &b) in wrong_l[start_l..start_l + num]
            .iter()
            .zip(&wrong_r[start_r..start_r + num])
        {
            ps.swap(l + a as usize, r - 1 - b as usize);
        }
        (num_l, num_r) = (num_l - num, num_r - num);
        (start_l, start_r) = (start_l + num, start_r + num);
        if num_l == 0 {
            kept_done(ps, l..l + BLOCK);
            l += BLOCK;
        }
        if num_r == 0 {
            others_done(&ps[r - BLOCK..r]);
            r -= BLOCK;
        }
    }
    // The rest (under three blocks, some of it classified already) by a Lomuto partition.
    let kept = partition_lomuto::<A>(&mut ps[l..r], keep);
    others_done(&ps[l + kept..r]);
    kept_done(ps, l..l + kept);
    l + kept
}

/// Branchless Lomuto partition, as [`partition`] without the box (for short ranges).
fn partition_lomuto<const A: usize>(ps: &mut [Photon], keep: impl Fn(f32) -> bool) -> usize {
    let mut kept = 0;
    for i in 0..ps.len() {
        let x = ps[i];
        let stay = keep(x.position[A]);
        ps[i] = ps[kept];
        ps[kept] = x;
        kept += stay as usize;
    }
    kept
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use glam::Vec3;
    use proptest::prelude::*;

    fn photons(keys: &[[f32; 3]]) -> Vec<Photon> {
        keys.iter()
            .enumerate()
            .map(|(i, &p)| Photon::new(Vec3::from_array(p), Vec3::ONE, Vec3::Y).with_kind(i as u16))
            .collect()
    }

    /// The box by brute force, on the three coordinates.
    fn brute_box(ps: &[Photon]) -> ([f32; 3], [f32; 3]) {
        let mut b = ([f32::INFINITY; 3], [f32::NEG_INFINITY; 3]);
        for p in ps {
            for c in 0..3 {
                b.0[c] = b.0[c].min(p.position[c]);
                b.1[c] = b.1[c].max(p.position[c]);
            }
        }
        b
    }

    fn three(e: Extent) -> ([f32; 3], [f32; 3]) {
        ([e.lo[0], e.lo[1], e.lo[2]], [e.hi[0], e.hi[1], e.hi[2]])
    }

    /// Splits a copy of `input` at `k` on `axis` and checks it against brute force: the same
    /// photons, rank k at k with no key above it before it and none below it after, and the
    /// boxes of the two sides exact.
    fn check_split(input: &[Photon], k: usize, axis: usize) {
        check_split_by(split, input, k, axis);
    }

    type Split = fn(&mut [Photon], usize, usize) -> (Extent, Extent);

    /// As [`check_split`], for the split `by`.
    fn check_split_by(by: Split, input: &[Photon], k: usize, axis: usize) {
        let mut ps = input.to_vec();
        let (left, right) = by(&mut ps, k, axis);
        let mut kinds: Vec<u16> = ps.iter().map(|p| p.kind()).collect();
        kinds.sort_unstable();
        let mut want: Vec<u16> = input.iter().map(|p| p.kind()).collect();
        want.sort_unstable();
        assert_eq!(kinds, want, "not a permutation (n {}, k {k})", input.len());
        let key = |p: &Photon| p.position[axis];
        let median = key(&ps[k]);
        let mut sorted: Vec<f32> = input.iter().map(key).collect();
        sorted.sort_unstable_by(f32::total_cmp);
        assert_eq!(median, sorted[k], "rank {k} of {}", input.len());
        assert!(
            ps[..k].iter().all(|p| key(p) <= median),
            "a larger key before k"
        );
        assert!(
            ps[k + 1..].iter().all(|p| key(p) >= median),
            "a smaller key after k"
        );
        assert_eq!(
            three(left),
            brute_box(&ps[..k]),
            "left box (n {}, k {k})",
            ps.len()
        );
        assert_eq!(three(right), brute_box(&ps[k + 1..]), "right box");
    }

    /// Uniform numbers in [0, 1) from `seed` (splitmix64), for the balancing's tests too.
    pub(crate) fn uniform(seed: u64) -> impl FnMut() -> f32 {
        let mut s = seed;
        move || {
            s = s.wrapping_add(0x9e37_79b9_7f4a_7c15);
            let mut z = s;
            z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
            ((z ^ (z >> 31)) >> 40) as f32 / (1u64 << 24) as f32
        }
    }

    fn noise(n: usize, seed: u64) -> Vec<[f32; 3]> {
        let mut u = uniform(seed);
        let mut rnd = move || u() - 0.5;
        (0..n).map(|_| [rnd(), rnd() * 1e-3, rnd() * 7.0]).collect()
    }

    /// Sizes across the thresholds (blocks, the sampled path, the recursion into the middle),
    /// ranks at both ends and in the middle, every axis.
    #[test]
    fn split_is_a_selection_with_exact_boxes() {
        for n in [
            1,
            2,
            3,
            2 * BLOCK - 1,
            2 * BLOCK + 1,
            SAMPLED_MIN - 1,
            SAMPLED_MIN,
            SAMPLED_MIN + 1,
            3 * SAMPLED_MIN + 77,
            100_003,
            PARALLEL_EXTENT + 5,
        ] {
            let input = photons(&noise(n, n as u64));
            for k in [0, n / 3, n / 2, n - 1] {
                for axis in 0..3 {
                    check_split(&input, k, axis);
                }
            }
        }
    }

    /// Inputs that defeat the sample: all keys equal, two keys, sorted and reversed, and one
    /// whose sampled positions hold the largest keys (the pivots miss rank k and the split
    /// falls back to the standard selection), and a plane (all y equal).
    #[test]
    fn split_survives_keys_that_defeat_the_sample() {
        let n = 3 * SAMPLED_MIN + 5;
        let stride = n / sample_size(n);
        let cases: Vec<Vec<[f32; 3]>> = vec![
            vec![[0.25, -1.0, 3.0]; n],
            (0..n).map(|i| [(i % 2) as f32, 0.0, 0.0]).collect(),
            (0..n).map(|i| [i as f32, 0.0, -(i as f32)]).collect(),
            (0..n).map(|i| [(n - i) as f32, 1.0, 0.0]).collect(),
            (0..n)
                .map(|i| {
                    let x = if i % stride == stride / 2 {
                        1e6 + i as f32
                    } else {
                        i as f32
                    };
                    [x, 0.0, 0.0]
                })
                .collect(),
            (0..n)
                .map(|i| [(i * 7919 % 1009) as f32, 0.0, (i % 13) as f32])
                .collect(),
        ];
        for c in &cases {
            let input = photons(c);
            for k in [0, n / 2, n - 1] {
                for axis in 0..3 {
                    check_split(&input, k, axis);
                }
            }
        }
    }

    /// The root's shared split is a selection with exact boxes, and arranges the photons the
    /// same on one thread and on two: spread keys, ties, and keys whose sampled positions hold
    /// the largest ones (the pivots miss rank k: the standard selection takes over).
    #[test]
    fn shared_split_is_a_selection_the_same_on_any_thread_count() {
        let n = SHARED_MIN + 1001;
        let stride = n / sample_size(n);
        let cases: Vec<Vec<[f32; 3]>> = vec![
            noise(n, 11),
            (0..n)
                .map(|i| [(i % 5) as f32, 0.0, (i % 3) as f32])
                .collect(),
            (0..n)
                .map(|i| {
                    let x = if i % stride == stride / 2 { 1e7 } else { 0.5 };
                    [x, i as f32, 0.0]
                })
                .collect(),
        ];
        let pool = |threads| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap()
        };
        for c in &cases {
            let input = photons(c);
            for (k, axis) in [(n / 2, 0), (n / 3, 2), (n - 1, 1)] {
                check_split_by(split_shared, &input, k, axis);
                let on = |threads| {
                    let mut ps = input.clone();
                    pool(threads).install(|| split_shared(&mut ps, k, axis));
                    ps
                };
                assert!(on(1) == on(2), "k {k}, axis {axis}");
            }
        }
    }

    /// A segment beyond the caches is split three ways in one pass (its kept blocks compacted
    /// as they finish), or, when too many keys lie between the pivots, in two: spread keys,
    /// keys of two values (the compaction gives up), and a plane.
    #[test]
    fn one_pass_split_is_a_selection_with_exact_boxes() {
        let n = COMPACT_MIN + 3;
        let cases: Vec<Vec<[f32; 3]>> = vec![
            noise(n, 21),
            (0..n)
                .map(|i| [(i % 2) as f32, 0.5, (i % 7) as f32])
                .collect(),
            (0..n)
                .map(|i| [(i * 7919 % 100_003) as f32, 0.0, 1.0])
                .collect(),
        ];
        for c in &cases {
            let input = photons(c);
            for (k, axis) in [(n / 2, 0), (n / 3, 2), (n - 1, 0)] {
                check_split(&input, k, axis);
            }
        }
    }

    /// `select` arranges the photons as `split` does (it only skips the boxes).
    #[test]
    fn select_is_split_without_the_boxes() {
        for n in [1, 40, SAMPLED_MIN - 1, SAMPLED_MIN, 5 * SAMPLED_MIN + 3] {
            let input = photons(&noise(n, 7 * n as u64));
            for axis in 0..3 {
                let (mut a, mut b) = (input.clone(), input.clone());
                split(&mut a, n / 2, axis);
                select(&mut b, n / 2, axis);
                assert!(a == b, "n {n}, axis {axis}");
            }
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]
        /// Random sizes and ranks, keys from a few values (many ties) or spread.
        #[test]
        fn split_matches_brute_force(
            keys in prop::collection::vec((0u8..6, -1e3f32..1e3), 1..6000),
            pick in 0.0f64..1.0,
            axis in 0usize..3,
            ties in any::<bool>(),
        ) {
            let pts: Vec<[f32; 3]> = keys
                .iter()
                .map(|&(a, b)| {
                    let v = if ties { a as f32 } else { b };
                    [v, b * 0.5, -v]
                })
                .collect();
            let k = ((pts.len() - 1) as f64 * pick) as usize;
            check_split(&photons(&pts), k, axis);
        }
    }
}

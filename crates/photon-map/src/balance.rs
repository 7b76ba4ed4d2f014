//! Balancing: the paper's left-balanced kd-tree, in place, in heap order (and the same
//! median splits in the bucketed in-order layout).
//!
//! Two passes over the photon array, no second copy of it:
//! 1. Recursively, on each segment, pick the axis of largest extent of the segment's box and
//!    select (not sort) the element at the left subtree's size as median: the segment ends up
//!    as the left-balanced tree's in-order layout. The selection ([`median::split`]) also
//!    returns the boxes of the two halves, so only the whole array's box is scanned (in
//!    parallel parts). The halves are independent, so large ones are split across threads
//!    with `rayon::join`; the root's split itself is shared by two tasks
//!    ([`median::split_shared`]). Segments of at most [`PRESORTED_MAX`] photons are balanced
//!    whole from index lists sorted once per axis ([`balance_presorted`]).
//! 2. Permute the in-order layout to heap order (node i at index i-1, children 2i, 2i+1) by
//!    following the permutation's cycles, in parallel (see [`inorder_to_heap`]).
//!
//! Every step computes exactly what the serial algorithm does (min and max are exact, each
//! segment's arrangement depends only on its photons, the root's halves are fixed, the
//! permutation is fixed), so the bytes are the same with any number of threads.
//!
//! Peak extra memory: two bits a photon for the permutation's cycles (n/4 bytes, 1.25 % of
//! the 20-byte records) and a few hundred bytes per 4096 photons of its long cycles, the
//! selection's sample (at most 128 KiB a thread), the presorted lists (about 590 KiB a
//! thread), the recursion's O(log n) stack, and rayon's threads. Time O(n log n).

use rayon::prelude::*;

use crate::median::{self, Extent, extent};
use crate::nearest::prefetch;
use crate::photon::{AXIS_LEAF, Photon};
use crate::presorted::{PRESORTED_MAX, Rule, balance_presorted};

/// Nodes in the left subtree of a left-balanced (complete) binary tree of `m` nodes.
pub fn left_subtree_size(m: usize) -> usize {
    if m <= 1 {
        return 0;
    }
    let h = usize::BITS - 1 - m.leading_zeros(); // floor(log2 m) >= 1
    let half = 1usize << (h - 1);
    let last = m - ((1usize << h) - 1); // nodes on the last level
    (half - 1) + last.min(half)
}

/// In-order index (0-based) of heap node `i` (1-based) in a left-balanced tree of `n` nodes.
///
/// Closed form: in the perfect tree of the same height H, node i = 2^d + k (depth d) has
/// in-order index p = (2k + 1) 2^(H-d) - 1, and the last level's slot t sits at 2t. The
/// complete tree lacks the last-level slots t >= m (m = nodes on the last level), so subtract
/// how many of those precede p: max(0, ceil(p / 2) - m).
pub fn heap_to_inorder(i: usize, n: usize) -> usize {
    debug_assert!(i >= 1 && i <= n);
    let h = usize::BITS - 1 - n.leading_zeros();
    let d = usize::BITS - 1 - i.leading_zeros();
    let k = i - (1usize << d);
    let p = ((2 * k + 1) << (h - d)) - 1;
    let m = n + 1 - (1usize << h);
    p - p.div_ceil(2).saturating_sub(m)
}

/// Segments smaller than this are balanced on the current thread.
const PARALLEL_MIN: usize = 1 << 15;

/// The median split of `ps` at `k` on `axis`, and the boxes of its halves; when both halves
/// are leaves (at most `leaf` photons) or short enough to be presorted, only the selection, as
/// those need no box. The root's split (`root`) is shared by two tasks.
fn split_at(ps: &mut [Photon], k: usize, axis: usize, leaf: usize, root: bool) -> (Extent, Extent) {
    let boxless = leaf.max(PRESORTED_MAX);
    if k <= boxless && ps.len() - k - 1 <= boxless {
        median::select(ps, k, axis);
        (Extent::EMPTY, Extent::EMPTY)
    } else if root {
        median::split_shared(ps, k, axis)
    } else {
        median::split(ps, k, axis)
    }
}

/// Step 1: rearranges `ps` into the in-order layout of a left-balanced kd-tree and stores
/// each node's split axis in its flags (AXIS_LEAF for nodes without children).
/// `ext` is the box of `ps`; `root` whether `ps` is the whole tree.
fn inorder_balance(ps: &mut [Photon], ext: Extent, root: bool) {
    let m = ps.len();
    if m == 0 {
        return;
    }
    if m <= PRESORTED_MAX {
        balance_presorted(ps, Rule::HEAP);
        return;
    }
    let axis = ext.largest_axis();
    let l = left_subtree_size(m);
    // Halves of at most one photon are leaves.
    let (left_ext, right_ext) = split_at(ps, l, axis, 1, root);
    ps[l].set_axis(axis as u16);
    let (left, rest) = ps.split_at_mut(l);
    let right = &mut rest[1..];
    if m >= PARALLEL_MIN {
        rayon::join(
            || inorder_balance(left, left_ext, false),
            || inorder_balance(right, right_ext, false),
        );
    } else {
        inorder_balance(left, left_ext, false);
        inorder_balance(right, right_ext, false);
    }
}

/// Step 2: permutes the in-order layout into heap order in place: heap slot `j` receives the
/// photon at in-order index `heap_to_inorder(j + 1)`, following the permutation's cycles.
///
/// The cycles depend only on n, so they are found from the indices alone ([`Cycles::of`], run
/// beside step 1), with two bits a slot. Most slots lie on a few very long cycles, which are
/// cut into runs of at most [`RUN`] slots, each run moved by one task with the photon its last
/// slot receives saved beforehand (the next run overwrites it); the short cycles are moved
/// whole, each by the task that owns its smallest slot. Every slot is read and written by one
/// task only, so the tasks run in parallel and the result is the serial one's, byte for byte.
/// Each task prefetches the photons a few slots ahead on its path (the path is known from
/// the indices), which hides most of the memory latency of the scattered reads.
fn inorder_to_heap(ps: &mut [Photon], cycles: Cycles) {
    let n = ps.len();
    debug_assert_eq!(cycles.n, n);
    // The photon each run's last slot receives: the one at the next run's first slot.
    let saved: Vec<Photon> = cycles.runs.iter().map(|r| ps[r.next]).collect();
    let base = SharedPhotons(ps.as_mut_ptr());
    let base = &base;
    rayon::join(
        || {
            cycles.runs.par_iter().zip(&saved).for_each(|(r, &last)| {
                // SAFETY: runs partition the slots of the long cycles, so this task alone
                // reads and writes its run's slots (its last source is the saved copy).
                unsafe { move_path(base.0, n, r.first, r.len, last) };
            });
        },
        || {
            let words = &cycles.leaders;
            words
                .par_iter()
                .enumerate()
                .with_min_len(256)
                .for_each(|(w, &bits)| {
                    let mut bits = bits;
                    while bits != 0 {
                        let start = w * 64 + bits.trailing_zeros() as usize;
                        bits &= bits - 1;
                        // SAFETY: a short cycle's slots are touched only by the task owning its
                        // smallest slot (its leader), and by no run.
                        unsafe {
                            let first = *base.0.add(start);
                            let len = cycle_len(start, n);
                            move_path(base.0, n, start, len, first);
                        }
                    }
                });
        },
    );
}

/// The base of the photon array, shared by the tasks of [`inorder_to_heap`], which touch
/// disjoint slots.
struct SharedPhotons(*mut Photon);
// SAFETY: see `inorder_to_heap`: every slot is accessed by one task only.
unsafe impl Sync for SharedPhotons {}

/// The source (in-order index) of heap slot `j` (0-based).
#[inline(always)]
fn source(j: usize, n: usize) -> usize {
    heap_to_inorder(j + 1, n)
}

/// Length of the cycle through `start`.
fn cycle_len(start: usize, n: usize) -> usize {
    let (mut j, mut len) = (source(start, n), 1);
    while j != start {
        j = source(j, n);
        len += 1;
    }
    len
}

/// Moves `len` photons along the path from slot `first`: slot j receives the photon at
/// `source(j)`, the path's last slot receives `last`.
///
/// # Safety
/// `base` points to `n` photons, and no other thread touches the path's slots meanwhile.
unsafe fn move_path(base: *mut Photon, n: usize, first: usize, len: usize, last: Photon) {
    const AHEAD: usize = 16;
    let mut ahead = first;
    for _ in 0..AHEAD.min(len) {
        ahead = source(ahead, n);
        prefetch_photon(base.wrapping_add(ahead));
    }
    let mut j = first;
    for t in 0..len {
        let src = source(j, n);
        if t + AHEAD < len {
            ahead = source(ahead, n);
            prefetch_photon(base.wrapping_add(ahead));
        }
        // SAFETY: j and src are slots of the path (src < n), owned by the caller.
        unsafe { *base.add(j) = if t + 1 == len { last } else { *base.add(src) } };
        j = src;
    }
}

/// Asks the cache for the lines holding the photon at `p` (a record may straddle two).
#[inline(always)]
fn prefetch_photon(p: *const Photon) {
    prefetch(p as *const u8);
    prefetch((p as *const u8).wrapping_add(std::mem::size_of::<Photon>() - 1));
}

/// Cycles longer than this are cut into runs of this many slots.
const RUN: usize = 1 << 12;

/// A stretch of a long cycle: `len` slots from `first` along the permutation; its last slot
/// receives the photon now at `next` (the next run's first slot).
struct Run {
    first: usize,
    len: usize,
    next: usize,
}

/// The cycles of the in-order to heap permutation of `n` slots.
struct Cycles {
    n: usize,
    /// One bit a slot: the smallest slot of a short cycle.
    leaders: Vec<u64>,
    /// The long cycles, cut into runs.
    runs: Vec<Run>,
}

impl Cycles {
    /// Walks every cycle once (indices only, one bit a slot to mark those seen).
    fn of(n: usize) -> Cycles {
        let words = n.div_ceil(64);
        let mut seen = vec![0u64; words];
        let mut leaders = vec![0u64; words];
        let mut runs = Vec::new();
        let mut cuts = Vec::new();
        for start in 0..n {
            if seen[start / 64] >> (start % 64) & 1 == 1 {
                continue;
            }
            cuts.clear();
            let (mut j, mut len) = (start, 0usize);
            loop {
                seen[j / 64] |= 1 << (j % 64);
                if len % RUN == 0 {
                    cuts.push(j);
                }
                len += 1;
                j = source(j, n);
                if j == start {
                    break;
                }
            }
            if len <= RUN {
                leaders[start / 64] |= 1 << (start % 64);
            } else {
                for (i, &first) in cuts.iter().enumerate() {
                    runs.push(Run {
                        first,
                        len: RUN.min(len - i * RUN),
                        next: cuts[(i + 1) % cuts.len()],
                    });
                }
            }
        }
        Cycles { n, leaders, runs }
    }
}

/// Balances `photons` in place into the paper's left-balanced kd-tree in heap order: node i
/// (1-based) is `photons[i - 1]`, its children are nodes 2i and 2i+1 when <= n; each inner
/// node's split axis is in its flags (kind bits are kept). Positions must be finite.
pub fn balance(photons: &mut [Photon]) {
    let n = photons.len();
    let ((), cycles) = rayon::join(
        || inorder_balance(photons, extent(photons), true),
        || Cycles::of(n),
    );
    inorder_to_heap(photons, cycles);
}

/// Checks that `photons` is a valid heap-ordered kd-tree: every node lies inside the box its
/// ancestors' split planes leave it, inner nodes have a split axis 0..2. O(n), no allocation
/// beyond an O(log n) stack. Returns the first offending heap index (1-based).
pub(crate) fn check_heap(photons: &[Photon]) -> Result<(), (usize, &'static str)> {
    let n = photons.len();
    if n == 0 {
        return Ok(());
    }
    let mut stack: Vec<(usize, [f32; 3], [f32; 3])> = Vec::with_capacity(64);
    stack.push((1, [f32::NEG_INFINITY; 3], [f32::INFINITY; 3]));
    while let Some((i, lo, hi)) = stack.pop() {
        let p = &photons[i - 1];
        if !(0..3).all(|k| p.position[k] >= lo[k] && p.position[k] <= hi[k]) {
            return Err((i, "is outside its subtree's split planes"));
        }
        if 2 * i <= n {
            let axis = p.axis();
            if axis > 2 {
                return Err((i, "is an inner node without a split axis"));
            }
            let s = p.position[axis];
            let (mut hl, mut lr) = (hi, lo);
            hl[axis] = s;
            lr[axis] = s;
            stack.push((2 * i, lo, hl));
            if 2 * i < n {
                stack.push((2 * i + 1, lr, hi));
            }
        }
    }
    Ok(())
}

/// `ext` is the box of `ps`; `root` whether `ps` is the whole tree.
fn bucketed(ps: &mut [Photon], bucket: usize, ext: Extent, root: bool) {
    let m = ps.len();
    if m <= bucket {
        ps.iter_mut().for_each(|p| p.set_axis(AXIS_LEAF));
        return;
    }
    if m <= PRESORTED_MAX {
        balance_presorted(ps, Rule::bucketed(bucket));
        return;
    }
    let axis = ext.largest_axis();
    let mid = m / 2;
    let (left_ext, right_ext) = split_at(ps, mid, axis, bucket, root);
    ps[mid].set_axis(axis as u16);
    let (left, rest) = ps.split_at_mut(mid);
    let right = &mut rest[1..];
    if m >= PARALLEL_MIN {
        rayon::join(
            || bucketed(left, bucket, left_ext, false),
            || bucketed(right, bucket, right_ext, false),
        );
    } else {
        bucketed(left, bucket, left_ext, false);
        bucketed(right, bucket, right_ext, false);
    }
}

/// Balances `photons` in place into [`crate::Contents::Map(TreeLayout::Bucketed)`]: the same median splits on
/// the axis of largest extent, left in in-order layout (range `[lo, hi)` has its median at
/// `lo + (hi - lo) / 2`; the left half is `[lo, mid)`), stopping at ranges of at most
/// `bucket` photons, which stay unordered. One pass, no permutation, no extra memory.
pub fn balance_bucketed(photons: &mut [Photon], bucket: usize) {
    bucketed(photons, bucket.max(1), extent(photons), true);
}

/// Checks the bucketed layout (every photon inside the box of its ancestors' splits).
pub(crate) fn check_bucketed(
    photons: &[Photon],
    bucket: usize,
) -> Result<(), (usize, &'static str)> {
    let bucket = bucket.max(1);
    let mut stack: Vec<(usize, usize, [f32; 3], [f32; 3])> = Vec::with_capacity(64);
    stack.push((0, photons.len(), [f32::NEG_INFINITY; 3], [f32::INFINITY; 3]));
    let inside = |p: &Photon, lo: &[f32; 3], hi: &[f32; 3]| {
        (0..3).all(|k| p.position[k] >= lo[k] && p.position[k] <= hi[k])
    };
    while let Some((a, b, lo, hi)) = stack.pop() {
        if b - a <= bucket {
            if let Some(k) = (a..b).find(|&k| !inside(&photons[k], &lo, &hi)) {
                return Err((k, "is outside its bucket's split planes"));
            }
            continue;
        }
        let mid = a + (b - a) / 2;
        let p = &photons[mid];
        if !inside(p, &lo, &hi) {
            return Err((mid, "is outside its subtree's split planes"));
        }
        let axis = p.axis();
        if axis > 2 {
            return Err((mid, "is an inner node without a split axis"));
        }
        let s = p.position[axis];
        let (mut hl, mut lr) = (hi, lo);
        hl[axis] = s;
        lr[axis] = s;
        stack.push((a, mid, lo, hl));
        stack.push((mid + 1, b, lr, hi));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

    fn subtree_size(i: usize, n: usize) -> usize {
        if i > n {
            0
        } else {
            1 + subtree_size(2 * i, n) + subtree_size(2 * i + 1, n)
        }
    }

    #[test]
    fn left_subtree_size_matches_the_heap() {
        for m in 0..300 {
            assert_eq!(left_subtree_size(m), subtree_size(2, m), "m = {m}");
        }
    }

    #[test]
    fn heap_to_inorder_is_the_inorder_walk() {
        for n in 1..200 {
            let mut order = Vec::new();
            fn walk(i: usize, n: usize, out: &mut Vec<usize>) {
                if i <= n {
                    walk(2 * i, n, out);
                    out.push(i);
                    walk(2 * i + 1, n, out);
                }
            }
            walk(1, n, &mut order);
            for (k, &i) in order.iter().enumerate() {
                assert_eq!(heap_to_inorder(i, n), k, "n = {n}, i = {i}");
            }
        }
    }

    fn pts(v: &[[f32; 3]]) -> Vec<Photon> {
        v.iter()
            .enumerate()
            .map(|(i, &p)| Photon::new(Vec3::from_array(p), Vec3::ONE, Vec3::Y).with_kind(i as u16))
            .collect()
    }

    fn check_is_permutation_and_tree(before: &[Photon], after: &[Photon]) {
        assert!(check_heap(after).is_ok(), "{:?}", check_heap(after));
        let mut kinds: Vec<u16> = after.iter().map(|p| p.kind()).collect();
        kinds.sort();
        let mut want: Vec<u16> = before.iter().map(|p| p.kind()).collect();
        want.sort();
        assert_eq!(kinds, want);
        for p in after {
            let orig = before.iter().find(|q| q.kind() == p.kind()).unwrap();
            assert_eq!(orig.position, p.position);
        }
    }

    #[test]
    fn small_planar_and_duplicate_inputs() {
        let mut cases: Vec<Vec<[f32; 3]>> = vec![
            vec![],
            vec![[1.0, 2.0, 3.0]],
            vec![[1.0, 0.0, 0.0], [0.0, 0.0, 0.0]],
            vec![[1.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0.5, 0.0, 0.0]],
            vec![[0.0; 3]; 17],
        ];
        cases.push(
            (0..1000)
                .map(|i| [(i * 37 % 101) as f32, 0.0, (i * 13 % 17) as f32])
                .collect(),
        );
        cases.push((0..1000).map(|i| [(i % 3) as f32, 0.0, 0.0]).collect());
        for c in cases {
            let before = pts(&c);
            let mut after = before.clone();
            balance(&mut after);
            check_is_permutation_and_tree(&before, &after);
            for bucket in [1, 2, 5, 32] {
                let mut after = before.clone();
                balance_bucketed(&mut after, bucket);
                assert!(check_bucketed(&after, bucket).is_ok());
                let mut k: Vec<u16> = after.iter().map(|p| p.kind()).collect();
                k.sort();
                assert_eq!(k, (0..before.len() as u16).collect::<Vec<_>>());
            }
        }
    }

    #[test]
    fn large_input_uses_threads_and_stays_a_tree() {
        let c: Vec<[f32; 3]> = (0..100_000u32)
            .map(|i| {
                let h = i.wrapping_mul(2_654_435_761);
                [(h % 1000) as f32, 0.0, ((h >> 10) % 1000) as f32]
            })
            .collect();
        let mut ps = pts(&c);
        balance(&mut ps);
        assert!(check_heap(&ps).is_ok());
        // A corrupted tree is caught.
        ps.swap(0, 50_000);
        assert!(check_heap(&ps).is_err());
    }

    /// The serial balancing, kept as the reference the parallel one must reproduce byte for
    /// byte: each segment's axis from a scan of its photons (not from the boxes the splits
    /// pass down), then the same median split.
    mod reference {
        use super::*;

        fn axis(ps: &[Photon]) -> usize {
            let mut lo = [f32::INFINITY; 3];
            let mut hi = [f32::NEG_INFINITY; 3];
            for p in ps {
                for k in 0..3 {
                    lo[k] = lo[k].min(p.position[k]);
                    hi[k] = hi[k].max(p.position[k]);
                }
            }
            let ext = [hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]];
            if ext[0] >= ext[1] && ext[0] >= ext[2] {
                0
            } else if ext[1] >= ext[2] {
                1
            } else {
                2
            }
        }

        /// The root's split is shared by two tasks, as in the library; the arrangement of
        /// `median::split_shared` depends on the segment only.
        fn split(ps: &mut [Photon], k: usize, axis: usize, root: bool) {
            if root {
                median::split_shared(ps, k, axis);
            } else {
                median::split(ps, k, axis);
            }
        }

        fn inorder(ps: &mut [Photon], root: bool) {
            let m = ps.len();
            if m == 0 {
                return;
            }
            if m <= PRESORTED_MAX {
                balance_presorted(ps, Rule::HEAP);
                return;
            }
            let a = axis(ps);
            let l = left_subtree_size(m);
            split(ps, l, a, root);
            ps[l].set_axis(a as u16);
            let (left, rest) = ps.split_at_mut(l);
            inorder(left, false);
            inorder(&mut rest[1..], false);
        }

        pub fn heap(ps: &mut [Photon]) {
            inorder(ps, true);
            let n = ps.len();
            let mut moved = vec![false; n];
            for start in 0..n {
                if moved[start] {
                    continue;
                }
                let saved = ps[start];
                let mut j = start;
                loop {
                    moved[j] = true;
                    let src = heap_to_inorder(j + 1, n);
                    if src == start {
                        ps[j] = saved;
                        break;
                    }
                    ps[j] = ps[src];
                    j = src;
                }
            }
        }

        pub fn bucketed(ps: &mut [Photon], bucket: usize, root: bool) {
            let m = ps.len();
            if m <= bucket {
                ps.iter_mut().for_each(|p| p.set_axis(AXIS_LEAF));
                return;
            }
            if m <= PRESORTED_MAX {
                balance_presorted(ps, Rule::bucketed(bucket));
                return;
            }
            let a = axis(ps);
            let mid = m / 2;
            split(ps, mid, a, root);
            ps[mid].set_axis(a as u16);
            let (left, rest) = ps.split_at_mut(mid);
            bucketed(left, bucket, false);
            bucketed(&mut rest[1..], bucket, false);
        }
    }

    /// Caustic-like photons: most on a thin curve, some spread, some exactly repeated.
    fn caustic_like(n: usize, seed: u64) -> Vec<Photon> {
        let mut rnd = crate::median::tests::uniform(seed);
        (0..n)
            .map(|i| {
                let p = match i % 10 {
                    0 | 1 => [rnd() * 4.0 - 2.0, 0.0, rnd() * 4.0 - 2.0],
                    2 => [0.25, 0.0, -0.5],
                    _ => {
                        let t = rnd() * std::f32::consts::TAU;
                        let r = 0.5 * (1.0 - t.cos());
                        [r * t.cos() + 0.01 * rnd(), 0.01 * rnd(), r * t.sin()]
                    }
                };
                Photon::new(Vec3::from_array(p), Vec3::ONE, Vec3::Y).with_kind(i as u16)
            })
            .collect()
    }

    fn pool(threads: usize) -> rayon::ThreadPool {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
    }

    /// The same bytes as the serial first release, on one thread and on two, for sizes that
    /// cross every threshold (parallel recursion and extent, long cycles cut into runs, and
    /// 2^k - 1 photons, whose permutation has a million short cycles at 2^24 - 1).
    #[test]
    fn parallel_balancing_gives_the_serial_bytes() {
        for (n, seed) in [
            (0, 1),
            (1, 1),
            (2, 1),
            // The last splits above the leaves: halves of 33 and 32 photons (bucket 32), of
            // 2 and 1 (heap).
            (66, 1),
            (4, 1),
            (RUN - 1, 2),
            (RUN + 1, 3),
            (3 * RUN + 17, 4),
            (PARALLEL_MIN + 3, 5),
            ((1 << 16) - 1, 6),
            ((1 << 18) + 1001, 7),
            (600_000, 8),
            // The root's split shared by two tasks.
            (median::SHARED_MIN + 3, 9),
        ] {
            let input = caustic_like(n, seed);
            let mut want_heap = input.clone();
            reference::heap(&mut want_heap);
            let mut want_bucketed = input.clone();
            reference::bucketed(&mut want_bucketed, 32, true);
            for threads in [1, 2] {
                let mut heap = input.clone();
                pool(threads).install(|| balance(&mut heap));
                assert!(heap == want_heap, "heap, {n} photons, {threads} threads");
                let mut b = input.clone();
                pool(threads).install(|| balance_bucketed(&mut b, 32));
                assert!(
                    b == want_bucketed,
                    "bucketed, {n} photons, {threads} threads"
                );
            }
        }
    }

    /// The cycles found from the indices cover every slot once: runs of at most RUN slots
    /// chained around their cycles, and short cycles' leaders their smallest slots.
    #[test]
    fn cycles_partition_the_slots() {
        for n in [1usize, 7, 100, RUN * 3 + 5, (1 << 15) - 1, 200_003] {
            let c = Cycles::of(n);
            let mut hits = vec![0u8; n];
            for r in &c.runs {
                assert!(r.len >= 1 && r.len <= RUN);
                let mut j = r.first;
                for _ in 0..r.len {
                    hits[j] += 1;
                    j = source(j, n);
                }
                assert_eq!(j, r.next, "a run must end where the next begins");
            }
            for start in 0..n {
                if c.leaders[start / 64] >> (start % 64) & 1 == 1 {
                    let mut j = start;
                    loop {
                        assert!(j >= start, "a leader is its cycle's smallest slot");
                        hits[j] += 1;
                        j = source(j, n);
                        if j == start {
                            break;
                        }
                    }
                }
            }
            assert!(hits.iter().all(|&h| h == 1), "{n} slots");
        }
    }
}

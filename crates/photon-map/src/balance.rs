//! Balancing: the paper's left-balanced kd-tree, in place, in heap order.
//!
//! Two passes over the photon array, no second copy of it:
//! 1. Recursively, on each segment, pick the axis of largest extent of the segment's box and
//!    select (not sort) the element at the left subtree's size as median: the segment ends up
//!    as the left-balanced tree's in-order layout. The halves are independent, so large ones
//!    are split across threads with `rayon::join`.
//! 2. Permute the in-order layout to heap order (node i at index i-1, children 2i, 2i+1) by
//!    following the permutation's cycles, with one bit per photon to mark moved ones.
//!
//! Peak extra memory: n bits for the bitset (n/8 bytes, 0.6 % of the 20-byte records), the
//! recursion's O(log n) stack, and rayon's threads. Time O(n log n).

use crate::photon::{AXIS_LEAF, Photon};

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

fn axis_of_largest_extent(ps: &[Photon]) -> usize {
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

/// Step 1: rearranges `ps` into the in-order layout of a left-balanced kd-tree and stores
/// each node's split axis in its flags (AXIS_LEAF for nodes without children).
fn inorder_balance(ps: &mut [Photon]) {
    let m = ps.len();
    if m == 0 {
        return;
    }
    if m == 1 {
        ps[0].set_axis(AXIS_LEAF);
        return;
    }
    let axis = axis_of_largest_extent(ps);
    let l = left_subtree_size(m);
    // total_cmp: positions are finite (checked when read), so this is the usual order.
    ps.select_nth_unstable_by(l, |a, b| a.position[axis].total_cmp(&b.position[axis]));
    ps[l].set_axis(axis as u16);
    let (left, rest) = ps.split_at_mut(l);
    let right = &mut rest[1..];
    if m >= PARALLEL_MIN {
        rayon::join(|| inorder_balance(left), || inorder_balance(right));
    } else {
        inorder_balance(left);
        inorder_balance(right);
    }
}

/// Step 2: permutes the in-order layout into heap order in place.
fn inorder_to_heap(ps: &mut [Photon]) {
    let n = ps.len();
    let mut moved = vec![0u64; n.div_ceil(64)];
    let mut is_moved = |j: usize, set: bool| {
        let (w, b) = (j / 64, 1u64 << (j % 64));
        let was = moved[w] & b != 0;
        if set {
            moved[w] |= b;
        }
        was
    };
    for start in 0..n {
        if is_moved(start, false) {
            continue;
        }
        // Heap slot j receives the photon at in-order index heap_to_inorder(j + 1).
        let saved = ps[start];
        let mut j = start;
        loop {
            is_moved(j, true);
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

/// Balances `photons` in place into the paper's left-balanced kd-tree in heap order: node i
/// (1-based) is `photons[i - 1]`, its children are nodes 2i and 2i+1 when <= n; each inner
/// node's split axis is in its flags (kind bits are kept). Positions must be finite.
pub fn balance(photons: &mut [Photon]) {
    inorder_balance(photons);
    inorder_to_heap(photons);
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

fn bucketed(ps: &mut [Photon], bucket: usize) {
    let m = ps.len();
    if m <= bucket {
        ps.iter_mut().for_each(|p| p.set_axis(AXIS_LEAF));
        return;
    }
    let axis = axis_of_largest_extent(ps);
    let mid = m / 2;
    ps.select_nth_unstable_by(mid, |a, b| a.position[axis].total_cmp(&b.position[axis]));
    ps[mid].set_axis(axis as u16);
    let (left, rest) = ps.split_at_mut(mid);
    let right = &mut rest[1..];
    if m >= PARALLEL_MIN {
        rayon::join(|| bucketed(left, bucket), || bucketed(right, bucket));
    } else {
        bucketed(left, bucket);
        bucketed(right, bucket);
    }
}

/// Balances `photons` in place into [`crate::Contents::Map(TreeLayout::Bucketed)`]: the same median splits on
/// the axis of largest extent, left in in-order layout (range `[lo, hi)` has its median at
/// `lo + (hi - lo) / 2`; the left half is `[lo, mid)`), stopping at ranges of at most
/// `bucket` photons, which stay unordered. One pass, no permutation, no extra memory.
pub fn balance_bucketed(photons: &mut [Photon], bucket: usize) {
    bucketed(photons, bucket.max(1));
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
}

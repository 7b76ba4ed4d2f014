//! Locating the N nearest photons (the paper's "locate photons"): a bounded max-heap of
//! candidates, whose top's distance shrinks the search radius, and pruning by the distance
//! to each node's split plane. The buffers live in [`NearestPhotons`], owned by the caller and
//! reused across queries: no allocation per query.
//!
//! Photons at exactly the maximum distance are excluded (strict `<`), as in Jensen's code.

use crate::photon::Photon;

/// Squared distance, in the one order of operations that every search and the brute force
/// use (so their results compare exactly).
#[inline(always)]
pub fn dist2(a: [f32; 3], b: [f32; 3]) -> f32 {
    let d = [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
    d[0] * d[0] + d[1] * d[1] + d[2] * d[2]
}

/// The result buffer of a nearest-photon query.
pub struct NearestPhotons {
    n: usize,
    /// Candidates (squared distance, photon index): `heap[..count]`, a max-heap on the
    /// distance once full; `heap[n]` is a sentinel (-inf) so that sifting may always look at
    /// both children without a bounds test.
    heap: Box<[(f32, u32)]>,
    count: usize,
    /// The current search radius squared: the query's maximum, then the heap's top.
    limit: f32,
    /// The result of the last query, filled in by `gather`: distances, indices, photons.
    d2: Vec<f32>,
    idx: Vec<u32>,
    found: Vec<Photon>,
    /// Deferred far subtrees: (node, squared distance to its split plane).
    pub(crate) stack: Vec<(u32, f32)>,
    /// Deferred far ranges of the bucketed layout: (lo, hi, squared distance to the range's
    /// cell, x's per-axis offsets to the cell).
    pub(crate) ranges: Vec<(u32, u32, f32, [f32; 3])>,
}

impl NearestPhotons {
    /// A buffer for queries of the `n` nearest photons (n >= 1).
    pub fn new(n: usize) -> Self {
        let n = n.max(1);
        NearestPhotons {
            n,
            heap: vec![(f32::NEG_INFINITY, 0); n + 1].into_boxed_slice(),
            count: 0,
            limit: 0.0,
            d2: Vec::with_capacity(n),
            idx: Vec::with_capacity(n),
            found: Vec::with_capacity(n),
            stack: Vec::with_capacity(64),
            ranges: Vec::with_capacity(64),
        }
    }

    /// How many photons a query looks for.
    pub fn capacity(&self) -> usize {
        self.n
    }

    /// The photons found by the last query (in no particular order).
    pub fn found(&self) -> &[Photon] {
        &self.found
    }

    /// Their squared distances to the query point (same order as [`found`](Self::found)).
    pub fn distances2(&self) -> &[f32] {
        &self.d2
    }

    /// (photon, squared distance) pairs of the last query.
    pub fn iter(&self) -> impl Iterator<Item = (&Photon, f32)> + '_ {
        self.found.iter().zip(self.d2.iter().copied())
    }

    /// Indices of the photons found into [`crate::PhotonMap::photons`].
    pub fn indices(&self) -> &[u32] {
        &self.idx
    }

    pub fn len(&self) -> usize {
        self.d2.len()
    }

    pub fn is_empty(&self) -> bool {
        self.d2.is_empty()
    }

    /// Whether the query found all N it asked for (then r^2 = max_dist2; otherwise the
    /// estimate should use the query's maximum radius).
    pub fn is_full(&self) -> bool {
        self.d2.len() == self.n
    }

    /// Squared distance of the farthest photon found (0 when none).
    pub fn max_dist2(&self) -> f32 {
        if self.is_full() {
            self.d2[0]
        } else {
            self.d2.iter().copied().fold(0.0, f32::max)
        }
    }

    #[inline(always)]
    pub(crate) fn limit(&self) -> f32 {
        self.limit
    }

    pub(crate) fn start(&mut self, max_dist2: f32) {
        self.count = 0;
        self.stack.clear();
        self.ranges.clear();
        // NaN or negative radius: find nothing.
        self.limit = if max_dist2 >= 0.0 { max_dist2 } else { 0.0 };
    }

    /// Offers a candidate at squared distance `d2 < self.limit()`.
    #[inline(always)]
    pub(crate) fn insert(&mut self, d2: f32, idx: u32) {
        debug_assert!(d2 < self.limit);
        if self.count < self.n {
            self.heap[self.count] = (d2, idx);
            self.count += 1;
            if self.count == self.n {
                // Full: heapify once (Jensen's trick), from now on the top is the radius.
                for i in (0..self.n / 2).rev() {
                    self.sift_down(i, self.heap[i]);
                }
                self.limit = self.heap[0].0;
            }
        } else {
            self.sift_down(0, (d2, idx));
            self.limit = self.heap[0].0;
        }
    }

    /// Places `e` at slot `i` of the full heap and sifts it down.
    #[inline(always)]
    fn sift_down(&mut self, mut i: usize, e: (f32, u32)) {
        let n = self.n;
        let h = self.heap.as_mut_ptr();
        // SAFETY: c < n and c + 1 <= n, and the heap has n + 1 slots (slot n is the -inf
        // sentinel, never larger than a real entry, so never chosen).
        unsafe {
            loop {
                let mut c = 2 * i + 1;
                if c >= n {
                    break;
                }
                c += ((*h.add(c + 1)).0 > (*h.add(c)).0) as usize;
                let child = *h.add(c);
                if child.0 <= e.0 {
                    break;
                }
                *h.add(i) = child;
                i = c;
            }
            *h.add(i) = e;
        }
    }

    /// Fills in the result (distances, indices, photon copies) after a search.
    pub(crate) fn gather(&mut self, photons: &[Photon]) {
        self.d2.clear();
        self.idx.clear();
        self.found.clear();
        for &(d, i) in &self.heap[..self.count] {
            self.d2.push(d);
            self.idx.push(i);
            self.found.push(photons[i as usize]);
        }
    }
}

/// The N nearest by scanning every photon: the reference the trees are tested against.
/// Returns (squared distance, index) pairs sorted by distance.
pub fn brute_force(photons: &[Photon], x: [f32; 3], max_dist2: f32, n: usize) -> Vec<(f32, u32)> {
    let mut all: Vec<(f32, u32)> = photons
        .iter()
        .enumerate()
        .map(|(i, p)| (dist2(p.position, x), i as u32))
        .filter(|&(d, _)| d < max_dist2)
        .collect();
    all.sort_by(|a, b| a.0.total_cmp(&b.0));
    all.truncate(n);
    all
}

/// Search of the heap-ordered tree (node i at `photons[i - 1]`).
pub(crate) fn locate_heap(photons: &[Photon], x: [f32; 3], np: &mut NearestPhotons) {
    let n = photons.len();
    let mut i = 1usize;
    if n == 0 {
        return;
    }
    loop {
        // Descend towards x, deferring far children whose plane is within the radius.
        while i <= n {
            if 8 * i <= n {
                // The node's eight great-grandchildren are contiguous (160 bytes): fetch
                // them three levels ahead of the descent.
                let block = photons.as_ptr().wrapping_add(8 * i - 1) as *const u8;
                prefetch(block);
                prefetch(block.wrapping_add(64));
                prefetch(block.wrapping_add(128));
                prefetch(block.wrapping_add(159));
            }
            let p = &photons[i - 1];
            if 2 * i <= n {
                let axis = p.axis().min(2);
                let delta = x[axis] - p.position[axis];
                let (near, far) = if delta < 0.0 {
                    (2 * i, 2 * i + 1)
                } else {
                    (2 * i + 1, 2 * i)
                };
                let plane2 = delta * delta;
                if far <= n && plane2 < np.limit() {
                    np.stack.push((far as u32, plane2));
                }
                let d2 = dist2(p.position, x);
                if d2 < np.limit() {
                    np.insert(d2, (i - 1) as u32);
                }
                i = near;
            } else {
                let d2 = dist2(p.position, x);
                if d2 < np.limit() {
                    np.insert(d2, (i - 1) as u32);
                }
                break;
            }
        }
        // Resume at the nearest deferred subtree still within the (shrunk) radius.
        loop {
            match np.stack.pop() {
                None => return,
                Some((node, plane2)) if plane2 < np.limit() => {
                    i = node as usize;
                    break;
                }
                Some(_) => {}
            }
        }
    }
}

/// Asks the cache for the line holding `p` (a hint: never faults, whatever the address).
#[inline(always)]
pub fn prefetch<T>(p: *const T) {
    #[cfg(target_arch = "x86_64")]
    // SAFETY: a prefetch is only a hint; it reads nothing and cannot fault, even for an
    // address outside any allocation (SSE is part of the x86_64 baseline).
    unsafe {
        core::arch::x86_64::_mm_prefetch(p as *const i8, core::arch::x86_64::_MM_HINT_T0)
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = p;
}

/// Prefetches what the bucketed search reads first in range `[lo, hi)`: its median photon
/// (which may straddle two lines), or the whole bucket if the range is a leaf.
#[inline(always)]
pub(crate) fn prefetch_range(photons: &[Photon], bucket: usize, lo: usize, hi: usize) {
    let base = photons.as_ptr();
    if hi - lo > bucket {
        let mid = base.wrapping_add(lo + (hi - lo) / 2);
        prefetch(mid);
        prefetch((mid as *const u8).wrapping_add(19));
    } else if hi > lo {
        let (a, b) = (
            base.wrapping_add(lo) as *const u8,
            base.wrapping_add(hi) as *const u8,
        );
        let mut line = a;
        while line < b {
            prefetch(line);
            line = line.wrapping_add(64);
        }
        prefetch(b.wrapping_sub(1));
    }
}

/// Search of the bucketed in-order layout (see [`crate::TreeLayout::Bucketed`]).
///
/// The layout is implicit, so the nodes a descent may read next are known before the
/// comparisons that choose among them: both children of each node are prefetched as soon as
/// the node is reached (below the top levels a large map's nodes are not in the caches, and
/// each level's load would otherwise wait for the previous one's), and the next deferred range is
/// prefetched while a bucket is scanned.
pub(crate) fn locate_bucketed(
    photons: &[Photon],
    bucket: usize,
    x: [f32; 3],
    np: &mut NearestPhotons,
) {
    let bucket = bucket.max(1);
    let (mut lo, mut hi) = (0usize, photons.len());
    // Per axis, x's signed offset from the current range's cell (0 inside it).
    let mut off = [0.0f32; 3];
    prefetch_range(photons, bucket, lo, hi);
    loop {
        while hi - lo > bucket {
            let mid = lo + (hi - lo) / 2;
            prefetch_range(photons, bucket, lo, mid);
            prefetch_range(photons, bucket, mid + 1, hi);
            let p = &photons[mid];
            let axis = p.axis().min(2);
            let delta = x[axis] - p.position[axis];
            let d2 = dist2(p.position, x);
            if d2 < np.limit() {
                np.insert(d2, mid as u32);
            }
            let (near, far) = if delta < 0.0 {
                ((lo, mid), (mid + 1, hi))
            } else {
                ((mid + 1, hi), (lo, mid))
            };
            // The far cell's distance to x: the offsets of the cells above it on the other
            // axes still count (Arya and Mount's incremental distance), not just this plane.
            let mut far_off = off;
            far_off[axis] = delta;
            let bound2 = cell_dist2(far_off);
            if bound2 < np.limit() && far.0 < far.1 {
                np.ranges
                    .push((far.0 as u32, far.1 as u32, bound2, far_off));
            }
            (lo, hi) = near;
        }
        if let Some(&(a, b, _, _)) = np.ranges.last() {
            prefetch_range(photons, bucket, a as usize, b as usize);
        }
        // A leaf bucket: contiguous, scanned without bounds checks (one slice).
        for (k, p) in photons[lo..hi].iter().enumerate() {
            let d2 = dist2(p.position, x);
            if d2 < np.limit() {
                np.insert(d2, (lo + k) as u32);
            }
        }
        loop {
            match np.ranges.pop() {
                None => return,
                Some((a, b, bound2, o)) if bound2 < np.limit() => {
                    (lo, hi, off) = (a as usize, b as usize, o);
                    break;
                }
                Some(_) => {}
            }
        }
    }
}

/// Squared distance to a cell from x's per-axis offsets to it. Never above [`dist2`] of any
/// photon in the cell, rounding included: each |offset| is a difference with a split plane
/// the photon lies beyond (float subtraction is monotonic, so |offset| <= |x - p| per axis),
/// and the squares are summed in dist2's order. So pruning by it stays exact.
#[inline(always)]
pub(crate) fn cell_dist2(off: [f32; 3]) -> f32 {
    off[0] * off[0] + off[1] * off[1] + off[2] * off[2]
}

/// Search of the arrival-order tree: root photon 0, `links[i]` = [left, right] (u32::MAX none).
pub(crate) fn locate_linked(
    photons: &[Photon],
    links: &[[u32; 2]],
    x: [f32; 3],
    np: &mut NearestPhotons,
) {
    if photons.is_empty() {
        return;
    }
    let mut i = 0u32;
    loop {
        while i != u32::MAX {
            let p = &photons[i as usize];
            let [l, r] = links[i as usize];
            let axis = p.axis().min(2);
            let delta = x[axis] - p.position[axis];
            let (near, far) = if delta < 0.0 { (l, r) } else { (r, l) };
            let plane2 = delta * delta;
            if far != u32::MAX && plane2 < np.limit() {
                np.stack.push((far, plane2));
            }
            let d2 = dist2(p.position, x);
            if d2 < np.limit() {
                np.insert(d2, i);
            }
            i = near;
        }
        loop {
            match np.stack.pop() {
                None => return,
                Some((node, plane2)) if plane2 < np.limit() => {
                    i = node;
                    break;
                }
                Some(_) => {}
            }
        }
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::PhotonMap;
    use glam::Vec3;
    use proptest::prelude::*;

    pub(crate) fn photon(p: [f32; 3]) -> Photon {
        Photon::new(Vec3::from_array(p), Vec3::ONE, Vec3::Y)
    }

    /// Point sets: uniform, planar (y = 0), clustered, duplicate-heavy.
    pub(crate) fn point_set() -> impl Strategy<Value = Vec<[f32; 3]>> {
        let coord = -2.0f32..2.0;
        let uniform = prop::collection::vec([coord.clone(), coord.clone(), coord.clone()], 0..400);
        let planar = prop::collection::vec(
            (coord.clone(), coord.clone()).prop_map(|(x, z)| [x, 0.0, z]),
            0..400,
        );
        let clustered = (
            prop::collection::vec([coord.clone(), coord.clone(), coord.clone()], 1..4),
            prop::collection::vec(
                (0usize..4, [-0.01f32..0.01, -0.01f32..0.01, -0.01f32..0.01]),
                0..400,
            ),
        )
            .prop_map(|(centres, offs)| {
                offs.iter()
                    .map(|&(c, o)| {
                        let c = centres[c % centres.len()];
                        [c[0] + o[0], c[1] + o[1], c[2] + o[2]]
                    })
                    .collect()
            });
        let dups = (
            prop::collection::vec([-1i8..=1, -1i8..=1, -1i8..=1], 1..5),
            prop::collection::vec(0usize..5, 0..400),
        )
            .prop_map(|(vals, picks)| {
                picks
                    .iter()
                    .map(|&k| vals[k % vals.len()].map(|v| v as f32 * 0.5))
                    .collect()
            });
        prop_oneof![uniform, planar, clustered, dups]
    }

    fn sorted(mut v: Vec<f32>) -> Vec<f32> {
        v.sort_by(f32::total_cmp);
        v
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(300))]
        #[test]
        fn trees_find_exactly_the_brute_force_distances(
            pts in point_set(),
            queries in prop::collection::vec([-2.5f32..2.5, -0.5f32..0.5, -2.5f32..2.5], 1..8),
            n in 1usize..500,
            r in prop_oneof![Just(f32::INFINITY), 0.0f32..3.0],
        ) {
            let photons: Vec<Photon> = pts.iter().map(|&p| photon(p)).collect();
            let maps = [
                PhotonMap::balanced_in_memory(photons.clone(), 1),
                PhotonMap::bucketed_in_memory(photons.clone(), 1),
                PhotonMap::bucketed_in_memory_with(photons.clone(), 1, 1),
                PhotonMap::bucketed_in_memory_with(photons.clone(), 1, 5),
                PhotonMap::unbalanced_in_memory(photons.clone(), 1),
            ];
            let mut np = NearestPhotons::new(n);
            for map in &maps {
                for q in &queries {
                    // Also query at a photon's own position (distance 0, ties).
                    let qs = [*q, pts.first().copied().unwrap_or(*q)];
                    for q in qs {
                        let max2 = r * r;
                        map.locate(Vec3::from_array(q), max2, &mut np);
                        let want = brute_force(map.photons(), q, max2, n);
                        let want_d: Vec<f32> = want.iter().map(|w| w.0).collect();
                        prop_assert_eq!(sorted(np.distances2().to_vec()), want_d.clone());
                        // The photons returned are the ones at those distances.
                        for (p, d) in np.iter() {
                            prop_assert_eq!(dist2(p.position, q), d);
                        }
                        let max = want_d.last().copied().unwrap_or(0.0);
                        prop_assert_eq!(np.max_dist2(), max);
                        prop_assert_eq!(np.is_full(), want.len() == n);
                    }
                }
            }
        }
    }

    #[test]
    fn empty_map_and_bad_radius_find_nothing() {
        let mut np = NearestPhotons::new(3);
        let map = PhotonMap::balanced_in_memory(Vec::new(), 0);
        map.locate(Vec3::ZERO, 1.0, &mut np);
        assert!(np.is_empty());
        assert_eq!(map.power_scale(), 0.0);
        let map = PhotonMap::balanced_in_memory(vec![photon([0.0; 3])], 4);
        map.locate(Vec3::ZERO, f32::NAN, &mut np);
        assert!(np.is_empty());
        map.locate(Vec3::ZERO, 1.0, &mut np);
        assert_eq!(np.len(), 1);
        assert_eq!(map.power_scale(), 0.25);
    }
}

//! The bottom of the balancing: a short segment's whole subtree built from three presorted
//! index lists instead of a median selection and a box scan per node.
//!
//! Below a few thousand photons, selecting each node's median (the standard library's
//! quickselect, two to three passes) and scanning both halves for their boxes took about half
//! of the balancing's time, most of it in the lowest seven levels. Here the segment's photons
//! are sorted once along each axis (as indices); then a node's box is the first and last
//! photon of each list, its median is at rank k of its split axis's list, and the other two
//! lists are split stably (one read and two branchless writes an entry) so that every list
//! stays sorted within each child. The photons are moved once, at the end.
//!
//! An axis on which every photon of the segment has the same coordinate (a flat receiver's:
//! the caustic photons of `ring` and `sphere` all lie at y = 0 exactly) gets no list: its
//! extent is zero at every node, so it is never the axis of largest extent except where all
//! three extents are zero, which only x can win (ties go to the lower axis); there, and in
//! leaves (kept in x order), the index order its list would hold is sorted from another list.
//! On a floor's photons that is a third less sorting and half the list splitting: the whole
//! tool ran 1320M instructions instead of 1475M at 2e6 photons (one thread), and the balance
//! took 0.82x the time at 2e7 (paired runs, one thread each).
//!
//! Ties are broken by the photon's index in the segment, so the result depends only on the
//! segment's contents (the same bytes on any thread). The split is a median split as in
//! [`crate::median::split`]: the left side holds the k lowest keys, the right side the
//! others; only the choice among equal keys and the order inside leaf buckets differ.

use bytemuck::Zeroable;

use crate::balance::left_subtree_size;
use crate::median::Extent;
use crate::photon::{AXIS_LEAF, Photon};

/// Segments of at most this many photons are balanced here (their index lists fit in u16
/// and, with the photons, in a 1 MiB L2 cache: 72 bytes of scratch and 20 of photon an
/// entry). 8191 rather than 2047: one level fewer of sampled block partitions and box scans
/// above the lists, 3.5% fewer instructions and 16% fewer mispredicted branches for the whole
/// tool at 8e6 photons (cachegrind); 16383 saves little more and outgrows the L2.
pub(crate) const PRESORTED_MAX: usize = 8191;

/// How a layout splits: the left half's size of a node of `m` photons, and the largest node
/// that is a leaf.
#[derive(Clone, Copy)]
pub(crate) struct Rule {
    pub rank: fn(usize) -> usize,
    pub leaf: usize,
}

impl Rule {
    /// The heap's split: the left-balanced tree's left subtree, down to single photons.
    pub const HEAP: Rule = Rule {
        rank: left_subtree_size,
        leaf: 1,
    };

    /// The bucketed layout's split: at the middle, down to buckets of at most `bucket`.
    pub fn bucketed(bucket: usize) -> Rule {
        Rule {
            rank: |m| m / 2,
            leaf: bucket,
        }
    }
}

/// The photon's key on an axis as an integer of the same order (`f32::total_cmp`'s), above
/// its index in the segment, which the sort carries along (and keeps in order among equal
/// keys, being stable).
#[inline(always)]
fn sort_key(x: f32, index: usize) -> u64 {
    let b = x.to_bits();
    let ordered = if b >> 31 == 1 { !b } else { b | 1 << 31 };
    (u64::from(ordered) << 32) | index as u64
}

/// Per-thread buffers, each of `PRESORTED_MAX + 1` entries (allocated once per thread).
struct Scratch {
    keys: [Vec<u64>; 3],
    spare_keys: Vec<u64>,
    lists: [Vec<u16>; 3],
    spare: Vec<u16>,
    side: Vec<u8>,
    order: Vec<u16>,
    axes: Vec<u8>,
    placed: Vec<Photon>,
}

impl Scratch {
    fn new() -> Scratch {
        let n = PRESORTED_MAX + 1;
        Scratch {
            keys: std::array::from_fn(|_| vec![0; n]),
            spare_keys: vec![0; n],
            lists: std::array::from_fn(|_| vec![0; n]),
            spare: vec![0; n],
            side: vec![0; n],
            order: vec![0; n],
            axes: vec![0; n],
            placed: vec![Photon::zeroed(); n],
        }
    }
}

thread_local! {
    static SCRATCH: std::cell::RefCell<Scratch> = std::cell::RefCell::new(Scratch::new());
}

/// Counts of each byte value of the keys' upper 32 bits, per byte.
type Counts = [[u32; 256]; 4];

/// Balances `ps` (at most [`PRESORTED_MAX`] photons) in place into the in-order layout of
/// `rule`'s tree: each inner node's median at its rank with its split axis (the axis of
/// largest extent) in its flags, leaves flagged [`AXIS_LEAF`].
pub(crate) fn balance_presorted(ps: &mut [Photon], rule: Rule) {
    let m = ps.len();
    assert!(m <= PRESORTED_MAX);
    if m == 0 {
        return;
    }
    SCRATCH.with_borrow_mut(|scratch| {
        let Scratch {
            keys,
            spare_keys,
            lists,
            spare,
            side,
            order,
            axes,
            placed,
        } = scratch;
        // One pass over the photons for the three axes' keys and their byte counts.
        let mut counts = [[[0u32; 256]; 4]; 3];
        for (i, p) in ps.iter().enumerate() {
            for axis in 0..3 {
                let k = sort_key(p.position[axis], i);
                keys[axis][i] = k;
                let h = (k >> 32) as u32;
                for (d, c) in counts[axis].iter_mut().enumerate() {
                    c[(h >> (8 * d)) as usize & 255] += 1;
                }
            }
        }
        // Flat axes (all keys equal) are not listed; with all three flat, x's list is kept
        // (the index order) to split on.
        let flat: [bool; 3] = std::array::from_fn(|axis| {
            (0..4).all(|d| {
                counts[axis][d][(keys[axis][0] >> (32 + 8 * d)) as usize & 255] as usize == m
            })
        });
        let mut listed = flat.map(|f| !f);
        if flat.iter().all(|&f| f) {
            listed[0] = true;
        }
        for axis in (0..3).filter(|&a| listed[a]) {
            radix_sort(
                &mut keys[axis][..m],
                &mut spare_keys[..m],
                &counts[axis],
                &mut lists[axis][..m],
            );
        }
        axes[..m].fill(AXIS_LEAF as u8);
        let mut tree = Tree {
            ps: &*ps,
            rule,
            listed,
            stand_in: listed.iter().position(|&l| l).unwrap_or(0),
            flat_at: std::array::from_fn(|axis| ps[0].position[axis]),
            spare,
            side,
            order,
            axes,
        };
        tree.node(lists, 0, m);
        for ((out, &i), &a) in placed.iter_mut().zip(&order[..m]).zip(&axes[..m]) {
            *out = ps[i as usize];
            out.set_axis(a.into());
        }
        ps.copy_from_slice(&placed[..m]);
    });
}

/// Writes to `list` the indices (low 16 bits) of `keys` in the order of their upper 32 bits,
/// stably (equal keys keep their order): a least significant digit radix sort, a byte a pass,
/// skipping the bytes all keys share (within a segment, usually the sign and exponent);
/// `counts` are the keys' byte counts. The last pass writes the indices; `keys` is left in
/// some intermediate order. All slices are as long as `keys`.
fn radix_sort(keys: &mut [u64], spare: &mut [u64], counts: &Counts, list: &mut [u16]) {
    let n = keys.len();
    // The bytes not shared by all keys, low to high (no allocation: this runs per segment).
    let mut passes = [0usize; 4];
    let mut count = 0;
    for d in 0..4 {
        if counts[d][(keys[0] >> (32 + 8 * d)) as usize & 255] as usize != n {
            passes[count] = d;
            count += 1;
        }
    }
    let passes = &passes[..count];
    let mut in_spare = false;
    for (p, &d) in passes.iter().enumerate() {
        let shift = 32 + 8 * d;
        let mut at = [0u32; 256];
        let mut sum = 0;
        for (a, &c) in at.iter_mut().zip(&counts[d]) {
            *a = sum;
            sum += c;
        }
        let (src, dst) = if in_spare {
            (&*spare, &mut *keys)
        } else {
            (&*keys, &mut *spare)
        };
        // SAFETY (both loops): `at[b]` starts at the number of keys in lower buckets and is
        // raised once per key of bucket b, so it stays below n = dst.len() = list.len().
        if p + 1 == passes.len() {
            for &k in src {
                unsafe {
                    let slot = at.get_unchecked_mut((k >> shift) as usize & 255);
                    *list.get_unchecked_mut(*slot as usize) = k as u16;
                    *slot += 1;
                }
            }
            return;
        }
        for &k in src {
            unsafe {
                let slot = at.get_unchecked_mut((k >> shift) as usize & 255);
                *dst.get_unchecked_mut(*slot as usize) = k;
                *slot += 1;
            }
        }
        in_spare = !in_spare;
    }
    // All keys equal: index order.
    for (l, &k) in list.iter_mut().zip(keys.iter()) {
        *l = k as u16;
    }
}

/// The recursion's state: the photons (not moved until the end), the final order (indices
/// into `ps`) and each slot's axis.
struct Tree<'a> {
    ps: &'a [Photon],
    rule: Rule,
    /// The axes that have a list (the others are flat).
    listed: [bool; 3],
    /// A listed axis, whose list stands in for a flat one's.
    stand_in: usize,
    /// Each flat axis's coordinate (that of every photon).
    flat_at: [f32; 3],
    spare: &'a mut [u16],
    /// Per photon, during a split: 1 left, 2 right, 0 the median.
    side: &'a mut [u8],
    order: &'a mut [u16],
    axes: &'a mut [u8],
}

impl Tree<'_> {
    /// Builds the subtree of slots `s..e`, whose photons are `lists[a][s..e]`, each list sorted
    /// on its axis.
    fn node(&mut self, lists: &mut [Vec<u16>; 3], s: usize, e: usize) {
        let m = e - s;
        if m <= self.rule.leaf {
            // Leaf slots keep AXIS_LEAF; they are in x order, which for a flat x is the
            // index order.
            let order = &mut self.order[s..e];
            if self.listed[0] {
                order.copy_from_slice(&lists[0][s..e]);
            } else {
                order.copy_from_slice(&lists[self.stand_in][s..e]);
                order.sort_unstable();
            }
            return;
        }
        let key = |axis: usize, j: usize| self.ps[lists[axis][j] as usize].position[axis];
        let mut ext = Extent::EMPTY;
        for axis in 0..3 {
            if self.listed[axis] {
                ext.lo[axis] = key(axis, s);
                ext.hi[axis] = key(axis, e - 1);
            } else {
                ext.lo[axis] = self.flat_at[axis];
                ext.hi[axis] = self.flat_at[axis];
            }
        }
        let axis = ext.largest_axis();
        let k = (self.rule.rank)(m);
        let mid = s + k;
        self.axes[mid] = axis as u8;
        // The split axis's list, in the node's order slots for a flat axis (which wins only
        // where all extents are zero, so only x can): its list would be the index order.
        let split: &[u16] = if self.listed[axis] {
            &lists[axis][s..e]
        } else {
            debug_assert!(axis == 0 && (0..3).all(|a| ext.hi[a] - ext.lo[a] == 0.0));
            let order = &mut self.order[s..e];
            order.copy_from_slice(&lists[self.stand_in][s..e]);
            order.sort_unstable();
            &self.order[s..e]
        };
        if k <= self.rule.leaf && m - k - 1 <= self.rule.leaf {
            // Both halves are leaves: the split axis's list is the order.
            if self.listed[axis] {
                self.order[s..e].copy_from_slice(&lists[axis][s..e]);
            }
            return;
        }
        let median = split[k];
        for &i in &split[..k] {
            self.side[i as usize] = 1;
        }
        for &i in &split[k + 1..] {
            self.side[i as usize] = 2;
        }
        self.side[median as usize] = 0;
        self.order[mid] = median;
        for (other, list) in lists.iter_mut().enumerate() {
            if other != axis && self.listed[other] {
                self.split_stably(&mut list[s..e], k, median);
            }
        }
        self.node(lists, s, mid);
        self.node(lists, mid + 1, e);
    }

    /// Rearranges `list` (sorted on its axis) by `side`: the left photons first, the median at
    /// `k`, the right ones after, each side in its old order.
    fn split_stably(&mut self, list: &mut [u16], k: usize, median: u16) {
        let n = list.len();
        let out = &mut self.spare[..n + 1];
        let side = &*self.side;
        let (mut l, mut r) = (0, k + 1);
        for &i in list.iter() {
            // Both cursors get the entry and one moves on (none for the median): a slot
            // written by the wrong side is overwritten by the next entry of its own side,
            // or is slot k (the median's) or the spare slot past the end.
            // SAFETY: entries index the segment's photons (< side.len()); l <= k and
            // r <= n: each side's cursor moves once per entry of that side, k left and
            // n - k - 1 right.
            unsafe {
                let s = *side.get_unchecked(i as usize);
                *out.get_unchecked_mut(l) = i;
                *out.get_unchecked_mut(r) = i;
                l += (s & 1) as usize;
                r += (s >> 1) as usize;
            }
        }
        debug_assert!(l == k && r == n);
        out[k] = median;
        list.copy_from_slice(&out[..n]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::median::tests::uniform;
    use glam::Vec3;

    /// The same tree by sorting: at each node, the photons sorted by (key on the axis of
    /// largest extent, index in the segment), the first k left; a node whose halves are both
    /// leaves is left in that order, any other leaf in x order.
    fn by_sorting(ps: &[Photon], rule: Rule) -> Vec<Photon> {
        fn node(set: &mut [(usize, Photon)], rule: Rule, out: &mut Vec<Photon>) {
            let m = set.len();
            let sort_on = |set: &mut [(usize, Photon)], a: usize| {
                set.sort_by(|x, y| {
                    x.1.position[a]
                        .total_cmp(&y.1.position[a])
                        .then(x.0.cmp(&y.0))
                })
            };
            if m <= rule.leaf {
                sort_on(set, 0);
                out.extend(set.iter().map(|&(_, mut p)| {
                    p.set_axis(AXIS_LEAF);
                    p
                }));
                return;
            }
            let mut ext = Extent::EMPTY;
            for (_, p) in set.iter() {
                for a in 0..3 {
                    ext.lo[a] = ext.lo[a].min(p.position[a]);
                    ext.hi[a] = ext.hi[a].max(p.position[a]);
                }
            }
            let axis = ext.largest_axis();
            sort_on(set, axis);
            let k = (rule.rank)(m);
            let (left, rest) = set.split_at_mut(k);
            let (median, right) = rest.split_first_mut().unwrap();
            let mut mp = median.1;
            mp.set_axis(axis as u16);
            if k <= rule.leaf && m - k - 1 <= rule.leaf {
                let leaf = |s: &[(usize, Photon)]| {
                    s.iter()
                        .map(|&(_, mut p)| {
                            p.set_axis(AXIS_LEAF);
                            p
                        })
                        .collect::<Vec<_>>()
                };
                out.extend(leaf(left));
                out.push(mp);
                out.extend(leaf(right));
                return;
            }
            node(left, rule, out);
            out.push(mp);
            node(right, rule, out);
        }
        let mut set: Vec<(usize, Photon)> = ps.iter().copied().enumerate().collect();
        let mut out = Vec::with_capacity(ps.len());
        node(&mut set, rule, &mut out);
        out
    }

    fn photons(n: usize, seed: u64, levels: f32) -> Vec<Photon> {
        let mut rnd = uniform(seed);
        (0..n)
            .map(|i| {
                // Coarse keys (levels > 0) make many ties.
                let mut q = || {
                    let x = rnd() * 2.0 - 1.0;
                    if levels > 0.0 {
                        (x * levels).round() / levels
                    } else {
                        x
                    }
                };
                let p = [q(), q() * 0.5, q() * 2.0];
                Photon::new(Vec3::from_array(p), Vec3::ONE, Vec3::Y).with_kind(i as u16)
            })
            .collect()
    }

    /// The lists' tree is the sorting's, slot for slot, with ties, negative zeros and sizes
    /// from 0 to the limit, for both layouts' rules.
    #[test]
    fn presorted_tree_is_the_sorted_one() {
        let mut sizes: Vec<usize> = (0..80).collect();
        sizes.extend([127, 128, 129, 255, 1000, 1023, 1024, PRESORTED_MAX]);
        for &n in &sizes {
            for (seed, levels) in [(1, 0.0), (2, 3.0), (3, 0.5)] {
                let mut input = photons(n, seed + n as u64 * 7, levels);
                if n > 3 {
                    input[1].position[0] = -0.0;
                    input[2].position[0] = 0.0;
                }
                for (name, rule) in [("bucketed", Rule::bucketed(32)), ("heap", Rule::HEAP)] {
                    let want = by_sorting(&input, rule);
                    let mut got = input.clone();
                    balance_presorted(&mut got, rule);
                    assert!(got == want, "{name}, {n} photons, seed {seed}");
                }
            }
        }
    }

    /// Axes on which every photon has the same coordinate (a floor's y, a wall's x, a line's
    /// two, a single point's three) get no list, and the tree is still the sorting's; nodes
    /// whose photons differ only in the sign of zero (all extents zero, keys not equal) too.
    #[test]
    fn flat_axes_give_the_sorted_tree() {
        let mut sizes: Vec<usize> = (1..70).collect();
        sizes.extend([129, 1000, PRESORTED_MAX]);
        for mask in 1..8u32 {
            for &n in &sizes {
                for (seed, levels) in [(4, 0.0), (5, 1.0)] {
                    let mut input = photons(n, seed + n as u64 * 3, levels);
                    for (i, p) in input.iter_mut().enumerate() {
                        for a in 0..3 {
                            if mask >> a & 1 == 1 {
                                p.position[a] = 0.25;
                            } else if levels > 0.0 && p.position[a] == 0.0 && i % 2 == 1 {
                                p.position[a] = -0.0;
                            }
                        }
                    }
                    for (name, rule) in [("bucketed", Rule::bucketed(32)), ("heap", Rule::HEAP)] {
                        let want = by_sorting(&input, rule);
                        let mut got = input.clone();
                        balance_presorted(&mut got, rule);
                        assert!(
                            got == want,
                            "{name}, flat axes {mask:03b}, {n} photons, seed {seed}"
                        );
                    }
                }
            }
        }
    }

    /// The index packed under the key never changes the key's order.
    #[test]
    fn sort_key_orders_as_total_cmp() {
        let xs = [
            f32::NEG_INFINITY,
            -1e30,
            -1.0,
            -1e-40,
            -0.0,
            0.0,
            1e-40,
            1.0,
            3e38,
            f32::INFINITY,
        ];
        for (a, &x) in xs.iter().enumerate() {
            for (b, &y) in xs.iter().enumerate() {
                assert_eq!(
                    sort_key(x, 2047).cmp(&sort_key(y, 0)).is_lt(),
                    a < b,
                    "{x} {y}"
                );
            }
        }
    }
}
